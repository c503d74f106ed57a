#!/usr/bin/env python3
"""Benchmark: the 2-rank speed-up of the whole cell at a given resolution.

Runs the fresh deck (``inputs/fresh.lmp``, the decks' defaults, from the built cell of ``--nw``, made
with ``cellsph-build-cell --jitter 0.01`` if it does not ship) for ``--steps`` steps on 1 and on 2
ranks, interleaved and repeated, and reports the medians of LAMMPS' loop times, the speed-up
(1-rank time / 2-rank time, of runs paired within one repeat) and the parallel efficiency
(speed-up / 2).  Never run it beside another job: timings here drift by 20-70 %.

Usage: .venv/bin/python scripts/bench_speedup.py [--nw 160] [--steps 20000] [--repeats 3] [-o FILE]
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def loop_time(text: str) -> tuple[float, int]:
    """(seconds, steps) of the longest loop of a LAMMPS output."""
    loops = [(float(t), int(n)) for t, n in re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", text)]
    return max(loops, key=lambda l: l[1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", type=int, default=160)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("-o", "--output", type=Path, help="append the result to this markdown file")
    ns = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        data = REPO / "inputs" / "data" / f"cell_nw{ns.nw}.data"
        if not data.is_file():
            data = tmp / f"cell_nw{ns.nw}.data"
            subprocess.run([str(BIN / "cellsph-build-cell"), "-o", str(data), "--nw", str(ns.nw), "--jitter", "0.01"],
                           check=True, capture_output=True)
        times: dict[int, list[float]] = {1: [], 2: []}
        for _ in range(ns.repeats):
            for n in (1, 2):
                cmd = [str(BIN / "lmp"), "-in", "inputs/fresh.lmp", "-var", "nw", str(ns.nw), "-var", "datafile",
                       str(data), "-var", "maxsteps", str(ns.steps), "-var", "outdir", str(tmp / f"r{n}"),
                       "-var", "restartevery", str(10 * ns.steps), "-var", "dumpevery", str(10 * ns.steps),
                       "-log", "none", "-nocite"]
                if n > 1:
                    cmd = [str(BIN / "mpiexec"), "-n", str(n)] + cmd
                p = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
                if p.returncode != 0:
                    raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stdout[-2000:]}")
                t, steps = loop_time(p.stdout)
                times[n].append(t)
        sp = [a / b for a, b in zip(times[1], times[2])]
        line = (f"n_w = {ns.nw}, {ns.steps} steps of the fresh deck, {ns.repeats} interleaved repeats: 1 rank "
                f"{statistics.median(times[1]):.2f} s, 2 ranks {statistics.median(times[2]):.2f} s (medians of the "
                f"loop times); speed-up {statistics.median(sp):.2f} (paired: {', '.join(f'{s:.2f}' for s in sp)}), "
                f"parallel efficiency {50 * statistics.median(sp):.0f} %")
    print(line)
    if ns.output:
        with open(ns.output, "a") as fh:
            fh.write(line + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
