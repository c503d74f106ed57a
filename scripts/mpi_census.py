#!/usr/bin/env python3
"""Benchmark: where a multi-rank run of a deck synchronises, call site by call site.

Builds the PMPI shim ``scripts/mpi_census.c`` with the environment's ``mpicc``, preloads it into every
rank of ``mpiexec -n NP lmp -in DECK`` (the fresh deck by default, ``--steps`` steps from the built
cell), and reports for every MPI call site made at least once per ``--every`` steps: the function,
calls per step, and the time per step spent in it on each rank.  A blocking call's time is its latency
plus the wait for the slower rank, so the table shows both how many synchronisations a step has and
where the ranks' work is unequal.  The shim adds a timer call per MPI call and nothing else.

Usage: .venv/bin/python scripts/mpi_census.py [--np 2] [--steps 20000] [--var NAME=VALUE ...] [-o FILE]
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SHIM = REPO / "scripts" / "mpi_census.c"


def build_shim(workdir: Path) -> Path:
    """Compile the shim into ``workdir`` with the environment's MPI compiler wrapper."""
    out = workdir / "libmpicensus.so"
    mpicc = BIN / "mpicc" if (BIN / "mpicc").exists() else Path(shutil.which("mpicc") or "mpicc")
    subprocess.run([str(mpicc), "-shared", "-fPIC", "-O2", str(SHIM), "-o", str(out), "-ldl"], check=True)
    return out


def demangle(names: list[str]) -> list[str]:
    """C++ symbol names made readable (c++filt if present)."""
    filt = shutil.which("c++filt")
    if not filt:
        return names
    p = subprocess.run([filt], input="\n".join(names), capture_output=True, text=True, check=True)
    return p.stdout.splitlines()


def parse(stderr: str) -> list[tuple[int, str, int, float, str]]:
    """(rank, function, calls, seconds, symbol) of each CENSUS line."""
    rows = []
    for line in stderr.splitlines():
        m = re.match(r"CENSUS (\d+) (\w+) (\d+) ([0-9.eE+-]+) (\S+) ", line + " ")
        if m:
            rows.append((int(m[1]), m[2], int(m[3]), float(m[4]), m[5]))
    return rows


def loop_time(text: str) -> tuple[float, int]:
    """(seconds, steps) of the longest loop of a LAMMPS output."""
    loops = [(float(t), int(n)) for t, n in re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", text)]
    return max(loops, key=lambda l: l[1])


def table(rows: list[tuple[int, str, int, float, str]], steps: int, every: int, nprocs: int) -> list[str]:
    """Markdown rows: one per call site made at least once per ``every`` steps."""
    sites: dict[tuple[str, str], dict[int, tuple[int, float]]] = defaultdict(dict)
    for rank, fn, calls, sec, sym in rows:
        sites[(fn, sym)][rank] = (calls, sec)
    keep = [(k, v) for k, v in sites.items() if max(c for c, _ in v.values()) * every >= steps]
    names = demangle([sym for (_, sym), _ in keep])
    out = ["| call site | MPI function | calls per step | " + " | ".join(f"us per step, rank {r}" for r in range(nprocs)) + " |",
           "|---|---|---|" + "---|" * nprocs]
    order = sorted(range(len(keep)), key=lambda i: -sum(s for _, s in keep[i][1].values()))
    for i in order:
        (fn, _), v = keep[i]
        calls = max(c for c, _ in v.values())
        per = " | ".join(f"{1e6 * v[r][1] / steps:.1f}" if r in v else "-" for r in range(nprocs))
        out.append(f"| `{names[i].replace('LAMMPS_NS::', '')}` | {fn} | {calls / steps:.2f} | {per} |")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--deck", default="inputs/fresh.lmp")
    ap.add_argument("--np", type=int, default=2, dest="nprocs")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--every", type=int, default=10, help="list the sites called at least once per this many steps")
    ap.add_argument("--var", action="append", default=[], metavar="NAME=VALUE", help="a deck variable (repeatable)")
    ap.add_argument("-o", "--output", type=Path, help="append the result to this markdown file")
    ns = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        shim = build_shim(tmp)
        # the shim prints the sites called at least CENSUS_MIN times: once per --every steps
        cmd = [str(BIN / "mpiexec"), "-n", str(ns.nprocs), "-env", "LD_PRELOAD", str(shim),
               "-env", "CENSUS_MIN", str(max(1, ns.steps // ns.every)), str(BIN / "lmp"),
               "-in", ns.deck, "-var", "outdir", str(tmp / "run"), "-var", "maxsteps", str(ns.steps),
               "-var", "minsteps", str(ns.steps), "-var", "restartevery", str(10 * ns.steps),
               "-var", "dumpevery", str(10 * ns.steps), "-log", "none", "-nocite"]
        for v in ns.var:
            name, _, value = v.partition("=")
            cmd += ["-var", name, value]
        p = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
        t, steps = loop_time(p.stdout)
        rows = parse(p.stderr)
    lines = [f"`scripts/mpi_census.py --np {ns.nprocs} --steps {ns.steps}"
             + "".join(f" --var {v}" for v in ns.var) + f"` ({ns.deck}): LAMMPS loop {1e6 * t / steps:.1f} us per step",
             "", *table(rows, steps, ns.every, ns.nprocs), ""]
    per_rank = defaultdict(float)
    for rank, fn, calls, sec, _ in rows:
        if calls * ns.every >= steps:
            per_rank[rank] += sec
    lines.append("Time in these calls per step: " + ", ".join(
        f"rank {r} {1e6 * per_rank[r] / steps:.1f} us ({100 * per_rank[r] / t:.0f} %)" for r in sorted(per_rank)))
    text = "\n".join(lines) + "\n"
    print(text)
    if ns.output:
        with open(ns.output, "a") as fh:
            fh.write("\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
