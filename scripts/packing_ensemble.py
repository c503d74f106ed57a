#!/usr/bin/env python3
"""The stage-1 states over an ensemble of built cells: the fast start against the cold-started long run.

A built cell's fluid is jittered by up to ``--jitter`` x0 (0.01, as the shipped cells) with a seed; each
seed is one realization of the same model, and the outermost fluid layer packs differently in each
(it rearranges in discrete events, each a step in the mass and the consistency error).  For every seed of
``--seeds`` (the shipped cell's 12345 first) this builds the cell (``cellsph-build-cell``), runs the
stage-1 states with the main job's defaults (``fast``: the stretched start, ``tol`` 1e-3) and from the cell
as built run long (``cold``: ``start cold``, ``tol`` 1e-4, a 2 ms guard, as ``docs/results/cold_start.csv``),
each with ``cellsph-run-states`` into ``--out``/s<seed>/{fast,cold}.  It then writes every run's row to
``--csv`` and a page (``-o``): per seed the consistency error and X/X0 of both starts, and over the seeds
each quantity's mean and spread with each start and the mean paired difference (fast - cold, the same
seed) with its standard error, against the same-answer tolerances (``cellsph.studies.sameanswer``).
With ``--held T`` it also runs fresh and turgor_150 of the ``--held-seeds`` from both starts with no
criterion (``tol 0``) for T seconds of model time (``--out``/s<seed>/{fast,cold}_held) and adds the
consistency error's mean over the 0.25 ms before each whole ms (from the thermo rows) and the settled
values side by side: how long the error takes to settle, and how far the two starts' settled states are
apart.  ``--no-run`` only reads the runs already in ``--out``.

Usage: .venv/bin/python scripts/packing_ensemble.py [--seeds 12345,1,2,3,4,5,6,7] [--nw 100]
[--states fresh,turgor_150,turgor_100,turgor_050,turgor_000] [--jitter 0.01] [--out runs/packing] [--no-run]
[--csv docs/results/packing.csv] [-o docs/results/packing.md] [--held 5e-3 --held-seeds 12345,1]
"""

from __future__ import annotations

import argparse
import csv
import datetime
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.measure.io import thermo_series  # noqa: E402
from cellsph.studies.sameanswer import ensemble, fmt_diff, rows, tolerances_text  # noqa: E402

#: the two starts: label -> the runner's --var pairs
STARTS = {"fast": [], "cold": [("start", "cold"), ("tol", "1e-4"), ("maxtime", "2e-3")]}
#: the columns of the CSV, after seed and start (a subset of states.csv)
COLUMNS = ("state", "stage", "X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "consistency_error_mean_pct",
           "consistency_error_std_pct", "fluid_mass_kg", "A_m2", "steps", "wall_time_s", "steady")


def build(out: Path, nw: int, seed: int, jitter: float) -> Path:
    data = out / "data" / f"cell_nw{nw}_s{seed}.data"
    if not data.is_file():
        data.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([str(Path(sys.executable).parent / "cellsph-build-cell"), "-o", str(data), "--nw", str(nw),
                        "--jitter", f"{jitter:g}", "--seed", str(seed)], check=True, cwd=REPO,
                       stdout=subprocess.DEVNULL)
    return data


def run(out: Path, nw: int, states: str, data: Path, extra: list[tuple[str, str]]) -> None:
    cmd = [str(Path(sys.executable).parent / "cellsph-run-states"), "--out", str(out), "--nw", str(nw),
           "--states", states, "--var", "datafile", str(data), "--no-figures", "--quiet"]
    for k, v in extra:
        cmd += ["--var", k, v]
    print(" ".join(cmd[1:]), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO)


HELD_STATES = "fresh,turgor_150"
WINDOW = 2.5e-4    # s: the thermo rows averaged before each whole ms of a held run


def cerr_at(log: Path, times: list[float]) -> list[float]:
    """The consistency error's mean over the thermo rows in (t - WINDOW, t] for each t (nan: no row)."""
    th = thermo_series(log)
    t, c = th.column("Time"), th.column("v_cerr")
    out = []
    for x in times:
        sel = c[(t > x - WINDOW) & (t <= x + 1e-12)]
        out.append(float(sel.mean()) if len(sel) else float("nan"))
    return out


