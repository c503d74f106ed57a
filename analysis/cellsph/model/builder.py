"""Cell builder: a LAMMPS data file for one 2-D plant cell (docs/model.md, 'Initial cell').

Wall: ``n_w`` particles equally spaced on the circle of radius ``R0 = D0/2``, bonded
in ring order (bond type 1) with one angle per joint (angle type 1).  The wall
spacing ``x0`` is the chord ``2 R0 sin(pi/n_w)``.  Fluid: the square grid of
spacing ``x0`` with nodes at ``((i+1/2) x0, (j+1/2) x0)`` about the cell centre,
keeping the nodes with ``r < R0 - eps0``.  This reproduces the paper's
(n_w, n_f) pairs (40,120) ... (160,1992) exactly.

Masses (Table 1): fluid total ``fraction * M0`` with ``M0 = rho0 pi R0^2 Z0``,
shared equally; wall total ``wall_mass_ratio * M0`` shared equally.

Data file: ``atom_style angle`` (atom-ID molecule-ID atom-type x y z), atom type 1
= fluid, 2 = wall; a ``CellProperties`` section holds per-atom ``rmass`` (kg) and
``rho`` (kg/m^3) for ``fix property/atom rmass d_rho`` (see inputs/cell_setup.lmp).
The ``Masses`` section gives each type its initial per-particle mass, so that a file
written back by LAMMPS' ``write_data`` reads in again; the styles use ``rmass``.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from .params import param

FLUID_TYPE = 1
WALL_TYPE = 2


@dataclass(frozen=True)
class CellSpec:
    """Parameters of one cell; SI units."""

    # the defaults are inputs/params.lmp's (nw, D0, eps0ratio, Z0, rho0, wallmassratio)
    n_w: int = int(param("nw"))                            #: wall particles
    d0: float = param("D0")                                #: initial cell diameter D0 (m)
    eps_ratio: float = param("eps0ratio")                  #: eps0/x0, gap between outermost fluid and wall
    fraction: float = 1.0                                  #: fluid mass as a fraction of M0 (X/X0 of stage 2)
    z0: float = param("Z0")                                #: initial cell height Z0 (m)
    rho0: float = param("rho0")                            #: initial fluid density (kg/m^3)
    wall_mass_ratio: float = param("wallmassratio")        #: wall mass / M0
    density: str = "mass"          #: 'mass': rho = rho0*fraction (Eq. 14, mass removed at fixed volume); 'rest': rho0
    jitter: float = 0.0            #: fluid positions displaced by up to jitter*x0 in x and y (breaks the grid's symmetry)
    seed: int = 12345              #: random seed of the jitter

    def validate(self) -> None:
        """Raise ValueError naming the first bad value."""
        if not isinstance(self.n_w, (int, np.integer)) or self.n_w < 8:
            raise ValueError(f"n_w = {self.n_w} must be an integer of at least 8")
        if not self.eps_ratio >= 0.0 or not math.isfinite(self.eps_ratio):
            raise ValueError(f"eps0/x0 = {self.eps_ratio} must be >= 0")
        if not self.d0 > 0.0 or not math.isfinite(self.d0):
            raise ValueError(f"D0 = {self.d0} must be > 0")
        if not (0.0 < self.fraction <= 1.0):
            raise ValueError(f"fraction = {self.fraction} must lie in (0, 1]")
        if not self.z0 > 0.0:
            raise ValueError(f"Z0 = {self.z0} must be > 0")
        if not self.rho0 > 0.0:
            raise ValueError(f"rho0 = {self.rho0} must be > 0")
        if not self.wall_mass_ratio > 0.0:
            raise ValueError(f"wall mass ratio = {self.wall_mass_ratio} must be > 0")
        if not (0.0 <= self.jitter < 0.5) or not math.isfinite(self.jitter):
            raise ValueError(f"jitter = {self.jitter} must lie in [0, 0.5)")
        if self.density not in ("mass", "rest"):
            raise ValueError(f"density = {self.density!r} must be 'mass' or 'rest'")

    @property
    def r0(self) -> float:
        """Initial cell radius R0 (m)."""
        return 0.5 * self.d0

    @property
    def x0(self) -> float:
        """Wall particle spacing = fluid grid spacing (m): the chord of the n_w-gon."""
        return 2.0 * self.r0 * math.sin(math.pi / self.n_w)

    @property
    def m0(self) -> float:
        """Fresh fluid mass M0 = rho0 pi R0^2 Z0 (kg)."""
        return self.rho0 * math.pi * self.r0**2 * self.z0


@dataclass
class Cell:
    """Particles of one cell; atom IDs are 1-based positions in these arrays."""

    spec: CellSpec
    xy: np.ndarray                 #: (N, 2) positions (m), wall atoms first
    types: np.ndarray              #: (N,) atom types
    mass: np.ndarray               #: (N,) per-atom mass (kg)
    rho: np.ndarray                #: (N,) per-atom density (kg/m^3)
    bonds: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int))   #: (n_w, 2) atom IDs
    angles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), int))  #: (n_w, 3) atom IDs

    @property
    def n_wall(self) -> int:
        return int(np.count_nonzero(self.types == WALL_TYPE))

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.types == FLUID_TYPE))


def fluid_grid(spec: CellSpec) -> np.ndarray:
    """Fluid nodes ((i+1/2) x0, (j+1/2) x0) with r < R0 - eps0, in row-major order."""
    x0, r0 = spec.x0, spec.r0
    rmax = r0 - spec.eps_ratio * x0
    n = int(math.ceil(r0 / x0)) + 1
    k = (np.arange(-n, n) + 0.5) * x0
    gx, gy = np.meshgrid(k, k, indexing="xy")
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    return pts[np.hypot(pts[:, 0], pts[:, 1]) < rmax]


def wall_ring(spec: CellSpec) -> np.ndarray:
    """n_w wall positions on the circle of radius R0, counter-clockwise from +x."""
    phi = 2.0 * math.pi * np.arange(spec.n_w) / spec.n_w
    return spec.r0 * np.column_stack([np.cos(phi), np.sin(phi)])


def build_cell(spec: CellSpec) -> Cell:
    """Particles, masses, bonds and angles of the cell described by ``spec``."""
    spec.validate()
    wall = wall_ring(spec)
    fluid = fluid_grid(spec)
    if spec.jitter > 0.0:
        # the square grid inside an n_w-gon (n_w a multiple of 4) has a fourfold symmetry that a
        # deterministic model keeps exactly (then EL = 1 whatever the deformation); a small
        # seeded jitter breaks it the same way on any number of MPI ranks
        rng = np.random.default_rng(spec.seed)
        fluid = fluid + rng.uniform(-1.0, 1.0, fluid.shape) * spec.jitter * spec.x0
    n_w, n_f = len(wall), len(fluid)
    if n_f == 0:
        raise ValueError(f"eps0/x0 = {spec.eps_ratio} leaves no fluid particle inside the wall")
    xy = np.vstack([wall, fluid])
    types = np.array([WALL_TYPE] * n_w + [FLUID_TYPE] * n_f)
    mass = np.empty(n_w + n_f)
    mass[:n_w] = spec.wall_mass_ratio * spec.m0 / n_w
    mass[n_w:] = spec.fraction * spec.m0 / n_f
    rho = np.full(n_w + n_f, spec.rho0)
    if spec.density == "mass":
        rho[n_w:] = spec.rho0 * spec.fraction
    ids = np.arange(1, n_w + 1)
    bonds = np.column_stack([ids, np.roll(ids, -1)])
    angles = np.column_stack([np.roll(ids, 1), ids, np.roll(ids, -1)])
    return Cell(spec, xy, types, mass, rho, bonds, angles)


def _f(v: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(v))


def _type_mass(cell: Cell, t: int) -> float:
    """Initial per-particle mass of type ``t``; the builder's value if no atom has that type."""
    m = cell.mass[cell.types == t]
    if len(m):
        return float(m[0])
    s = cell.spec
    if t == WALL_TYPE:
        return s.wall_mass_ratio * s.m0 / s.n_w
    return s.fraction * s.m0 / len(fluid_grid(s))


