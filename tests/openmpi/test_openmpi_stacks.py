"""Open MPI beside MPICH: the parallel table, the runner, the mixed-stack errors, and the same
state from the wheel/MPICH build and the site/Open MPI build."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cellsph.runs.states import read_final
from ompi_helpers import MPICH_BIN, OMPI_BIN, REPO, clean_env, only_openmpi
from test_analysis_cli import make_states

pytestmark = only_openmpi

PY = Path(sys.executable)
#: largest relative difference allowed between the two builds after 3000 steps; measured: 0
#: (the same compiler flags and operation order give bit-identical positions and velocities)
CROSS_BUILD_RTOL = 1e-10


def run(cmd: list, env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], cwd=REPO, capture_output=True, text=True, timeout=timeout,
                          env=env or dict(os.environ))


def test_table_one_and_two_ranks_identical(tmp_path) -> None:
    res = make_states(tmp_path / "results")
    table = [PY, "-m", "cellsph.measure.cli", "table", "--manifest", res, "--window", 3, "--quiet", "-o"]
    p1 = run(table + [tmp_path / "t1.csv"])
    p2 = run([OMPI_BIN / "mpirun", "-np", 2] + table + [tmp_path / "t2.csv"])
    assert p1.returncode == 0 and p2.returncode == 0, p1.stderr + p2.stderr
    assert (tmp_path / "t1.csv").read_bytes() == (tmp_path / "t2.csv").read_bytes()
    rows = (tmp_path / "t1.csv").read_text().splitlines()
    assert len(rows) == 5 and rows[1].startswith("fresh,")


def test_runner_with_open_mpi(tmp_path) -> None:
    cmd = [OMPI_BIN / "cellsph-run-states", "--mpi", "openmpi", "--nw", 40, "--np", 2, "--states",
           "fresh,moisture_020", "--var", "maxsteps", 1500, "--var", "rampsteps", 1000, "--no-figures",
           "--out", tmp_path]
    proc = run(cmd)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "running on 2 rank(s)" in proc.stdout
    f = read_final(tmp_path / "moisture_020" / "final.txt")
    assert f["step"] == 1500
    rows = (tmp_path / "states.csv").read_text().splitlines()
    assert len(rows) == 3 and abs(float(rows[2].split(",")[2]) - 0.2) < 1e-12


def test_runner_refuses_root_without_open_mpis_opt_in(tmp_path) -> None:
    if os.geteuid() != 0:
        pytest.skip("only as root")
    env = {k: v for k, v in os.environ.items() if not k.startswith("OMPI_ALLOW_RUN_AS_ROOT")}
    proc = run([OMPI_BIN / "cellsph-run-states", "--nw", 40, "--states", "fresh", "--out", tmp_path], env=env)
    assert proc.returncode == 2 and "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" in proc.stderr


def test_mixed_stacks_are_a_clear_error(tmp_path) -> None:
    if not (MPICH_BIN / "lmp").is_file():
        pytest.skip("no .venv/ (scripts/setup.sh)")
    # the site lmp under MPICH's mpiexec
    p = run([MPICH_BIN / "mpiexec", "-n", 2, OMPI_BIN / "lmp", "-h"], env=clean_env())
    assert p.returncode != 0 and "started by MPICH's mpiexec" in p.stderr, p.stderr
    # the wheel's lmp and the MPICH python under Open MPI's mpirun
    for prog in ([MPICH_BIN / "lmp", "-h"], [MPICH_BIN / "python", "-m", "cellsph.measure.cli", "table", "--run", "a", 1,
                                            "x", "y", "-o", tmp_path / "t.csv"]):
        p = run([OMPI_BIN / "mpirun", "-np", 2] + prog, env=clean_env())
        assert p.returncode != 0
        assert "MPI stacks mixed: this program belongs to the PyPI LAMMPS wheel with MPICH" in p.stderr, p.stderr
        assert "started by Open MPI's mpirun" in p.stderr


def _data_section(path: Path, name: str) -> dict[int, list[float]]:
    rows, on = {}, False
    for line in path.read_text().splitlines():
        t = line.split()
        if t and t[0][0].isalpha():
            on = t[0] == name
        elif on and t:
            rows[int(t[0])] = [float(x) for x in t[1:]]
    return rows


def _max_rel(a: dict[int, list[float]], b: dict[int, list[float]], scale: float) -> float:
    assert a.keys() == b.keys() and a
    return max(abs(x - y) / scale for k in a for x, y in zip(a[k], b[k]))


def test_wheel_mpich_and_site_openmpi_give_the_same_state(tmp_path) -> None:
    """3000 steps of the n_w = 40 fresh deck on 2 ranks with each build: the same final state."""
    if not (MPICH_BIN / "lmp").is_file():
        if os.environ.get("CI"):
            pytest.fail("no .venv/: the comparison needs scripts/setup.sh first")
        pytest.skip("no .venv/ (scripts/setup.sh)")
    finals = {}
    for stack, bindir in (("mpich", MPICH_BIN), ("openmpi", OMPI_BIN)):
        out = tmp_path / stack
        p = run([bindir / "mpiexec", "-n", 2, bindir / "lmp", "-in", REPO / "inputs" / "fresh.lmp", "-nocite",
                 "-log", "none", "-var", "nw", 40, "-var", "maxsteps", 3000, "-var", "outdir", out], env=clean_env())
        assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
        assert ("LAMMPS (22 Jul 2025" if stack == "mpich" else "LAMMPS (4 Jul 2026)") in p.stdout
        finals[stack] = (read_final(out / "final.txt"), out / "final.data")
    (fm, dm), (fo, do) = finals["mpich"], finals["openmpi"]
    assert fm["step"] == fo["step"] == 3000
    for k, v in fm.items():
        if isinstance(v, float):
            assert fo[k] == pytest.approx(v, rel=CROSS_BUILD_RTOL, abs=1e-300), k
    # every position (m) relative to the cell radius, every velocity relative to the largest speed
    assert _max_rel(_data_section(dm, "Atoms"), _data_section(do, "Atoms"), 75e-6) <= CROSS_BUILD_RTOL
    vm = _data_section(dm, "Velocities")
    vmax = max(abs(x) for r in vm.values() for x in r)
    assert vmax > 0 and _max_rel(vm, _data_section(do, "Velocities"), vmax) <= CROSS_BUILD_RTOL
