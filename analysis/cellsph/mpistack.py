"""Which MPI stack this environment uses, and a clear error when two stacks are mixed.

Two environments exist side by side: ``.venv/`` (``scripts/setup.sh``: the PyPI LAMMPS
wheel with MPICH) and ``.venv-openmpi/`` (``scripts/setup_openmpi.sh``: LAMMPS built
from source with Debian's Open MPI, docs/openmpi.md).  A program of one stack started by
the other stack's ``mpirun`` aborts in ``MPI_Init`` ("Invalid communicator") with no hint
of the cause; :func:`check_launcher` turns that into an error naming both stacks.
It reads the environment only (no MPI call), so it runs before ``mpi4py`` or LAMMPS load.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Mapping

from . import REPO_ROOT

STACKS = ("mpich", "openmpi")
#: the environment of each stack in the repository, and the script that makes it
VENVS = {"mpich": (REPO_ROOT / ".venv", "scripts/setup.sh"),
         "openmpi": (REPO_ROOT / ".venv-openmpi", "scripts/setup_openmpi.sh")}
NAMES = {"mpich": "the PyPI LAMMPS wheel with MPICH (.venv/)",
         "openmpi": "LAMMPS built from source with Open MPI (.venv-openmpi/)"}
LAUNCHERS = {"mpich": "MPICH's mpiexec (hydra)", "openmpi": "Open MPI's mpirun"}
#: set to skip the check (e.g. a launcher this module mistakes for the other stack)
SKIP_VAR = "CELLSPH_SKIP_MPI_CHECK"


def venv_stack(prefix: str | Path | None = None) -> str:
    """``"openmpi"`` if the environment was made by setup_openmpi.sh, else ``"mpich"``."""
    marker = Path(prefix or sys.prefix) / "share" / "cellsph" / "mpi"
    try:
        return marker.read_text().strip() or "mpich"
    except OSError:
        return "mpich"


def launcher_stack(env: Mapping[str, str] | None = None) -> str | None:
    """The stack whose ``mpirun`` started this process, if it was one of the two."""
    env = os.environ if env is None else env
    if "OMPI_COMM_WORLD_SIZE" in env:
        return "openmpi"
    if "HYDI_CONTROL_FD" in env:  # MPICH's hydra (mpiexec of the mpich wheel)
        return "mpich"
    return None


def bindir(stack: str) -> Path:
    """``bin/`` of the repository's environment of ``stack`` (the running one if it is that stack)."""
    if venv_stack() == stack:
        return Path(sys.executable).parent
    return VENVS[stack][0] / "bin"


def mismatch(env: Mapping[str, str] | None = None, stack: str | None = None) -> str | None:
    """The error message if this process was started by the other stack's ``mpirun``."""
    env = os.environ if env is None else env
    stack = stack or venv_stack()
    launcher = launcher_stack(env)
    if env.get(SKIP_VAR) or launcher is None or launcher == stack:
        return None
    own = VENVS[stack][0] / "bin" / "mpirun"
    return (f"cellsph: error: MPI stacks mixed: this program belongs to {NAMES[stack]}, but it was started "
            f"by {LAUNCHERS[launcher]}; the two cannot run together (MPI_Init aborts). Use this environment's "
            f"own launcher ({own} -np N ...), or the programs of {NAMES[launcher]} "
            f"({VENVS[launcher][0] / 'bin'}/...).")


def check_launcher() -> None:
    """Exit with :func:`mismatch`'s message if the stacks are mixed."""
    msg = mismatch()
    if msg:
        print(msg, file=sys.stderr, flush=True)
        raise SystemExit(2)


def run_problem(stack: str, nprocs: int, env: Mapping[str, str] | None = None) -> str | None:
    """Why ``lmp`` of ``stack`` cannot be started on ``nprocs`` ranks from here (None: it can)."""
    env = os.environ if env is None else env
    launcher = launcher_stack(env)
    if launcher is not None and launcher != stack and not env.get(SKIP_VAR):
        return f"--mpi {stack} asked for under {LAUNCHERS[launcher]}: the MPI stacks cannot be mixed"
    bindir_ = bindir(stack)
    if not (bindir_ / "lmp").is_file() or (nprocs > 1 and not (bindir_ / "mpiexec").exists()):
        return f"no lmp/mpiexec of {NAMES[stack]} in {bindir_}: run bash {VENVS[stack][1]}"
    if stack == "openmpi" and nprocs > 1 and hasattr(os, "geteuid") and os.geteuid() == 0 \
            and not (env.get("OMPI_ALLOW_RUN_AS_ROOT") and env.get("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM")):
        return ("Open MPI's mpirun refuses to run as root; if that is intended (a container, CI), set "
                "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
    return None
