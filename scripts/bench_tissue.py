#!/usr/bin/env python3
"""Benchmark: the cost of a tissue against the single cell, and its scaling on 1 and 2 ranks.

Every run is the fresh deck (``inputs/fresh.lmp``, the decks' defaults, cold start) for ``--steps``
steps from a built cell or tissue (``cellsph-build-tissue --jitter 0.01``, n_w = ``--nw`` per cell);
the figures are medians of LAMMPS' loop times over interleaved repeats (ratios of runs paired within
one repeat), with the halo (LAMMPS' ``Nghost`` average per rank) and the ``Comm`` share of the loop.

* **Per particle-step**: the single cell (``-var cells no``, ``--cell-steps`` steps: 30 x ``--steps``, as long a loop
  as the tissue's) against a tissue of ``--rings`` rings
  (37 cells at 3), 1 rank: loop time / (steps x atoms).
* **Apart**: the same tissue with its cells ``APART`` x0 apart and no lamellae (no interaction between
  cells): what the tissue costs beyond the atoms' count is the tissue's
  interactions if this run is cheaper, the size of the system if it is not.
* **Size ladder**: the same "apart" cells, 7, 19 and 37 of them (cold start): the cost per atom-step of
  cells that never meet, against how many there are (how much of a step's data stays in the cache).
* **Steady**: the single cell and the tissue from their steady fresh states (``--steady DIR``: the
  ``final.data`` of ``DIR/cell40/fresh`` and ``DIR/r<rings>/fresh``, the report's part-4 sweeps,
  continued as ``cellsph-run-states --chain`` continues a state, with the steady-state test off), as a
  sweep spends most of its steps: the cold start's first steps move fast and rebuild the neighbour lists
  more often.  Skipped when a sweep has not finished.
* **Strong scaling**: a tissue of about 10^5 atoms (``--big-rings``, 631 cells of n_w = 40 at 14) on
  1 and 2 ranks: speed-up and parallel efficiency (speed-up / 2).
* **Weak scaling**: ``--weak-rings`` R1 R2 (cell counts about 1:2) on 1 and on 2 ranks: efficiency =
  (per-atom time of the 1-rank run) / (per-atom-per-rank time of the 2-rank run).

Usage: .venv/bin/python scripts/bench_tissue.py [--nw 40] [--steps 2000] [--repeats 3] [--steady DIR] [-o FILE]
[--json FILE].
Never run it beside another job: timings here drift by 20-70 %.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
APART = 5.0     #: the gap (/ x0) of the "apart" tissue: beyond every cut-off (the neighbour list reaches about 3.4 x0)
BIN = Path(sys.executable).parent
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.model.builder import CellSpec  # noqa: E402
from cellsph.model.tissue import RING_BOND, TissueSpec, build_tissue, write_data  # noqa: E402
from cellsph.runs.states import chain_variables  # noqa: E402


def run(data: Path, cells: str, nw: int, steps: int, nprocs: int, out: Path,
        extra: dict[str, str] | None = None) -> dict[str, float]:
    """One fresh-deck run: loop time (s), steps, atoms, mean ghosts per rank, Comm share of the loop."""
    cmd = [str(BIN / "lmp"), "-in", "inputs/fresh.lmp", "-var", "cells", cells, "-var", "nw", str(nw),
           "-var", "datafile", str(data), "-var", "start", "cold", "-var", "outdir", str(out),
           "-var", "maxsteps", str(steps), "-var", "restartevery", str(100 * steps), "-var", "dumpevery",
           str(100 * steps), "-var", "thermoevery", str(steps), "-log", "none", "-nocite"]
    for k, v in (extra or {}).items():
        cmd += ["-var", k, v]
    if nprocs > 1:
        cmd = [str(BIN / "mpiexec"), "-n", str(nprocs)] + cmd
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stdout[-3000:]}\n{p.stderr[-1000:]}")
    text = p.stdout
    loops = [(float(t), int(n), m.end()) for m in re.finditer(
        r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", text) for t, n in [m.groups()[:2]]]
    t, n, end = max(loops, key=lambda l: l[1])
    atoms = int(re.search(r"for \d+ steps with (\d+) atoms", text[end - 200:end]).group(1))
    comm = re.compile(r"^Comm\s*\|\s*[0-9.eE+-]+\s*\|\s*([0-9.eE+-]+)", re.M).search(text, end)
    ghost = re.compile(r"^Nghost:\s*([0-9.eE+-]+) ave", re.M).search(text, end)
    return {"t": t, "steps": n, "atoms": atoms, "comm": float(comm.group(1)) / t if comm else 0.0,
            "ghost": float(ghost.group(1)) if ghost else 0.0}


def build(tmp: Path, rings: int, nw: int, gap: float | None = None) -> Path:
    """The tissue of ``rings`` rings (``gap``: its cells that far apart / x0 and without lamellae, so that
    no two cells interact)."""
    path = tmp / f"tissue_r{rings}_nw{nw}{'' if gap is None else f'_gap{gap:g}'}.data"
    if not path.is_file():
        kw = {} if gap is None else {"gap_ratio": gap, "lamella_ratio": gap + 0.5}
        t = build_tissue(TissueSpec(cell=CellSpec(n_w=nw, jitter=0.01), rings=rings, **kw))
        if gap is not None:
            # no lamellae: a long bond would lengthen pair cellwall/lj's element reach (1.5 x the longest bond)
            ring = t.bond_types == RING_BOND
            t = dataclasses.replace(t, bonds=t.bonds[ring], bond_types=t.bond_types[ring])
        write_data(t, path)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", type=int, default=40, help="wall particles per cell (default %(default)s)")
    ap.add_argument("--steps", type=int, default=2000, help="steps per run (default %(default)s)")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats (default %(default)s)")
    ap.add_argument("--cell-steps", type=int, default=0, help="steps of the single-cell runs (default 0: 30 x --steps, "
                    "so that its loop lasts about as long as the tissue's and start-up noise does not decide it)")
    ap.add_argument("--rings", type=int, default=3, help="the tissue of the per-particle comparison (3: 37 cells)")
    ap.add_argument("--big-rings", type=int, default=14, help="the strong-scaling tissue (14: 631 cells, 1.05e5 atoms "
                    "at n_w = 40)")
    ap.add_argument("--big-steps", type=int, default=300, help="steps of the strong-scaling runs (default %(default)s)")
    ap.add_argument("--weak-rings", type=int, nargs=2, default=[4, 6], help="weak scaling: the 1-rank and the "
                    "2-rank tissue (default 4 6: 61 and 127 cells)")
    ap.add_argument("--steady", type=Path, default=REPO / "runs" / "report" / "tissue",
                    help="the sweeps whose steady fresh states the 'steady' runs start from (default %(default)s)")
    ap.add_argument("-o", "--output", type=Path, help="markdown file to write")
    ap.add_argument("--json", type=Path, help="also write the figures as JSON (read by cellsph-report part 4)")
    ns = ap.parse_args(argv)
    cell_steps = ns.cell_steps or 30 * ns.steps
    ncells = lambda rr: 1 + 3 * rr * (rr + 1)  # noqa: E731
    lines = ["# A tissue's cost against the single cell, and its scaling", "",
             f"Measured {datetime.date.today().isoformat()} by `scripts/bench_tissue.py --nw {ns.nw} --steps {ns.steps} "
             f"--repeats {ns.repeats}` (the single cell {cell_steps} steps) on this machine ({len(__import__('os').sched_getaffinity(0))} usable cores): the fresh "
             "deck, cold start (the *_steady runs: from the sweeps' steady fresh states), medians of LAMMPS' loop times of interleaved runs (the script's docstring says what each "
             "run is). Ghosts: LAMMPS' `Nghost` average per rank; Comm: its share of the loop.", ""]
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        single = REPO / "inputs" / "data" / f"cell_nw{ns.nw}.data"
        if not single.is_file():
            single = build(tmp, 0, ns.nw)
        small, big = build(tmp, ns.rings, ns.nw), build(tmp, ns.big_rings, ns.nw)
        apart = build(tmp, ns.rings, ns.nw, gap=APART)
        w1, w2 = build(tmp, ns.weak_rings[0], ns.nw), build(tmp, ns.weak_rings[1], ns.nw)
        ladder = [r for r in (1, 2) if r < ns.rings]
        lad = {r: build(tmp, r, ns.nw, gap=APART) for r in ladder}
        # the steady fresh states (a state's final.data, continued as --chain continues it; tol 0: never steady)
        srcs = {"cell_steady": (ns.steady / f"cell{ns.nw}" / "fresh" / "final.data", "no"),
                "tissue_steady": (ns.steady / f"r{ns.rings}" / "fresh" / "final.data", "yes")}
        steady = all(src.is_file() and (src.parent / "final.txt").is_file() for src, _ in srcs.values())
        keys = ["cell", "tissue", "apart", "big1", "big2", "weak1", "weak2"] + [f"apart{r}" for r in ladder] + \
            (list(srcs) if steady else [])
        res: dict[str, list[dict]] = {k: [] for k in keys}
        for r in range(ns.repeats):
            res["cell"].append(run(single, "no", ns.nw, cell_steps, 1, tmp / "o"))
            res["tissue"].append(run(small, "yes", ns.nw, ns.steps, 1, tmp / "o"))
            res["apart"].append(run(apart, "yes", ns.nw, ns.steps, 1, tmp / "o"))
            for rr in ladder:
                n = ncells(rr)
                res[f"apart{rr}"].append(run(lad[rr], "yes", ns.nw, ns.steps * ncells(ns.rings) // n, 1, tmp / "o"))
            if steady:
                for key, (src, cells) in srcs.items():
                    extra = {k: v for k, v in chain_variables({}, src).items() if k not in ("datafile", "start")}
                    res[key].append(run(src, cells, ns.nw, cell_steps if cells == "no" else ns.steps, 1, tmp / "o",
                                        extra={**extra, "tol": "0"}))
            res["big1"].append(run(big, "yes", ns.nw, ns.big_steps, 1, tmp / "o"))
            res["big2"].append(run(big, "yes", ns.nw, ns.big_steps, 2, tmp / "o"))
            res["weak1"].append(run(w1, "yes", ns.nw, ns.steps, 1, tmp / "o"))
            res["weak2"].append(run(w2, "yes", ns.nw, ns.steps, 2, tmp / "o"))
            print(f"bench_tissue: repeat {r + 1}/{ns.repeats} done", flush=True)

    def per(x: dict, ranks: int = 1) -> float:      # ns per atom-step (per rank's share of the atoms)
        return 1e9 * x["t"] * ranks / (x["steps"] * x["atoms"])

    med = statistics.median
    lines += ["| run | cells | atoms | ranks | us per step | ns per atom-step (x ranks) | ghosts per rank | Comm |",
              "|---|---|---|---|---|---|---|---|"]
    table = []
    order = [("cell", 1, 1), ("tissue", ncells(ns.rings), 1)] + \
        [(f"apart{rr}", ncells(rr), 1) for rr in ladder] + [("apart", ncells(ns.rings), 1)] + \
        ([("cell_steady", 1, 1), ("tissue_steady", ncells(ns.rings), 1)] if steady else []) + \
        [("big1", ncells(ns.big_rings), 1), ("big2", ncells(ns.big_rings), 2), ("weak1", ncells(ns.weak_rings[0]), 1),
         ("weak2", ncells(ns.weak_rings[1]), 2)]
    for key, cells, ranks in order:
        v = res[key]
        table.append({"run": key, "cells": cells, "atoms": v[0]["atoms"], "ranks": ranks,
                      "us_step": med(1e6 * x["t"] / x["steps"] for x in v), "ns_atom_step": med(per(x, ranks) for x in v),
                      "ghosts": med(x["ghost"] for x in v), "comm": med(x["comm"] for x in v)})
        lines.append(f"| {key} | {cells} | {v[0]['atoms']} | {ranks} | {med(1e6 * x['t'] / x['steps'] for x in v):.1f} | "
                     f"{med(per(x, ranks) for x in v):.1f} | {med(x['ghost'] for x in v):.0f} | "
                     f"{100 * med(x['comm'] for x in v):.1f} % |")
    ratios = [per(t) / per(c) for t, c in zip(res["tissue"], res["cell"])]
    steady_ratios = [per(t) / per(c) for t, c in zip(res["tissue_steady"], res["cell_steady"])] if steady else []
    lad_rows = [{"cells": ncells(rr), "ratio": med(per(a) / per(c) for a, c in zip(res[f"apart{rr}"], res["cell"]))}
                for rr in ladder]
    apart_ratios = [per(a) / per(c) for a, c in zip(res["apart"], res["cell"])]
    lad_text = ", ".join("{}: {:.2f}x".format(x["cells"], x["ratio"]) for x in
                         lad_rows + [{"cells": ncells(ns.rings), "ratio": med(apart_ratios)}])
    speeds = [a["t"] / b["t"] for a, b in zip(res["big1"], res["big2"])]
    ratio, speed = med(ratios), med(speeds)
    weak = med(per(a) / per(b, 2) for a, b in zip(res["weak1"], res["weak2"]))
    lines += ["", f"* Per atom-step, the {ncells(ns.rings)}-cell tissue costs **{ratio:.2f}x** the single cell on 1 rank "
              f"(paired: {', '.join(f'{x:.2f}' for x in ratios)}); the same cells {APART:g} x0 apart (no two "
              f"interact): **{med(apart_ratios):.2f}x** (paired: {', '.join(f'{x:.2f}' for x in apart_ratios)}).",
              f"* Cells that never meet, against their number (cold start, / the single cell): "
              f"{lad_text}.",
              (f"* From the steady fresh states (the sweeps' `final.data`): the {ncells(ns.rings)}-cell tissue costs "
               f"**{med(steady_ratios):.2f}x** the single cell (paired: {', '.join(f'{x:.2f}' for x in steady_ratios)})."
               if steady else f"* Steady fresh states: not measured ({ns.steady} has no finished cell{ns.nw} and "
               f"r{ns.rings} fresh state)."),
              f"* Strong scaling, {res['big1'][0]['atoms']} atoms ({ncells(ns.big_rings)} cells): 2-rank speed-up "
              f"**{speed:.2f}**, parallel efficiency **{100 * speed / 2:.0f} %** (paired: "
              f"{', '.join(f'{x:.2f}' for x in speeds)}).",
              f"* Weak scaling, {ncells(ns.weak_rings[0])} cells on 1 rank against {ncells(ns.weak_rings[1])} on 2: "
              f"efficiency **{100 * weak:.0f} %**."]
    text = "\n".join(lines) + "\n"
    print(text)
    if ns.output:
        ns.output.write_text(text)
        print(f"bench_tissue: wrote {ns.output}")
    if ns.json:
        ns.json.write_text(json.dumps({"date": datetime.date.today().isoformat(), "nw": ns.nw, "steps": ns.steps,
                                       "cell_steps": cell_steps, "repeats": ns.repeats, "rows": table,
                                       "cells": ncells(ns.rings), "ratio": ratio, "ratios": ratios,
                                       "apart_ratio": med(apart_ratios), "apart_ratios": apart_ratios,
                                       "ladder": lad_rows,
                                       "steady_ratio": med(steady_ratios) if steady else None,
                                       "steady_ratios": steady_ratios,
                                       "big_atoms": res["big1"][0]["atoms"], "speedup": speed, "speedups": speeds,
                                       "weak": weak}, indent=1) + "\n")
        print(f"bench_tissue: wrote {ns.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
