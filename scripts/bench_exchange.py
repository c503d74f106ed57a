#!/usr/bin/env python3
"""Benchmark: what the fluid pair's own two exchanges cost on 2 ranks, against an atom style that would carry them.

A step of the cell on 2 ranks makes four point-to-point exchanges where ``sph/taitwater`` makes two:
besides LAMMPS' forward (x, v) and reverse (f), pair sph/cellfluid forwards each atom's density and mass
and sends the density rate back.  ``sph/taitwater`` needs neither, because atom style ``sph`` puts rho in
LAMMPS' forward exchange and drho in its reverse one.  This script measures whether the cell would gain
from the same, on the steady fresh cell (``inputs/fresh.lmp`` from its steady state, as
``scripts/bench_cell.py`` times it), four runs interleaved and repeated:

* ``angle``: the deck as shipped (``atom_style angle``; rho and rmass in fix property/atom);
* ``hybrid``: ``atom_style hybrid angle sph`` (the data file rewritten to that style, the decks copied
  with only that line changed).  The pair still keeps its own density, so what this adds is the
  atom style's cost: LAMMPS' exchanges carry sph's rho, esph and vest forward and drho, desph back;
* ``no exchange``: a scratch build of the plugin whose pair skips its own forward and reverse exchange
  (the source patched in a temporary copy).  Not physics: the ghosts keep the density and mass of their
  last neighbour build and their density rates are lost; it is the cost of the step without the two;
* ``hybrid, no exchange``: both, the best an atom style carrying the density could do (it would still
  need the per-atom mass on the ghosts, which no atom style with bonds forwards every step).

Medians of LAMMPS' loop times; ratios to ``angle`` are medians of runs paired within one repeat, with
quartiles and range.  On 1 rank the two styles have no ghosts to exchange (boundary f f p), so
``--nprocs 1 2`` shows the atom style's own cost there.

Usage: .venv/bin/python scripts/bench_exchange.py [--steps 5000] [--repeats 10] [--nprocs 2]
[--commstyle brick|tiled] [-o docs/results/bench_exchange.md].  Never run it beside another job: timings here drift by 20-70 %.
"""

from __future__ import annotations

import argparse
import datetime
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_cell import cell_cmd, loop_of, run, steady_start  # noqa: E402
from cellsph.mpistack import NAMES, run_problem, venv_stack  # noqa: E402

#: the pair's two exchanges in lammps-plugin/pair_sph_cellfluid.cpp, each exactly once
EXCHANGE_LINES = ("  comm->forward_comm(this);\n", "  if (newton_pair) comm->reverse_comm(this);\n")
ATOM_STYLE_LINE = "atom_style      angle\n"
RUNS = ("angle", "hybrid", "no exchange", "hybrid, no exchange")


def without_exchanges(source: str) -> str:
    """pair_sph_cellfluid.cpp with its forward and reverse exchange taken out (each must occur once)."""
    for line in EXCHANGE_LINES:
        if source.count(line) != 1:
            raise ValueError(f"pair_sph_cellfluid.cpp: expected the line {line.strip()!r} once, found it "
                             f"{source.count(line)} times (the source changed: update bench_exchange.py)")
        source = source.replace(line, "  // (bench_exchange.py: exchange removed)\n")
    return source


def hybrid_data(text: str) -> str:
    """A data file of atom style angle rewritten for ``atom_style hybrid angle sph``.

    Atoms lines ``id mol type x y z [ix iy iz]`` become ``id type x y z mol rho esph cv [ix iy iz]``
    (sph's rho 0, esph 0, cv 1: the pair does not read them); every other section is kept."""
    out, in_atoms = [], False
    for line in text.splitlines():
        if line.startswith("Atoms"):
            out.append("Atoms # hybrid")
            in_atoms = True
            continue
        if line[:1].isalpha():
            in_atoms = False
        tok = line.split()
        if in_atoms and tok:
            if len(tok) not in (6, 9):
                raise ValueError(f"Atoms line {line!r}: expected 6 or 9 fields of atom style angle")
            out.append(" ".join([tok[0], tok[2], *tok[3:6], tok[1], "0", "0", "1", *tok[6:]]))
            continue
        out.append(line)
    return "\n".join(out) + "\n"


def hybrid_decks(dest: Path) -> Path:
    """A copy of inputs/ (as ``dest/inputs``) whose set-up declares the hybrid atom style; returns ``dest``."""
    shutil.copytree(REPO / "inputs", dest / "inputs")
    setup = dest / "inputs" / "cell_setup.lmp"
    text = setup.read_text()
    if text.count(ATOM_STYLE_LINE) != 1:
        raise ValueError(f"{setup}: expected the line {ATOM_STYLE_LINE.strip()!r} once")
    setup.write_text(text.replace(ATOM_STYLE_LINE, "atom_style      hybrid angle sph\n"))
    return dest


