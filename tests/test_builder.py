"""Cell builder: the paper's resolutions, masses, placement, errors, and LAMMPS reading."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from cellsph.model.builder import FLUID_TYPE, WALL_TYPE, CellSpec, build_cell, write_data
from helpers import BIN, cell_setup_commands

PAPER_PAIRS = [(40, 120), (60, 276), (80, 492), (100, 788), (120, 1124), (140, 1528), (160, 1992)]


@pytest.mark.parametrize("n_w,n_f", PAPER_PAIRS)
def test_paper_resolutions(n_w: int, n_f: int) -> None:
    cell = build_cell(CellSpec(n_w=n_w))
    assert (cell.n_wall, cell.n_fluid) == (n_w, n_f)


@pytest.mark.parametrize("fraction", [1.0, 0.4])
def test_masses_sum_to_targets(fraction: float) -> None:
    spec = CellSpec(n_w=100, fraction=fraction)
    cell = build_cell(spec)
    m0 = 1000.0 * math.pi * (75e-6) ** 2 * 100e-6
    assert spec.m0 == pytest.approx(m0, rel=1e-15)
    assert spec.m0 == pytest.approx(1.767e-9, rel=1e-3)  # Table 1: 1.77e-9 kg
    fl = cell.types == FLUID_TYPE
    assert cell.mass[fl].sum() == pytest.approx(fraction * m0, rel=1e-13)
    assert cell.mass[~fl].sum() == pytest.approx(0.1 * m0, rel=1e-13)
    assert np.ptp(cell.mass[fl]) == 0.0  # shared equally
    # stage-2 default: density scaled with the removed mass (Eq. 14 at fixed volume)
    assert np.allclose(cell.rho[fl], 1000.0 * fraction, rtol=1e-15)


def test_fluid_inside_wall_by_eps0() -> None:
    spec = CellSpec(n_w=60, eps_ratio=0.2)
    cell = build_cell(spec)
    r = np.hypot(cell.xy[:, 0], cell.xy[:, 1])
    fl = cell.types == FLUID_TYPE
    assert np.all(r[fl] < spec.r0 - 0.2 * spec.x0)
    assert np.allclose(r[~fl], spec.r0, rtol=1e-14)
    # consecutive wall particles are x0 apart, and the ring closes
    w = cell.xy[~fl]
    gaps = np.hypot(*(np.roll(w, -1, axis=0) - w).T)
    assert np.allclose(gaps, spec.x0, rtol=1e-12)
    # grid spacing x0: nearest fluid neighbour distance
    f = cell.xy[fl]
    d = np.hypot(f[:, None, 0] - f[None, :, 0], f[:, None, 1] - f[None, :, 1])
    d[d == 0] = np.inf
    assert d.min() == pytest.approx(spec.x0, rel=1e-12)


def test_eps_zero_and_larger_gaps_change_count() -> None:
    n = [build_cell(CellSpec(n_w=100, eps_ratio=e)).n_fluid for e in (0.0, 0.2, 1.0)]
    assert n[0] >= n[1] > n[2]


def test_topology_is_ring() -> None:
    cell = build_cell(CellSpec(n_w=12))
    assert cell.bonds.tolist()[0] == [1, 2] and cell.bonds.tolist()[-1] == [12, 1]
    assert cell.angles.tolist()[0] == [12, 1, 2]
    assert all(t == WALL_TYPE for t in cell.types[:12])


@pytest.mark.parametrize(
    "args,needle",
    [(["--nw", "7"], "n_w = 7"), (["--eps", "-0.1"], "eps0/x0 = -0.1"), (["--d0", "0"], "D0 = 0.0"),
     (["--fraction", "0"], "fraction = 0.0"), (["--fraction", "1.5"], "fraction = 1.5")],
)
def test_bad_parameters_one_line_error_no_file(tmp_path, args, needle) -> None:
    out = tmp_path / "bad.data"
    proc = subprocess.run([str(BIN / "cellsph-build-cell"), "-o", str(out)] + args,
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert not out.exists()


def test_data_file_reads_into_lammps(tmp_path, lmp_factory) -> None:
    cell = build_cell(CellSpec(n_w=40, fraction=0.8))
    path = write_data(cell, tmp_path / "cell.data")
    lmp = lmp_factory()
    for c in cell_setup_commands(path, nw=40):
        lmp.command(c)
    assert lmp.get_natoms() == 160
    assert lmp.extract_global("nbonds") == 40
    assert lmp.extract_global("nangles") == 40
    assert lmp.extract_global("ntypes") == 2
    assert lmp.extract_setting("nbondtypes") == 1 and lmp.extract_setting("nangletypes") == 1
    lmp.command("variable mf equal mass(fluid)")
    lmp.command("variable nf equal count(fluid)")
    assert lmp.extract_variable("nf") == 120
    assert lmp.extract_variable("mf") == pytest.approx(0.8 * cell.spec.m0, rel=1e-13)


@pytest.mark.parametrize("n_w", [40, 100])
def test_shipped_cells_are_the_builders(n_w: int) -> None:
    """inputs/data/cell_nw<N>.data is exactly what cellsph-build-cell --nw N --jitter 0.01 writes."""
    from cellsph.model.builder import data_text
    from helpers import REPO
    shipped = (REPO / "inputs" / "data" / f"cell_nw{n_w}.data").read_text()
    assert shipped == data_text(build_cell(CellSpec(n_w=n_w, jitter=0.01)))
