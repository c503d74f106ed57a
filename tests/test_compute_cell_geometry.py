"""compute cell/geometry against analytic polygons and ellipses, on 1 and 2 MPI ranks."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from cellsph.model.builder import CellSpec, build_cell, write_data
from helpers import INPUTS, cell_setup_commands, lmp_error, run_lmp

NAMES = ["A", "P", "D", "R", "EL", "C", "xc", "yc", "nwall", "nfluid", "mfluid", "major", "minor"]


def geometry_inprocess(lmp_factory, datafile: Path, nw: int) -> dict[str, float]:
    lmp = lmp_factory()
    for c in cell_setup_commands(datafile, nw):
        lmp.command(c)
    lmp.command("pair_style zero ${h0}")
    lmp.command("pair_coeff * *")
    lmp.command("run 0")
    vec = [lmp.extract_compute("geo", 0, 1)[k] for k in range(len(NAMES))]
    return dict(zip(NAMES, vec))


def geometry_lmp(tmp_path: Path, datafile: Path, nw: int, nprocs: int) -> dict[str, float]:
    out = tmp_path / f"geo{nprocs}.txt"
    run_lmp(INPUTS / "smoke.lmp", {"datafile": datafile, "nw": nw, "out": out}, nprocs=nprocs)
    return dict(zip(NAMES, map(float, out.read_text().split())))


@pytest.mark.parametrize("n", [8, 40, 100, 160])
def test_regular_polygon_analytic(tmp_path, lmp_factory, n: int) -> None:
    spec = CellSpec(n_w=n)
    path = write_data(build_cell(spec), tmp_path / "cell.data")
    g = geometry_inprocess(lmp_factory, path, n)
    r = spec.r0
    area = 0.5 * n * r * r * math.sin(2 * math.pi / n)
    per = 2 * n * r * math.sin(math.pi / n)
    assert g["A"] == pytest.approx(area, rel=1e-12)
    assert g["P"] == pytest.approx(per, rel=1e-12)
    assert g["D"] == pytest.approx(math.sqrt(4 * area / math.pi), rel=1e-12)
    assert g["R"] == pytest.approx(4 * math.pi * area / per**2, rel=1e-12)
    assert g["EL"] == pytest.approx(1.0, rel=1e-12)
    assert g["C"] == pytest.approx(1.0, rel=1e-12)
    assert abs(g["xc"]) < 1e-12 * r and abs(g["yc"]) < 1e-12 * r
    assert g["nwall"] == n and g["nfluid"] == build_cell(spec).n_fluid
    assert g["mfluid"] == pytest.approx(spec.m0, rel=1e-12)


def _ellipse_cell(tmp_path: Path, n: int, a: float, b: float, shuffle: bool = False,
                  shift: tuple[float, float] = (0.0, 0.0)) -> Path:
    """Wall on an ellipse (semi-axes a along x, b along y), optionally with shuffled wall IDs."""
    cell = build_cell(CellSpec(n_w=n))
    phi = 2 * math.pi * np.arange(n) / n
    cell.xy[:n] = np.column_stack([a * np.cos(phi), b * np.sin(phi)]) + np.asarray(shift)
    if shuffle:
        rng = np.random.default_rng(7)
        perm = rng.permutation(n)          # new position of ring atom k is perm[k]
        xy = cell.xy.copy()
        xy[perm] = cell.xy[:n]
        cell.xy[:n] = xy[:n]
        ids = perm + 1
        cell.bonds = np.column_stack([ids, np.roll(ids, -1)])
        cell.angles = np.column_stack([np.roll(ids, 1), ids, np.roll(ids, -1)])
    return write_data(cell, tmp_path / "ellipse.data")


def _polygon_reference(xy: np.ndarray) -> tuple[float, float, float]:
    """Area and moment eigenvalues by a triangle fan about the first vertex (independent formula)."""
    p0 = xy[0]
    area = 0.0
    m = np.zeros((2, 2))
    c = np.zeros(2)
    for k in range(1, len(xy) - 1):
        t = np.array([p0, xy[k], xy[k + 1]])
        at = 0.5 * ((t[1, 0] - t[0, 0]) * (t[2, 1] - t[0, 1]) - (t[2, 0] - t[0, 0]) * (t[1, 1] - t[0, 1]))
        area += at
        c += at * t.mean(axis=0)
        # second moment of a triangle about the origin: A/12 (sum v v^T + (sum v)(sum v)^T)
        s = t.sum(axis=0)
        m += at / 12.0 * (sum(np.outer(v, v) for v in t) + np.outer(s, s))
    c /= area
    m -= area * np.outer(c, c)
    lam = np.linalg.eigvalsh(m)
    return abs(area), lam[1], lam[0]


def test_ellipse_elongation(tmp_path, lmp_factory) -> None:
    n, a, b = 100, 90e-6, 45e-6
    path = _ellipse_cell(tmp_path, n, a, b)
    g = geometry_inprocess(lmp_factory, path, n)
    assert g["EL"] == pytest.approx(a / b, rel=2e-3)        # polygon discretisation error
    assert g["C"] == pytest.approx(math.sqrt(a * b) / a, rel=2e-3)
    phi = 2 * math.pi * np.arange(n) / n
    area, l1, l2 = _polygon_reference(np.column_stack([a * np.cos(phi), b * np.sin(phi)]))
    assert g["A"] == pytest.approx(area, rel=1e-12)
    assert g["EL"] == pytest.approx(math.sqrt(l1 / l2), rel=1e-12)


def test_ring_order_from_bonds_not_ids(tmp_path, lmp_factory) -> None:
    n, a, b = 60, 80e-6, 50e-6
    ref = geometry_inprocess(lmp_factory, _ellipse_cell(tmp_path, n, a, b), n)
    shuffled = geometry_inprocess(lmp_factory, _ellipse_cell(tmp_path, n, a, b, shuffle=True), n)
    for k in ("A", "P", "EL", "C"):
        assert shuffled[k] == pytest.approx(ref[k], rel=1e-12), k


def test_one_and_two_ranks_agree(tmp_path) -> None:
    n = 100
    path = _ellipse_cell(tmp_path, n, 85e-6, 60e-6, shuffle=True, shift=(3e-6, -2e-6))
    g1 = geometry_lmp(tmp_path, path, n, 1)
    g2 = geometry_lmp(tmp_path, path, n, 2)
    for k in NAMES:
        assert g2[k] == pytest.approx(g1[k], rel=1e-13, abs=1e-30), k
    assert g1["xc"] == pytest.approx(3e-6, rel=1e-9)


def test_open_wall_is_an_error(tmp_path) -> None:
    cell = build_cell(CellSpec(n_w=20))
    cell.bonds = cell.bonds[:-1]   # cut the ring
    text = write_data(cell, tmp_path / "open.data").read_text().replace("20 bonds", "19 bonds")
    (tmp_path / "open.data").write_text(text)
    proc = run_lmp(INPUTS / "smoke.lmp", {"datafile": tmp_path / "open.data", "nw": 20,
                                          "out": tmp_path / "x.txt"}, check=False)
    assert proc.returncode != 0
    assert "one closed ring" in lmp_error(proc)


def test_newton_bond_off_on_two_ranks(tmp_path) -> None:
    """With newton_bond off every bond is stored on both its atoms: the ring is still found once."""
    from wall_helpers import cell_setup_newton
    n = 60
    path = _ellipse_cell(tmp_path, n, 80e-6, 55e-6, shuffle=True, shift=(-4e-6, 1e-6))
    ref = geometry_lmp(tmp_path, path, n, 1)
    setup = cell_setup_newton(tmp_path / "setup.lmp", "on off")
    deck = tmp_path / "smoke_off.lmp"
    # newton_bond off stores an angle on all three atoms: each owner needs both others as ghosts
    deck.write_text((INPUTS / "smoke.lmp").read_text().replace(
        "inputs/cell_setup.lmp", f"{setup}\ncomm_modify cutoff $(6.0*v_x0)"))
    out = tmp_path / "off.txt"
    run_lmp(deck, {"datafile": path, "nw": n, "out": out}, nprocs=2)
    off = dict(zip(NAMES, map(float, out.read_text().split())))
    assert off["nwall"] == n
    for k in NAMES:
        assert off[k] == pytest.approx(ref[k], rel=1e-13, abs=1e-30), k


def test_same_after_data_file_and_restart(tmp_path, lmp_factory) -> None:
    """The ring rebuilt from a written data file or restart file (shuffled IDs) gives the same geometry."""
    n = 40
    path = _ellipse_cell(tmp_path, n, 70e-6, 50e-6, shuffle=True)
    lmp = lmp_factory()
    for c in cell_setup_commands(path, n) + ["pair_style zero ${h0}", "pair_coeff * *", "run 0",
                                             f"write_data {tmp_path / 'w.data'} nocoeff",
                                             f"write_restart {tmp_path / 'w.restart'}"]:
        lmp.command(c)
    ref = [lmp.extract_compute("geo", 0, 1)[k] for k in range(len(NAMES))]
    assert ref[NAMES.index("EL")] == pytest.approx(70 / 50, rel=2e-2)
    # write_data puts the per-atom properties in the fix's own section and writes zero per-type masses
    text = (tmp_path / "w.data").read_text()
    (tmp_path / "w.data").write_text(re.sub(r"\nMasses\n\n(?:\d+ 0\n)+", "\n", text))
    back = lmp_factory()
    for c in ["variable propsection string cellprops"] + cell_setup_commands(tmp_path / "w.data", n) + [
            "pair_style zero ${h0}", "pair_coeff * *", "run 0"]:
        back.command(c)
    assert [back.extract_compute("geo", 0, 1)[k] for k in range(len(NAMES))] == ref
    rs = lmp_factory()
    for c in [f"read_restart {tmp_path / 'w.restart'}", "fix cellprops all property/atom rmass d_rho ghost yes",
              "group fluid type 1", "group wall type 2", "compute geo wall cell/geometry fluid",
              "pair_style zero 1e-5", "pair_coeff * *", "run 0"]:
        rs.command(c)
    assert [rs.extract_compute("geo", 0, 1)[k] for k in range(len(NAMES))] == ref


def test_atoms_moved_between_runs_on_two_ranks(tmp_path) -> None:
    """A run without a re-neighbouring, the cell moved by a quarter of its diameter between runs (a
    third of its wall atoms go to the other rank), another run: every run's setup sets the neighbour
    build count back to 0, so the compute must also see the build's step to know the ring moved.
    The moved cell has the same area, perimeter and diameter, and its centre moved by the shift."""
    shift = 0.25 * 150e-6
    deck = tmp_path / "move.lmp"
    deck.write_text((INPUTS / "smoke.lmp").read_text().replace(
        "run             0\n",
        "run             5\n"
        f"displace_atoms  all move {shift!r} 0 0\n"
        "run             5\n"))
    out = tmp_path / "move.txt"
    data = INPUTS / "data" / "cell_nw40.data"
    run_lmp(deck, {"datafile": data, "nw": 40, "out": out}, nprocs=2)
    ref = geometry_lmp(tmp_path, data, 40, 2)
    moved = dict(zip(NAMES, map(float, out.read_text().split())))
    for k in ("A", "P", "D", "nwall"):
        assert moved[k] == pytest.approx(ref[k], rel=1e-12), k
    assert moved["xc"] - ref["xc"] == pytest.approx(shift, rel=1e-9)