def build_plugin(tmp: Path) -> Path:
    """Build the plugin without the pair's exchanges in ``tmp``; returns the directory holding it."""
    src, plug = tmp / "src", tmp / "plugin"
    (src / "lammps-plugin").mkdir(parents=True)
    shutil.copy(REPO / "CMakeLists.txt", src)
    for f in (REPO / "lammps-plugin").iterdir():
        shutil.copy(f, src / "lammps-plugin")
    pair = src / "lammps-plugin" / "pair_sph_cellfluid.cpp"
    pair.write_text(without_exchanges(pair.read_text()))
    for cmd in (["cmake", "-S", str(src), "-B", str(tmp / "build"), f"-DCELLSPH_PYTHON={sys.executable}",
                 "-DCMAKE_BUILD_TYPE=Release", f"-DCELLSPH_PLUGIN_DIR={plug}"],
                ["cmake", "--build", str(tmp / "build"), "-j", "2"]):
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"bench_exchange: {' '.join(cmd)} failed:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    return plug


def timed(cmd: list[str], nprocs: int, cwd: Path, plugin: Path | None) -> tuple[float, int]:
    """Loop time (s) and steps of one run of ``cmd`` on ``nprocs`` ranks in ``cwd`` (with the plugin of
    directory ``plugin``, else the environment's)."""
    env = dict(os.environ, CELLSPH_PLUGIN_DIR=str(plugin)) if plugin else None
    t, steps, _ = loop_of(run(cmd, nprocs, cwd=cwd, env=env))
    return t, steps


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="timed steps per run (default %(default)s)")
    ap.add_argument("--repeats", type=int, default=10, help="interleaved repeats (default %(default)s)")
    ap.add_argument("--nprocs", type=int, nargs="+", default=[2], help="MPI rank counts (default 2)")
    ap.add_argument("--commstyle", default="", help="LAMMPS comm_style of every run (-var commstyle; default: "
                    "the decks', tiled; docs/results/bench_exchange.md was measured with brick)")
    ap.add_argument("-o", "--output", help="markdown page to write (default: print only)")
    ns = ap.parse_args(argv)
    stack = venv_stack()
    problem = run_problem(stack, max(ns.nprocs))
    if problem:
        ap.error(problem)
    day = datetime.date.today().isoformat()
    lines = ["# The fluid pair's own exchanges against an atom style that carries the density", "",
             f"Measured {day} by `scripts/bench_exchange.py --steps {ns.steps} --repeats {ns.repeats} --nprocs "
             f"{' '.join(map(str, ns.nprocs))}{' --commstyle ' + ns.commstyle if ns.commstyle else ''}` with "
             f"{NAMES[stack]} (comm_style {ns.commstyle or 'of the decks'}) on the steady fresh cell (n_w = 100); the "
             "script's docstring says what each run is. Medians of LAMMPS loop times; ratios to `angle` (the "
             "decks as shipped) are medians of runs paired within one repeat, with quartiles and range.", ""]
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        start = steady_start(tmp)
        (tmp / "hybrid.data").write_text(hybrid_data(start.read_text()))
        hyb = hybrid_decks(tmp / "hybrid")
        plugin = build_plugin(tmp / "noexch")
        setups = {"angle": (REPO, start, None), "hybrid": (hyb, tmp / "hybrid.data", None),
                  "no exchange": (REPO, start, plugin), "hybrid, no exchange": (hyb, tmp / "hybrid.data", plugin)}
        for n in ns.nprocs:
            cost: dict[str, list[float]] = {k: [] for k in RUNS}
            for _ in range(ns.repeats):
                for k, (cwd, data, plug) in setups.items():
                    extra = ["-var", "commstyle", ns.commstyle] if ns.commstyle else []
                    t, steps = timed(cell_cmd(data, tmp / f"out{n}", ns.steps) + extra, n, cwd, plug)
                    cost[k].append(t / steps)
            lines += [f"## {n} MPI rank{'s' if n > 1 else ''}", "",
                      "| run | us per step | / angle | paired ratios: quartiles (range) |", "|---|---|---|---|"]
            for k, v in cost.items():
                pairs = sorted(a / b for a, b in zip(v, cost["angle"]))
                q = statistics.quantiles(pairs, n=4) if len(pairs) > 1 else [pairs[0]] * 3
                lines.append(f"| {k} | {statistics.median(v) * 1e6:.1f} | {statistics.median(pairs):.3f} | "
                             f"{q[0]:.3f}-{q[2]:.3f} ({pairs[0]:.3f}-{pairs[-1]:.3f}) |")
            lines.append("")
            print("\n".join(lines[-len(cost) - 4:]), flush=True)
    if ns.output:
        Path(ns.output).write_text("\n".join(lines) + "\n")
        print(f"bench_exchange: wrote {ns.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
