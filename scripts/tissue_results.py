#!/usr/bin/env python3
"""Results: the nine dryness states of a tissue against the single cell (docs/results/tissue_states.md).

Reads the outputs of ``cellsph-run-states --tissue`` (``--tissue DIR``: tissue_states.csv; optional
``--shrink DIR`` with wall contraction, ``--shrink-value c``) and of ``cellsph-run-states`` for the
single cell at the same n_w (``--cell DIR``: states.csv), and writes one markdown page: per state
the cells' medians (quartiles) of A/A0, P/P0, R/R0, EL/EL0, C/C0 beside the single cell's, interior
against boundary cells, the tissue's area, the integrity checks and whether each state is steady;
then, for X/X0 = 0.2, which of the paper's differences between its single cell and the apple-tissue
measurements (its Section 5.2: the measured perimeter keeps falling in stage 2, the measured cells
stay rounder, A/A0 follows the measurements down to X/X0 = 0.4, EL rises, C stays) the tissue and
the wall contraction move.

Usage: .venv/bin/python scripts/tissue_results.py --tissue T --cell C [--shrink S --shrink-value 0.2]
       [--figure PNG] -o docs/results/tissue_states.md
"""

from __future__ import annotations

import argparse
import csv
import datetime
import shutil
import sys
from pathlib import Path

QUANT = ("A/A0", "P/P0", "R/R0", "EL/EL0", "C/C0")


def rows(path: Path) -> dict[str, dict[str, str]]:
    with open(path) as fh:
        return {r["state"]: r for r in csv.DictReader(fh)}


def f(x: str, spec: str = ".3f") -> str:
    try:
        return format(float(x), spec)
    except (TypeError, ValueError):
        return "-"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tissue", type=Path, required=True, help="cellsph-run-states --tissue output directory")
    ap.add_argument("--cell", type=Path, required=True, help="cellsph-run-states output of the single cell")
    ap.add_argument("--shrink", type=Path, help="a --tissue output directory run with -var wallshrink")
    ap.add_argument("--shrink-value", type=float, help="its wallshrink c")
    ap.add_argument("--figure", type=Path, help="copy the tissue's picture (tissue.png) here")
    ap.add_argument("-o", "--output", type=Path, required=True)
    ns = ap.parse_args(argv)
    t, c = rows(ns.tissue / "tissue_states.csv"), rows(ns.cell / "states.csv")
    s = rows(ns.shrink / "tissue_states.csv") if ns.shrink else {}
    order = [k for k in c if k in t]
    ncells = sum(1 for _ in open(ns.tissue / "tissue_cells.csv")) - 1
    ncells //= max(len(t), 1)
    lines = ["# A tissue through the nine dryness states", "",
             f"Written {datetime.date.today().isoformat()} by `scripts/tissue_results.py` from `cellsph-run-states "
             f"--tissue` ({ncells} cells) and `cellsph-run-states` (the single cell) at the same n_w, Table 1 values, "
             "both from the cold start. Each ratio of a cell is to the same cell in the fresh state; the tissue's "
             "columns are medians over its cells with the quartiles in brackets (docs/tissue.md).", "",
             "## The cells' medians beside the single cell", "",
             "| state | X/X0 | " + " | ".join(f"{q} tissue | {q} cell" for q in QUANT) + " | tissue A/A0 | steady (tissue / cell) |",
             "|---|---|" + "---|---|" * len(QUANT) + "---|---|"]
    for k in order:
        r, rc = t[k], c[k]
        cols = " | ".join(f"{f(r[q + '_median'])} ({f(r[q + '_q1'])}-{f(r[q + '_q3'])}) | {f(rc[q])}" for q in QUANT)
        lines.append(f"| {k} | {f(r['X/X0'])} | {cols} | {f(r['tissue_A/A0'])} | {r['steady']} / {rc['steady']} |")
    lines += ["", "## Interior and boundary cells (medians)", "",
              "| state | " + " | ".join(f"{q} interior | {q} boundary" for q in QUANT) + " |",
              "|---|" + "---|---|" * len(QUANT)]
    for k in order:
        r = t[k]
        lines.append(f"| {k} | " + " | ".join(f"{f(r[q + '_interior'])} | {f(r[q + '_boundary'])}" for q in QUANT) + " |")
    lines += ["", "## Integrity and targets", "",
              "Mass deviation: the largest |X/X0 / target - 1| over the cells, target = the state's X/X0 in stage 2 "
              "(the ramp's), 1 in stage 1 (where it is how far the turgor moved the cells' water).", "",
              "| state | fluid outside its cell | fluid in another | wall in another | largest mass deviation | mean P (kPa) | steps |",
              "|---|---|---|---|---|---|---|"]
    for k in order:
        r = t[k]
        lines.append(f"| {k} | {r['fluid_outside']} | {r['fluid_in_other']} | {r['wall_in_other']} | "
                     f"{f(r['mass_deviation'], '.2e')} | {f(float(r['Pmean_Pa']) / 1e3, '.2f')} | {r['steps']} |")
    if s:
        lines += ["", f"## With wall contraction (wallshrink = {ns.shrink_value})", "",
                  "| state | X/X0 | " + " | ".join(f"{q} with | {q} without" for q in QUANT) + " | steady |",
                  "|---|---|" + "---|---|" * len(QUANT) + "---|"]
        for k in order:
            if k not in s:
                continue
            r, r0 = s[k], t[k]
            lines.append(f"| {k} | {f(r['X/X0'])} | " + " | ".join(f"{f(r[q + '_median'])} | {f(r0[q + '_median'])}" for q in QUANT)
                         + f" | {r['steady']} |")
    if "moisture_020" in t and "moisture_020" in c:
        r, rc = t["moisture_020"], c["moisture_020"]
        rs = s.get("moisture_020")
        lines += ["", "## X/X0 = 0.2 against the paper's reading of the measurements", "",
                  "The paper (Section 5.2, Fig. 7) compares its single cell with apple-tissue measurements: the "
                  "measured perimeter keeps falling through stage 2 where the single cell's stays near 0.96; the "
                  "measured cells stay rounder; A/A0 follows the measurements down to X/X0 = 0.4 and then falls "
                  "more steeply; EL rises and C stays nearly constant in both. The measured values themselves are "
                  "in the paper's figures only, so this compares directions:", ""]

        def move(q: str, want: str, a: float, b: float) -> str:
            if abs(a - b) < 0.005:          # within the medians' third digit: no move
                return "no move towards"
            better = (a < b) if want == "lower" else (a > b)
            return "towards" if better else "away from"
        for q, want, what in (("P/P0", "lower", "a falling perimeter"), ("R/R0", "higher", "rounder cells"),
                              ("A/A0", "higher", "less steep area loss below X/X0 = 0.4")):
            a, b = float(r[q + "_median"]), float(rc[q])
            line = f"* {q}: tissue median {a:.3f} against the single cell's {b:.3f}: {move(q, want, a, b)} {what}"
            if rs:
                a2 = float(rs[q + "_median"])
                line += f"; with wall contraction {a2:.3f}, {move(q, want, a2, a)} it against the tissue without"
            lines.append(line + ".")
    if ns.figure:
        lines += ["", f"![the tissue at each state]({ns.figure.name})"]
    text = "\n".join(lines) + "\n"
    ns.output.write_text(text)
    if ns.figure:
        shutil.copyfile(ns.tissue / "tissue.png", ns.figure)
    print(f"tissue_results: wrote {ns.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
