#!/usr/bin/env python3
"""How far the 0 kPa state is from steady at its guard: turgor_000 held for many guards at several n_w.

For each resolution it runs the fresh state with the decks' defaults (the reference of the ratios, as in
the main job's table) and then ``inputs/turgor_000.lmp`` with a guard of ``--maxtime`` seconds of model
time and ``-var tol 0`` (no steady stop), a thermo row every 25 000 steps, 1 rank, into
``--out``/nw<N>/.  A cell that does not ship (``inputs/data`` has n_w = 40 and 100) is built there with
``cellsph-build-cell --jitter 0.01``.  It then reads the thermo rows and writes a markdown page:

* X/X0 and A/A0 (over the fresh state's mass and area), R/R0, EL/EL0, the mean fluid pressure (the EOS
  mean ``v_Pm``) and the r.m.s. speed at the ``--times``;
* over the last ``--window`` of model time: the mean of ``v_Pm``, of the fluid's virial pressure ``v_Pvir``
  and of the wall's mean elastic force ``c_wt[4]`` (N; negative: compressed), and the least-squares slope
  of X/X0 in % of its mean per ms.

At P_T = Pi = 0, Eq. 17 moves mass out of the cell for as long as the mean fluid pressure is above zero,
so a mean pressure that stays above zero with the fluid at rest keeps draining the cell.

``--nw 40,60,100,160:8e-3`` gives one resolution a guard of its own (N:T).  ``--no-run`` reads the runs
already in ``--out``.

Usage: .venv/bin/python scripts/turgor0_hold.py [--nw 40,60,100,160:8e-3] [--maxtime 2e-2]
[--times 1e-3,2e-3,5e-3,1e-2,2e-2] [--window 4e-3] [--out runs/turgor0_hold] [--no-run]
[-o docs/results/turgor0_hold.md]  (the shipped page: about 25 min on 1 core)
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.measure.io import thermo_series  # noqa: E402
from cellsph.runs.states import read_final  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from segment_contact import datafile  # noqa: E402  (the shipped cell, else one built as they are)

BIN = Path(sys.executable).parent
THERMO_EVERY = 25000


def resolutions(spec: str, maxtime: float) -> list[tuple[int, float]]:
    """``40,60,160:8e-3`` -> [(40, maxtime), (60, maxtime), (160, 8e-3)]."""
    out = []
    for item in spec.split(","):
        n, _, t = item.partition(":")
        out.append((int(n), float(t) if t else maxtime))
    return out


def run(out: Path, nw: int, maxtime: float) -> None:
    """The fresh state (defaults) and turgor_000 held for ``maxtime`` into ``out``."""
    data = datafile(out, nw)
    common = [str(BIN / "lmp"), "-var", "nw", str(nw), "-var", "datafile", str(data), "-screen", "none"]
    for deck, sub, extra in (("fresh", "fresh", []),
                             ("turgor_000", "turgor_000", ["-var", "maxtime", f"{maxtime:g}", "-var", "tol", "0",
                                                           "-var", "thermoevery", str(THERMO_EVERY),
                                                           "-var", "dumpevery", str(10 ** 9),
                                                           "-var", "restartevery", "1000000"])):
        cmd = common + ["-in", f"inputs/{deck}.lmp", "-var", "outdir", str(out / sub), "-log", "none"] + extra
        print(" ".join(cmd[1:]), flush=True)
        subprocess.run(cmd, cwd=REPO, check=True)


def summary(log: Path, fresh: dict, times: list[float], window: float, until: float = 0.0) -> dict[str, object]:
    """The held run's values at ``times`` and over the ``window`` that ends at ``until`` (0: at the run's
    end; see the module's docstring)."""
    th = thermo_series(log)
    t = th.column("Time")
    x = th.column("f_fl[1]") / float(fresh["mass"])
    cols = {"X/X0": x, "A/A0": th.column("c_geo[1]") / float(fresh["A"]),
            "R/R0": th.column("c_geo[4]") / float(fresh["R"]), "EL/EL0": th.column("c_geo[5]") / float(fresh["EL"]),
            "P (Pa)": th.column("v_Pm"), "vrms (m/s)": th.column("v_vrms")}
    # a time more than one thermo interval beyond the run's end has no row
    gap = t[-1] - t[-2] if len(t) > 1 else 0.0
    at = [{name: float(v[int(np.argmin(np.abs(t - s)))]) for name, v in cols.items()} if s <= t[-1] + gap else None
          for s in times]
    stop = until if until > 0.0 else t[-1]
    sel = (t >= stop - window - 1e-12) & (t <= stop + 1e-12)
    slope = np.polyfit(t[sel] * 1e3, x[sel], 1)[0] if sel.sum() >= 3 else float("nan")
    return {"end": float(t[-1]), "steps": int(th.column("Step")[-1]), "at": at, "until": float(stop),
            "P": float(cols["P (Pa)"][sel].mean()), "Pvir": float(th.column("v_Pvir")[sel].mean()),
            "Fe": float(th.column("c_wt[4]")[sel].mean()), "slope": float(100 * slope / x[sel].mean()),
            "window": window}


