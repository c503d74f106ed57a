#!/usr/bin/env python3
"""Check the dryness-state results against the paper's figures and write a report.

    .venv/bin/python scripts/validate_states.py [--results results] [-o docs/results/states.md]

Reads ``<results>/states.csv`` and every state's ``final.lammpstrj`` (written by
``cellsph-run-states``), measures the final cells with ``cellsph.measure.table.measure_dump``
and checks what the paper's figures show (docs/model.md, 'Measured quantities'): the fresh cell's
roundness, consistency error, density fluctuation and Young-Laplace stretch; stage 1's
X/X0 against turgor; stage 2's mass, containment, wall crossings, monotone shrinkage,
pressure and wrinkling.  Every check is printed as PASS or FAIL with the measured value;
the exit status is the number of failed checks.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path


from cellsph.measure.io import Dump
from cellsph.measure.cell import detached_fraction
from cellsph.measure.table import measure_dump, wall_history
from cellsph.model.params import deck_stage, deck_xfrac, param, run_steps
from cellsph.model.wall import young_laplace_stretch

REPO = Path(__file__).resolve().parents[1]
Z0, R0 = param("Z0"), 0.5 * param("D0")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results", help="results directory of cellsph-run-states")
    ap.add_argument("-o", "--output", default="docs/results/states.md", help="report to write")
    ap.add_argument("--nw", type=int, default=100)
    ns = ap.parse_args(argv)
    res = Path(ns.results)
    rows = {r["state"]: r for r in csv.DictReader(open(res / "states.csv"))}
    data = REPO / "inputs" / "data" / f"cell_nw{ns.nw}.data"
    geo = {s: measure_dump(res / s / "final.lammpstrj", data, quiet=True)[-1] for s in rows}
    num = lambda s, k: float(rows[s][k])
    checks: list[tuple[str, bool, str]] = []

    def check(name: str, ok: bool, value: str) -> None:
        checks.append((name, bool(ok), value))

    f = "fresh"
    fin = {}
    for line in (res / f / "final.txt").read_text().split("\n"):
        tok = line.split()
        fin.update({k: v for k, v in zip(tok[0::2], tok[1::2])})
    check("fresh: steady", num(f, "steady") == 1, f"{rows[f]['steps']} steps")
    check("fresh: round, R/R_polygon > 0.99", float(fin["R"]) / (math.pi / (ns.nw * math.tan(math.pi / ns.nw))) > 0.99,
          f"R = {float(fin['R']):.5f}")
    cerr = num(f, "consistency_error_pct")
    check("fresh: |consistency error| < 1 % (paper 0.07 %)", abs(cerr) < 1.0, f"{cerr:+.3f} %")
    rf = num(f, "density_fluctuation_pct")
    check("fresh: density fluctuation near the paper's 0.0005 %", rf < 0.005, f"{rf:.5f} %")
    lam, lam_yl = num(f, "stretch"), young_laplace_stretch(num(f, "Pmean_Pa"))
    check("fresh: wall stretch = Young-Laplace stretch at the mean pressure (0.2 %)",
          abs(lam / lam_yl - 1) < 2e-3, f"lam = {lam:.5f}, Young-Laplace {lam_yl:.5f}")

    stage1 = [s for s in ("fresh", "turgor_150", "turgor_100", "turgor_050", "turgor_000") if s in rows]
    xs = [num(s, "X/X0") for s in stage1]
    check("stage 1: X/X0 falls monotonically with turgor", all(a > b for a, b in zip(xs, xs[1:])),
          ", ".join(f"{s} {x:.4f}" for s, x in zip(stage1, xs)))
    if "turgor_100" in rows:
        x100 = num("turgor_100", "X/X0")
        check("stage 1: X/X0 at 100 kPa in 0.93-0.98 (paper 0.95)", 0.93 <= x100 <= 0.98, f"{x100:.4f}")
    check("stage 1: stays round (R/R0 > 0.99)", all(num(s, "R/R0") > 0.99 for s in stage1),
          ", ".join(f"{num(s, 'R/R0'):.4f}" for s in stage1))
    pp = [num(s, "P/P0") for s in stage1]
    check("stage 1: P/P0 falls slightly", all(a >= b for a, b in zip(pp, pp[1:])) and pp[-1] > 0.9,
          ", ".join(f"{p:.4f}" for p in pp))

    stage2 = [s for s in ("moisture_080", "moisture_060", "moisture_040", "moisture_020") if s in rows]
    for s in stage2:
        target = num(s, "X/X0") * 1000.0 * math.pi * R0**2 * Z0
        check(f"{s}: fluid mass within 1 % of target", abs(num(s, "fluid_mass_kg") / target - 1) < 0.01,
              f"{num(s, 'fluid_mass_kg') / target - 1:+.2e}")
        check(f"{s}: no fluid outside the wall", geo[s]["n_outside"] == 0, f"{geo[s]['n_outside']}")
        check(f"{s}: wall never crosses itself", geo[s]["n_self_intersections"] == 0,
              f"{geo[s]['n_self_intersections']}")
    seq = ["turgor_000"] + stage2 if "turgor_000" in rows else stage2
    for k in ("A/A0", "D/D0"):
        v = [num(s, k) for s in seq]
        check(f"stage 2: {k} falls with X/X0", all(a > b for a, b in zip(v, v[1:])), ", ".join(f"{x:.4f}" for x in v))
    v = [num(s, "P/P0") for s in stage2]
    check("stage 2: P/P0 nearly constant (within 5 %)", all(abs(x - 1) < 0.05 for x in v), ", ".join(f"{x:.4f}" for x in v))
    v = [num(s, "R/R0") for s in seq]
    check("stage 2: R/R0 falls", all(a > b for a, b in zip(v, v[1:])), ", ".join(f"{x:.4f}" for x in v))
    for s in ("moisture_040", "moisture_020"):
        if s in rows:
            n = geo[s]["curv_sign_changes"]
            check(f"{s}: wall wrinkles (>= 10 curvature sign changes)", n >= 10, f"{n}")
    # the attraction reaches 2 h0 = 2.6 x0: a wall particle farther than that from all fluid is detached
    x0 = 2 * R0 * math.sin(math.pi / ns.nw)
    for s in stage2:
        frac = detached_fraction(Dump(res / s / "final.lammpstrj").frame(-1), 2.6 * x0)
        check(f"{s}: fluid attached to the wall (< 5 % of wall particles beyond the attraction's reach)",
              frac < 0.05, f"{100 * frac:.0f} % detached")

    wall = sum(float(r["wall_time_s"]) for r in rows.values() if r["wall_time_s"])
    lines = ["# Dryness states: validation", "",
             f"Made by `scripts/validate_states.py` from `{res}` (n_w = {ns.nw}); "
             f"sum of the states' wall times: {wall:.0f} s (as `cellsph-run-states` laid them out: by default side "
             "by side on one rank each).", "",
             "| check | result | measured |", "|---|---|---|"]
    lines += [f"| {n} | {'PASS' if ok else 'FAIL'} | {v} |" for n, ok, v in checks]
    lines += ["", "## The table (`states.csv`)", "", "| " + " | ".join(
        ["state", "X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0", "P mean (Pa)", "cerr (%)", "steps", "wall (s)"]) + " |",
              "|" + "---|" * 12]
    for s, r in rows.items():
        lines.append("| " + " | ".join([s] + [f"{float(r[k]):.4f}" for k in ("X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0")]
                                       + [f"{float(r['Pmean_Pa']):.0f}", r["consistency_error_pct"] and f"{float(r['consistency_error_pct']):+.3f}",
                                          r["steps"], r["wall_time_s"]]) + " |")
    lines += stage2_in_time(res, stage2, data, 2.6 * x0, float(fin["A"]))
    Path(ns.output).write_text("\n".join(lines) + "\n")
    for n, ok, v in checks:
        print(f"{'PASS' if ok else 'FAIL'}  {n}: {v}")
    failed = sum(not ok for _, ok, _ in checks)
    print(f"{len(checks) - failed} passed, {failed} failed; report {ns.output}")
    return failed


def stage2_in_time(res: Path, states: list[str], data: Path, reach: float, a_fresh: float) -> list[str]:
    """The table of each stage-2 state's bends and detachment at the end of its mass ramp and at its
    end, from the frames of its trajectory dump."""
    out = ["", "## Stage 2 in time", "",
           f"From each state's trajectory dump (`dump.lammpstrj`): curvature sign changes of the wall (bends), the "
           f"share of wall particles with no fluid within the attraction's reach 2 h0 (detached) and the wall's bending "
           f"energy (Eq. 7's, k_b = {param('kb'):g} N m/rad, about the round ring; pJ), in the first frame at or after "
           f"the end of the mass ramp (its `ramptime`, {param('ramptime'):g} s, in the state's steps) and in the last frame.", "",
           "| state | bends at the ramp's end | most bends (step) | bends at the end | detached at the ramp's end | "
           "detached at the end | A/A0 at the ramp's end | A/A0 at the end | bending energy at the ramp's end (pJ) | "
           "bending energy at the end (pJ) | last frame |", "|" + "---|" * 11]
    for s in states:
        dump = res / s / "dump.lammpstrj"
        if not dump.exists():
            continue
        hist = wall_history(dump, data, reach, param("kb"))
        ramp = run_steps("rampsteps", {}, deck_stage(s), deck_xfrac(s))
        end_ramp = next((h for h in hist if h["step"] >= ramp), hist[-1])
        most = max(hist, key=lambda h: h["bends"])
        last = hist[-1]
        out.append(f"| {s} | {end_ramp['bends']} | {most['bends']} ({most['step']}) | {last['bends']} | "
                   f"{100 * end_ramp['detached']:.0f} % | {100 * last['detached']:.0f} % | "
                   f"{end_ramp['A_m2'] / a_fresh:.3f} | {last['A_m2'] / a_fresh:.3f} | "
                   f"{1e12 * end_ramp['bend_J']:.2f} | {1e12 * last['bend_J']:.2f} | {last['step']} |")
    return out


if __name__ == "__main__":
    sys.exit(main())
