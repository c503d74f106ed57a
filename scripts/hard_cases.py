#!/usr/bin/env python3
"""Stability on hard cases (issue 7, part 2): run a matrix of hard runs and give each a verdict.

    .venv/bin/python scripts/hard_cases.py [--out runs/hard] [-o docs/results_hard_cases.md]
        [--cases name,name] [--jobs 2] [--maxsteps 400000]

Each case is a dryness-state deck with ``-var`` overrides (1 MPI rank; ``--jobs`` cases side by
side).  A case's run is cached in ``<out>/<case>/``: a rerun only computes cases without a
``final.txt`` or ``error.txt``.  Every case is checked for: a clean LAMMPS exit, finite values,
no lost atoms, no fluid particle outside the wall polygon, no wall self-crossing, fluid mass
within 1 % of its target (stage 2), and the steady state reached before the guard.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
M0 = 1000.0 * math.pi * (75e-6) ** 2 * 100e-6


@dataclass(frozen=True)
class Case:
    name: str
    deck: str
    what: str
    var: dict[str, str] = field(default_factory=dict)
    xfrac: float | None = None      #: stage-2 target mass fraction
    nw: int = 100


CASES = [
    Case("jump_x020", "moisture_020", "X/X0 = 0.2 set at once (rho = 0.2 rho0) on the full cell", {"rampsteps": "1"}, 0.2),
    Case("jump_x010", "moisture_020", "X/X0 = 0.1 set at once on the full cell", {"xfrac": "0.1", "rampsteps": "1"}, 0.1),
    Case("ramp_x010", "moisture_020", "X/X0 = 0.1 by the decks' 0.4 ms mass ramp", {"xfrac": "0.1"}, 0.1),
    Case("lp_x2", "fresh", "fresh cell, L_p x 2", {"Lp": "5e-6"}),
    Case("lp_x5", "fresh", "fresh cell, L_p x 5", {"Lp": "1.25e-5"}),
    Case("lp_x10", "fresh", "fresh cell, L_p x 10", {"Lp": "2.5e-5"}),
    Case("lp_x20", "fresh", "fresh cell, L_p x 20", {"Lp": "5e-5"}),
    Case("lp_x50", "fresh", "fresh cell, L_p x 50", {"Lp": "1.25e-4"}),
    Case("lp_x100", "fresh", "fresh cell, L_p x 100", {"Lp": "2.5e-4"}),
    Case("lp_x200", "fresh", "fresh cell, L_p x 200", {"Lp": "5e-4"}),
    Case("stiff_8E", "moisture_020", "X/X0 = 0.2, wall stiffness 8 E", {"G": "144e6"}, 0.2),
    Case("kb_0.01", "moisture_040", "X/X0 = 0.4, bending 0.01 k_b", {"kb": "1e-13"}, 0.4),
    Case("kb_100", "moisture_040", "X/X0 = 0.4, bending 100 k_b", {"kb": "1e-9"}, 0.4),
    Case("fa_10", "moisture_040", "X/X0 = 0.4, attraction 10 f0_a", {"f0a": "2e-11"}, 0.4),
    Case("nw40", "fresh", "fresh cell, n_w = 40", {}, None, 40),
    Case("nw160", "fresh", "fresh cell, n_w = 160", {}, None, 160),
    Case("dt_2e-9", "fresh", "fresh cell, dt = 2e-9 s", {"dt": "2e-9"}),
    Case("dt_4e-9", "fresh", "fresh cell, dt = 4e-9 s (the acoustic limit 0.25 h/c)", {"dt": "4e-9"}),
    Case("dt_8e-9", "fresh", "fresh cell, dt = 8e-9 s (twice the acoustic limit)", {"dt": "8e-9"}),
]


def data_file(nw: int, out: Path) -> Path:
    from cellsph.builder import cell_data_file

    return cell_data_file(nw, out)


def run_case(c: Case, out: Path, maxsteps: int) -> None:
    d = out / c.name
    if (d / "final.txt").is_file() or (d / "error.txt").is_file():
        return
    d.mkdir(parents=True, exist_ok=True)
    var = {"nw": str(c.nw), "datafile": str(data_file(c.nw, out)), "outdir": str(d), "maxsteps": str(maxsteps),
           "dumpevery": "100000", "restartevery": str(10 * maxsteps)}
    var.update(c.var)
    cmd = [str(BIN / "lmp"), "-in", str(REPO / "inputs" / f"{c.deck}.lmp"), "-log", "none", "-screen", "none", "-nocite"]
    for k, v in var.items():
        cmd += ["-var", k, v]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    (d / "wall_time.txt").write_text(f"{time.perf_counter() - t0:.1f}\n")
    if proc.returncode != 0 or not (d / "final.txt").is_file():
        log = d / "log.lammps"
        lines = log.read_text().splitlines() if log.is_file() else []
        err = [l for l in lines if "ERROR" in l]
        (d / "error.txt").write_text((err[-1] if err else f"exit {proc.returncode}") + "\n")


def verdict(c: Case, out: Path) -> tuple[str, str]:
    """(PASS/FAIL, reason and figures) of a finished case."""
    from cellsph.runner import read_final
    from cellsph.table import measure_dump

    d = out / c.name
    wall = (d / "wall_time.txt").read_text().strip() if (d / "wall_time.txt").is_file() else "?"
    if (d / "error.txt").is_file():
        return "FAIL", f"LAMMPS stopped: {(d / 'error.txt').read_text().strip()} ({wall} s)"
    f = read_final(d / "final.txt")
    bad = [k for k, v in f.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        return "FAIL", f"non-finite {', '.join(bad)}"
    g = measure_dump(d / "final.lammpstrj", data_file(c.nw, out), quiet=True)[-1]
    problems = []
    if g["n_outside"]:
        problems.append(f"{int(g['n_outside'])} fluid outside the wall")
    if g["n_self_intersections"]:
        problems.append(f"{int(g['n_self_intersections'])} wall self-crossings")
    if c.xfrac is not None and abs(f["mass"] / (c.xfrac * M0) - 1) > 0.01:
        problems.append(f"mass {f['mass'] / (c.xfrac * M0) - 1:+.2%} off target")
    if not f["steady"]:
        problems.append(f"not steady by step {int(f['step'])}")
    figures = (f"{int(f['step'])} steps, {wall} s; D/D0 {f['D'] / 150e-6:.4f}, R {f['R']:.4f}, P {f['Pmean'] / 1e3:.2f} kPa"
               + (f", consistency error {f['cerr']:+.2f} %" if c.deck == "fresh" else ""))
    return ("FAIL" if problems else "PASS"), "; ".join(problems + [figures])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/hard", help="cache of the runs (default %(default)s)")
    ap.add_argument("-o", "--output", default="docs/results_hard_cases.md", help="report (default %(default)s)")
    ap.add_argument("--cases", default="all", help="comma-separated case names (default all)")
    ap.add_argument("--jobs", type=int, default=2, help="cases run side by side, 1 rank each (default 2)")
    ap.add_argument("--maxsteps", type=int, default=600000, help="step guard of every case (default %(default)s)")
    ns = ap.parse_args(argv)
    cases = CASES if ns.cases == "all" else [c for c in CASES if c.name in ns.cases.split(",")]
    out = (REPO / ns.out) if not Path(ns.out).is_absolute() else Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=ns.jobs) as pool:
        for c, _ in zip(cases, pool.map(lambda c: run_case(c, out, ns.maxsteps), cases)):
            print(f"done {c.name}", flush=True)
    rows = [(c, *verdict(c, out)) for c in cases]
    lines = ["# Stability on hard cases", "",
             f"`scripts/hard_cases.py` (1 rank per case, {ns.jobs} side by side, guard {ns.maxsteps} steps); "
             f"this report took {time.perf_counter() - t0:.0f} s to make (cached runs are not rerun).", "",
             "| case | what | verdict | reason and figures |", "|---|---|---|---|"]
    lines += [f"| {c.name} | {c.what} | {v} | {why} |" for c, v, why in rows]
    Path(ns.output).write_text("\n".join(lines) + "\n")
    for c, v, why in rows:
        print(f"{v}  {c.name}: {why}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
