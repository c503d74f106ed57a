"""Make the plain ``from lammps import lammps; lammps()`` work in the project's venv.

The PyPI LAMMPS wheel's ``liblammps.so`` needs ``libmpi.so.12``, which the ``mpich`` wheel puts in
``<venv>/lib``, a directory the dynamic loader does not search: without help, ``import lammps``
fails with "libmpi.so.12: cannot open shared object file".  ``scripts/setup.sh`` writes a ``.pth``
file that imports this module when the venv's Python starts.  It only registers an import hook;
the first ``import lammps`` then loads the venv's ``libmpi.so.12`` with ``RTLD_GLOBAL``, and
LAMMPS finds it loaded.  Nothing is loaded in a Python that never imports lammps.
"""

from __future__ import annotations

import ctypes
import importlib.abc
import os
import sys

LIBMPI = "libmpi.so.12"


def preload() -> bool:
    """Load the venv's MPI library into the process (True if there is one to load)."""
    path = os.path.join(sys.prefix, "lib", LIBMPI)
    if not os.path.exists(path):
        return False
    ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
    return True


class _LammpsHook(importlib.abc.MetaPathFinder):
    """Preloads MPI on the first import of the ``lammps`` package, then steps aside."""

    def find_spec(self, fullname, path, target=None):
        if fullname == "lammps":
            sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _LammpsHook)]
            preload()
        return None          # the normal finders import the package


def install() -> None:
    """Register the hook once (idempotent)."""
    if "lammps" not in sys.modules and not any(isinstance(f, _LammpsHook) for f in sys.meta_path):
        sys.meta_path.insert(0, _LammpsHook())


install()
