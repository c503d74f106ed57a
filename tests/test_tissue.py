"""The tissue builder and compute cell/geometry permolecule yes (one row per cell), on 1 and 2 ranks."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cellsph.model import tissue as T
from cellsph.model.builder import CellSpec, build_cell
from cellsph.model.builder import write_data as write_cell
from helpers import BIN, INPUTS, ZERO_FORCES, lmp_error, run_lmp

NAMES = ["A", "P", "D", "R", "EL", "C", "xc", "yc", "nwall", "nfluid", "mfluid", "major", "minor"]


# ---------------------------------------------------------------- builder

@pytest.mark.parametrize("rings,ncells", [(0, 1), (1, 7), (2, 19), (3, 37)])
def test_cell_count_and_molecules(rings: int, ncells: int) -> None:
    spec = T.TissueSpec(cell=CellSpec(n_w=40), rings=rings)
    t = T.build_tissue(spec)
    one = build_cell(spec.cell)
    assert spec.n_cells == ncells == len(t.centres)
    assert len(t.types) == ncells * len(one.types)
    assert sorted(set(t.molecule.tolist())) == list(range(1, ncells + 1))
    # every neighbour of the centre cell is one pitch away; a ring-r tissue has 3 r (3 r + 1) contacts
    assert len(t.neighbours) == 3 * rings * (3 * rings + 1)
    d = np.linalg.norm(t.centres[1:7] - t.centres[0], axis=1) if rings else np.zeros(0)
    assert np.allclose(d, spec.pitch, rtol=1e-12)


def test_one_cell_tissue_is_the_single_cell() -> None:
    cell = CellSpec(n_w=60, jitter=0.01)
    t = T.build_tissue(T.TissueSpec(cell=cell, rings=0))
    one = build_cell(cell)
    assert np.array_equal(t.xy, one.xy) and np.array_equal(t.mass, one.mass) and np.array_equal(t.rho, one.rho)
    assert np.array_equal(t.bonds, one.bonds) and np.array_equal(t.angles, one.angles)
    assert np.array_equal(t.types, one.types) and len(t.lamellae) == 0


def test_cells_do_not_overlap_and_fluid_stays_in_its_cell() -> None:
    spec = T.TissueSpec(cell=CellSpec(n_w=40, jitter=0.01), rings=1, gap_ratio=1.0)
    t = T.build_tissue(spec)
    x0, r0 = spec.cell.x0, spec.cell.r0
    for k, c in enumerate(t.centres):
        mine = t.molecule == k + 1
        fluid = mine & (t.types == T.FLUID_TYPE)
        # every fluid particle inside its own wall circle, and outside every other
        assert np.all(np.linalg.norm(t.xy[fluid] - c, axis=1) < r0)
        others = np.delete(t.centres, k, axis=0)
        assert np.all(np.linalg.norm(t.xy[fluid][:, None] - others[None], axis=-1) > r0)
    # the closest atoms of two different cells are their facing walls, gap x0 apart (n_w = 40: the
    # cells along x face each other exactly)
    wall = t.types == T.WALL_TYPE
    xy, mol = t.xy[wall], t.molecule[wall]
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    d[mol[:, None] == mol[None]] = np.inf
    assert d.min() == pytest.approx(spec.gap_ratio * x0, rel=1e-9)


@pytest.mark.parametrize("nw", [40, 60, 100])
def test_lamellae_join_facing_walls_of_neighbours(nw: int) -> None:
    spec = T.TissueSpec(cell=CellSpec(n_w=nw), rings=1)
    t = T.build_tissue(spec)
    lam = t.lamellae - 1
    x0 = spec.cell.x0
    assert len(lam) > 0
    assert np.all(t.types[lam] == T.WALL_TYPE)
    ma, mb = t.molecule[lam[:, 0]], t.molecule[lam[:, 1]]
    assert np.all(ma != mb)
    pairs = {(min(a, b) - 1, max(a, b) - 1) for a, b in zip(ma, mb)}
    assert pairs == set(t.neighbours)                       # every contact joined, only contacts
    length = np.linalg.norm(t.xy[lam[:, 0]] - t.xy[lam[:, 1]], axis=1) / x0
    assert length.min() >= spec.gap_ratio * (1 - 1e-9) and length.max() <= spec.lamella_ratio
    assert len(np.unique(lam)) == lam.size                  # a wall particle has at most one lamella
    if nw % 6 == 0:
        # a particle points at every neighbour, and all six contacts of the centre cell look alike
        per_contact = []
        for a, b in t.neighbours:
            sel = ((ma == a + 1) & (mb == b + 1)) | ((ma == b + 1) & (mb == a + 1))
            assert length[sel].min() == pytest.approx(spec.gap_ratio, rel=1e-9)
            if a == 0:
                per_contact.append(int(np.count_nonzero(sel)))
        assert len(per_contact) == 6 and len(set(per_contact)) == 1, per_contact


def test_impossible_tissues_are_errors() -> None:
    with pytest.raises(ValueError, match="overlap"):
        T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=40), rings=1, gap_ratio=0.0))
    with pytest.raises(ValueError, match="below the gap"):
        T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=40), rings=1, gap_ratio=1.0, lamella_ratio=0.9))
    # n_w = 40 is no multiple of 6: at 60 degrees no wall particle faces its neighbour's at the gap
    with pytest.raises(ValueError, match=r"cells 1 and \d+: no facing wall particles"):
        T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=40), rings=1, gap_ratio=1.0, lamella_ratio=1.0))
    with pytest.raises(ValueError, match="rings"):
        T.build_tissue(T.TissueSpec(rings=-1))


def test_cli_writes_a_tissue_and_names_a_bad_value(tmp_path: Path) -> None:
    out = tmp_path / "t.data"
    ok = subprocess.run([str(BIN / "cellsph-build-tissue"), "-o", str(out), "--rings", "1", "--nw", "40"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert "7 cells" in ok.stdout
    text = out.read_text()
    assert "2 bond types" in text and f"{len(T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=40))).types)} atoms" in text
    bad = subprocess.run([sys.executable, "-m", "cellsph.model.tissue", "-o", str(tmp_path / "x.data"),
                          "--gap", "-1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "gap/x0 = -1.0" in bad.stderr


# ---------------------------------------------------------------- compute cell/geometry permolecule yes

DECK = """variable        out index cells.txt
include         {inputs}/params.lmp
{setup}
# the deformed tissues' lamellae (kept, to be left out of the rings) span up to about D0
comm_modify     cutoff $(2.0*v_D0)
compute         cells wall cell/geometry fluid permolecule yes
{zero}fix             cellsout all ave/time 1 1 1 c_cells[*] mode vector file ${{out}} format " %.17g"
run             0
"""


def _deck(tmp_path: Path, setup: str | None = None) -> Path:
    setup = setup or f"include         {INPUTS}/cell_setup.lmp"
    deck = tmp_path / "cells.lmp"
    deck.write_text(DECK.format(inputs=INPUTS, setup=setup, zero=ZERO_FORCES))
    return deck


def cells_lmp(tmp_path: Path, data: Path, nw: int, nprocs: int = 1, setup: str | None = None) -> np.ndarray:
    """Rows of compute cell/geometry permolecule yes (molecule order) from a run 0 of ``data``."""
    out = tmp_path / f"cells{nprocs}.txt"
    run_lmp(_deck(tmp_path, setup), {"datafile": data, "nw": nw, "out": out}, nprocs=nprocs)
    rows = [list(map(float, l.split()[1:])) for l in out.read_text().splitlines()[4:]]
    return np.array(rows)


def single_lmp(tmp_path: Path, data: Path, nw: int) -> dict[str, float]:
    out = tmp_path / "one.txt"
    run_lmp(INPUTS / "smoke.lmp", {"datafile": data, "nw": nw, "out": out})
    return dict(zip(NAMES, map(float, out.read_text().split())))


def _deformed(nw: int, rings: int = 1, seed: int = 3) -> T.Tissue:
    """A tissue whose walls are ellipses of random axes and orientations about their cells' centres."""
    t = T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=nw), rings=rings))
    rng = np.random.default_rng(seed)
    phi = 2 * math.pi * np.arange(nw) / nw
    r0 = t.spec.cell.r0
    for k, c in enumerate(t.centres):
        a, b = r0 * rng.uniform(0.7, 1.0), r0 * rng.uniform(0.4, 0.7)
        th = rng.uniform(0, math.pi)
        e = np.column_stack([a * np.cos(phi), b * np.sin(phi)])
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        wall = (t.molecule == k + 1) & (t.types == T.WALL_TYPE)
        t.xy[wall] = e @ rot.T + c
    return t


