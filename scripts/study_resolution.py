#!/usr/bin/env python3
"""Speed against error over resolution (issue 7, part 1, the resolution axis; paper Fig. 4a).

    .venv/bin/python scripts/study_resolution.py [--nw 40 60 80 100 120 140 160] [--np 2]
        [--out runs/resolution] [-o docs/results_resolution.md] [--maxsteps 800000]

Runs the fresh state (inputs/fresh.lmp, Table 1) at each resolution n_w (n_f from the builder,
cells with the shipped 0.01 x0 jitter) on ``--np`` ranks until its steady state or the guard,
and records the consistency error, density fluctuation, steps to steady state, wall time and
steps per second.  Runs are cached in ``<out>/nw<N>_np<P>/`` (a rerun only computes missing
ones).  Writes a markdown report with the table and ``results_resolution.png`` (error and wall
time against resolution) beside it.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def data_file(nw: int, out: Path) -> Path:
    from cellsph.builder import cell_data_file

    return cell_data_file(nw, out)


def run(nw: int, nprocs: int, out: Path, maxsteps: int) -> Path:
    d = out / f"nw{nw}_np{nprocs}"
    if (d / "final.txt").is_file():
        return d
    d.mkdir(parents=True, exist_ok=True)
    cmd = [str(BIN / "lmp"), "-in", str(REPO / "inputs" / "fresh.lmp"), "-log", "none", "-screen", "none",
           "-nocite", "-var", "nw", str(nw), "-var", "datafile", str(data_file(nw, out)), "-var", "outdir", str(d),
           "-var", "maxsteps", str(maxsteps), "-var", "dumpevery", str(maxsteps), "-var", "restartevery",
           str(10 * maxsteps)]
    if nprocs > 1:
        cmd = [str(BIN / "mpiexec"), "-n", str(nprocs)] + cmd
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    (d / "wall_time.txt").write_text(f"{time.perf_counter() - t0:.2f}\n")
    if proc.returncode != 0:
        raise RuntimeError(f"n_w = {nw} on {nprocs} ranks failed: {proc.stdout[-500:]}")
    return d


def loop_time(log: Path) -> float:
    """LAMMPS' loop time of the (last) run in a log (s)."""
    times = re.findall(r"Loop time of ([0-9.eE+-]+) on", log.read_text())
    return float(times[-1])


def main(argv: list[str] | None = None) -> int:
    from cellsph.runner import read_final

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", type=int, nargs="+", default=[40, 60, 80, 100, 120, 140, 160])
    ap.add_argument("--np", type=int, default=2, dest="nprocs")
    ap.add_argument("--out", default="runs/resolution")
    ap.add_argument("-o", "--output", default="docs/results_resolution.md")
    ap.add_argument("--maxsteps", type=int, default=800000)
    ns = ap.parse_args(argv)
    out = Path(ns.out) if Path(ns.out).is_absolute() else REPO / ns.out
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for nw in ns.nw:
        d = run(nw, ns.nprocs, out, ns.maxsteps)
        f = read_final(d / "final.txt")
        lt = loop_time(d / "log.lammps")
        nf = int(re.search(r"n_f=(\d+)", data_file(nw, out).read_text().splitlines()[0]).group(1))
        rows.append(dict(nw=nw, nf=nf, steps=int(f["step"]), steady=int(f["steady"]), cerr=f["cerr"],
                         rhofluc=f["rhofluc"], wall=lt, sps=f["step"] / lt,
                         cost=lt / f["step"] / (nw + nf) * 1e9))
        print(f"n_w {nw:3d} n_f {nf:4d}: {int(f['step'])} steps ({'steady' if f['steady'] else 'guard'}), "
              f"error {f['cerr']:+.3f} %, density fluctuation {f['rhofluc']:.5f} %, {lt:.1f} s", flush=True)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    ax[0].plot([r["nw"] for r in rows], [abs(r["cerr"]) for r in rows], "o-")
    ax[0].set_xlabel("n_w"); ax[0].set_ylabel("|consistency error| (%)"); ax[0].set_yscale("log")
    ax[0].axhline(0.07, ls="--", c="gray", lw=0.8); ax[0].text(40, 0.075, "paper 0.07 %", fontsize=8, color="gray")
    ax[1].plot([r["nw"] for r in rows], [r["wall"] for r in rows], "s-")
    ax[1].set_xlabel("n_w"); ax[1].set_ylabel(f"wall time to steady state (s, {ns.nprocs} ranks)")
    fig.tight_layout()
    png = Path(ns.output).with_suffix(".png")
    fig.savefig(png, dpi=80)
    lines = ["# Speed against error: resolution", "",
             f"`scripts/study_resolution.py`: the fresh state (Table 1) at each resolution on {ns.nprocs} MPI ranks, "
             f"until steady or {ns.maxsteps} steps. Wall time = LAMMPS loop time.", "",
             f"![error and wall time against resolution]({png.name})", "",
             "| n_w | n_f | steps | steady | consistency error (%) | density fluctuation (%) | wall time (s) | steps/s | ns per particle-step |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['nw']} | {r['nf']} | {r['steps']} | {r['steady']} | {r['cerr']:+.3f} | {r['rhofluc']:.5f} | "
              f"{r['wall']:.1f} | {r['sps']:.0f} | {r['cost']:.0f} |" for r in rows]
    Path(ns.output).write_text("\n".join(lines) + "\n")
    print(f"wrote {ns.output} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