def held_lines(out: Path, seeds: list[int], held: float) -> list[str]:
    """The page's section on the runs held without a criterion."""
    times = [k * 1e-3 for k in range(1, int(round(held / 1e-3)) + 1)]
    L = ["", f"## Held for {held * 1e3:g} ms", "",
         f"Fresh and turgor_150 of the seeds {', '.join(map(str, seeds))} from both starts with no criterion (`tol` 0) "
         f"for {held * 1e3:g} ms of model time. The consistency error (%) is the mean of the thermo rows in the "
         f"{WINDOW * 1e3:g} ms before each time; the last columns compare the two starts at the end.", "",
         "| seed | state | start | " + " | ".join(f"{x * 1e3:g} ms" for x in times) + " |",
         "|---|---|---|" + "---|" * len(times)]
    ends = []
    for seed in seeds:
        tabs = {k: rows(out / f"s{seed}" / f"{k}_held") for k in ("fast", "cold")}
        for st in HELD_STATES.split(","):
            for k in ("fast", "cold"):
                vals = cerr_at(out / f"s{seed}" / f"{k}_held" / st / "log.lammps", times)
                L.append(f"| {seed} | {st} | {k} | " + " | ".join(f"{v:+.3f}" for v in vals) + " |")
            f, c = tabs["fast"][st], tabs["cold"][st]
            dc = float(f["consistency_error_mean_pct"]) - float(c["consistency_error_mean_pct"])
            ends.append(f"| {seed} | {st} | {dc:+.3f} | "
                        f"{100 * (float(f['X/X0']) / float(c['X/X0']) - 1):+.3f} % | "
                        f"{100 * (float(f['fluid_mass_kg']) / float(c['fluid_mass_kg']) - 1):+.3f} % | "
                        f"{100 * (float(f['A/A0']) / float(c['A/A0']) - 1):+.4f} % |")
    L += ["", f"At {held * 1e3:g} ms, fast against cold of the same seed (the consistency error: the steady-window "
          "mean of the last samples):", "",
          "| seed | state | cerr fast - cold (points) | X/X0 fast / cold - 1 | mass fast / cold - 1 | "
          "A/A0 fast / cold - 1 |",
          "|---|---|---|---|---|---|"] + ends
    return L


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="12345,1,2,3,4,5,6,7", help="jitter seeds, comma-separated (default "
                    "%(default)s; 12345 is the shipped cell's)")
    ap.add_argument("--nw", type=int, default=100)
    ap.add_argument("--states", default="fresh,turgor_150,turgor_100,turgor_050,turgor_000",
                    help="stage-1 states, fresh first (it normalises the others) (default %(default)s)")
    ap.add_argument("--jitter", type=float, default=0.01, help="the built cells' jitter / x0 (default %(default)s)")
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "packing")
    ap.add_argument("--held", type=float, default=0.0, help="also hold fresh and turgor_150 of --held-seeds this "
                    "model time (s) from both starts without a criterion (default 0: not)")
    ap.add_argument("--held-seeds", default="12345,1", help="the seeds of --held (default %(default)s)")
    ap.add_argument("--no-run", action="store_true", help="read the runs already in --out")
    ap.add_argument("--csv", type=Path, default=REPO / "docs" / "results" / "packing.csv")
    ap.add_argument("-o", "--output", type=Path, default=REPO / "docs" / "results" / "packing.md")
    ns = ap.parse_args(argv)
    seeds = [int(s) for s in ns.seeds.split(",")]
    if ns.states.split(",")[0] != "fresh":
        ap.error("--states must start with fresh (the other states are normalised by it)")

    tables: dict[str, list[dict[str, dict[str, str]]]] = {k: [] for k in STARTS}
    for seed in seeds:
        data = build(ns.out, ns.nw, seed, ns.jitter)
        for start, extra in STARTS.items():
            d = ns.out / f"s{seed}" / start
            if not ns.no_run:
                run(d, ns.nw, ns.states, data, extra)
            tables[start].append(rows(d))
    held_seeds = [int(x) for x in ns.held_seeds.split(",")] if ns.held > 0.0 else []
    for seed in held_seeds:
        data = build(ns.out, ns.nw, seed, ns.jitter)
        for start, extra in STARTS.items():
            keep = [kv for kv in extra if kv[0] == "start"]
            if not ns.no_run:
                run(ns.out / f"s{seed}" / f"{start}_held", ns.nw, HELD_STATES, data,
                    keep + [("tol", "0"), ("maxtime", f"{ns.held:g}")])

    ns.csv.parent.mkdir(parents=True, exist_ok=True)
    with open(ns.csv, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("seed", "start") + COLUMNS)
        for i, seed in enumerate(seeds):
            for start in STARTS:
                for r in tables[start][i].values():
                    w.writerow([seed, start] + [r.get(c, "") for c in COLUMNS])

    ens = ensemble(tables["cold"], tables["fast"])
    shown = ns.csv.relative_to(REPO) if ns.csv.is_relative_to(REPO) else ns.csv
    states = list(tables["cold"][0])
    L = ["# The stage-1 states over an ensemble of built cells", "",
         f"Measured {datetime.date.today()} by `scripts/packing_ensemble.py`: {len(seeds)} built cells (n_w = {ns.nw}, "
         f"fluid jittered by up to {ns.jitter:g} x0 with the seeds {', '.join(map(str, seeds))}; 12345 is the "
         "shipped cell), each run through the stage-1 states with the main job's defaults (`fast`: the stretched "
         "start, `tol` 1e-3) and from the cell as built run long (`cold`: `start cold`, `tol` 1e-4, a 2 ms guard), "
         f"1 rank per state, two side by side. The rows are in `{shown}`.",
         "", "## Each realization", "",
         "| seed | state | cerr cold (%) | cerr fast (%) | fast - cold | X/X0 cold | X/X0 fast | fast / cold - 1 | "
         "steps cold | steps fast |", "|---|---|---|---|---|---|---|---|---|---|"]
    for i, seed in enumerate(seeds):
        for s in states:
            c, f = tables["cold"][i][s], tables["fast"][i][s]
            # a state at its guard has no steady window, so no consistency error
            ce = (f"{float(c['consistency_error_mean_pct']):+.3f} | {float(f['consistency_error_mean_pct']):+.3f} | "
                  f"{float(f['consistency_error_mean_pct']) - float(c['consistency_error_mean_pct']):+.3f}"
                  if c["consistency_error_mean_pct"] and f["consistency_error_mean_pct"] else "- | - | -")
            xc, xf = float(c["X/X0"]), float(f["X/X0"])
            L.append(f"| {seed} | {s} | {ce} | {xc:.5f} | {xf:.5f} | {100 * (xf / xc - 1):+.3f} % | {c['steps']} | "
                     f"{f['steps']} |")
    L += ["", "## Over the realizations", "",
          f"Mean and spread (sample standard deviation) over the {len(seeds)} seeds with each start, and the mean of "
          "the paired differences (fast - cold, the same seed; relative for the quantities with a relative tolerance) "
          "with its standard error. Tolerances: " + tolerances_text() + ". 'resolved': twice the standard error is "
          "below the tolerance, so the ensemble can tell a difference of the tolerance apart.", "",
          "| state | quantity | cold mean | cold spread | fast mean | fast spread | fast - cold | standard error | "
          "tolerance | within | resolved |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in ens:
        L.append(f"| {e.state} | {e.quantity} | {e.ref_mean:.5g} | {e.ref_sd:.2g} | {e.mean:.5g} | {e.sd:.2g} | "
                 f"{fmt_diff(e.diff, e.relative)} | {fmt_diff(e.se, e.relative)} | "
                 f"{fmt_diff(e.tol, e.relative).lstrip('+')} | "
                 f"{'yes' if e.within else 'no'} | {'yes' if e.resolved else 'no'} |")
    within = sum(e.within for e in ens)
    L += ["", f"{within} of {len(ens)} mean differences are within the tolerances.", ""]
    if held_seeds:
        L += held_lines(ns.out, held_seeds, ns.held) + [""]
    wall = {k: sum(float(r["wall_time_s"]) for t in v for r in t.values()) for k, v in tables.items()}
    L += [f"Run time of the states (the runs' own wall times, summed): cold {wall['cold']:.0f} s, "
          f"fast {wall['fast']:.0f} s.", ""]
    ns.output.write_text("\n".join(L))
    print(f"wrote {ns.output} and {ns.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
