"""inputs/energy_replay.lmp: the potential energies of dump frames through the decks' forces."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from analysis_synth import write_dump
from cellsph.measure.geometry import bending_energy
from cellsph.model.builder import CellSpec, build_cell, write_data
from helpers import INPUTS, run_lmp

NW = 40
KB = 1e-11    # params.lmp's kb (N m/rad)


def _replay(tmp_path: Path, frames: list[tuple[int, np.ndarray]], cell, **var) -> np.ndarray:
    data = write_data(cell, tmp_path / "cell.data")
    dump = write_dump(tmp_path / "cell.lammpstrj", frames, cell)
    out = tmp_path / "energies.txt"
    run_lmp(INPUTS / "energy_replay.lmp", {"nw": NW, "datafile": data, "dump": dump, "out": out,
                                            "steps": " ".join(str(s) for s, _ in frames), **var})
    return np.loadtxt(out, ndmin=2)


def test_bending_energy_of_wrinkled_walls_equals_the_geometry_module(tmp_path: Path) -> None:
    # the wall as an ellipse and with a mode-7 wrinkle (an independent evaluation of Eq. 7's energy)
    cell = build_cell(CellSpec(n_w=NW))
    wall = np.flatnonzero(cell.types == 2)
    phi = 2 * math.pi * np.arange(NW) / NW
    r0 = cell.spec.r0
    frames = [(0, cell.xy.copy())]
    for step, rr in ((100, r0 * (1 + 0.1 * np.cos(2 * phi))), (200, r0 * (1 + 0.03 * np.cos(7 * phi)))):
        xy = cell.xy.copy()
        xy[wall] = np.column_stack([rr * np.cos(phi), rr * np.sin(phi)])
        frames.append((step, xy))
    e = _replay(tmp_path, frames, cell)
    assert list(e[:, 0]) == [0, 100, 200]
    for (step, xy), row in zip(frames, e):
        ref = bending_energy(xy[wall], KB, 2 * math.pi / NW)
        assert row[1] == pytest.approx(ref, rel=1e-9, abs=1e-25), step
    assert e[0, 1] == pytest.approx(0.0, abs=1e-25)    # the built round ring rests
    assert e[2, 1] > e[1, 1] > 0.0                      # seven small waves cost more than one oval


def test_contact_energy_without_attraction_is_its_repulsion_only(tmp_path: Path) -> None:
    # the attraction is the contact's only negative energy: with f0a = 0 what is left (the
    # repulsion, here the built cell's start-up push) is >= 0, and the attraction lowers it
    cell = build_cell(CellSpec(n_w=NW))
    full = _replay(tmp_path, [(0, cell.xy.copy())], cell)
    rep = _replay(tmp_path, [(0, cell.xy.copy())], cell, f0a=0)
    assert full[0, 3] < rep[0, 3] and rep[0, 3] >= 0.0
    assert full[0, 1] == rep[0, 1] and full[0, 2] == rep[0, 2]
