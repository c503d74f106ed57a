"""Helpers shared by the cellsph test modules (imported as ``from helpers import ...``).

C++ styles are exercised through LAMMPS' Python module (in-process, one rank) and
through the venv's ``lmp`` launcher and ``mpiexec`` (subprocess, 1 or 2 ranks).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Sequence

REPO = Path(__file__).resolve().parents[1]
INPUTS = REPO / "inputs"
BIN = Path(sys.executable).parent
LMP = BIN / "lmp"
MPIEXEC = BIN / "mpiexec"


#: deck lines that switch every force off (a deck that only measures), in the decks' layout
ZERO_FORCES = """pair_style      zero ${h0}
pair_coeff      * *
bond_style      zero
bond_coeff      *
angle_style     zero
angle_coeff     *
"""


def run_lmp(deck: str | Path, variables: dict[str, object] | None = None, nprocs: int = 1,
            cwd: Path | None = None, check: bool = True, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run a deck with the venv's ``lmp`` (on ``nprocs`` ranks through ``mpiexec``)."""
    cmd: list[str] = [str(LMP), "-in", str(deck), "-log", "none", "-nocite"]
    for k, v in (variables or {}).items():
        cmd += ["-var", k, str(v)]
    if nprocs > 1:
        cmd = [str(MPIEXEC), "-n", str(nprocs)] + cmd
    # env: Python's copy, without what an Open MPI singleton (an earlier in-process MPI_Init)
    # put into the C environment; with those an mpirun child fails silently
    proc = subprocess.run(cmd, cwd=cwd or REPO, capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ))
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-2000:]}")
    return proc


def lmp_error(proc: subprocess.CompletedProcess) -> str:
    """The first LAMMPS 'ERROR' line of a run (empty if none)."""
    for line in (proc.stdout + proc.stderr).splitlines():
        if line.startswith("ERROR"):
            return line
    return ""


def cell_setup_commands(datafile: Path | str, nw: int = 100) -> list[str]:
    """The commands of params.lmp + cell_setup.lmp for an in-process instance."""
    return [f"variable nw index {nw}", f"variable datafile string {datafile}",
            f"include {INPUTS / 'params.lmp'}", f"include {INPUTS / 'cell_setup.lmp'}"]


def run_state(tmp_path: Path, state: str, nprocs: int = 2, **var) -> dict:
    """Run dryness-state deck ``inputs/<state>.lmp`` on the coarse cell (n_w = 40) into
    ``tmp_path/<state>_<nprocs>``; returns its ``final.txt`` values plus ``outdir``."""
    from cellsph.runs.states import read_final

    out = tmp_path / f"{state}_{nprocs}"
    v = {"nw": 40, "outdir": out, "thermoevery": 5000, "dumpevery": 5000, "restartevery": 5000}
    v.update(var)
    run_lmp(INPUTS / f"{state}.lmp", v, nprocs=nprocs)
    f = read_final(out / "final.txt")
    f["outdir"] = out
    return f


def whole_and_resumed(tmp_path: Path, nprocs: int = 2, **var) -> tuple[dict, dict, dict]:
    """The fresh deck run 4000 steps at once, and run to 2000 then resumed from restart.a to 4000:
    (whole, part, resumed) as :func:`run_state` returns them (``var``: more deck variables)."""
    whole = run_state(tmp_path, "fresh", nprocs, maxsteps=4000, restartevery=2000, **var)
    part = run_state(tmp_path / "p", "fresh", nprocs, maxsteps=2000, restartevery=2000, **var)
    resumed = run_state(tmp_path / "p", "fresh", nprocs, maxsteps=4000, restartevery=2000, restart="a", **var)
    return whole, part, resumed
