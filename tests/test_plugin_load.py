"""The plugin is found with no 'plugin load' line: lmp launcher, mpiexec -n 2, Python module."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from cellsph.plugin import plugin_path, plugin_styles
from helpers import run_lmp

EXPECTED = {("compute", "cell/geometry")}


def _deck(tmp_path: Path) -> Path:
    deck = tmp_path / "list.lmp"
    deck.write_text("plugin list\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n")
    return deck


def test_plugin_built_in_package_dir() -> None:
    assert plugin_path().is_file() and plugin_path().name.endswith("plugin.so")


def test_lmp_launcher_autoloads(tmp_path) -> None:
    out = run_lmp(_deck(tmp_path)).stdout
    for style, name in EXPECTED:
        assert f"{style} style plugin {name}" in out, out


def test_mpiexec_two_ranks_autoloads(tmp_path) -> None:
    out = run_lmp(_deck(tmp_path), nprocs=2).stdout
    assert "1 by 1 by 2 MPI processor grid" in out, out
    for style, name in EXPECTED:
        assert f"{style} style plugin {name}" in out, out


def test_python_module_sees_styles(lmp_factory) -> None:
    lmp = lmp_factory()
    assert EXPECTED <= set(plugin_styles(lmp))
    assert lmp.has_style("compute", "cell/geometry")


def test_plain_lammps_python_idiom_in_a_fresh_interpreter() -> None:
    # the LAMMPS manual's own idiom, with nothing imported first (no mpi4py): the .pth hook of
    # scripts/setup.sh preloads the venv's libmpi.so.12
    code = ("from lammps import lammps\n"
            "lmp = lammps()\n"
            "lmp.command('plugin list')\n"
            "print('STYLES', sorted(name for _, name in lmp.available_plugins()))\n"
            "lmp.close()\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "compute style plugin cell/geometry" in proc.stdout
    assert "fix style plugin cell/history" in proc.stdout
    styles = next(l for l in proc.stdout.splitlines() if l.startswith("STYLES"))
    assert "sph/cellfluid" in styles and "cellwall/neohookean" in styles


def test_python_without_lammps_loads_no_mpi() -> None:
    code = ("import sys\nprint('lammps' in sys.modules, 'mpi4py' in sys.modules,"
            " 'libmpi' in open('/proc/self/maps').read())\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.stdout.split() == ["False", "False", "False"], proc.stderr
