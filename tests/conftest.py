"""pytest fixtures of the cellsph test-suite (helper functions are in helpers.py)."""

from __future__ import annotations

from typing import Sequence

import pytest


@pytest.fixture
def lmp_factory():
    """Open in-process LAMMPS instances with the cellsph plugin; closes them afterwards."""
    from cellsph.plugin import open_lammps

    opened = []

    def make(args: Sequence[str] = ("-log", "none", "-screen", "none", "-nocite")):
        lmp = open_lammps(args)
        opened.append(lmp)
        return lmp

    yield make
    for lmp in opened:
        lmp.close()
