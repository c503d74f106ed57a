#!/usr/bin/env python3
"""The stage-2 decks' time step as a measured choice: the four stage-2 states at larger steps against 1e-9 s.

For each n_w, runs the stage-2 states (with the fresh state the runner normalises by) with
``cellsph-run-states --var dtstage2 DT`` for Table 1's 1e-9 s and for every ``--steps`` value, where
``auto`` is the decks' own rule (min(dtstage2max, dtcfl h0 sqrt(X/X0) / c): the flaccid start), each into
``<out>/nw<N>/dt<DT>``; then writes a markdown page with, for every step and state, the six shape ratios
against the 1e-9 s run's and whether they are within the stage-2 tolerances of
``scripts/compare_states.py`` (A/A0, D/D0, P/P0 within 1 %, R/R0, EL/EL0, C/C0 within 0.02).  The states
run to the same 1 ms guard (model time) at every step, so each pair compares the same model time.
Existing runs (a ``states.csv``) are reused; ``--no-run`` only writes the page.

``--steps N:LIST`` and ``--states N:LIST`` give resolution N its own steps and states (repeatable); a
resolution without a shipped cell gets one built under ``<out>/nw<N>`` (``cellsph-build-cell --jitter 0.01``).

Usage: .venv/bin/python scripts/stage2_dt.py [--nw 40,100] [--steps [N:]2e-9,3e-9,4e-9,auto ...]
[--states [N:]moisture_080,moisture_060,moisture_040,moisture_020 ...] [--out runs/stage2_dt] [--no-run]
[-o docs/results/stage2_dt.md]
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cellsph.studies.sameanswer import compare, rows as table  # noqa: E402
from segment_contact import datafile  # noqa: E402  (the shipped cell, else one built as they are)

REPO = Path(__file__).resolve().parents[1]
REFERENCE = "1e-9"


def run(out: Path, nw: int, step: str, states: str, data: Path) -> None:
    if (out / "states.csv").is_file():
        return
    cmd = [str(Path(sys.executable).parent / "cellsph-run-states"), "--out", str(out), "--nw", str(nw),
           "--states", f"fresh,{states}", "--no-figures", "--quiet"]
    if data != REPO / "inputs" / "data" / f"cell_nw{nw}.data":    # the runner's own default otherwise
        cmd += ["--var", "datafile", str(data)]
    if step != "auto":
        cmd += ["--var", "dtstage2", step]
    print(" ".join(cmd[1:]), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO)


def step_of(out: Path, state: str) -> str:
    """The step the state ran at (the last 'timestep' of its log)."""
    lines = [l for l in (out / state / "log.lammps").read_text().splitlines() if l.startswith("timestep")]
    return lines[-1].split()[1] if lines else "?"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", default="40,100", help="resolutions (default %(default)s)")
    ap.add_argument("--steps", action="append", default=None, help="steps (s) against 1e-9 s, comma-separated; "
                    "auto: the decks' rule; N:LIST for resolution N alone (repeatable; default 2e-9,3e-9,4e-9,auto)")
    ap.add_argument("--states", action="append", default=None, help="stage-2 states, comma-separated; N:LIST for "
                    "resolution N alone (repeatable; default moisture_080,moisture_060,moisture_040,moisture_020)")
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "stage2_dt")
    ap.add_argument("--no-run", action="store_true", help="only write the page from the runs in --out")
    ap.add_argument("-o", "--output", type=Path, default=REPO / "docs" / "results" / "stage2_dt.md")
    ns = ap.parse_args(argv)
    def per_nw(specs: list[str], default: str) -> dict[int, list[str]]:
        out = {int(n): default.split(",") for n in ns.nw.split(",")}
        for spec in specs:
            key, _, val = spec.rpartition(":")
            for nw in ([int(key)] if key else [int(n) for n in ns.nw.split(",")]):
                out[nw] = val.split(",")
        return out

    steps = per_nw(ns.steps or [], "2e-9,3e-9,4e-9,auto")
    states_of = per_nw(ns.states or [], "moisture_080,moisture_060,moisture_040,moisture_020")
    lines = ["# The stage-2 time step against Table 1's 1e-9 s", "",
             f"Measured {datetime.date.today()} by `scripts/stage2_dt.py` (the decks' defaults: the flaccid start, "
             "Eq. 17 beside the ramp; every state to its 1 ms guard, so each pair compares one model time; "
             "`auto` is the decks' rule min(dtstage2max, dtcfl h0 sqrt(X/X0) / c)). Differences against the "
             "1e-9 s run: A/A0, D/D0, P/P0 in %, R/R0, EL/EL0, C/C0 absolute; 'within' against the stage-2 "
             "tolerances (1 %, 0.02).", ""]
    for nw in (int(n) for n in ns.nw.split(",")):
        base = ns.out / f"nw{nw}"
        states = states_of[nw]
        if not ns.no_run:
            data = datafile(base, nw)
            for step in [REFERENCE] + steps[nw]:
                run(base / f"dt{step}", nw, step, ",".join(states), data)
        ref = table(base / f"dt{REFERENCE}")
        lines += [f"## n_w = {nw}", "", "| step | state | dt (s) | steps | A/A0 | D/D0 | P/P0 | R/R0 | EL/EL0 | C/C0 | "
                  "within |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for step in steps[nw]:
            cur = table(base / f"dt{step}")
            for s in states:
                diffs = compare(ref[s], cur[s])
                cells = " | ".join(f"{100 * (y / x - 1):+.2f} %" if k in ("A/A0", "D/D0", "P/P0") else f"{y - x:+.3f}"
                                   for k, x, y, _ in diffs if k != "cerr (%)")
                ok = all(w for _, _, _, w in diffs)
                lines.append(f"| {step} | {s} | {step_of(base / f'dt{step}', s)} | {cur[s]['steps']} | {cells} | "
                             f"{'yes' if ok else 'no'} |")
        lines.append("")
        lines.append("The 1e-9 s states: " + "; ".join(
            f"{s} A/A0 {float(ref[s]['A/A0']):.4f}, EL/EL0 {float(ref[s]['EL/EL0']):.3f}" for s in states) + ".")
        lines.append("")
    ns.output.write_text("\n".join(lines) + "\n")
    print(f"wrote {ns.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