def test_rows_equal_the_single_cell_compute(tmp_path: Path) -> None:
    nw = 40
    t = _deformed(nw)
    data = T.write_data(t, tmp_path / "tissue.data")
    rows = cells_lmp(tmp_path, data, nw)
    assert rows.shape == (7, len(NAMES))
    one = build_cell(t.spec.cell)
    n = len(one.types)
    for k in range(7):
        # the same cell alone, moved to the origin (the single cell's box), through the single-cell
        # (gathered ring) compute
        cell = build_cell(t.spec.cell if k == 0 else CellSpec(n_w=nw, seed=t.spec.cell.seed + k))
        cell.xy = t.xy[k * n:(k + 1) * n] - t.centres[k]
        ref = single_lmp(tmp_path, write_cell(cell, tmp_path / f"cell{k}.data"), nw)
        ref["xc"] += t.centres[k, 0]
        ref["yc"] += t.centres[k, 1]
        for j, name in enumerate(NAMES):
            scale = t.spec.cell.r0 if name in ("xc", "yc") else abs(ref[name])
            assert rows[k, j] == pytest.approx(ref[name], rel=1e-12, abs=1e-12 * scale), (k, name)
        # and the ellipse's own polygon: its centroid is the cell's centre
        assert rows[k, NAMES.index("xc")] == pytest.approx(t.centres[k, 0], abs=1e-12 * t.spec.cell.r0)
        assert rows[k, NAMES.index("EL")] > 1.4