def data_text(cell: Cell) -> str:
    """The LAMMPS data file of ``cell`` as text."""
    s = cell.spec
    n = len(cell.types)
    half = s.d0  # box half-width: room for the wall to move
    out = [
        f"# cellsph cell: n_w={cell.n_wall} n_f={cell.n_fluid} D0={s.d0!r} x0={s.x0!r} "
        f"eps0/x0={s.eps_ratio!r} fraction={s.fraction!r} Z0={s.z0!r} rho0={s.rho0!r} density={s.density} "
        f"jitter={s.jitter!r} seed={s.seed}",
        "",
        f"{n} atoms",
        "2 atom types",
        f"{len(cell.bonds)} bonds",
        "1 bond types",
        f"{len(cell.angles)} angles",
        "1 angle types",
        "",
        f"{-half!r} {half!r} xlo xhi",
        f"{-half!r} {half!r} ylo yhi",
        f"{-0.5 * s.z0!r} {0.5 * s.z0!r} zlo zhi",
        "",
        "Masses",
        "",
        # initial per-particle masses: every atom of a type starts equal; styles use rmass
        f"{FLUID_TYPE} {_f(_type_mass(cell, FLUID_TYPE))}",
        f"{WALL_TYPE} {_f(_type_mass(cell, WALL_TYPE))}",
        "",
        "Atoms # angle",
        "",
    ]
    for i in range(n):
        out.append(f"{i + 1} 1 {cell.types[i]} {_f(cell.xy[i, 0])} {_f(cell.xy[i, 1])} 0.0")
    out += ["", "Bonds", ""]
    for k, (a, b) in enumerate(cell.bonds):
        out.append(f"{k + 1} 1 {a} {b}")
    out += ["", "Angles", ""]
    for k, (a, b, c) in enumerate(cell.angles):
        out.append(f"{k + 1} 1 {a} {b} {c}")
    out += ["", "CellProperties", ""]
    for i in range(n):
        out.append(f"{i + 1} {_f(cell.mass[i])} {_f(cell.rho[i])}")
    return "\n".join(out) + "\n"


