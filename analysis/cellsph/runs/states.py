"""Runner of the dryness states (the README's main job), ``cellsph-run-states``.

Runs every dryness state deck ``inputs/<state>.lmp`` (stage 1: turgor 200, 150, 100, 50,
0 kPa; stage 2: X/X0 = 0.8, 0.6, 0.4, 0.2), each until its steady state (docs/decks.md), with a
progress line per state.  By default as many states run side by side as there are usable cores,
one MPI rank each, the longest expected first (``--jobs``/``--np`` set them).
An interrupted sweep resumes: a state with a ``final.txt`` is done and skipped; a state
with restart files continues from the newest one.  With ``--chain`` each state starts from
the steady output (``final.data``) of the state before it, in the order above, instead of
from the built cell.  It then writes to ``--out``:

* ``states.csv``: per state X/X0, A/A0, D/D0, P/P0, R/R0, EL/EL0, C/C0 (normalised by the
  fresh state), turgor (Pa), Z (m), consistency error (%), density fluctuation (%),
  steps, wall time (s), steady (1/0);
* ``manifest.csv`` for ``cellsph-analyse``, and through it ``states.png`` (the paper's
  Fig. 7 layout), ``snapshots.png`` (Fig. 5 layout) and ``analysis_table.csv``.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import os
import re
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from .. import REPO_ROOT, mpistack
from ..measure.format import fmt
from .cache import files_hash
from .launch import newest_restart, run_deck
from ..model.params import param


@dataclass(frozen=True)
class State:
    """One dryness state: its deck and how its X/X0 is defined."""

    name: str
    stage: int
    turgor: float                    #: P_T of the deck (Pa)
    xfrac: float | None = None       #: stage 2: the set fluid mass fraction X/X0


STATES: tuple[State, ...] = (
    State("fresh", 1, 200e3),
    State("turgor_150", 1, 150e3),
    State("turgor_100", 1, 100e3),
    State("turgor_050", 1, 50e3),
    State("turgor_000", 1, 0.0),
    State("moisture_080", 2, 0.0, 0.8),
    State("moisture_060", 2, 0.0, 0.6),
    State("moisture_040", 2, 0.0, 0.4),
    State("moisture_020", 2, 0.0, 0.2),
)

COLUMNS = ["state", "stage", "X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0", "turgor_Pa",
           "Pmean_Pa", "Z_m", "stretch", "consistency_error_pct", "density_fluctuation_pct", "steps",
           "wall_time_s", "steady", "fluid_mass_kg", "A_m2", "D_m",
           "consistency_error_mean_pct", "consistency_error_std_pct", "Pvirial_Pa",
           "PrZ_N", "wall_load_fluid_N", "wall_load_virtual_N", "wall_load_wall_N"]


def parse_values(text: str) -> dict[str, float | str]:
    """A line of alternating keys and values (the decks' ``final.txt`` format); numbers as floats."""
    tok = text.split()
    out: dict[str, float | str] = {}
    for k, v in zip(tok[0::2], tok[1::2]):
        try:
            out[k] = float(v)
        except ValueError:
            out[k] = v
    return out


def launch_problem(mpi: str, nprocs: int, data: Path, nw: int) -> str | None:
    """Why runs on ``nprocs`` ranks of MPI stack ``mpi`` from data file ``data`` cannot start (None: they
    can): the stack's problem, or a missing data file with the command that makes it."""
    problem = mpistack.run_problem(mpi, nprocs)
    if problem:
        return problem
    if not data.is_file():
        return f"no data file {data}; make it with cellsph-build-cell -o {data} --nw {nw}"
    return None


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def layout(jobs: int, nprocs: int, nstates: int, chain: bool = False,
           cores: int | None = None) -> tuple[int, int]:
    """(states side by side, ranks per state) for ``nstates`` states to run; 0 means auto: as many
    states side by side as the cores and the states allow (1 with ``chain``), then the cores shared
    out between them.  Two 1-rank states side by side beat one 2-rank state after the other on 2 cores
    (docs/decks.md, 'Using the cores')."""
    cores = cores or usable_cores()
    if jobs == 0:
        jobs = 1 if chain else max(1, min(cores // max(nprocs, 1), nstates))
    if nprocs == 0:
        nprocs = max(1, cores // jobs)
    return jobs, nprocs


def expected_cost(state: State) -> float:
    """A state's expected share of a sweep's time (rank only), from the measured sweeps: the stage-2
    states run to or near the guard and the lower X/X0 the longer a step, then turgor_000 (guard), then
    the other stage-1 states.  Side by side, the longest start first, so the last do not run alone."""
    if state.stage == 2 and state.xfrac is not None:
        return 2.0 + (1.0 - state.xfrac)
    return 1.5 if state.turgor == 0.0 else 1.0


def read_final(path: Path) -> dict[str, float | str]:
    """The ``final.txt`` line a state deck prints: alternating keys and values."""
    return parse_values(path.read_text())


def run_state(state: State, out: Path, nprocs: int, variables: dict[str, str], mpi: str | None = None,
              progress: str | None = None, position: int = 0) -> tuple[float, bool]:
    """Run (or resume) one state with MPI stack ``mpi`` (default: this environment's); returns
    (wall time of this call in s, resumed?)."""
    outdir = out / state.name
    log = outdir / "log.lammps"
    earlier = loop_time(log.read_text()) if log.is_file() else 0.0
    res = run_deck(state.name, outdir, variables, nprocs, progress=progress, position=position, mpi=mpi)
    if res.error is not None:
        raise RuntimeError(f"state {state.name} failed: {res.error}")
    # a resumed state records the time of the call that finished it and the LAMMPS loop times of the
    # calls before it, which its log.lammps (appended to by every call) holds
    wall = res.wall_s + (earlier if res.resumed else 0.0)
    (outdir / "wall_time.txt").write_text(f"{wall:.3f}\n")
    return res.wall_s, res.resumed


def loop_time(log_text: str) -> float:
    """LAMMPS' loop times (s) summed over the runs of a log (``Loop time of T on N procs ...``)."""
    return sum(float(t) for t in re.findall(r"^Loop time of ([0-9.eE+-]+) on ", log_text, re.M))


#: the files that decide a state's result besides its variables and data file
STAMP_GLOBS = ("inputs/*.lmp", "lammps-plugin/*.cpp", "lammps-plugin/*.h")
#: variables that only change what is written, not the result
OUTPUT_VARS = ("dumpevery", "restartevery", "thermoevery")


def settings_stamp(state: State, variables: dict[str, str], data_hash: str, sources: str) -> dict[str, str]:
    """What a state's result depends on: its deck, the variables passed to it, the data file's hash and
    the decks' and styles' sources' (``files_hash(STAMP_GLOBS)``).  Kept as settings.json beside the
    state's output, so that a finished or interrupted state is only reused for the same settings."""
    return {"state": state.name,
            "variables": " ".join(f"{k}={v}" for k, v in sorted(variables.items())
                                  if k not in OUTPUT_VARS and k != "datafile"),
            "data": data_hash, "sources": sources}


#: deck variables of a state that starts from another state's final.data (--chain)
CHAIN_VARS = {"propsection": "cellprops", "start": "cold"}


def chain_variables(variables: dict[str, str], source: Path) -> dict[str, str]:
    """The variables of a state that continues from the steady output ``source`` (a final.data): its
    data file, and the cell height and smoothing length the fluid had there (from the final.txt beside
    it), so that the fluid's first step is the source's last."""
    fin = read_final(source.parent / "final.txt")
    return {**variables, "datafile": str(source), **CHAIN_VARS,
            "Zstart": repr(float(fin["Z"])), "hstart": repr(float(fin["h"]))}


def _without_guard(variables: str) -> str:
    return " ".join(w for w in variables.split() if not w.startswith("maxsteps="))


def stale_reason(outdir: Path, stamp: dict[str, str]) -> str | None:
    """Why the results in ``outdir`` are not those ``stamp`` asks for (None: they are, or none exist).
    An interrupted state may resume under another guard (``maxsteps`` decides where a run stops,
    not its course); a finished one is reused only with every setting the same."""
    finished = (outdir / "final.txt").is_file()
    if not (finished or newest_restart(outdir) is not None):
        return None
    path = outdir / "settings.json"
    if not path.is_file():
        return "it has no settings.json (run by an older cellsph)"
    old = json.loads(path.read_text())
    same = (lambda k: old.get(k) == stamp[k]) if finished else \
        (lambda k: (_without_guard(old.get(k, "")) == _without_guard(stamp[k])) if k == "variables"
         else old.get(k) == stamp[k])
    diff = [k for k in stamp if not same(k)]
    if not diff:
        return None
    what = {"variables": f"variables '{old.get('variables', '')}' now '{stamp['variables']}'",
            "data": "another data file", "sources": "other decks or styles", "state": "another state"}
    return "it was run with " + ", ".join(what[k] for k in diff)


def table_rows(out: Path, states: Sequence[State]) -> list[dict[str, object]]:
    """Rows of ``states.csv``, normalised by the fresh state's steady values."""
    finals = {s.name: read_final(out / s.name / "final.txt") for s in states if (out / s.name / "final.txt").is_file()}
    if "fresh" not in finals:
        raise RuntimeError("the fresh state has no result: it is the reference of every ratio")
    ref = finals["fresh"]
    rows = []
    for s in states:
        if s.name not in finals:
            continue
        f = finals[s.name]
        turgid = s.stage == 1 and s.turgor > 0        # the consistency error needs a turgor
        x = f["mass"] / ref["mass"] if s.stage == 1 else s.xfrac
        wt = out / s.name / "wall_time.txt"
        rows.append({
            "state": s.name, "stage": s.stage, "X/X0": x,
            "A/A0": f["A"] / ref["A"], "D/D0": f["D"] / ref["D"], "P/P0": f["P"] / ref["P"],
            "R/R0": f["R"] / ref["R"], "EL/EL0": f["EL"] / ref["EL"], "C/C0": f["C"] / ref["C"],
            "turgor_Pa": s.turgor, "Pmean_Pa": f["Pmean"], "Z_m": f["Z"], "stretch": f["stretch"],
            "consistency_error_pct": f["cerr"] if turgid else "",
            "density_fluctuation_pct": f["rhofluc"], "steps": int(f["step"]),
            "wall_time_s": float(wt.read_text()) if wt.is_file() else "", "steady": int(f["steady"]),
            "fluid_mass_kg": f["mass"], "A_m2": f["A"], "D_m": f["D"],
            # over the steady-state window (decks older than these keys leave them empty)
            "consistency_error_mean_pct": f.get("cerrmean", "") if turgid else "",
            "consistency_error_std_pct": f.get("cerrstd", "") if turgid else "",
            "Pvirial_Pa": f.get("Pvir", ""),
            "PrZ_N": f.get("PrZ", ""), "wall_load_fluid_N": f.get("loadfw", ""),
            "wall_load_virtual_N": f.get("loadvm", ""), "wall_load_wall_N": f.get("loadww", ""),
        })
    return rows


def write_outputs(out: Path, rows: list[dict[str, object]], nw: int, figures: bool) -> None:
    """states.csv, manifest.csv and (through cellsph-analyse) the pictures."""
    with open(out / "states.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([fmt(r[c], ".10g") for c in COLUMNS])
    data = REPO_ROOT / "inputs" / "data" / f"cell_nw{nw}.data"
    write_manifest(out, [(r["state"], r["X/X0"], f"{r['state']}/final.lammpstrj", r["state"] == "fresh")
                         for r in rows], data, "model", figures)


def write_manifest(out: Path, runs: Sequence[tuple[object, object, str, bool]], data: Path, variant: str,
                   figures: bool = True) -> None:
    """``out/manifest.csv`` for ``cellsph-analyse`` (one row per (label, X/X0, dump relative to ``out``,
    reference?)), then, with ``figures``, ``analysis_table.csv``, ``states.png`` (Fig. 7 layout) and
    ``snapshots.png`` (Fig. 5 layout) through ``cellsph-analyse table``."""
    with open(out / "manifest.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["label", "x_over_x0", "dump", "data", "variant", "reference"])
        for label, x, dump, ref in runs:
            w.writerow([label, fmt(x, ".10g"), dump, str(data), variant, 1 if ref else 0])
    if not figures:
        return
    analyse = Path(sys.executable).parent / "cellsph-analyse"
    cmd = [str(analyse), "table", "--manifest", str(out), "-o", str(out / "analysis_table.csv"),
           "--figure", str(out / "states.png"), "--snapshots", str(out / "snapshots.png"), "--quiet"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"cellsph-analyse failed: {proc.stderr.strip()}")


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="cellsph-run-states", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output directory (default %(default)s)")
    ap.add_argument("--nw", type=int, default=100, help="wall particles n_w; inputs/data/cell_nw<N>.data "
                    "must exist (100 and 40 ship; make others with cellsph-build-cell) (default %(default)s)")
    ap.add_argument("--np", type=int, default=0, dest="nprocs", help="MPI ranks per state (default 0: the usable "
                    "cores / --jobs)")
    ap.add_argument("--jobs", type=int, default=0, help="states run side by side (default 0: as many as the usable "
                    "cores and the states left allow, 1 with --chain); on 2 cores two 1-rank states side by side "
                    "give 1.28-1.30 times the throughput of one 2-rank state after the other (docs/decks.md, "
                    "'Using the cores')")
    ap.add_argument("--states", default="all",
                    help="comma-separated state names (default: all nine, fresh first)")
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="pass -var NAME VALUE to every deck (e.g. --var maxsteps 200000)")
    ap.add_argument("--mpi", choices=mpistack.STACKS, default=mpistack.venv_stack(),
                    help="MPI stack: mpich (.venv/, the wheel) or openmpi (.venv-openmpi/, the site build of "
                    "scripts/setup_openmpi.sh) (default: this environment's, %(default)s)")
    ap.add_argument("--chain", action="store_true", help="each state starts from the steady output (final.data) "
                    "of the one before it (fresh, turgor_150, ..., turgor_000, moisture_080, ..., moisture_020), "
                    "not from the built cell; the states then run one after the other (--jobs 1)")
    ap.add_argument("--tissue", type=int, default=None, metavar="RINGS",
                    help="run a hexagonal tissue of 1 + 3 RINGS (RINGS + 1) cells instead of one cell (every "
                    "deck with -var cells yes; the tissue is built once as OUT/tissue_r<RINGS>_nw<N>.data unless "
                    "--var datafile gives one): writes tissue_states.csv, tissue_cells.csv and tissue.png "
                    "(docs/tissue.md)")
    ap.add_argument("--voronoi", type=int, default=None, metavar="CELLS",
                    help="run a disordered tissue of CELLS Voronoi cells instead (cellsph-build-tissue --arrangement "
                    "voronoi, seed --tissue-seed, built once as OUT/tissue_v<CELLS>_s<SEED>_nw<N>.data with its "
                    ".cells file; every deck with -var cells yes -var cellshape built); the outputs of --tissue")
    ap.add_argument("--tissue-seed", type=int, default=1, help="with --voronoi: the seed of its seeds (default %(default)s)")
    ap.add_argument("--fresh", action="store_true", help="discard earlier results of these states")
    ap.add_argument("--tables", action="store_true",
                    help="run nothing: write the tables (and figures) again from the finished states in --out, "
                         "whatever decks made them (after the analysis changed)")
    ap.add_argument("--no-figures", action="store_true", help="write the tables only")
    ap.add_argument("--quiet", action="store_true", help="no live progress inside a state (on a terminal a bar "
                    "per state; otherwise a line per minute with the step, the steady-state distance and the time left)")
    ns = ap.parse_args(argv)
    if ns.jobs < 0 or ns.nprocs < 0:
        print(f"cellsph-run-states: error: --jobs {ns.jobs} and --np {ns.nprocs} must be >= 1 (or 0: auto)",
              file=sys.stderr)
        return 2
    if ns.chain and ns.jobs > 1:
        print(f"cellsph-run-states: error: --chain runs each state from the one before it: --jobs {ns.jobs} "
              "must be 1", file=sys.stderr)
        return 2
    if ns.tissue is not None and ns.voronoi is not None:
        print("cellsph-run-states: error: --tissue and --voronoi are two kinds of tissue: give one", file=sys.stderr)
        return 2
    if ns.voronoi is not None and (ns.chain or ns.voronoi < 1):
        print(f"cellsph-run-states: error: --voronoi {ns.voronoi} needs CELLS >= 1 and no --chain (a tissue state "
              "starts from the built tissue)", file=sys.stderr)
        return 2
    if ns.tissue is not None and (ns.chain or ns.tissue < 0):
        print(f"cellsph-run-states: error: --tissue {ns.tissue} needs RINGS >= 0 and no --chain (a tissue state "
              "starts from the built tissue)", file=sys.stderr)
        return 2
    if ns.chain and any(k in CHAIN_VARS or k in ("datafile", "Zstart", "hstart") for k, _ in ns.var):
        print("cellsph-run-states: error: --chain sets datafile, propsection, start, Zstart and hstart itself; "
              "do not pass them with --var", file=sys.stderr)
        return 2

    names = [s.name for s in STATES]
    wanted = names if ns.states == "all" else [n.strip() for n in ns.states.split(",")]
    bad = [n for n in wanted if n not in names]
    if bad:
        print(f"cellsph-run-states: error: unknown state {bad[0]} (known: {', '.join(names)})", file=sys.stderr)
        return 2
    if "fresh" not in wanted:
        wanted = ["fresh"] + wanted  # the reference of every ratio
    states = [s for s in STATES if s.name in wanted]
    # the decks' data file: the shipped cell of this n_w, or the one passed as --var datafile
    given = dict(ns.var or []).get("datafile")
    out = Path(ns.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    variables = {"nw": str(ns.nw), **{k: v for k, v in ns.var}}
    if ns.tissue is not None:
        from .tissue import tissue_data
        data = Path(given) if given else tissue_data(out, ns.tissue, ns.nw)
        variables.update({"cells": "yes", "datafile": str(data)})
    elif ns.voronoi is not None:
        from .tissue import voronoi_data
        data = Path(given) if given else voronoi_data(out, ns.voronoi, ns.tissue_seed, ns.nw)
        variables.update({"cells": "yes", "cellshape": "built", "datafile": str(data)})
    else:
        data = Path(given) if given else REPO_ROOT / "inputs" / "data" / f"cell_nw{ns.nw}.data"
    jobs, nprocs = layout(ns.jobs, ns.nprocs, len(states), ns.chain)
    problem = launch_problem(ns.mpi, nprocs, data, ns.nw)
    if problem:
        print(f"cellsph-run-states: error: {problem}", file=sys.stderr)
        return 2

    t_all = time.perf_counter()
    if ns.tables:
        unfinished = [s.name for s in states if not (out / s.name / "final.txt").is_file()]
        if unfinished:
            print(f"cellsph-run-states: error: --tables needs every state finished; {out} has no result of "
                  f"{', '.join(unfinished)}", file=sys.stderr)
            return 2
        return write_tables(ns, out, states, data, t_all)
    data_hash = hashlib.sha256(data.read_bytes()).hexdigest()[:16]
    sources = files_hash(STAMP_GLOBS)
    todo = []

    def admit(k: int, s: State, svars: dict[str, str], shash: str) -> str | None:
        """Check state s's earlier output against its settings, record them; None, or why it cannot run."""
        outdir = out / s.name
        stamp = settings_stamp(s, svars, shash, sources)
        why = stale_reason(outdir, stamp)
        if why:
            return (f"{outdir} holds another run of {s.name}: {why}; rerun it with --fresh, or give another "
                    "--out")
        outdir.mkdir(parents=True, exist_ok=True)
        (outdir / "settings.json").write_text(json.dumps(stamp, indent=1) + "\n")
        if (outdir / "final.txt").is_file():
            print(f"[{k}/{len(states)}] {s.name:13s} done earlier, skipped", flush=True)
        return None

    for k, s in enumerate(states, 1):
        outdir = out / s.name
        if ns.fresh and outdir.exists():
            for p in outdir.iterdir():
                p.unlink()
        # a chained state's data file is its predecessor's output: checked when its turn comes
        if ns.chain and k > 1:
            todo.append((k, s))
            continue
        why = admit(k, s, variables, data_hash)
        if why:
            print(f"cellsph-run-states: error: {why}", file=sys.stderr)
            return 2
        if not (outdir / "final.txt").is_file():
            todo.append((k, s))

    if todo and (ns.jobs == 0 or ns.nprocs == 0):
        # auto: laid out for the states left to run (a resumed sweep may have one left, given all the cores)
        again = layout(ns.jobs, ns.nprocs, len(todo), ns.chain)
        if again[1] != nprocs:
            problem = launch_problem(ns.mpi, again[1], data, ns.nw)
            if problem:
                print(f"cellsph-run-states: error: {problem}", file=sys.stderr)
                return 2
        jobs, nprocs = again
    if jobs > 1:
        todo.sort(key=lambda item: expected_cost(item[1]), reverse=True)
    if todo:
        print(f"cellsph-run-states: {len(todo)} state(s) to run, {jobs} side by side on {nprocs} rank(s) each",
              flush=True)

    d0 = param("D0")
    slots = list(range(jobs))               # terminal rows of the progress bars side by side
    lock = threading.Lock()

    def one(item: tuple[int, State]) -> str | None:
        k, s = item
        svars = variables
        if ns.chain and k > 1:
            source = out / states[k - 2].name / "final.data"
            if not source.is_file():
                return f"state {s.name} continues from {source}, which the state before it did not write"
            svars = chain_variables(variables, source)
            why = admit(k, s, svars, hashlib.sha256(source.read_bytes()).hexdigest()[:16])
            if why:
                return why
            if (out / s.name / "final.txt").is_file():
                return None
        with lock:    # side by side, one line at a time
            row = slots.pop(0)
            print(f"[{k}/{len(states)}] {s.name:13s} running on {nprocs} rank(s) ...", flush=True)
        try:
            wall, resumed = run_state(s, out, nprocs, svars, ns.mpi,
                                      progress=None if ns.quiet else f"[{k}/{len(states)}] {s.name:13s}", position=row)
        except RuntimeError as exc:
            return str(exc)
        finally:
            with lock:
                slots.append(row)
        f = read_final(out / s.name / "final.txt")
        what = (f"{int(f['cells'])} cells, A/A0_init {f['AA0']:.4f}, R_min {f['Rmin']:.4f}" if "cells" in f
                else f"D/D0_init {f['D'] / d0:.4f}, R {f['R']:.4f}")
        with lock:
            print(f"[{k}/{len(states)}] {s.name:13s} {'resumed, ' if resumed else ''}{int(f['step'])} steps, "
                  f"{'steady' if f['steady'] else 'NOT steady (maxsteps)'}, {wall:.1f} s: {what}, "
                  f"P {f['Pmean'] / 1e3:.2f} kPa, mass {f['mass']:.4e} kg", flush=True)
        return None

    # the states are independent (each starts from the built cell): --jobs of them side by side;
    # chained, each needs the one before it, and the first failure ends the sweep
    if ns.chain:
        errors = []
        for item in todo:
            e = one(item)
            if e:
                errors.append(e)
                break
    else:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            errors = [e for e in pool.map(one, todo) if e]
    if errors:
        for e in errors:
            print(f"cellsph-run-states: error: {e}", file=sys.stderr)
        return 1
    return write_tables(ns, out, states, data, t_all)


def write_tables(ns: argparse.Namespace, out: Path, states: list[State], data: Path, t_all: float) -> int:
    """The sweep's tables and figures from its finished states; the command's exit code."""
    try:
        if ns.tissue is not None or ns.voronoi is not None:
            from .tissue import tissue_rows, write_tissue_outputs
            srows, crows, panels = tissue_rows(out, states, data)
            files = write_tissue_outputs(out, srows, crows, panels, figure=not ns.no_figures)
            print(f"cellsph-run-states: wrote {', '.join(p.name for p in files)} in {out} in "
                  f"{time.perf_counter() - t_all:.1f} s")
            return 0
        rows = table_rows(out, states)
        write_outputs(out, rows, ns.nw, figures=not ns.no_figures)
    except RuntimeError as exc:
        print(f"cellsph-run-states: error: {exc}", file=sys.stderr)
        return 1
    print(f"cellsph-run-states: wrote {out / 'states.csv'}"
          f"{'' if ns.no_figures else ', states.png, snapshots.png'} in {time.perf_counter() - t_all:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
