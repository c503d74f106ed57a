"""Locate the cellsph LAMMPS plugin and open LAMMPS instances that can use it.

``plugin_dir`` is the ``lammps.plugins`` entry point: LAMMPS' Python launcher
(``.venv/bin/lmp``) and ``import lammps`` put the directory it returns on
``LAMMPS_PLUGIN_PATH``, and LAMMPS autoloads every ``*plugin.so`` found there.
The directory is the CMake output directory itself, so the fresh build is the
only copy LAMMPS can find.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

PLUGIN_NAME = "cellsphplugin.so"


def plugin_dir() -> str:
    """Directory holding ``cellsphplugin.so`` (entry point of group ``lammps.plugins``)."""
    return str(Path(__file__).resolve().parent / "_plugin")


def plugin_path() -> Path:
    """Full path of the plugin shared object."""
    return Path(plugin_dir()) / PLUGIN_NAME


def open_lammps(args: Sequence[str] = ("-log", "none", "-screen", "none"), comm=None):
    """Return a ``lammps.lammps`` instance with the cellsph styles available.

    ``mpi4py.MPI`` is imported first: it loads the venv's ``libmpi.so.12`` that
    ``liblammps.so`` needs (otherwise: "libmpi.so.12: cannot open shared object file").
    """
    from mpi4py import MPI  # noqa: F401  (must precede lammps)
    import lammps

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
        print(f"cellsph: plugin not built: {path} is missing (run scripts/setup.sh)", file=sys.stderr)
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
