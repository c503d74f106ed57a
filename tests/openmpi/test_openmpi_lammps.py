"""The site LAMMPS (built from source with Open MPI) runs the plugin and the decks on 1 and 2 ranks.

The same checks as the default suite's plugin-load, state-deck and restart tests, short and
coarse (n_w = 40, a few thousand steps), against this environment's ``lmp`` and ``mpiexec``.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from cellsph.measure.table import measure_dump
from helpers import INPUTS, run_lmp, run_state, whole_and_resumed
from ompi_helpers import REPO, SITE_VERSION, only_openmpi

pytestmark = only_openmpi

M0 = 1000.0 * math.pi * (75e-6) ** 2 * 100e-6            # fluid mass of the built fresh cell (kg)
DATA40 = REPO / "inputs" / "data" / "cell_nw40.data"
STYLES = ["pair style plugin cellwall/lj", "pair style plugin sph/cellfluid",
          "bond style plugin cellwall/neohookean", "angle style plugin cellwall/bending",
          "fix style plugin cellfluid/drying", "compute style plugin cell/geometry",
          "compute style plugin cellwall/tension"]


@pytest.mark.parametrize("nprocs", [1, 2])
def test_site_lmp_autoloads_this_environments_plugin(tmp_path, nprocs: int) -> None:
    deck = tmp_path / "list.lmp"
    deck.write_text("plugin list\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n")
    out = run_lmp(deck, nprocs=nprocs).stdout
    assert out.startswith("LAMMPS (4 Jul 2026)"), out[:200]
    # only the Open MPI build of the plugin, never the package's MPICH copy (_plugin/)
    assert f"Loaded 1 plugins from {Path(sys.prefix) / 'share' / 'cellsph' / 'plugin'}" in out, out
    assert "_plugin" not in out
    assert f"1 by 1 by {nprocs} MPI processor grid" in out, out
    for line in STYLES:
        assert line in out, out


def test_python_module_is_the_site_build() -> None:
    # in a child, as a user runs it (and the pytest process stays free of MPI_Init)
    code = ("from cellsph.plugin import open_lammps, plugin_dir, plugin_styles\n"
            "lmp = open_lammps()\n"
            "print(lmp.version(), plugin_dir(), sorted(plugin_styles(lmp)))\n"
            "lmp.close()\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    version, pdir, styles = proc.stdout.split(" ", 2)
    assert int(version) == SITE_VERSION
    assert Path(pdir) == Path(sys.prefix) / "share" / "cellsph" / "plugin"
    assert "('compute', 'cell/geometry')" in styles and "('fix', 'cellfluid/drying')" in styles


def test_fresh_deck_two_ranks(tmp_path) -> None:
    f = run_state(tmp_path, "fresh", maxsteps=3000)
    assert f["step"] == 3000 and f["steady"] == 0
    g = measure_dump(f["outdir"] / "final.lammpstrj", DATA40, quiet=True)[-1]
    assert g["n_wall"] == 40 and g["n_fluid"] == 127        # the shipped rings cell
    assert g["n_outside"] == 0 and g["n_self_intersections"] == 0
    assert f["R"] > 0.985                                     # turgid: stays round
    # the wall, pushed out by the contact at the start, rings about its turgid size (steady D/D0 =
    # 1.035 at n_w = 40): D/D0 = 1.037, 1.018, 1.030 at steps 300, 1000, 3000 (MPICH, 2 ranks, the point contacts)
    assert 1.002 < f["D"] / 150e-6 < 1.045
    # water flows in: 1.080 M0 at step 3000 with the decks' segment contacts (1.017 M0 with the point
    # contacts of before 2026-12-21); the steady fresh cell holds about 1.10 M0
    assert 1.04 * M0 < f["mass"] < 1.10 * M0
    assert 50e3 < f["Pmean"] < 230e3


def test_stage2_deck_holds_the_target_mass(tmp_path) -> None:
    # 4 us of ramp and 2 us of hold at the deck's 4e-9 s (n_w = 40)
    f = run_state(tmp_path, "moisture_060", rampsteps=1000, maxsteps=1500)
    assert f["step"] == 1500
    assert f["mass"] == pytest.approx(0.6 * M0, rel=1e-9)
    g = measure_dump(f["outdir"] / "final.lammpstrj", DATA40, quiet=True)[-1]
    assert g["n_outside"] == 0 and g["n_self_intersections"] == 0
    # the flaccid start (the default): the fast ramp has put the fluid under tension (-15.4 kPa with MPICH
    # on 1 rank), calmly (r.m.s. speed 0.029 m/s), before the wall follows it
    assert -20e3 < f["Pmean"] < -1e3 and f["vrms"] < 0.05


def test_same_cell_on_one_and_two_ranks(tmp_path) -> None:
    f1 = run_state(tmp_path, "fresh", nprocs=1, maxsteps=3000)
    f2 = run_state(tmp_path, "fresh", nprocs=2, maxsteps=3000)
    for k in ("A", "P", "D", "R", "mass", "Pmean", "Z", "stretch"):
        assert f2[k] == pytest.approx(f1[k], rel=1e-8), k


def test_resume_from_restart_on_two_ranks(tmp_path) -> None:
    whole, part, resumed = whole_and_resumed(tmp_path)
    assert part["step"] == 2000 and resumed["step"] == 4000
    # segments ending on restart steps: the resumed run repeats the whole one bit for bit
    assert (resumed["outdir"] / "final.txt").read_text() == (whole["outdir"] / "final.txt").read_text()
    assert (resumed["outdir"] / "final.data").read_bytes() == (whole["outdir"] / "final.data").read_bytes()