"""Runner of the dryness states (the README's main job), ``cellsph-run-states``.

Until the wall and fluid styles land, the only deck is ``inputs/smoke.lmp``: the
runner builds the cell, runs that deck on the requested MPI ranks and writes the
geometry of the initial cell to ``<out>/states.csv``, saying so.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import time
from pathlib import Path
from typing import Sequence

from . import REPO_ROOT
from .builder import CellSpec, build_cell, write_data

GEOMETRY = ["A_m2", "P_m", "D_m", "R", "EL", "C", "xc_m", "yc_m", "n_wall", "n_fluid",
            "fluid_mass_kg", "major_m", "minor_m"]


def lmp_command(nprocs: int) -> list[str]:
    """The venv's lmp launcher, through mpiexec when ``nprocs`` > 1."""
    bindir = Path(sys.executable).parent
    cmd = [str(bindir / "lmp")]
    if nprocs > 1:
        cmd = [str(bindir / "mpiexec"), "-n", str(nprocs)] + cmd
    return cmd


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="cellsph-run-states", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output directory (default %(default)s)")
    ap.add_argument("--nw", type=int, default=100, help="wall particles n_w (default %(default)s)")
    ap.add_argument("--np", type=int, default=2, dest="nprocs", help="MPI ranks (default %(default)s)")
    ns = ap.parse_args(argv)
    out = Path(ns.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    data = write_data(build_cell(CellSpec(n_w=ns.nw)), out / f"cell_nw{ns.nw}.data")
    print("cellsph-run-states: the wall and fluid styles have not landed yet; running the "
          "geometry smoke deck on the initial cell only")
    t0 = time.perf_counter()
    geo = out / "initial_geometry.txt"
    cmd = lmp_command(ns.nprocs) + ["-in", str(REPO_ROOT / "inputs" / "smoke.lmp"), "-log",
                                    str(out / "log.smoke"), "-var", "datafile", str(data),
                                    "-var", "nw", str(ns.nw), "-var", "out", str(geo)]
    proc = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        print(proc.stdout[-3000:], proc.stderr[-2000:], file=sys.stderr)
        return proc.returncode
    values = geo.read_text().split()
    with open(out / "states.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["state"] + GEOMETRY + ["wall_time_s"])
        w.writerow(["initial"] + values + [f"{time.perf_counter() - t0:.3f}"])
    print(f"cellsph-run-states: wrote {out / 'states.csv'} ({ns.nprocs} ranks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
