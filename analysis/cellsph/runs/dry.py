"""A continuous drying path, ``cellsph-dry``: one cell dried from the fresh state without stopping.

The path deck ``inputs/dry.lmp`` starts from the steady fresh state (``<out>/fresh``, run first with
the state decks' settings when it is not there) and lowers the turgor linearly to 0, then the fluid
mass linearly to 0.2 M0, then holds it (docs/decks.md, 'Drying path').  As the cell passes each
dryness state it writes a line of values and a dump.  This command runs (or resumes) it into
``<out>/<label>`` (``--label``, default ``dry``) and writes there

* ``dry.csv``: a row per mark, in the columns of ``states.csv`` (ratios to the fresh
  state's steady values), plus the step and time (s) of the mark;
* ``states.png`` and ``snapshots.png`` (through ``cellsph-analyse``, the state table's pictures);
* with ``--compare``, ``compare.md``: each mark beside the independent state of the same
  name from ``<out>/states.csv`` (the README's main job), and the differences.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import sys
import threading
import time
from pathlib import Path
from typing import Sequence

from .. import REPO_ROOT, mpistack
from ..measure.format import fmt
from .cache import files_hash
from .launch import run_deck
from ..model.params import param
from .states import COLUMNS, STAMP_GLOBS, STATES, chain_variables, launch_problem, parse_values, read_final, \
    run_state, settings_stamp, stale_reason, table_rows, write_manifest

#: the marks in the order the path passes them (the state deck names; the last one after the hold)
MARKS = tuple(s.name for s in STATES[1:]) + ("moisture_020_held",)
#: what a mark row adds to the state table's columns
EXTRA = ["time_s"]
#: the quantities compared with the independent states, and how (ratio columns: relative difference)
COMPARED = ["X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0", "Pmean_Pa"]


def read_marks(path: Path) -> list[dict[str, float | str]]:
    """The lines of a path's ``marks.txt`` (the final.txt format, one per mark)."""
    if not path.is_file():
        return []
    return [parse_values(line) for line in path.read_text().splitlines() if line.strip()]


def mark_rows(marks: list[dict[str, float | str]], fresh: dict[str, float | str],
              m0: float) -> list[dict[str, object]]:
    """Rows of ``dry.csv``: every mark normalised by the fresh state's steady values; X/X0 as the state
    table has it: the fresh state's mass in stage 1, the built cell's M0 (``m0``, kg) in stage 2."""
    rows = []
    for f in marks:
        stage = 1 if str(f["state"]).startswith("turgor") else 2
        rows.append({
            "state": f["state"], "stage": stage,
            "X/X0": f["mass"] / (fresh["mass"] if stage == 1 else m0),
            "A/A0": f["A"] / fresh["A"], "D/D0": f["D"] / fresh["D"], "P/P0": f["P"] / fresh["P"],
            "R/R0": f["R"] / fresh["R"], "EL/EL0": f["EL"] / fresh["EL"], "C/C0": f["C"] / fresh["C"],
            "turgor_Pa": f["PT"], "Pmean_Pa": f["Pmean"], "Z_m": f["Z"], "stretch": f["stretch"],
            "consistency_error_pct": f["cerr"] if float(f["PT"]) > 0 else "",
            "density_fluctuation_pct": f["rhofluc"], "steps": int(f["step"]), "wall_time_s": "",
            "steady": 0, "fluid_mass_kg": f["mass"], "A_m2": f["A"], "D_m": f["D"],
            "consistency_error_mean_pct": f["cerrmean"] if float(f["PT"]) > 0 else "",
            "consistency_error_std_pct": f["cerrstd"] if float(f["PT"]) > 0 else "",
            "Pvirial_Pa": f["Pvir"], "PrZ_N": f["PrZ"], "wall_load_fluid_N": f["loadfw"],
            "wall_load_virtual_N": f["loadvm"], "wall_load_wall_N": f["loadww"], "time_s": f["time"],
        })
    return rows