def test_one_and_two_ranks_agree(tmp_path: Path) -> None:
    nw = 40
    data = T.write_data(_deformed(nw, seed=5), tmp_path / "tissue.data")
    r1 = cells_lmp(tmp_path, data, nw, 1)
    r2 = cells_lmp(tmp_path, data, nw, 2)
    # to round-off: the per-molecule sums add the two ranks' parts in another order (the centroid
    # of the centre cell is 0 to within that, so it is measured against the cell's size)
    scale = np.abs(r1).max(axis=0)
    assert np.all(np.abs(r2 - r1) <= 1e-13 * scale), np.abs(r2 - r1) / scale


def test_cell_across_a_periodic_boundary(tmp_path: Path) -> None:
    """A cell cut by a periodic x boundary (its atoms wrapped, image flags set by read_data) has the
    geometry of the same cell inside the box."""
    nw = 40
    t = _deformed(nw, seed=11)
    inside = cells_lmp(tmp_path, T.write_data(t, tmp_path / "in.data"), nw)
    text = (tmp_path / "in.data").read_text().splitlines()
    lo, hi = t.centres[:, 0].min() - t.spec.cell.d0, t.centres[:, 0].max() + t.spec.cell.d0
    # a periodic box whose x boundary runs through the centre cell
    text = [f"{0.0!r} {float(hi - lo)!r} xlo xhi" if l.endswith("xlo xhi") else l for l in text]
    (tmp_path / "cut.data").write_text("\n".join(text) + "\n")
    setup = (INPUTS / "cell_setup.lmp").read_text().replace("boundary        f f p", "boundary        p f p")
    (tmp_path / "setup_p.lmp").write_text(setup)
    cut = cells_lmp(tmp_path, tmp_path / "cut.data", nw, 2, setup=f"include {tmp_path / 'setup_p.lmp'}")
    for j, name in enumerate(NAMES):
        if name == "xc":
            continue        # the centroid is reported unwrapped: it may lie outside the box
        assert np.allclose(cut[:, j], inside[:, j], rtol=1e-12, atol=1e-12 * abs(inside[:, j]).max()), name


