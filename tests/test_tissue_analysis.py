"""Measuring a tissue (cellsph.measure.tissue, cellsph-analyse tissue) and the tissue runner
(cellsph-run-states --tissue)."""

from __future__ import annotations

import csv
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from analysis_synth import write_dump
from cellsph.measure.io import Dump, read_data
from cellsph.measure.tissue import measure_tissue, quartiles
from cellsph.model import tissue as T
from cellsph.model.builder import CellSpec
from helpers import BIN

NW = 40
BOX = 400e-6


def _tissue(tmp_path: Path, xy_edit=None) -> tuple[T.Tissue, Path, Path]:
    t = T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=NW), rings=1))
    data = T.write_data(t, tmp_path / "t.data")
    xy = t.xy.copy()
    if xy_edit:
        xy_edit(t, xy)
    return t, data, write_dump(tmp_path / "t.lammpstrj", [(0, xy)], t, box=BOX)


def _measure(data: Path, dump: Path):
    d = Dump(dump)
    fr = d.frame(0)
    d.close()
    return measure_tissue(read_data(data), fr)


def test_built_tissue_shapes_neighbours_and_no_defects(tmp_path: Path) -> None:
    t, data, dump = _tissue(tmp_path)
    cells = _measure(data, dump)
    r0 = t.spec.cell.r0
    area = 0.5 * NW * r0 * r0 * math.sin(2 * math.pi / NW)           # the regular n_w-gon
    assert [c.mol for c in cells] == list(range(1, 8))
    for c, centre in zip(cells, t.centres):
        assert c.shape.area == pytest.approx(area, rel=1e-12)
        assert c.shape.xc == pytest.approx(centre[0], abs=1e-12 * r0)
        assert c.fluid_mass == pytest.approx(t.spec.cell.m0, rel=1e-12)
        assert (c.fluid_outside, c.fluid_in_other, c.wall_in_other) == (0, 0, 0)
    # the centre cell touches six, each outer cell three (the centre and two of the ring)
    assert [c.neighbours for c in cells] == [6, 3, 3, 3, 3, 3, 3]
    assert [c.interior for c in cells] == [True] + [False] * 6


def test_escaped_fluid_and_crossing_walls_are_counted(tmp_path: Path) -> None:
    def fluid_escapes(t: T.Tissue, xy: np.ndarray) -> None:
        # a fluid particle of cell 2 moved into the centre of cell 1
        f2 = np.flatnonzero((t.molecule == 2) & (t.types == T.FLUID_TYPE))[0]
        xy[f2] = t.centres[0] + [1e-6, 2e-6]
    _, data, dump = _tissue(tmp_path, fluid_escapes)
    cells = {c.mol: c for c in _measure(data, dump)}
    assert (cells[2].fluid_outside, cells[2].fluid_in_other) == (1, 1)
    assert sum(c.fluid_outside + c.fluid_in_other + c.wall_in_other for c in cells.values()) == 2

    def wall_crosses(t: T.Tissue, xy: np.ndarray) -> None:
        # a wall particle of cell 3 pushed into the centre of cell 1: cell 3's polygon now reaches in
        w3 = np.flatnonzero((t.molecule == 3) & (t.types == T.WALL_TYPE))[5]
        xy[w3] = t.centres[0] - [3e-6, 1e-6]
    _, data, dump = _tissue(tmp_path, wall_crosses)
    cells = {c.mol: c for c in _measure(data, dump)}
    assert cells[3].wall_in_other == 1
    assert cells[1].fluid_in_other > 0          # (and the spike cuts off some of cell 3's own fluid)


def test_each_cell_has_the_mean_pressure_of_its_own_fluid(tmp_path: Path) -> None:
    t = T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=NW), rings=1))
    data = T.write_data(t, tmp_path / "t.data")
    # cell m's fluid particles at 1000 m Pa +- 50 Pa, its wall at 1e9 Pa (walls must not count)
    alt = np.where(np.arange(len(t.types)) % 2 == 0, 50.0, -50.0)
    p = np.where(t.types == T.FLUID_TYPE, 1000.0 * t.molecule + alt, 1e9)
    dump = write_dump(tmp_path / "p.lammpstrj", [(0, t.xy)], t, box=BOX, extra={"d_pressure": [p]})
    cells = _measure(data, dump)
    for c in cells:
        fl = (t.molecule == c.mol) & (t.types == T.FLUID_TYPE)
        assert c.pressure == pytest.approx(p[fl].mean(), rel=1e-12)
        assert abs(c.pressure - 1000.0 * c.mol) <= 50.0
    # without a pressure column there is none to report
    plain = write_dump(tmp_path / "n.lammpstrj", [(0, t.xy)], t, box=BOX)
    assert all(math.isnan(c.pressure) for c in _measure(data, plain))


