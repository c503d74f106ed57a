#!/usr/bin/env python3
"""Results: the nine dryness states of a tissue against the single cell (docs/results/tissue_states.md).

Reads the outputs of ``cellsph-run-states --tissue`` (``--tissue DIR``: tissue_states.csv; optional
``--shrink DIR`` with wall contraction, ``--shrink-value c``) and of ``cellsph-run-states`` for the
single cell at the same n_w (``--cell DIR``: states.csv), and writes one markdown page: per state
the cells' medians (quartiles) of A/A0, P/P0, R/R0, EL/EL0, C/C0 beside the single cell's, interior
against boundary cells, the tissue's area, the integrity checks and whether each state is steady;
then, for X/X0 = 0.2, whether the tissue and the wall contraction move each median towards what the
apple-tissue measurements show (``cellsph.studies.part4.MEASURED``, the report's part 4 does the same).

Usage: .venv/bin/python scripts/tissue_results.py --tissue T --cell C [--shrink S --shrink-value 0.2]
       [--figure PNG] -o docs/results/tissue_states.md
"""

from __future__ import annotations

import argparse
import datetime
import json
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))
from cellsph.studies import part4 as P  # noqa: E402


def start_of(out: Path) -> str:
    """How the runs in ``out`` started (their moisture_020's settings.json: -var start, else the decks'
    default, which a tissue overrides with cold)."""
    settings = out / "moisture_020" / "settings.json"
    text = json.loads(settings.read_text()).get("variables", "") if settings.is_file() else ""
    cells = "cells=yes" in text or (out / "tissue_states.csv").is_file()
    if "start=cold" in text or cells:
        return "from the cold start (every state from the cell as built)"
    return ("from the decks' start (`start stretched`: stage 1 from the Young-Laplace stretch, stage 2 "
            "from the flaccid cell)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tissue", type=Path, required=True, help="cellsph-run-states --tissue output directory")
    ap.add_argument("--cell", type=Path, required=True, help="cellsph-run-states output of the single cell")
    ap.add_argument("--shrink", type=Path, help="a --tissue output directory run with -var wallshrink")
    ap.add_argument("--shrink-value", type=float, help="its wallshrink c")
    ap.add_argument("--figure", type=Path, help="copy the tissue's picture (tissue.png) here")
    ap.add_argument("-o", "--output", type=Path, required=True)
    ns = ap.parse_args(argv)
    t, c = P.read_rows(ns.tissue / "tissue_states.csv"), P.read_rows(ns.cell / "states.csv")
    s = P.read_rows(ns.shrink / "tissue_states.csv") if ns.shrink else {}
    order = [k for k in c if k in t]
    ncells = sum(1 for _ in open(ns.tissue / "tissue_cells.csv")) - 1
    ncells //= max(len(t), 1)
    lines = ["# A tissue through the nine dryness states", "",
             f"Written {datetime.date.today().isoformat()} by `scripts/tissue_results.py` from `cellsph-run-states "
             f"--tissue` ({ncells} cells) and `cellsph-run-states` (the single cell) at the same n_w, Table 1 values; "
             f"the tissue {start_of(ns.tissue)}, the single cell {start_of(ns.cell)}. Each ratio of a cell is to the same cell in the fresh state; the tissue's "
             "columns are medians over its cells with the quartiles in brackets (docs/tissue.md).", "",
             "## The cells' medians beside the single cell", ""]
    lines += P.tissue_table(t, c, order)
    lines += ["", "## Interior and boundary cells (medians)", ""] + P.interior_table(t, order)
    lines += ["", "## Integrity and targets", "",
              "Mass deviation: the largest |X/X0 / target - 1| over the cells, target = the state's X/X0 in stage 2 "
              "(the ramp's), 1 in stage 1 (where it is how far the turgor moved the cells' water).", ""]
    lines += P.integrity_table(t, order)
    if s:
        lines += ["", f"## With wall contraction (wallshrink = {ns.shrink_value})", ""] + P.tissue_table(s, c, order)
    sweeps = (P.Sweep("cell40", "the single cell", None), P.Sweep("r1", "the tissue", 1),
              P.Sweep("r1_shrink", "with wall contraction", 1))
    lines += ["", "## X/X0 = 0.2 against the measurements", ""]
    lines += P.comparison(P.Part4({"cell40": c, "r1": t, "r1_shrink": s}, order, sweeps, {}, {}), f"{ncells} cells")
    if ns.figure:
        lines += ["", f"![the tissue at each state]({ns.figure.name})"]
    ns.output.write_text("\n".join(lines) + "\n")
    if ns.figure:
        shutil.copyfile(ns.tissue / "tissue.png", ns.figure)
    print(f"tissue_results: wrote {ns.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