def _bad_ring(tmp_path: Path, nw: int) -> Path:
    t = T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=nw), rings=1))
    t.bonds[3] = t.bonds[3][::-1]          # one ring bond of cell 1 the wrong way round
    return T.write_data(t, tmp_path / "bad.data")


def test_a_reversed_ring_bond_is_an_error(tmp_path: Path) -> None:
    proc = run_lmp(_deck(tmp_path), {"datafile": _bad_ring(tmp_path, 40), "nw": 40, "out": tmp_path / "x"},
                   check=False)
    assert proc.returncode != 0
    assert "head to tail" in lmp_error(proc) and "molecule 1" in lmp_error(proc)


def test_the_single_cell_form_on_a_tissue_names_permolecule(tmp_path: Path) -> None:
    data = T.write_data(T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=40), rings=1)), tmp_path / "t.data")
    proc = run_lmp(INPUTS / "smoke.lmp", {"datafile": data, "nw": 40, "out": tmp_path / "x"}, check=False)
    assert proc.returncode != 0 and "permolecule yes" in lmp_error(proc)


def test_newton_bond_off_is_an_error(tmp_path: Path) -> None:
    data = T.write_data(T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=40), rings=1)), tmp_path / "t.data")
    setup = (INPUTS / "cell_setup.lmp").read_text().replace("newton          on", "newton          on off")
    (tmp_path / "setup_off.lmp").write_text(setup)
    proc = run_lmp(_deck(tmp_path, f"include {tmp_path / 'setup_off.lmp'}"),
                   {"datafile": data, "nw": 40, "out": tmp_path / "x"}, check=False)
    assert proc.returncode != 0 and "newton_bond on" in lmp_error(proc)


def _neighbour_cutoff(tmp_path: Path, data: Path, **var) -> float:
    """LAMMPS' master neighbour-list cut-off (m) of the fresh deck's first step on ``data``."""
    proc = run_lmp(INPUTS / "fresh.lmp", {"cells": "yes", "nw": 40, "datafile": data, "start": "cold",
                                          "maxsteps": 0, "outdir": tmp_path / "o", **var})
    cuts = [float(l.split("=")[1]) for l in proc.stdout.splitlines() if "master list distance cutoff" in l]
    assert cuts, proc.stdout[-2000:]
    return cuts[0]


def test_a_long_lamella_does_not_lengthen_the_midpoints_reach(tmp_path: Path) -> None:
    # the virtual midpoints sit on wall elements only: a lamella three x0 long (cells 3 x0 apart)
    # must leave every cut-off as the default tissue has it (before: 1.5 x the longest bond of any
    # type, 3.7 x0 instead of 2 hmax + skin = 3.0 x0)
    spec = CellSpec(n_w=40)
    near = T.write_data(T.build_tissue(T.TissueSpec(cell=spec, rings=1)), tmp_path / "near.data")
    far = T.write_data(T.build_tissue(T.TissueSpec(cell=spec, rings=1, gap_ratio=3.0, lamella_ratio=3.5)),
                       tmp_path / "far.data")
    c_near = _neighbour_cutoff(tmp_path, near)
    c_far = _neighbour_cutoff(tmp_path, far, gapratio=3.0)
    assert c_far == pytest.approx(c_near, rel=1e-12)
    assert c_near / spec.x0 < 3.1