def test_quartiles() -> None:
    assert quartiles(np.array([1.0, 2.0, 3.0, 4.0, 5.0])) == (3.0, 2.0, 4.0)
    assert all(math.isnan(v) for v in quartiles(np.zeros(0)))


def test_analyse_tissue_command(tmp_path: Path) -> None:
    _, data, dump = _tissue(tmp_path)
    out = tmp_path / "cells.csv"
    proc = subprocess.run([str(BIN / "cellsph-analyse"), "tissue", str(dump), "--data", str(data), "-o", str(out),
                           "--figure", str(tmp_path / "t.png"), "--quiet"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 7 and rows[0]["interior"] == "1" and (tmp_path / "t.png").stat().st_size > 0
    bad = subprocess.run([str(BIN / "cellsph-analyse"), "tissue", str(dump), "--data", str(tmp_path / "none.data"),
                          "-o", str(out)], capture_output=True, text=True)
    assert bad.returncode == 2 and "none.data does not exist" in bad.stderr


def test_runner_runs_a_tissue_through_two_states(tmp_path: Path) -> None:
    out = tmp_path / "res"
    proc = subprocess.run([str(BIN / "cellsph-run-states"), "--out", str(out), "--tissue", "1", "--nw", str(NW),
                           "--states", "fresh,moisture_060", "--var", "maxsteps", "2000", "--var", "rampsteps",
                           "1500", "--quiet"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = {r["state"]: r for r in csv.DictReader((out / "tissue_states.csv").open())}
    assert set(rows) == {"fresh", "moisture_060"}
    fresh, dry = rows["fresh"], rows["moisture_060"]
    assert float(fresh["A/A0_median"]) == 1.0 and float(fresh["tissue_A/A0"]) == 1.0
    assert float(dry["X/X0"]) == 0.6 and float(dry["mass_deviation"]) < 1e-10
    assert 0.4 < float(dry["tissue_A/A0"]) < 0.9          # the cells shrink with their fluid
    for r in rows.values():
        assert (r["fluid_outside"], r["fluid_in_other"], r["wall_in_other"]) == ("0", "0", "0")
    cells = list(csv.DictReader((out / "tissue_cells.csv").open()))
    assert len(cells) == 14 and sum(int(c["interior"]) for c in cells) == 2
    assert (out / "tissue.png").stat().st_size > 0
    assert (out / "tissue_r1_nw40.data").is_file()
    # each cell's mean fluid pressure, and the median cell's
    pcell = sorted(float(c["Pmean_Pa"]) for c in cells if c["state"] == "fresh")
    assert float(fresh["Pcell_median_Pa"]) == pytest.approx(pcell[3], rel=1e-12)    # the median of 7
    assert all(1e5 < p < 3e5 for p in pcell)    # the fresh cells near their 200 kPa turgor
    # --tables writes the same tables again from the finished states, and runs nothing
    before = (out / "tissue_states.csv").read_text(), (out / "tissue_cells.csv").read_text()
    (out / "tissue_states.csv").unlink()
    again = subprocess.run([str(BIN / "cellsph-run-states"), "--out", str(out), "--tissue", "1", "--nw", str(NW),
                            "--states", "fresh,moisture_060", "--tables", "--no-figures"],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 0 and "running" not in again.stdout, again.stdout + again.stderr
    assert ((out / "tissue_states.csv").read_text(), (out / "tissue_cells.csv").read_text()) == before
    missing = subprocess.run([str(BIN / "cellsph-run-states"), "--out", str(out), "--tissue", "1", "--nw", str(NW),
                              "--states", "fresh,moisture_040", "--tables"], capture_output=True, text=True)
    assert missing.returncode == 2 and "moisture_040" in missing.stderr
    # --chain is a single cell's
    bad = subprocess.run([str(BIN / "cellsph-run-states"), "--out", str(out), "--tissue", "1", "--chain"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--chain" in bad.stderr
