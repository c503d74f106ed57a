"""Locate the cellsph LAMMPS plugin and open LAMMPS instances that can use it.

``plugin_dir`` is the ``lammps.plugins`` entry point: LAMMPS' Python launcher
(``.venv/bin/lmp``) and ``import lammps`` put the directory it returns on
``LAMMPS_PLUGIN_PATH``, and LAMMPS autoloads every ``*plugin.so`` found there.
The directory is the CMake output directory itself, so the fresh build is the
only copy LAMMPS can find.

Which build: ``$CELLSPH_PLUGIN_DIR`` if set; else the environment's own
``<venv>/share/cellsph/plugin/`` if it has one (``.venv-openmpi/``, the Open MPI
build of ``scripts/setup_openmpi.sh``, docs/openmpi.md); else the package's
``_plugin/`` (``scripts/setup.sh``, the wheel and MPICH).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Sequence

from .mpistack import check_launcher

PLUGIN_NAME = "cellsphplugin.so"
#: environment variable naming the plugin directory explicitly
PLUGIN_DIR_VAR = "CELLSPH_PLUGIN_DIR"


def plugin_dir() -> str:
    """Directory holding ``cellsphplugin.so`` (entry point of group ``lammps.plugins``).

    Called by the wheel's ``lmp`` launcher before LAMMPS starts: exits with a clear
    message if the other MPI stack's ``mpirun`` started it (cellsph.mpistack).
    """
    check_launcher()
    if os.environ.get(PLUGIN_DIR_VAR):
        return os.environ[PLUGIN_DIR_VAR]
    own = Path(sys.prefix) / "share" / "cellsph" / "plugin"
    if own.is_dir():
        return str(own)
    return str(Path(__file__).resolve().parent / "_plugin")


def plugin_path() -> Path:
    """Full path of the plugin shared object."""
    return Path(plugin_dir()) / PLUGIN_NAME


def open_lammps(args: Sequence[str] = ("-log", "none", "-screen", "none"), comm=None):
    """Return a ``lammps.lammps`` instance with the cellsph styles available.

    ``mpi4py.MPI`` is imported first, so that ``comm`` may be an mpi4py communicator and
    MPI is initialised the way mpi4py expects (the venv's ``libmpi.so.12`` itself is
    preloaded on any ``import lammps`` by :mod:`cellsph._mpipreload`).
    The plugin directory is put first on ``LAMMPS_PLUGIN_PATH`` here too: a LAMMPS
    Python module built from source does not read the entry point.
    """
    check_launcher()
    from mpi4py import MPI  # noqa: F401  (must precede lammps)
    import lammps

    mine, package = plugin_dir(), str(Path(__file__).resolve().parent / "_plugin")
    # this build first; never the package's (MPICH) copy beside another build
    rest = [p for p in os.environ.get("LAMMPS_PLUGIN_PATH", "").split(os.pathsep)
            if p and p != mine and (p != package or mine == package)]
    os.environ["LAMMPS_PLUGIN_PATH"] = os.pathsep.join([mine] + rest)

    return lammps.lammps(cmdargs=list(args), comm=comm)


def plugin_styles(lmp) -> list[tuple[str, str]]:
    """(style, name) pairs of the loaded plugin styles of a LAMMPS instance."""
    return [tuple(p) for p in lmp.available_plugins()]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cellsph.plugin [--check]``: print the plugin path and its styles."""
    ap = argparse.ArgumentParser(prog="python -m cellsph.plugin", description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="fail unless LAMMPS loads the plugin")
    ns = ap.parse_args(argv)
    path = plugin_path()
    if not path.is_file():
        print(f"cellsph: plugin not built: {path} is missing (run scripts/setup.sh, or "
              f"scripts/setup_openmpi.sh for .venv-openmpi)", file=sys.stderr)
        return 1
    lmp = open_lammps()
    styles = plugin_styles(lmp)
    lmp.close()
    if ns.check and not styles:
        print(f"cellsph: LAMMPS did not load {path}", file=sys.stderr)
        return 1
    print(f"cellsph plugin {path}: " + ", ".join(f"{s} {n}" for s, n in styles))
    return 0


if __name__ == "__main__":
    sys.exit(main())
