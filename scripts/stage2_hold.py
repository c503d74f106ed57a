#!/usr/bin/env python3
"""How far the stage-2 states are from steady at the guard: the four states held beyond it.

Runs ``cellsph-run-states`` for the stage-2 states (and the fresh state, their reference) with a guard of
``--maxtime`` seconds of model time (default 2 ms, twice the decks' 1 ms), ``--var tol 0`` so that no
state stops before it, and a dump every ``--dumpevery`` steps, into ``--out``.  It then measures every
dump frame (``cellsph.measure``; a state that stops with an ERROR before its guard up to its last frame,
named on the page with the ERROR) and writes a markdown page: each state's A/A0, EL/EL0, R/R0 and C/C0
(over the fresh state's, as the main job's table) at the ``--times`` (default 0.6 ms, the earliest a
state can stop behind its 0.4 ms ramp, 1 ms, the guard, and 2 ms), the change from the guard to the
last time against the stage-2 tolerances (A/A0 within 1 %, EL/EL0 within 0.02), and the range of the
last 0.5 ms.  ``--no-run`` measures the runs already in ``--out``.

Usage: .venv/bin/python scripts/stage2_hold.py [--nw 100,40] [--maxtime 2e-3] [--dumpevery 10000]
[--states moisture_080,moisture_060,moisture_040,moisture_020] [--times 6e-4,1e-3,2e-3] [--block 2e-3]
[--out runs/stage2_hold] (each resolution into <out>/nw<N>) [--no-run] [-o docs/results/stage2_hold.md]
(``docs/results/stage2_long.md``: ``--maxtime 1e-2 --dumpevery 25000 --times 1e-3,2e-3,5e-3,1e-2 --block 2e-3
--out runs/stage2_long``, about 20 min)
"""

from __future__ import annotations

import argparse
import datetime
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.measure.table import measure_dump  # noqa: E402
from cellsph.runs.states import read_final  # noqa: E402
from cellsph.studies.sameanswer import mean_sd  # noqa: E402

SHAPES = (("A/A0", "A_m2", "A"), ("EL/EL0", "EL", "EL"), ("R/R0", "R", "R"), ("C/C0", "C", "C"))
TAIL = 5e-4    # s: the window of the last range


def data_file(nw: int) -> Path:
    return REPO / "inputs" / "data" / f"cell_nw{nw}.data"


def run(out: Path, nw: int, states: str, maxtime: float, dumpevery: int) -> None:
    cmd = [str(Path(sys.executable).parent / "cellsph-run-states"), "--out", str(out), "--nw", str(nw),
           "--states", f"fresh,{states}",
           "--var", "maxtime", f"{maxtime:g}", "--var", "tol", "0", "--var", "dumpevery", str(dumpevery),
           "--no-figures", "--quiet"]
    print(" ".join(cmd[1:]), flush=True)
    # a state that stops with an ERROR is measured up to its last frame (main says where and why)
    if subprocess.run(cmd, cwd=REPO).returncode != 0:
        print(f"stage2_hold: a state of {out} stopped with an error; measuring what it wrote", flush=True)


def stopped(out: Path, state: str) -> str:
    """'' for a state that ran to its guard, else the ERROR line of its log."""
    if (out / state / "final.txt").is_file():
        return ""
    log = out / state / "log.lammps"
    errs = [ln.strip() for ln in log.read_text().splitlines() if ln.startswith("ERROR")] if log.is_file() else []
    # LAMMPS ends the line with the source file and line of the build, a path of that machine: not the page's
    return re.sub(r"\s*\([^()]*\.(cpp|h):\d+\)$", "", errs[-1]) if errs else "no final.txt and no ERROR line in its log"


def measure(out: Path, nw: int, state: str, fresh: dict) -> list[dict[str, float]]:
    """Per dump frame: the time (s) and the four descriptors over the fresh state's."""
    rows = measure_dump(out / state / "dump.lammpstrj", data_file(nw), quiet=True)
    return [{"t": float(r["time_s"]), **{lab: float(r[col]) / float(fresh[key]) for lab, col, key in SHAPES}}
            for r in rows]


def nearest(rows: list[dict[str, float]], t: float) -> dict[str, float]:
    return min(rows, key=lambda r: abs(r["t"] - t))


def block_stats(rows: list[dict[str, float]], start: float, length: float) \
        -> list[tuple[float, float, dict[str, tuple[float, float]]]]:
    """(block start, block end, {descriptor: (mean, sample sd)}) of the frames in consecutive blocks of
    ``length`` from ``start`` on; a last block shorter than half the length is left out."""
    out, t0, end = [], start, rows[-1]["t"]
    while t0 + 0.5 * length <= end + 1e-12:
        sel = [r for r in rows if t0 <= r["t"] < t0 + length or (t0 + length > end and r["t"] == end)]
        if len(sel) >= 2:
            out.append((t0, min(t0 + length, end), {lab: mean_sd([r[lab] for r in sel]) for lab, _, _ in SHAPES[:2]}))
        t0 += length
    return out


