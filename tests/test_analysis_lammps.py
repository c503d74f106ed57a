"""The Python geometry against compute cell/geometry on the same LAMMPS frame, and the log reader."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from analysis_synth import ellipse_cell
from cellsph.model.builder import CellSpec, build_cell, write_data
from cellsph.measure.io import Dump, read_data, read_log, thermo_series
from cellsph.measure.cell import CellTopology, measure_frame
from helpers import INPUTS, LMP, REPO, run_lmp, ZERO_FORCES

NAMES = ["A_m2", "P_m", "D_m", "R", "EL", "C", "xc_m", "yc_m", "n_wall", "n_fluid", "fluid_mass_kg",
         "major_m", "minor_m"]

DECK = """\
include         {inputs}/params.lmp
include         {inputs}/cell_setup.lmp
{zero}timestep        ${{dt}}
variable        press atom 2e5+1e9*x
dump            d all custom 1 ${{dumpfile}} id mol type x y z vx vy vz mass d_rho v_press
dump_modify     d format float %.17g
thermo_style    custom step pe c_geo[1] c_geo[2] c_geo[5] c_geo[11]
thermo_modify   format float %.17g
run             0
print           "{fmt}" file ${{out}} screen no
write_data      ${{out}}.data
"""


def _deck(tmp_path: Path) -> Path:
    fmt = " ".join(f"$(c_geo[{k}]:%.17g)" for k in range(1, 14))
    deck = tmp_path / "dump.lmp"
    deck.write_text(DECK.format(inputs=INPUTS, fmt=fmt, zero=ZERO_FORCES))
    return deck


def _perturbed_cell(tmp_path: Path) -> Path:
    """An elliptic, wrinkled, shifted cell with shuffled wall IDs."""
    n = 100
    cell, _ = ellipse_cell(tmp_path / "tmp.data", n, 85e-6, 60e-6, shuffle=True)
    rng = np.random.default_rng(3)
    cell.xy[:n] += rng.normal(0.0, 0.6e-6, size=(n, 2))
    cell.xy[n:] *= 0.9 * np.array([85.0, 60.0]) / 75.0       # the fluid grid squeezed into the ellipse
    cell.xy += np.array([7e-6, -4e-6])
    return write_data(cell, tmp_path / "cell.data")


@pytest.mark.parametrize("nprocs", [1, 2])
def test_agrees_with_compute_cell_geometry(tmp_path, nprocs: int) -> None:
    data = _perturbed_cell(tmp_path)
    dump, out = tmp_path / "d.lammpstrj", tmp_path / "geo.txt"
    run_lmp(_deck(tmp_path), {"datafile": data, "dumpfile": dump, "out": out}, nprocs=nprocs)
    ref = dict(zip(NAMES, map(float, out.read_text().split())))
    cell = CellTopology.from_topology(read_data(data))
    d = Dump(dump)
    assert d.pressure_column == "v_press"
    fr = d.frame(0)
    got = measure_frame(cell, fr, path=str(dump))
    for k in NAMES:
        assert got[k] == pytest.approx(ref[k], rel=1e-10), k
    # the pressure column and the escaped-fluid count of this clean frame
    x = read_data(data).xy[np.searchsorted(read_data(data).ids, cell.fluid_ids), 0]
    assert got["p_mean_Pa"] == pytest.approx(np.mean(2e5 + 1e9 * x), rel=1e-12)
    assert got["n_outside"] == 0 and got["n_self_intersections"] == 0
    # LAMMPS' own write_data output (image flags, Velocities, the 'cellprops' section) reads the same
    wd, top = read_data(f"{out}.data"), read_data(data)
    assert np.array_equal(wd.ids, top.ids) and np.array_equal(wd.types, top.types)
    assert np.array_equal(wd.mass, top.mass) and np.array_equal(wd.rho, top.rho)
    assert np.array_equal(CellTopology.from_topology(wd).ring_ids, cell.ring_ids)
    assert np.allclose(wd.xy, top.xy, rtol=0, atol=1e-20)


def test_log_thermo_columns_by_name(tmp_path) -> None:
    cell = build_cell(CellSpec(n_w=40))
    data = write_data(cell, tmp_path / "c.data")
    deck = tmp_path / "two.lmp"
    deck.write_text(f"""include {INPUTS}/params.lmp
include {INPUTS}/cell_setup.lmp
pair_style zero ${{h0}}
pair_coeff * *
timestep ${{dt}}
velocity all set 1e-3 0 0 units box
fix nve all nve
fix 2d all enforce2d
thermo_style custom step time c_geo[1] ke
thermo_modify format float %.17g
thermo 2
run 4
thermo_style custom step c_geo[2]
run 2
""")
    log = tmp_path / "log.lammps"
    subprocess.run([str(LMP), "-in", str(deck), "-var", "datafile", str(data), "-var", "nw", "40", "-log", str(log),
                    "-screen", "none", "-nocite"], cwd=REPO, check=True)
    blocks = read_log(log)
    assert [b.columns for b in blocks] == [["Step", "Time", "c_geo[1]", "KinEng"], ["Step", "c_geo[2]"]]
    assert blocks[0].column("Step").tolist() == [0, 2, 4]
    assert blocks[0].column("Time")[-1] == pytest.approx(4e-9, rel=1e-12)
    spec = CellSpec(n_w=40)
    assert blocks[0].column("c_geo[1]")[0] == pytest.approx(0.5 * 40 * spec.r0**2 * math.sin(2 * math.pi / 40),
                                                            rel=1e-12)
    ke = 0.5 * cell.mass.sum() * 1e-6
    assert blocks[0].column("KinEng")[0] == pytest.approx(ke, rel=1e-12)
    s = thermo_series(log)            # common columns of both blocks; step 4 kept once
    assert s.columns == ["Step"] and s.column("Step").tolist() == [0, 2, 4, 6]
