"""Helpers of the wall-style tests: small custom systems, forces, energies, ring geometry."""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path
from typing import Sequence

import numpy as np

from cellsph.model.builder import WALL_TYPE, Cell, CellSpec, build_cell, write_data
from helpers import INPUTS, cell_setup_commands, lmp_error, run_lmp

# Table 1 (SI), as in inputs/params.lmp
G, Z0, T0, BETA, GAMMA = 18e6, 100e-6, 6e-6, 0.5, 5e-6
KB = 1e-11
F0RF, F0A, F0RW = 1e-12, 2e-12, 1e-12
SPEC = CellSpec(n_w=100)
X0 = SPEC.x0
R0 = SPEC.r0

#: an empty 2-d box of the wall styles' atom style, for decks that must stop at a command
BOX = ("units si\ndimension 2\nboundary f f p\natom_style angle\n"
       "region b block -1e-4 1e-4 -1e-4 1e-4 -1e-6 1e-6 units box\n")
BOX_TYPES = "create_box 2 b bond/types 1 angle/types 1"


def deck_error(tmp_path: Path, commands: str, box: str = BOX_TYPES) -> tuple[subprocess.CompletedProcess, str]:
    """Run ``commands`` after an empty box made by ``box`` (a create_box line) with ``lmp``; the process
    and its first LAMMPS ERROR line."""
    deck = tmp_path / "bad.lmp"
    deck.write_text(BOX + box + "\n" + commands)
    proc = run_lmp(deck, check=False)
    return proc, lmp_error(proc)


def alpha(lam: float, beta: float = BETA) -> float:
    """Eq. 3."""
    return math.sqrt((beta + math.sqrt(beta**2 - 4.0 * (beta - 1.0) / lam**6)) / 2.0)


def tension(lam: float, beta: float = BETA) -> float:
    """Eq. 2: F_e (N) with Table 1's G, Z0, T0."""
    return G * Z0 * T0 * (lam - 1.0 / (alpha(lam, beta) ** 2 * lam**5))


def custom_cell(xy: np.ndarray, types: Sequence[int], bonds: Sequence[Sequence[int]] = (),
                angles: Sequence[Sequence[int]] = ()) -> Cell:
    """A Cell of arbitrary particles (atom IDs = 1-based rows of xy)."""
    xy = np.asarray(xy, float)
    n = len(xy)
    return Cell(SPEC, xy, np.asarray(types, int), np.full(n, 1.767e-12), np.full(n, 1000.0),
                np.asarray(bonds, int).reshape(-1, 2), np.asarray(angles, int).reshape(-1, 3))


def ring_only(n: int = 100, radius: float | None = None) -> Cell:
    """The builder's wall ring of n particles without the fluid."""
    cell = build_cell(CellSpec(n_w=n))
    w = cell.types == WALL_TYPE
    c = Cell(cell.spec, cell.xy[w].copy(), cell.types[w], cell.mass[w], cell.rho[w], cell.bonds, cell.angles)
    if radius is not None:
        c.xy *= radius / cell.spec.r0
    return c


def data_file(cell: Cell, path: Path) -> Path:
    """Write the builder's data file of `cell`, dropping empty Bonds/Angles sections (LAMMPS rejects them)."""
    text = write_data(cell, path).read_text()
    if len(cell.bonds) == 0:
        text = text.replace("\nBonds\n\n\n", "\n")
    if len(cell.angles) == 0:
        text = text.replace("\nAngles\n\n\n", "\n")
    path.write_text(text)
    return path


def cell_setup_newton(path: Path, newton: str) -> Path:
    """A copy of inputs/cell_setup.lmp at `path` whose newton line reads `newton` ("on off", "off").

    LAMMPS fixes newton_bond once the box exists, so the setting must change in the set-up itself."""
    text = (INPUTS / "cell_setup.lmp").read_text()
    new, n = re.subn(r"^newton\s+on$", f"newton          {newton}", text, flags=re.M)
    assert n == 1, "inputs/cell_setup.lmp: expected one 'newton on' line"
    path.write_text(new)
    return path