def write_csv(path: Path, rows: list[dict[str, object]]) -> None:
    """``dry.csv``: the state table's columns and the mark's time."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS + EXTRA)
        for r in rows:
            w.writerow([fmt(r[c], ".10g") for c in COLUMNS + EXTRA])


def write_figures(dry: Path, rows: list[dict[str, object]], nw: int, fresh_dir: str = "../fresh") -> None:
    """``manifest.csv`` of the path (the fresh state as the reference, then every mark's dump) and,
    through ``cellsph-analyse table``, ``states.png`` (the paper's Fig. 7 layout) and ``snapshots.png``
    (Fig. 5 layout) of the path."""
    runs = [("fresh", 1.0, f"{fresh_dir}/final.lammpstrj", True)]
    runs += [(r["state"], r["X/X0"], f"mark_{r['state']}.lammpstrj", False) for r in rows]
    write_manifest(dry, runs, REPO_ROOT / "inputs" / "data" / f"cell_nw{nw}.data", "path")


def compare_table(path_rows: list[dict[str, object]], state_rows: list[dict[str, object]]) -> str:
    """Markdown: each mark of the path beside the independent state of its name, and the difference
    (ratios: in percent of the state's value; the mean pressure: in kPa)."""
    states = {str(r["state"]): r for r in state_rows}
    head = "| mark | step | " + " | ".join(f"{c} path / states / diff" for c in COMPARED) + " |"
    lines = [head, "|" + "---|" * (len(COMPARED) + 2)]
    for r in path_rows:
        name = str(r["state"])
        s = states.get(name.removesuffix("_held"))
        cells = [name, str(r["steps"])]
        for c in COMPARED:
            p = float(r[c])
            if s is None:
                cells.append(f"{p:.4g}")
            elif c == "Pmean_Pa":
                q = float(s[c])
                cells.append(f"{p / 1e3:.1f} / {q / 1e3:.1f} / {(p - q) / 1e3:+.1f} kPa")
            else:
                q = float(s[c])
                cells.append(f"{p:.4f} / {q:.4f} / {100 * (p - q) / q:+.2f} %")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _progress(marks: Path, stop: threading.Event, t0: float) -> None:
    """One line per mark as the path passes it."""
    seen = 0
    while True:
        last = stop.wait(0.5)
        recs = read_marks(marks)
        for rec in recs[seen:]:
            print(f"cellsph-dry: {rec['state']:18s} step {int(rec['step']):8d}  mass {rec['mass']:.4e} kg  "
                  f"P {rec['Pmean'] / 1e3:8.2f} kPa  ({time.perf_counter() - t0:.0f} s)", flush=True)
        seen = max(seen, len(recs))
        if last:
            return


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="cellsph-dry", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output directory: the path goes to <out>/dry and starts "
                    "from <out>/fresh (default %(default)s)")
    ap.add_argument("--label", default="dry", help="the path's directory under --out, so that paths of "
                    "other rates share one fresh state (default %(default)s)")
    ap.add_argument("--nw", type=int, default=100, help="wall particles n_w (default %(default)s)")
    ap.add_argument("--np", type=int, default=2, dest="nprocs", help="MPI ranks (default %(default)s)")
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="pass -var NAME VALUE to the path deck and, if it must run, the fresh state's "
                    "(e.g. --var dryprate 0.25 --var drysteps2 800000 for a path twice as slow)")
    ap.add_argument("--mpi", choices=mpistack.STACKS, default=mpistack.venv_stack(),
                    help="MPI stack (default: this environment's, %(default)s)")
    ap.add_argument("--compare", action="store_true", help="also write <out>/<label>/compare.md against the "
                    "independent states of cellsph-run-states in --states")
    ap.add_argument("--states", default=None, help="output directory of cellsph-run-states to compare with "
                    "(default: --out)")
    ap.add_argument("--fresh", action="store_true", help="discard an earlier path (not the fresh state)")
    ap.add_argument("--no-figures", action="store_true", help="write the tables only")
    ns = ap.parse_args(argv)
    if ns.nprocs < 1:
        print(f"cellsph-dry: error: --np {ns.nprocs} must be >= 1", file=sys.stderr)
        return 2
    own = [k for k, _ in ns.var if k in ("datafile", "propsection", "start", "Zstart", "hstart", "outdir")]
    if own:
        print(f"cellsph-dry: error: the path starts from <out>/fresh and sets {own[0]} itself; do not pass it "
              "with --var", file=sys.stderr)
        return 2
    data = REPO_ROOT / "inputs" / "data" / f"cell_nw{ns.nw}.data"
    problem = launch_problem(ns.mpi, ns.nprocs, data, ns.nw)
    if problem:
        print(f"cellsph-dry: error: {problem}", file=sys.stderr)
        return 2
    out = Path(ns.out).resolve()
    variables = {"nw": str(ns.nw), **{k: v for k, v in ns.var}}
    sources = files_hash(STAMP_GLOBS)
    t0 = time.perf_counter()

    # the start: the fresh state as cellsph-run-states makes it (reused when its settings match)
    fresh = STATES[0]
    fvars = {k: v for k, v in variables.items() if not k.startswith("dry")}
    stamp = settings_stamp(fresh, fvars, hashlib.sha256(data.read_bytes()).hexdigest()[:16], sources)
    why = stale_reason(out / "fresh", stamp)
    if why:
        print(f"cellsph-dry: error: {out / 'fresh'} holds another run of fresh: {why}; give another --out",
              file=sys.stderr)
        return 2
    (out / "fresh").mkdir(parents=True, exist_ok=True)
    (out / "fresh" / "settings.json").write_text(json.dumps(stamp, indent=1) + "\n")
    if not (out / "fresh" / "final.txt").is_file():
        print(f"cellsph-dry: the fresh state first, on {ns.nprocs} rank(s) ...", flush=True)
        try:
            wall, _ = run_state(fresh, out, ns.nprocs, fvars, ns.mpi, progress="cellsph-dry: fresh")
        except RuntimeError as exc:
            print(f"cellsph-dry: error: {exc}", file=sys.stderr)
            return 1
        print(f"cellsph-dry: fresh steady in {wall:.1f} s", flush=True)
    source = out / "fresh" / "final.data"
    pvars = chain_variables(variables, source)
    if "/" in ns.label or ns.label in ("", ".", "..") or ns.label in {st.name for st in STATES}:
        print(f"cellsph-dry: error: --label {ns.label!r} must be a plain name other than a state's",
              file=sys.stderr)
        return 2
    dry = out / ns.label
    dstamp = {"deck": "dry", "variables": " ".join(f"{k}={v}" for k, v in sorted(pvars.items())
                                                   if k not in ("dumpevery", "restartevery", "thermoevery",
                                                                "datafile")),
              "data": hashlib.sha256(source.read_bytes()).hexdigest()[:16], "sources": sources}
    if ns.fresh and dry.exists():
        for p in dry.iterdir():
            p.unlink()
    old = json.loads((dry / "settings.json").read_text()) if (dry / "settings.json").is_file() else None
    if old is not None and old != dstamp:
        what = (f"variables '{old.get('variables')}' now '{dstamp['variables']}'"
                if old.get("variables") != dstamp["variables"] else "another fresh state or other decks or styles")
        print(f"cellsph-dry: error: {dry} holds a path of other settings ({what}); rerun it with --fresh, "
              "or give another --out", file=sys.stderr)
        return 2
    dry.mkdir(parents=True, exist_ok=True)
    (dry / "settings.json").write_text(json.dumps(dstamp, indent=1) + "\n")

    if not (dry / "final.txt").is_file():
        print(f"cellsph-dry: the drying path on {ns.nprocs} rank(s) ...", flush=True)
        stop = threading.Event()
        watcher = threading.Thread(target=_progress, args=(dry / "marks.txt", stop, t0), daemon=True)
        watcher.start()
        res = run_deck("dry", dry, pvars, ns.nprocs, mpi=ns.mpi)
        stop.set()
        watcher.join()
        if res.error is not None:
            print(f"cellsph-dry: error: the path failed: {res.error}", file=sys.stderr)
            return 1
        (dry / "wall_time.txt").write_text(f"{res.wall_s:.3f}\n")
        print(f"cellsph-dry: path done in {res.wall_s:.1f} s{' (resumed)' if res.resumed else ''}", flush=True)
    else:
        print(f"cellsph-dry: {dry} done earlier, tables only", flush=True)

    m0 = param("rho0") * math.pi * (0.5 * param("D0")) ** 2 * param("Z0")
    rows = mark_rows(read_marks(dry / "marks.txt"), read_final(out / "fresh" / "final.txt"), m0)
    write_csv(dry / "dry.csv", rows)
    print(f"cellsph-dry: wrote {dry / 'dry.csv'}")
    if not ns.no_figures:
        try:
            write_figures(dry, rows, ns.nw)
        except RuntimeError as exc:
            print(f"cellsph-dry: error: {exc}", file=sys.stderr)
            return 1
        print(f"cellsph-dry: wrote {dry / 'states.png'}, {dry / 'snapshots.png'}")
    if ns.compare:
        sdir = Path(ns.states).resolve() if ns.states else out
        if not (sdir / "fresh" / "final.txt").is_file():
            print(f"cellsph-dry: error: --compare needs the states of cellsph-run-states --out {sdir}",
                  file=sys.stderr)
            return 1
        (dry / "compare.md").write_text(compare_table(rows, table_rows(sdir, STATES)))
        print(f"cellsph-dry: wrote {dry / 'compare.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
