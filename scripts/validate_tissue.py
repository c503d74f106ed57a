#!/usr/bin/env python3
"""Validation: a one-cell tissue reaches the single cell's steady states.

Runs the fresh state and X/X0 = 0.4 (``--states``) twice from the same cell (n_w = ``--nw``): as the
single cell (``inputs/data/cell_nw<N>.data``, ``-var cells no``) and as a one-cell tissue (the same
cell from ``cellsph-build-tissue --rings 0``, ``-var cells yes``: every style ``permolecule yes``,
the wall bonds in ``bond_style hybrid``), both from the cold start, each to its steady state or its
guard.  Writes the two final states side by side (area, perimeter, roundness, fluid mass, mean
pressure, Z, h, steps) and their relative differences.

Usage: .venv/bin/python scripts/validate_tissue.py [--nw 40] [--states fresh,moisture_040] [-o FILE]
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.model.builder import CellSpec  # noqa: E402
from cellsph.model.tissue import TissueSpec, build_tissue, write_data  # noqa: E402
from cellsph.runs.states import read_final  # noqa: E402
from cellsph.studies.common import write_page  # noqa: E402


def run(state: str, data: Path, cells: str, nw: int, out: Path) -> dict:
    cmd = [str(BIN / "lmp"), "-in", f"inputs/{state}.lmp", "-var", "cells", cells, "-var", "nw", str(nw),
           "-var", "datafile", str(data), "-var", "start", "cold", "-var", "outdir", str(out),
           "-log", "none", "-screen", "none", "-nocite"]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stdout[-2000:]}\n{p.stderr[-1000:]}")
    return read_final(out / "final.txt")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", type=int, default=40)
    ap.add_argument("--states", default="fresh,moisture_040")
    ap.add_argument("-o", "--output", type=Path, help="markdown file to write")
    ns = ap.parse_args(argv)
    lines = ["# A one-cell tissue against the single cell", "",
             f"Written {datetime.date.today().isoformat()} by `scripts/validate_tissue.py --nw {ns.nw} --states "
             f"{ns.states}`: each state from the cold start to its steady state (or guard), the single cell "
             "(`-var cells no`) and the same cell as a one-cell tissue (`-var cells yes`).", "",
             "| state | form | steps | steady | A (m^2) | P (m) | R | fluid mass (kg) | Pmean (Pa) | Z (m) | h (m) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    diffs = []
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        one = write_data(build_tissue(TissueSpec(cell=CellSpec(n_w=ns.nw, jitter=0.01), rings=0)), tmp / "one.data")
        cell = REPO / "inputs" / "data" / f"cell_nw{ns.nw}.data"
        for state in ns.states.split(","):
            a = run(state, cell, "no", ns.nw, tmp / f"{state}_cell")
            b = run(state, one, "yes", ns.nw, tmp / f"{state}_tissue")
            with open(tmp / f"{state}_tissue" / "final_cells.txt") as fh:
                row = [float(v) for v in fh.read().splitlines()[1].split()]
            bt = {"A": row[1], "P": row[2], "R": row[4], "mass": row[14], "Pmean": b["Pmean"], "Z": row[16],
                  "h": row[17], "step": b["step"], "steady": b["steady"]}
            for form, v in (("cell", a), ("one-cell tissue", bt)):
                lines.append(f"| {state} | {form} | {int(v['step'])} | {int(v['steady'])} | {v['A']:.10g} | {v['P']:.10g} | "
                             f"{v['R']:.10g} | {v['mass']:.10g} | {v['Pmean']:.8g} | {v['Z']:.10g} | {v['h']:.10g} |")
            rel = {k: abs(bt[k] - a[k]) / abs(a[k]) for k in ("A", "P", "R", "mass", "Z", "h")}
            diffs.append((state, rel, int(a["step"]), int(bt["step"])))
            print(f"validate_tissue: {state} done", flush=True)
    lines += ["", "Largest relative difference of the final states (A, P, R, fluid mass, Z, h):", ""]
    for state, rel, sa, sb in diffs:
        k = max(rel, key=rel.get)
        lines.append(f"* {state}: {rel[k]:.2e} ({k}); steps {sa} (cell) and {sb} (tissue)")
    write_page("\n".join(lines) + "\n", ns.output, "validate_tissue")
    return 0


if __name__ == "__main__":
    sys.exit(main())
