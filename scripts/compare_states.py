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
import csv
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))
from cellsph.studies.common import write_page  # noqa: E402

REL1 = ("X/X0", "A/A0", "D/D0", "P/P0", "R/R0")          #: stage 1, relative tolerance TOL1
REL2 = ("A/A0", "D/D0", "P/P0")                           #: stage 2, relative tolerance TOL2
ABS2 = ("R/R0", "EL/EL0", "C/C0")                         #: stage 2, absolute tolerance TOLABS2
TOL1, TOL2, TOLABS2, TOLCERR = 1e-3, 1e-2, 0.02, 0.05


def shown(path: Path) -> str:
    """A directory as the page names it: relative to the working directory when inside it."""
    full, here = path.resolve(), Path.cwd().resolve()
    return str(full.relative_to(here)) if full.is_relative_to(here) else path.name


def rows(path: Path) -> dict[str, dict[str, str]]:
    with open(path / "states.csv") as fh:
        return {r["state"]: r for r in csv.DictReader(fh)}


def compare(a: dict[str, str], b: dict[str, str]) -> list[tuple[str, float, float, bool]]:
    """(quantity, a, b, within tolerance) for one state."""
    out = []
    stage = int(a["stage"])
    for k in (REL1 if stage == 1 else REL2):
        x, y = float(a[k]), float(b[k])
        out.append((k, x, y, abs(y / x - 1.0) <= (TOL1 if stage == 1 else TOL2)))
    if stage == 2:
        for k in ABS2:
            x, y = float(a[k]), float(b[k])
            out.append((k, x, y, abs(y - x) <= TOLABS2))
    ca, cb = a.get("consistency_error_mean_pct", ""), b.get("consistency_error_mean_pct", "")
    if ca and cb:
        out.append(("cerr (%)", float(ca), float(cb), abs(float(cb) - float(ca)) <= TOLCERR))
    return out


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
    lines = [f"# {ns.title}", "",
             f"{na}: `{shown(ns.a)}`; {nb}: `{shown(ns.b)}` (written by `scripts/compare_states.py`). Tolerances: stage 1 "
             f"X/X0, A/A0, D/D0, P/P0, R/R0 within {100 * TOL1:g} %, the consistency error (steady-window mean) "
             f"within {TOLCERR} points; stage 2 A/A0, D/D0, P/P0 within {100 * TOL2:g} %, R/R0, EL/EL0, C/C0 within "
             f"{TOLABS2}. 'no' marks a difference beyond them.", "",
             f"| state | quantity | {na} | {nb} | difference | within |", "|---|---|---|---|---|---|"]
    summary = []
    for s, a in ra.items():
        if s not in rb:
            continue
        b = rb[s]
        for k, x, y, ok in compare(a, b):
            d = f"{y - x:+.3f}" if k in ABS2 or k.startswith("cerr") else f"{100 * (y / x - 1):+.3f} %"
            lines.append(f"| {s} | {k} | {x:.5g} | {y:.5g} | {d} | {'yes' if ok else 'no'} |")
        summary.append(f"| {s} | {a['steps']} | {b['steps']} | {float(a['wall_time_s']):.1f} | "
                       f"{float(b['wall_time_s']):.1f} | {a['steady']} | {b['steady']} |")
    ta = sum(float(r["wall_time_s"]) for r in ra.values())
    tb = sum(float(rb[s]["wall_time_s"]) for s in ra if s in rb)
    lines += ["", f"| state | steps {na} | steps {nb} | wall (s) {na} | wall (s) {nb} | steady {na} | steady {nb} |",
              "|---|---|---|---|---|---|---|"] + summary + \
             ["", f"Wall time of the runs, all states: {na} {ta:.0f} s, {nb} {tb:.0f} s."]
    write_page("\n".join(lines) + "\n", ns.output, "compare_states")
    return 0


if __name__ == "__main__":
    sys.exit(main())