def open_system(lmp_factory, cell: Cell, tmp_path: Path, styles: Sequence[str], nw: int = 100,
                name: str = "sys.data"):
    """In-process LAMMPS with params.lmp + cell_setup.lmp on `cell`, then `styles` commands."""
    path = data_file(cell, tmp_path / name)
    lmp = lmp_factory()
    for c in cell_setup_commands(path, nw):
        lmp.command(c)
    for c in styles:
        lmp.command(c)
    lmp.command("thermo_style custom step pe ke ebond eangle evdwl")
    lmp.command("thermo_modify norm no")
    return lmp


def natoms(lmp) -> int:
    return int(lmp.get_natoms())


def by_id(lmp, name: str) -> np.ndarray:
    """Per-atom array `name` (x, v or f) of the first natoms atoms, ordered by atom ID."""
    n = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:n]
    arr = lmp.numpy.extract_atom(name)[:n]
    out = np.zeros((natoms(lmp), 3))
    out[ids - 1] = arr
    return out


def set_positions(lmp, xy: np.ndarray) -> None:
    """Overwrite positions (rows by atom ID) of a 1-rank instance."""
    n = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:n]
    x = lmp.numpy.extract_atom("x")
    x[:n, 0] = xy[ids - 1, 0]
    x[:n, 1] = xy[ids - 1, 1]


def energy_forces(lmp, xy: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """Potential energy (J) and forces (N, by ID) after `run 0` at positions xy."""
    if xy is not None:
        set_positions(lmp, xy)
    lmp.command("run 0")
    return float(lmp.get_thermo("pe")), by_id(lmp, "f")


def fd_check(lmp, xy: np.ndarray, atoms: Sequence[int], h: float, rel: float = 1e-6) -> float:
    """Max relative mismatch of F = -dE/dx (central differences, step h) over `atoms` (0-based)."""
    _, f = energy_forces(lmp, xy)
    worst = 0.0
    scale = np.max(np.abs(f[:, :2]))
    assert scale > 0.0
    for a in atoms:
        for d in range(2):
            xp, xm = xy.copy(), xy.copy()
            xp[a, d] += h
            xm[a, d] -= h
            ep, _ = energy_forces(lmp, xp)
            em, _ = energy_forces(lmp, xm)
            num = -(ep - em) / (2 * h)
            worst = max(worst, abs(num - f[a, d]) / scale)
    energy_forces(lmp, xy)
    return worst


def segments_cross(xy: np.ndarray) -> bool:
    """True if two non-adjacent edges of the closed polygon xy intersect."""
    n = len(xy)
    p, q = xy, np.roll(xy, -1, axis=0)
    for i in range(n):
        j = np.arange(i + 2, n)
        if i == 0:
            j = j[j != n - 1]
        if len(j) == 0:
            continue
        a, b, c, d = p[i], q[i], p[j], q[j]

        def orient(u, v, w):
            return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

        o1, o2 = orient(a, b, c), orient(a, b, d)
        o3, o4 = orient(c, d, a[None, :]), orient(c, d, b[None, :])
        if np.any((o1 * o2 < 0) & (o3 * o4 < 0)):
            return True
    return False


def turning_angles(xy: np.ndarray) -> np.ndarray:
    """Signed external angle at each vertex of the closed polygon xy (radians)."""
    a = xy - np.roll(xy, 1, axis=0)
    b = np.roll(xy, -1, axis=0) - xy
    return np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1))


def wall_styles(kb: float = KB, gamma: float = 0.0, f0rw: float = F0RW, n: int = 100,
                pair: bool = True) -> list[str]:
    """Bond + angle (+ wall-wall pair) commands for a wall ring of n particles at Table 1 values."""
    x0 = 2 * R0 * math.sin(math.pi / n)
    cmds = ["bond_style cellwall/neohookean",
            f"bond_coeff 1 {G} {Z0} {T0} {x0!r} {BETA} {gamma}",
            "angle_style cellwall/bending",
            f"angle_coeff 1 {kb} {360.0 / n!r}",
            "special_bonds lj 0 1 1",
            "comm_modify vel yes"]
    if pair:
        cmds += [f"pair_style cellwall/lj {2.6 * x0!r}",
                 f"pair_coeff 1 1 0 0 {x0!r}",
                 f"pair_coeff 1 2 {F0RF} {F0A} {x0!r}",
                 f"pair_coeff 2 2 {f0rw} 0 {x0!r}"]
    else:
        cmds += [f"pair_style zero {x0!r}", "pair_coeff * *"]
    return cmds