def block_table(nw: int, states: list[str], blocks: dict, length: float) -> list[str]:
    """Markdown lines: each state's block means and spreads, and the largest difference between two
    blocks' means."""
    lines = ["", f"Block means from 1 ms on, n_w = {nw} (mean and sample spread of the dump frames in each "
             f"{length * 1e3:g} ms block; the last column: the largest difference between two blocks' means, "
             "A/A0 in % of their mean):", "", "| state | block (ms) | A/A0 | EL/EL0 |", "|---|---|---|---|"]
    for state in states:
        bl = blocks[(nw, state)]
        for t0, t1, st in bl:
            (ma, sa), (me, se) = st["A/A0"], st["EL/EL0"]
            lines.append(f"| {state} | {t0 * 1e3:g}-{t1 * 1e3:g} | {ma:.4f} +- {sa:.4f} | {me:.3f} +- {se:.3f} |")
        if len(bl) > 1:
            a = [st["A/A0"][0] for *_, st in bl]
            e = [st["EL/EL0"][0] for *_, st in bl]
            lines.append(f"| {state} | largest block difference | {100 * (max(a) - min(a)) / (sum(a) / len(a)):.2f} % "
                         f"| {max(e) - min(e):.3f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", default="100,40", help="wall particles, comma-separated (shipped cells: 40, 100; "
                    "default %(default)s); each into <out>/nw<N>")
    ap.add_argument("--maxtime", type=float, default=2e-3, help="the held states' guard (s, default %(default)s)")
    ap.add_argument("--dumpevery", type=int, default=10000, help="steps between dump frames (default %(default)s)")
    ap.add_argument("--states", default="moisture_080,moisture_060,moisture_040,moisture_020")
    ap.add_argument("--times", default="6e-4,1e-3,2e-3", help="model times of the table (s); the guard's change "
                    "is from 1e-3 to the last (default %(default)s)")
    ap.add_argument("--block", type=float, default=0.0, help="with a guard of several ms: also the mean and spread "
                    "of A/A0 and EL/EL0 over consecutive blocks of this model time (s) from 1 ms on (default 0: none)")
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "stage2_hold")
    ap.add_argument("--no-run", action="store_true", help="measure the runs already in --out")
    ap.add_argument("-o", "--output", type=Path, default=REPO / "docs" / "results" / "stage2_hold.md")
    ns = ap.parse_args(argv)
    times = [float(t) for t in ns.times.split(",")]
    head = " | ".join(f"{lab} at {t * 1e3:g} ms" for t in times for lab, _, _ in SHAPES[:2])
    lines = [
        "# The stage-2 states held beyond the guard",
        "",
        f"Measured {datetime.date.today()} by `scripts/stage2_hold.py` (the decks' defaults, guard "
        f"{ns.maxtime * 1e3:g} ms instead of 1 ms, `-var tol 0`: no state stops before it; a dump every "
        f"{ns.dumpevery} steps, measured by `cellsph.measure`). Descriptors over the fresh state's, as in the main "
        "job's table; the fresh state is run with the same settings, so it is its state at the guard, not at its "
        "steady stop. The stage-2 states are the main job's up to 1 ms (the same decks, the same bits): at n_w = 100 "
        "the 1 ms columns are the main job's figures but for that normalisation and the nearest dump frame.",
    ]
    blocks: dict[tuple[int, str], list[tuple[float, float, dict[str, tuple[float, float]]]]] = {}
    for nw in (int(n) for n in ns.nw.split(",")):
        out = ns.out / f"nw{nw}"
        if not ns.no_run:
            run(out, nw, ns.states, ns.maxtime, ns.dumpevery)
        fresh = read_final(out / "fresh" / "final.txt")
        lines += ["", f"## n_w = {nw}", "",
                  f"| state | {head} | A/A0 change from 1 ms (%) | EL/EL0 change from 1 ms | A/A0, EL/EL0 range of "
                  f"the last {TAIL * 1e3:g} ms |",
                  "|---|" + "---|" * (2 * len(times) + 3)]
        early = []
        for state in ns.states.split(","):
            rows = measure(out, nw, state, fresh)
            why = stopped(out, state)
            if why:
                early.append(f"* {state} stopped at {rows[-1]['t'] * 1e3:.2f} ms: {why}")
            # a time more than a frame's interval after the last frame has no value (the dump's last frame
            # of a state run to its guard is within one interval of it)
            gap = (rows[-1]["t"] - rows[-2]["t"]) if len(rows) > 1 else 0.0
            at = [nearest(rows, t) if t <= rows[-1]["t"] + gap else None for t in times]
            guard, last = nearest(rows, 1e-3), rows[-1]
            tail = [r for r in rows if r["t"] >= rows[-1]["t"] - TAIL]
            cells = " | ".join(f"{r['A/A0']:.4f} | {r['EL/EL0']:.3f}" if r else "- | -" for r in at)
            lines.append(f"| {state} | {cells} | {100 * (last['A/A0'] / guard['A/A0'] - 1):+.2f} | "
                         f"{last['EL/EL0'] - guard['EL/EL0']:+.3f} | {min(r['A/A0'] for r in tail):.4f}-"
                         f"{max(r['A/A0'] for r in tail):.4f}, {min(r['EL/EL0'] for r in tail):.3f}-"
                         f"{max(r['EL/EL0'] for r in tail):.3f} |")
            print(lines[-1], flush=True)
            if ns.block > 0.0:
                blocks[(nw, state)] = block_stats(rows, 1e-3, ns.block)
        if early:
            lines += ["", "Stopped before the guard (their changes and last range are to their last frame):", ""] + early
        if ns.block > 0.0:
            lines += block_table(nw, ns.states.split(","), blocks, ns.block)
    lines += ["", "The stage-2 tolerances of a state against a longer run: A/A0, D/D0, P/P0 within 1 %, R/R0, "
              "EL/EL0, C/C0 within 0.02.", ""]
    ns.output.write_text("\n".join(lines))
    print(f"wrote {ns.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