def window_table(rows: list[tuple[int, dict]], head: str) -> list[str]:
    """Markdown lines: each resolution's window means and drain."""
    lines = ["", head, "", "| n_w | held to (ms) | steps | window (ms) | mean P (Pa) | virial P (Pa) | wall force F_e (N) "
             "| X/X0 slope (% per ms) |", "|---|---|---|---|---|---|---|---|"]
    for nw, s in rows:
        lines.append(f"| {nw} | {s['end'] * 1e3:.1f} | {s['steps']} | {s['until'] * 1e3 - s['window'] * 1e3:g}-"
                     f"{s['until'] * 1e3:g} | {s['P']:+.1f} | {s['Pvir']:+.1f} | {s['Fe']:.2e} | {s['slope']:+.3f} |")
    return lines


def page(rows: list[tuple[int, dict]], times: list[float], window: float,
         common: list[tuple[int, dict]] | None = None) -> list[str]:
    """The markdown page of the summaries, one resolution a row block (``common``: the same summaries over
    one window for every resolution)."""
    names = ("X/X0", "A/A0", "R/R0", "EL/EL0", "P (Pa)", "vrms (m/s)")
    lines = ["# The 0 kPa state held for many guards", "",
             f"Measured {datetime.date.today()} by `scripts/turgor0_hold.py` (the module's docstring says what is "
             "run): turgor_000 from the built cell with the decks' defaults but `-var tol 0` and a longer guard "
             "(the main job stops it at 1 ms), 1 rank. Ratios over each resolution's own fresh state.", "",
             "| n_w | t (ms) | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]
    fmt = {"X/X0": "{:.4f}", "A/A0": "{:.4f}", "R/R0": "{:.4f}", "EL/EL0": "{:.4f}", "P (Pa)": "{:+.1f}",
           "vrms (m/s)": "{:.2g}"}
    for nw, s in rows:
        for tm, a in zip(times, s["at"]):
            if a:
                lines.append(f"| {nw} | {tm * 1e3:g} | " + " | ".join(fmt[n].format(a[n]) for n in names) + " |")
    lines += window_table(rows, f"Over the last {window * 1e3:g} ms of each run (means; the slope of X/X0 a "
                          "least-squares line):")
    if common:
        lines += window_table(common, "Over one window for every resolution (ending where the shortest run ends):")
    lines += ["", "A stage-1 state may differ from a longer run by 0.1 % in X/X0 and A/A0 (the same-answer "
              "tolerances); Eq. 17 at P_T = Pi = 0 drains the cell while the mean pressure is above zero.", ""]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", default="40,60,100,160:8e-3", help="resolutions, N or N:T with a guard T of its own "
                    "(default %(default)s)")
    ap.add_argument("--maxtime", type=float, default=2e-2, help="the held run's guard (s, default %(default)s)")
    ap.add_argument("--times", default="1e-3,2e-3,5e-3,1e-2,2e-2", help="model times of the table (s)")
    ap.add_argument("--window", type=float, default=4e-3, help="the last window of the means and the slope (s)")
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "turgor0_hold")
    ap.add_argument("--no-run", action="store_true", help="read the runs already in --out")
    ap.add_argument("-o", "--output", type=Path, default=REPO / "docs" / "results" / "turgor0_hold.md")
    ns = ap.parse_args(argv)
    times = [float(x) for x in ns.times.split(",")]
    rows, logs = [], []
    for nw, maxtime in resolutions(ns.nw, ns.maxtime):
        out = ns.out / f"nw{nw}"
        if not ns.no_run:
            run(out, nw, maxtime)
        fresh = read_final(out / "fresh" / "final.txt")
        logs.append((nw, out / "turgor_000" / "log.lammps", fresh))
        rows.append((nw, summary(logs[-1][1], fresh, times, ns.window)))
        print(f"n_w = {nw}: mean P {rows[-1][1]['P']:+.1f} Pa, X/X0 slope {rows[-1][1]['slope']:+.3f} % per ms",
              flush=True)
    # runs of unequal length: their last windows sit at different times after the start, so the trend
    # with n_w is also read over one window that every run has
    shortest = min(s["end"] for _, s in rows)
    common = None
    if any(s["end"] > shortest + 1e-9 for _, s in rows):
        common = [(nw, summary(log, fresh, times, ns.window, until=shortest)) for nw, log, fresh in logs]
    ns.output.write_text("\n".join(page(rows, times, ns.window, common)))
    print(f"wrote {ns.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
