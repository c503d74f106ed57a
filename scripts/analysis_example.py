#!/usr/bin/env python3
"""Example of the analysis pipeline on real LAMMPS dumps (cellsph-analyse table/snapshots/timeseries).

Builds the n_w = 100 cell at fluid fractions X/X0 = 1, 0.8, 0.6, 0.4, 0.2, runs
``scripts/analysis_demo.lmp`` on each (stock LAMMPS styles, NOT the cellsph model: the physics
styles have not landed), writes ``<out>/<variant>/<state>/`` with the data file, dump and log,
and a ``<out>/manifest.csv`` (X/X0 of the dried states left empty, so the table takes it from
the dumped fluid mass), then the table, six-panel figure, snapshots and one time series.

    .venv/bin/python scripts/analysis_example.py [--out results/analysis_example] [--np 2] [--static] [--docs]

``--static`` runs 0 steps (the builder's cells as they start); ``--docs`` copies the figures to
docs/analysis_states.png and docs/analysis_snapshots.png (80 dpi, each < 200 kB).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
STATES = [("fresh", 1.0), ("X0.8", 0.8), ("X0.6", 0.6), ("X0.4", 0.4), ("X0.2", 0.2)]
VARIANTS = [("Ka 1e-13", "1e-13"), ("Ka 1e-12", "1e-12")]


def run(cmd: list[str]) -> None:
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=REPO, check=True)


def mpi(n: int) -> list[str]:
    return [str(BIN / "mpiexec"), "-n", str(n)] if n > 1 else []


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/analysis_example")
    ap.add_argument("--np", type=int, default=2, dest="nprocs")
    ap.add_argument("--nsteps", type=int, default=20000)
    ap.add_argument("--static", action="store_true", help="0 steps: the cells as built")
    ap.add_argument("--docs", action="store_true", help="copy the figures to docs/")
    ns = ap.parse_args()
    out = (REPO / ns.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    variants = VARIANTS[:1] if ns.static else VARIANTS
    lines = ["label,x_over_x0,dump,data,variant,reference"]
    for vname, ka in variants:
        for label, f in STATES:
            d = out / vname.replace(" ", "_") / label
            d.mkdir(parents=True, exist_ok=True)
            run([str(BIN / "cellsph-build-cell"), "-o", str(d / "cell.data"), "--nw", "100", "--fraction", str(f)])
            run(mpi(ns.nprocs) + [str(BIN / "lmp"), "-in", "scripts/analysis_demo.lmp", "-nocite", "-screen", "none",
                                  "-log", str(d / "log.lammps"), "-var", "datafile", str(d / "cell.data"),
                                  "-var", "f", str(f), "-var", "Ka", ka,
                                  "-var", "nsteps", "0" if ns.static else str(ns.nsteps),
                                  "-var", "dumpfile", str(d / "dump.lammpstrj")])
            rel = d.relative_to(out)
            x = "1.0" if label == "fresh" else ""
            lines.append(f"{label},{x},{rel}/dump.lammpstrj,{rel}/cell.data,{vname},{1 if label == 'fresh' else ''}")
    (out / "manifest.csv").write_text("\n".join(lines) + "\n")
    cli = [str(sys.executable), "-m", "cellsph.cli"]
    run(mpi(ns.nprocs) + cli + ["table", "--manifest", str(out), "-o", str(out / "table.csv"),
                                "--figure", str(out / "states.png"), "--snapshots", str(out / "snapshots.png"),
                                "--window", "1" if ns.static else "3", "--dpi", "80", "--ncols", "5",
                                "--title", "analysis demo: stock LAMMPS styles, not the cellsph model"])
    d = out / variants[0][0].replace(" ", "_") / "X0.4"
    run(mpi(ns.nprocs) + cli + ["timeseries", "--log", str(d / "log.lammps"), "--columns", "c_geo[1],KinEng",
                                "--dump", str(d / "dump.lammpstrj"), "--data", str(d / "cell.data"),
                                "-o", str(out / "timeseries_X0.4.png"), "--csv", str(out / "frames_X0.4.csv"),
                                "--dt", "1e-7"])
    if ns.docs:
        shutil.copy(out / "states.png", REPO / "docs" / "analysis_states.png")
        shutil.copy(out / "snapshots.png", REPO / "docs" / "analysis_snapshots.png")
    print((out / "table.csv").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
