#!/usr/bin/env python3
"""Two state tables side by side: the same states run two ways (e.g. independent and --chain).

Reads the ``states.csv`` of two ``cellsph-run-states`` output directories and writes a markdown table
per state with both runs' ratios, the consistency error, steps, wall time and steady flag, and the
differences checked against tolerances (by default issue-style ones: stage 1 A/A0, D/D0, P/P0, R/R0,
X/X0 within 0.1 %, the consistency error within 0.05 points; stage 2 A/A0, D/D0, P/P0 within 1 %,
R/R0, EL/EL0, C/C0 within 0.02).

Usage: .venv/bin/python scripts/compare_states.py A_DIR B_DIR [--names independent,chained]
[-o docs/results/chain.md] [--title TEXT]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))
from cellsph.studies.common import write_page  # noqa: E402
from cellsph.studies.sameanswer import rows, side_by_side, tolerances_text  # noqa: E402


def shown(path: Path) -> str:
    """A directory as the page names it: relative to the working directory when inside it."""
    full, here = path.resolve(), Path.cwd().resolve()
    return str(full.relative_to(here)) if full.is_relative_to(here) else path.name


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--names", default="A,B", help="the two runs' names (default %(default)s)")
    ap.add_argument("--title", default="Two runs of the dryness states side by side")
    ap.add_argument("-o", "--output", type=Path)
    ns = ap.parse_args(argv)
    na, nb = ns.names.split(",")
    ra, rb = rows(ns.a), rows(ns.b)
    table, _, _ = side_by_side(ra, rb, na, nb)
    lines = [f"# {ns.title}", "",
             f"{na}: `{shown(ns.a)}`; {nb}: `{shown(ns.b)}` (written by `scripts/compare_states.py`). Tolerances: "
             f"{tolerances_text()}. 'no' marks a difference beyond them.", ""] + table
    write_page("\n".join(lines) + "\n", ns.output, "compare_states")
    return 0


if __name__ == "__main__":
    sys.exit(main())
