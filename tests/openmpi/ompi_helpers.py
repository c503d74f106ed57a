"""Helpers of the Open MPI suite (tests/openmpi/, run by scripts/test_openmpi.sh).

Its tests run only in ``.venv-openmpi/`` (scripts/setup_openmpi.sh): there the suite's
``run_lmp`` (tests/helpers.py) starts this environment's ``lmp`` (the site LAMMPS built
with Open MPI) through its ``mpiexec`` (Open MPI).  In the default suite (``.venv/``,
wheel and MPICH) every test here is skipped.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from cellsph.mpistack import VENVS, venv_stack

REPO = Path(__file__).resolve().parents[2]
MPICH_BIN = VENVS["mpich"][0] / "bin"
OMPI_BIN = VENVS["openmpi"][0] / "bin"
#: the LAMMPS version of the site build (scripts/setup_openmpi.sh)
SITE_VERSION = 20260704

only_openmpi = pytest.mark.skipif(venv_stack() != "openmpi",
                                  reason="Open MPI suite: run by .venv-openmpi's python (scripts/test_openmpi.sh)")


def clean_env() -> dict[str, str]:
    """The environment without any MPI launcher's variables (for a child of another stack)."""
    return {k: v for k, v in os.environ.items()
            if not k.startswith(("OMPI_COMM_", "PMIX_", "PMI_", "HYDI_", "MPI_LOCAL"))}
