#!/usr/bin/env python3
"""Replay the decks' steady-state criterion (cellsph.runs.steady) over finished runs.

    .venv/bin/python scripts/steady_criterion.py RUNDIR... [-o docs/results/steady_criterion.md] [--date D]

A RUNDIR is a state's output directory (log.lammps, steady.txt, final.txt), or a directory of
them, searched to any depth (every directory holding a log.lammps is replayed; symbolic links to
runs elsewhere are not followed, so a shared run counts once).  For each run: the step where its own
criterion stopped it, the step where the present criterion would have, and how far the fluid mass
and the area at that step are from the run's last values.  Runs of decks older than the present
criterion carry no samples in steady.txt: their thermo rows (every thermoevery steps) are replayed
with the same baseline in steps.  Also the slow relaxation time of each stage-1 run's mass tail.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from cellsph import REPO_ROOT as REPO
from cellsph.runs.steady import Criterion, Replay, replay, series_from_log, table


def _shown(path: Path) -> str:
    """A run directory as the page names it: relative to the repository when inside it."""
    full = path.resolve()
    return str(full.relative_to(REPO)) + "/" if full.is_relative_to(REPO) else path.name + "/"


def runs_under(paths: list[Path]) -> list[Path]:
    out: list[Path] = []
    for p in paths:
        if (p / "log.lammps").is_file():
            out.append(p)
        else:
            out += sorted(q.parent for q in p.rglob("log.lammps"))
    return out


def tail_tau(outdir: Path, start: float = 1e5) -> float | None:
    """Relaxation time (steps) of the mass after ``start``: three equal blocks of the tail with means
    m1, m2, m3 give (m2 - m1)/(m3 - m2) = exp(L/tau) for an exponential (None: not one)."""
    s = series_from_log(outdir / "log.lammps")
    keep = s.steps >= start
    t, m = s.steps[keep], s.mass[keep]
    if len(t) < 9:
        return None
    k = len(t) // 3
    m1, m2, m3 = m[:k].mean(), m[k:2 * k].mean(), m[2 * k:3 * k].mean()
    if (m2 - m1) * (m3 - m2) <= 0 or abs(m2 - m1) <= abs(m3 - m2):
        return None
    return float((t[k] - t[0]) / math.log((m2 - m1) / (m3 - m2)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("-o", "--out", type=Path, help="markdown file to write (default: print)")
    ap.add_argument("--date", default="", help="measurement date for the page")
    ap.add_argument("--strip", default="", help="prefix removed from the run names")
    a = ap.parse_args(argv)
    crit = Criterion.from_params()
    rows: list[Replay] = []
    taus: list[tuple[str, float | None]] = []
    for d in runs_under(a.runs):
        if not (d / "final.txt").is_file():
            print(f"skipped {d}: no final.txt (unfinished)", file=sys.stderr)
            continue
        name = str(d).removeprefix(a.strip)
        rows.append(replay(d, crit, name))
        if not d.name.startswith("moisture"):
            taus.append((name, tail_tau(d)))
    lines = ["# The steady-state criterion replayed over finished runs", "",
             f"Measured {a.date} by `scripts/steady_criterion.py` (offline, from the runs' logs) with the decks' "
             f"criterion: tol = {crit.tol:g}, k = {crit.k:g}, baseline = {crit.baseline} samples every "
             f"{crit.check} steps ({(crit.baseline - 1) * crit.check} steps), vtol = {crit.vtol:g} m/s, "
             f"minsteps = {crit.minsteps} (docs/decks.md, 'Steady state and the guard').  Runs: every finished "
             f"state (a final.txt) under {', '.join(_shown(r) for r in a.runs)} (the output of `cellsph-contact`, "
             "not in the repository).", "",
             "These runs were made by decks with the previous criterion (least-squares change of M and A over "
             "10 samples, 20 000 steps, below 1e-5); their steady.txt has no samples, so their thermo rows "
             "(every `samples every` steps) are replayed with the same baseline in steps.  'old stop' is where "
             "that criterion ended the run ('guard': it ran to maxsteps); 'new stop' where the present one "
             "would have ('not in run': not before the run's last step, which says nothing about later); "
             "the differences are of the values at the new stop against the run's last values.", ""]
    lines += table(rows)
    stopped = [r for r in rows if r.new_stop is not None]
    if stopped:
        early = [r for r in stopped if r.old_stop is not None]
        lines += ["", f"Stopped within the run: {len(stopped)} of {len(rows)} runs, at steps "
                  f"{min(r.new_stop for r in stopped)} to {max(r.new_stop for r in stopped)}"
                  + (f" (their own criterion: {min(r.old_stop for r in early)} to {max(r.old_stop for r in early)})"
                     if early else "")
                  + f"; largest |M/M(end) - 1| {100 * max(abs(r.dmass) for r in stopped):.3f} %, "
                  f"|A/A(end) - 1| {100 * max(abs(r.darea) for r in stopped):.3f} %."]
    lines += ["", "Relaxation time of the fluid mass after step 100 000 (three equal blocks of the tail, "
              "(m2 - m1)/(m3 - m2) = exp(L/tau); '-': not an exponential there):", "",
              "| run | tau (steps) |", "|---|---|"]
    lines += [f"| {n} | {'-' if t is None else f'{t:.3g}'} |" for n, t in taus]
    text = "\n".join(lines) + "\n"
    if a.out:
        a.out.write_text(text)
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
