"""cellsph.measure.universe: MDAnalysis Universes of the project's data files, checked with MDAnalysis' API."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cellsph.measure.io import AnalysisError, Dump, TruncatedDumpWarning
from cellsph.measure.universe import universe
from helpers import INPUTS, REPO, run_lmp

DATA40 = REPO / "inputs" / "data" / "cell_nw40.data"
M0 = 1000.0 * math.pi * (75e-6) ** 2 * 100e-6


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("uni") / "fresh"
    run_lmp(INPUTS / "fresh.lmp", {"nw": 40, "maxsteps": 2000, "dumpevery": 500, "outdir": out})
    return out


def test_builder_data_file_has_bonds_masses_densities() -> None:
    u = universe(DATA40)
    assert u.atoms.n_atoms == 167       # the shipped n_w = 40 cell: 40 wall atoms, 127 fluid atoms on rings
    assert len(u.bonds) == 40 and len(u.angles) == 40
    wall, fluid = u.select_atoms("type 2"), u.select_atoms("type 1")
    assert wall.n_atoms == 40 and fluid.n_atoms == 127
    # per-atom masses from CellProperties: fluid M0, wall 0.1 M0
    assert fluid.masses.sum() == pytest.approx(M0, rel=1e-12)
    assert wall.masses.sum() == pytest.approx(0.1 * M0, rel=1e-12)
    assert np.all(fluid.densities == 1000.0)
    # the ring: every wall atom bonded to two wall atoms
    assert all(len(a.bonds) == 2 for a in wall)
    assert set(u.bonds.indices.ravel()) == set(wall.indices)


def test_final_data_and_dump_trajectory(run) -> None:
    u = universe(run / "final.data", run / "dump.lammpstrj")
    assert u.trajectory.n_frames == 5 and len(u.bonds) == 40
    # densities and masses of the final state, not the built cell's
    assert not np.all(u.select_atoms("type 1").densities == 1000.0)
    u.trajectory[-1]
    assert u.trajectory.ts.data["step"] == 2000
    # positions are LAMMPS' own (the dump reader's shift to the box corner undone)
    final = Dump(run / "final.lammpstrj").frame(-1)
    order = np.argsort(final.ids)
    pos = u.atoms.positions[:, :2]
    assert np.allclose(pos, final.xy[order][np.searchsorted(final.ids[order], u.atoms.ids)], atol=5e-11)   # float32
    assert abs(pos[:, 0].mean()) < 5e-6


def test_missing_files_are_one_line_errors(tmp_path) -> None:
    with pytest.raises(AnalysisError, match="does not exist"):
        universe(tmp_path / "none.data")
    with pytest.raises(AnalysisError, match="dump .* does not exist"):
        universe(DATA40, tmp_path / "none.lammpstrj")


def test_truncated_dump_warns_about_its_last_frame(tmp_path, run) -> None:
    text = (run / "dump.lammpstrj").read_text()
    cut = tmp_path / "cut.lammpstrj"
    cut.write_text(text[: len(text) - 2000])
    with pytest.warns(TruncatedDumpWarning, match=r"last frame \(step 2000\) is incomplete.*4 complete frames"):
        d = Dump(cut)
    assert d.n_frames == 4
