"""A disordered tissue: the Voronoi builder (chords of x0, walls at rest as built, masses that tile each
cell, no overlap), fix cellfluid/drying cellref (each cell's own D0 and M0), and the state decks with
-var cellshape built (1 = 2 ranks, a resumed run repeats the whole one, the cells keep their fluid)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cellsph.measure.geometry import points_inside
from cellsph.model import tissue as T
from cellsph.model import voronoi as V
from cellsph.model.builder import CellSpec
from helpers import INPUTS, lmp_error, run_lmp, run_state, whole_and_resumed

NW = 40
CELL = CellSpec(n_w=NW, jitter=0.01)


def _spec(n: int = 7, seed: int = 1, **kw) -> T.TissueSpec:
    return T.TissueSpec(cell=kw.pop("cell", CELL), arrangement="voronoi", voronoi=V.VoronoiSpec(n_cells=n, seed=seed), **kw)


@pytest.fixture(scope="module")
def vtissue() -> T.Tissue:
    return T.build_tissue(_spec())


@pytest.fixture(scope="module")
def vdata(tmp_path_factory, vtissue) -> Path:
    return T.write_data(vtissue, tmp_path_factory.mktemp("voronoi") / "v7.data")


def _walls(t: T.Tissue) -> dict[int, np.ndarray]:
    return {m: t.xy[(t.molecule == m) & (t.types == V.WALL_TYPE)] for m in range(1, t.spec.n_cells + 1)}


def test_walls_are_chords_of_x0_at_rest_as_built(vtissue) -> None:
    t = vtissue
    x0 = CELL.x0
    for m, w in _walls(t).items():
        chords = np.linalg.norm(np.roll(w, -1, axis=0) - w, axis=1)
        assert np.abs(chords / x0 - 1).max() < 1e-12, m            # every element at the bond's L0
        ref = t.thetaref[(t.molecule == m) & (t.types == V.WALL_TYPE)]
        assert sum(ref) == pytest.approx(360.0, abs=1e-9)           # a closed counter-clockwise ring
        assert (ref > -1e-9).all()                                  # convex: no joint bent inward (flat sides: 0)
        np.testing.assert_allclose(ref, V.turning_degrees(w), atol=1e-12)
    # the cells differ: sizes and wall counts
    nws = [len(w) for w in _walls(t).values()]
    assert len(set(nws)) > 1 and np.ptp(t.cellref[:, 0]) > 0.05 * CELL.d0


def test_cells_tile_their_outlines_and_do_not_overlap(vtissue) -> None:
    t = vtissue
    walls = _walls(t)
    for m, w in walls.items():
        fl = (t.molecule == m) & (t.types == V.FLUID_TYPE)
        # the fluid's masses are rho0 Z0 times areas that tile the smooth outline: M0 of the cell
        assert t.mass[fl].sum() == pytest.approx(t.cellref[m - 1, 1], rel=1e-12)
        d0, m0 = t.cellref[m - 1]
        assert m0 == pytest.approx(CELL.rho0 * CELL.z0 * math.pi * d0 * d0 / 4.0, rel=1e-13)
        assert points_inside(t.xy[fl], w).all()
        for j, other in walls.items():
            if j != m:
                assert not points_inside(t.xy[fl], other).any()
                assert not points_inside(w, other).any()
    # lamellae: one-to-one, between facing walls of two cells, within the reach
    lam = t.lamellae
    assert len(lam) > 0 and len(np.unique(lam)) == lam.size
    mol = t.molecule[lam - 1]
    assert (mol[:, 0] != mol[:, 1]).all()
    d = np.linalg.norm(t.xy[lam[:, 0] - 1] - t.xy[lam[:, 1] - 1], axis=1)
    assert d.max() <= t.spec.lamella_ratio * CELL.x0 and d.min() >= 0.99 * t.spec.gap_ratio * CELL.x0


def test_clipped_voronoi_areas_tile_a_polygon() -> None:
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    pts = np.array([[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]])
    np.testing.assert_allclose(V.clipped_voronoi_areas(pts, sq), 0.25, rtol=1e-14)
    rng = np.random.default_rng(3)
    a = V.clipped_voronoi_areas(rng.uniform(0.1, 0.9, (30, 2)), sq)
    assert a.sum() == pytest.approx(1.0, rel=1e-13) and (a > 0).all()


def test_builder_is_seeded_and_checks_its_values(tmp_path) -> None:
    a = T.data_text(T.build_tissue(_spec(4, seed=2)))
    assert a == T.data_text(T.build_tissue(_spec(4, seed=2)))
    assert a != T.data_text(T.build_tissue(_spec(4, seed=3)))
    for kw, msg in (({"n_cells": 0}, "cells = 0"), ({"corner": 0.6}, "corner radius / D0 = 0.6")):
        with pytest.raises(ValueError, match=msg.replace("(", r"\(")):
            T.build_tissue(T.TissueSpec(cell=CELL, arrangement="voronoi", voronoi=V.VoronoiSpec(**kw)))
    with pytest.raises(ValueError, match="arrangement = 'square'"):
        T.build_tissue(T.TissueSpec(cell=CELL, arrangement="square"))


def test_cellref_gives_each_cell_its_own_references(tmp_path, vdata, vtissue) -> None:
    # stage 2: every cell's fluid on X times its own M0, and h = h0 at the start in every cell
    r = run_state(tmp_path, "moisture_060", 1, cells="yes", cellshape="built", datafile=vdata, rampsteps=1000,
                  maxsteps=1500, minsteps=10 ** 6)
    cells = np.loadtxt(r["outdir"] / "final_cells.txt", comments="#")
    # (final_cells.txt prints 12 digits)
    np.testing.assert_allclose(cells[:, 14], 0.6 * vtissue.cellref[:, 1], rtol=1e-11)
    np.testing.assert_allclose(cells[:, 15], 0.6, rtol=1e-11)                    # X/X0 of each cell
    np.testing.assert_allclose(cells[:, 20], math.pi / 4 * vtissue.cellref[:, 0] ** 2, rtol=1e-11)
    # the fix reads the file: a bad one is an ERROR naming its line
    bad = tmp_path / "bad.cells"
    bad.write_text("1 1e-4 1e-9\n1 1e-4 1e-9\n")
    proc = run_lmp(INPUTS / "fresh.lmp", {"cells": "yes", "cellshape": "built", "nw": NW, "datafile": vdata,
                                          "cellfile": bad, "outdir": tmp_path / "b", "maxsteps": 10}, check=False)
    assert "cellref" in lmp_error(proc) and "line 2: cell 1 given twice" in lmp_error(proc)
    proc = run_lmp(INPUTS / "fresh.lmp", {"cellshape": "built", "nw": NW, "outdir": tmp_path / "c", "maxsteps": 10},
                   check=False)
    assert "cellshape = built is a tissue" in lmp_error(proc)


def test_built_shapes_rest_at_the_start(lmp_factory, vdata) -> None:
    lmp = lmp_factory()
    for c in ["variable cells index yes", "variable cellshape index built", f"variable nw index {NW}",
              f"variable datafile string {vdata}", "variable PT index 200e3", "variable Pi index -200e3",
              "variable transfer index yes", "variable start index cold", f"include {INPUTS / 'params.lmp'}",
              f"include {INPUTS / 'cell_setup.lmp'}", f"include {INPUTS / 'cell_forces.lmp'}",
              "thermo_style custom step eangle", "run 0"]:
        lmp.command(c)
    # every joint at its reference: no bending energy (round-off of the turning angles only)
    assert abs(lmp.get_thermo("eangle")) < 1e-28
    # and h = h0 in every cell: h0 D / D0 with the cell's own D0 (the wall polygon's D is the smooth
    # outline's less a little, as for the round cell)
    h0 = lmp.extract_variable("h0")
    hmax = lmp.extract_fix("fl", 0, 1, 3)
    assert 0.99 * h0 < hmax <= h0


def test_voronoi_tissue_one_and_two_ranks_agree_and_resume(tmp_path, vdata) -> None:
    r1 = run_state(tmp_path, "fresh", 1, cells="yes", cellshape="built", datafile=vdata, maxsteps=400, restartevery=400)
    r2 = run_state(tmp_path, "fresh", 2, cells="yes", cellshape="built", datafile=vdata, maxsteps=400, restartevery=400)
    c1 = np.loadtxt(r1["outdir"] / "final_cells.txt", comments="#")
    c2 = np.loadtxt(r2["outdir"] / "final_cells.txt", comments="#")
    np.testing.assert_allclose(c1, c2, rtol=1e-9, atol=0)
    (tmp_path / "r").mkdir()
    whole, _, resumed = whole_and_resumed(tmp_path / "r", cells="yes", cellshape="built", datafile=vdata)
    assert resumed["A"] == whole["A"] and resumed["mass"] == whole["mass"]


def test_interior_cells_are_those_off_the_tissue_edge(tmp_path) -> None:
    # the cells whose Voronoi polygon does not touch the seeds' square are the interior ones, by the widest
    # gap between their lamellae in the built tissue (hexagonal tissues: tests/test_tissue_analysis.py)
    from analysis_synth import write_dump
    from cellsph.measure.io import Dump, read_data
    from cellsph.measure.tissue import measure_tissue
    spec = _spec(19)
    t = T.build_tissue(spec)
    data = T.write_data(t, tmp_path / "v19.data")
    dump = write_dump(tmp_path / "v19.lammpstrj", [(0, t.xy)], t, box=1e-3)
    polys, _, _ = V.voronoi_cells(spec.voronoi, spec.pitch)
    side = math.sqrt(19 * 0.5 * math.sqrt(3.0) * spec.pitch ** 2)
    edge = [bool(((np.abs(p) < 1e-9 * side) | (np.abs(p - side) < 1e-9 * side)).any()) for p in polys]
    d = Dump(dump)
    cells = measure_tissue(read_data(data), d.frame(0))
    d.close()
    assert [c.interior for c in sorted(cells, key=lambda c: c.mol)] == [not e for e in edge]
    assert 0 < sum(not e for e in edge) < 19
