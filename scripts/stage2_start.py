#!/usr/bin/env python3
"""Stage 2 from the flaccid cell against stage 2 from the built cell, and the flaccid start's step.

Reads three sets of finished stage-2 states (each a ``cellsph-run-states`` output directory with
``states.csv``, or any directory with ``fresh/final.txt`` and ``moisture_*/{final.txt,dump.lammpstrj,
log.lammps}``) and writes one markdown page:

* ``--built DIR``: from the cell as built, ``-var start cold`` (the stage-2 decks' start until 2026-12-15:
  no transfer, 1e-9 s);
* ``--flaccid DIR``: the decks' defaults (the flaccid start, Eq. 17 beside the ramp, the step
  min(dtstage2max, dtcfl h0 sqrt(X/X0) / c));
* ``--reference DIR``: the same at Table 1's 1e-9 s (``-var dtstage2 1e-9``): is the larger step's state the
  same state?

For each state: the six shape ratios (normalised by each set's own fresh state), the mean and lowest
particle pressure at the end, the curvature sign changes and the detached share of the wall (no fluid
within 2 h0) of the last frame, the steps, the step, and whether the criterion ended the run; and the
start-up: the largest r.m.s. speed and |mean pressure| over the first 0.1 ms (the thermo rows).

Make the directories with (n_w = 100, 2 cores)::

    bash scripts/run_states.sh                                            # results/: the defaults
    .venv/bin/cellsph-run-states --out runs/stage2_built --var start cold --states fresh,moisture_080,...
    .venv/bin/cellsph-run-states --out runs/stage2_dt1e-9 --var dtstage2 1e-9 --states fresh,moisture_080,...

Usage: .venv/bin/python scripts/stage2_start.py --built DIR --flaccid DIR --reference DIR
[--nw N] [-o docs/results/stage2_start.md [--append]]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))

from cellsph.measure.io import Dump, thermo_series  # noqa: E402
from cellsph.measure.table import wall_history  # noqa: E402
from cellsph.model.params import param  # noqa: E402
from cellsph.runs.states import read_final  # noqa: E402

STATES = ("moisture_080", "moisture_060", "moisture_040", "moisture_020")
SHAPE = (("A", "A/A0"), ("D", "D/D0"), ("P", "P/P0"), ("R", "R/R0"), ("EL", "EL/EL0"), ("C", "C/C0"))
STARTUP = 1e-4     #: the start-up window (s)


def timestep(log: Path) -> float:
    """The last ``timestep`` the deck set (its echoed line in log.lammps)."""
    lines = [l for l in log.read_text().splitlines() if l.startswith("timestep") and "$" not in l]
    return float(lines[-1].split()[1])


def state_row(root: Path, state: str, fresh: dict, nw: int) -> dict:
    """One state of one set: ratios, pressures, bends, detachment, steps, step and the start-up."""
    d = root / state
    f = read_final(d / "final.txt")
    row = {lab: f[k] / fresh[k] for k, lab in SHAPE}
    frame = Dump(str(d / "final.lammpstrj")).frame(0)
    fluid = frame.types == 1
    row["Pmean"], row["Pmin"] = f["Pmean"], float(frame.pressure[fluid].min())
    x0 = float(param("D0")) * math.sin(math.pi / nw)
    hist = wall_history(d / "dump.lammpstrj", REPO / "inputs" / "data" / f"cell_nw{nw}.data",
                        2.0 * float(param("h0ratio")) * x0, float(param("kb")))
    row["bends"], row["detached"] = hist[-1]["bends"], hist[-1]["detached"]
    row["steps"], row["steady"], row["dt"] = int(f["step"]), int(f["steady"]), timestep(d / "log.lammps")
    th = thermo_series(d / "log.lammps")
    t, v, p = th.column("Time"), th.column("v_vrms"), th.column("v_Pm")
    early = [k for k in range(len(t)) if t[k] <= STARTUP]
    row["vmax"] = max(v[k] for k in early)
    row["pmax"] = max(abs(p[k]) for k in early)
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--built", type=Path, required=True, help="the states from the built cell (start cold)")
    ap.add_argument("--flaccid", type=Path, required=True, help="the decks' defaults (the flaccid start)")
    ap.add_argument("--reference", type=Path, required=True, help="the flaccid start at dtstage2 = 1e-9 s")
    ap.add_argument("--nw", type=int, default=100)
    ap.add_argument("-o", "--output", type=Path)
    ap.add_argument("--append", action="store_true", help="add the tables to the end of --output as a section "
                    "of their own (another n_w)")
    ns = ap.parse_args(argv)
    sets = (("built (start cold)", ns.built), ("flaccid (defaults)", ns.flaccid), ("flaccid at 1e-9 s", ns.reference))
    rows = {}
    for name, root in sets:
        fresh = read_final(root / "fresh" / "final.txt")
        for s in STATES:
            if (root / s / "final.txt").is_file():
                rows[(name, s)] = state_row(root, s, fresh, ns.nw)
    L = (["", f"## n_w = {ns.nw}", ""] if ns.append else
         ["# Stage 2 from the flaccid cell and from the built cell", "", f"## n_w = {ns.nw}", ""]) + [
         f"Written by `scripts/stage2_start.py` (n_w = {ns.nw}; the directories: "
         + ", ".join(f"{n}: `{p}`" for n, p in sets) + "). Ratios normalised by each set's own fresh state; "
         "pressures at the end (Pa); bends = curvature sign changes and detached = wall particles with no fluid "
         f"within 2 h0, both in the last frame; start-up = the largest r.m.s. speed and |mean pressure| of the "
         f"thermo rows in the first {STARTUP * 1e3:g} ms.", "",
         "| state | start | A/A0 | D/D0 | P/P0 | R/R0 | EL/EL0 | C/C0 | mean / lowest P (Pa) | bends | detached | "
         "steps | dt (s) | steady | start-up vrms (m/s) / abs(P) (Pa) |",
         "|" + "---|" * 15]
    for s in STATES:
        for name, _ in sets:
            r = rows.get((name, s))
            if r is None:
                continue
            L.append(f"| {s} | {name} | " + " | ".join(f"{r[lab]:.4f}" for _, lab in SHAPE)
                     + f" | {r['Pmean']:.0f} / {r['Pmin']:.0f} | {r['bends']} | {100 * r['detached']:.0f} % | "
                     f"{r['steps']} | {r['dt']:.4g} | {'yes' if r['steady'] else 'no'} | "
                     f"{r['vmax']:.3g} / {r['pmax']:.3g} |")
    L += ["", "Differences, flaccid at its step against flaccid at 1e-9 s (tolerances of a stage-2 answer: A/A0, "
          "D/D0, P/P0 within 1 %, R/R0, EL/EL0, C/C0 within 0.02):", "",
          "| state | A/A0 | D/D0 | P/P0 | R/R0 | EL/EL0 | C/C0 | within |", "|" + "---|" * 8]
    for s in STATES:
        a, b = rows.get(("flaccid (defaults)", s)), rows.get(("flaccid at 1e-9 s", s))
        if a is None or b is None:
            continue
        rel = [100 * (a[lab] / b[lab] - 1) for _, lab in SHAPE[:3]]
        ab = [a[lab] - b[lab] for _, lab in SHAPE[3:]]
        ok = all(abs(x) <= 1.0 for x in rel) and all(abs(x) <= 0.02 for x in ab)
        L.append(f"| {s} | " + " | ".join(f"{x:+.2f} %" for x in rel) + " | "
                 + " | ".join(f"{x:+.3f}" for x in ab) + f" | {'yes' if ok else 'no'} |")
    text = "\n".join(L) + "\n"
    print(text)
    if ns.output:
        if ns.append:
            text = ns.output.read_text() + text
        ns.output.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