def write_data(cell: Cell, path: str | Path) -> Path:
    """Write ``cell`` as a LAMMPS data file; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = data_text(cell)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


def cell_data_file(n_w: int, workdir: str | Path, jitter: float = 0.01) -> Path:
    """The shipped ``inputs/data/cell_nw<n_w>.data`` if there is one, else a cell built like it
    (default spec, ``jitter``) in ``workdir``, reused when it already exists."""
    from .. import REPO_ROOT

    shipped = REPO_ROOT / "inputs" / "data" / f"cell_nw{n_w}.data"
    if shipped.is_file():
        return shipped
    path = Path(workdir) / f"cell_nw{n_w}.data"
    if not path.is_file():
        write_data(build_cell(CellSpec(n_w=n_w, jitter=jitter)), path)
    return path


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="cellsph-build-cell",
        description="Write a LAMMPS data file for one SPH-DEM plant cell (wall ring + fluid grid).",
    )
    d = CellSpec()
    ap.add_argument("-o", "--output", required=True, help="data file to write")
    ap.add_argument("--nw", type=int, default=d.n_w, help="wall particles n_w (>= 8; default %(default)s)")
    ap.add_argument("--d0", type=float, default=d.d0, help="cell diameter D0 in m (default %(default)s)")
    ap.add_argument("--eps", type=float, default=d.eps_ratio, help="eps0/x0, fluid-wall gap (default %(default)s)")
    ap.add_argument("--fraction", type=float, default=d.fraction,
                    help="fluid mass / M0, in (0, 1] (default %(default)s)")
    ap.add_argument("--z0", type=float, default=d.z0, help="cell height Z0 in m (default %(default)s)")
    ap.add_argument("--rho0", type=float, default=d.rho0, help="fluid density rho0 in kg/m^3 (default %(default)s)")
    ap.add_argument("--wall-mass-ratio", type=float, default=d.wall_mass_ratio,
                    help="wall mass / M0 (default %(default)s)")
    ap.add_argument("--jitter", type=float, default=d.jitter,
                    help="displace fluid particles by up to JITTER*x0 (seeded), in [0, 0.5) (default %(default)s)")
    ap.add_argument("--seed", type=int, default=d.seed, help="seed of the jitter (default %(default)s)")
    ap.add_argument("--density", choices=("mass", "rest"), default=d.density,
                    help="initial fluid density: 'mass' = rho0*fraction, 'rest' = rho0 (default %(default)s)")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point ``cellsph-build-cell``."""
    ns = parser().parse_args(argv)
    spec = CellSpec(n_w=ns.nw, d0=ns.d0, eps_ratio=ns.eps, fraction=ns.fraction, z0=ns.z0,
                    rho0=ns.rho0, wall_mass_ratio=ns.wall_mass_ratio, density=ns.density,
                    jitter=ns.jitter, seed=ns.seed)
    try:
        cell = build_cell(spec)
    except ValueError as exc:
        print(f"cellsph-build-cell: error: {exc}", file=sys.stderr)
        return 2
    path = write_data(cell, ns.output)
    print(f"cellsph-build-cell: wrote {path}: n_w={cell.n_wall} n_f={cell.n_fluid} x0={spec.x0:.6g} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
