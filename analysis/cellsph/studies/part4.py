"""Part 4 of the report: a tissue of cells through the nine dryness states (docs/tissue.md).

Four sweeps of ``cellsph-run-states`` at n_w = 40 per cell, Table 1 values, cold starts, each in
``<out>/tissue/<name>/`` (resumable: the runner's own progress, resume and settings checks):

* ``cell40``: the single cell, the reference of every comparison;
* ``r1``: a 7-cell tissue (one hexagonal ring around a centre cell);
* ``r1_shrink``: the same with wall contraction (``-var wallshrink`` :data:`SHRINK`);
* ``r3``: a 37-cell tissue;
* ``v19``: a disordered tissue of 19 Voronoi cells (``--voronoi 19 --tissue-seed 1``, each wall at rest
  as built, each cell its own D0 and M0).

Then ``scripts/bench_tissue.py`` (alone on the machine) for the cost per atom-step and the 1- and
2-rank scaling, its figures kept as ``<out>/tissue/bench.json``.  The section compares the cells'
medians with the single cell and, at X/X0 = 0.2, with the directions the apple-tissue measurements
give (:data:`MEASURED`), with and without wall contraction.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from .. import REPO_ROOT

BIN = Path(sys.executable).parent
NW = 40                 #: wall particles per cell of every sweep
SHRINK = "0.2"          #: wall contraction c of the r1_shrink sweep (fix cellfluid/drying shrink)
QUANT = ("A/A0", "P/P0", "R/R0", "EL/EL0", "C/C0")
#: the miniature's states and deck variables (--tiny: the numbers mean nothing)
TINY_STATES = "fresh,moisture_020"
TINY_VARS = {"maxsteps": "2000", "minsteps": "500", "check": "500", "rampsteps": "1000", "tol": "1e-4"}

#: The source of the measured directions, and what it reports for apple parenchyma cells dried at 70 C
SOURCE = ("L. Mayor, M. A. Silva, A. M. Sereno, *Microstructural changes during drying of apple slices*, "
          "Drying Technology 23 (2005) 2261-2276, doi:10.1080/07373930500212776")
#: quantity -> (what the measurements show, how a model value v moves towards it from u: 'lower' = the
#: smaller is closer, 'one' = the closer to 1, 'higher' = the larger)
MEASURED = {
    "P/P0": ("the perimeter falls with the moisture, through stage 2 (the cells shrink in size)", "lower"),
    "R/R0": ("roundness decreases only slightly", "one"),
    "C/C0": ("compactness stays constant", "one"),
    "EL/EL0": ("elongation increases, in the final stage", None),
    "A/A0": ("the area falls with the moisture; the paper's single cell follows it down to X/X0 = 0.4 and "
             "then falls more steeply (its Section 5.2)", "higher"),
}


@dataclass(frozen=True)
class Sweep:
    """One ``cellsph-run-states`` sweep of part 4."""

    name: str                         #: its directory under <out>/tissue/
    title: str
    rings: int | None                 #: hexagonal rings of the tissue; None: the single cell (or a Voronoi tissue)
    var: dict[str, str] = field(default_factory=dict)   #: deck variables (--var)
    voronoi: int | None = None        #: a disordered tissue of this many cells (seed 1)

    @property
    def tissue(self) -> bool:
        return self.rings is not None or self.voronoi is not None

    @property
    def csv(self) -> str:
        return "tissue_states.csv" if self.tissue else "states.csv"


def sweeps(tiny: bool = False) -> tuple[Sweep, ...]:
    """The sweeps of part 4 (the miniature: no 37-cell tissue, 4 disordered cells)."""
    out = (Sweep("cell40", "the single cell", None), Sweep("r1", "7 cells", 1),
           Sweep("r1_shrink", f"7 cells, wall contraction c = {SHRINK}", 1, {"wallshrink": SHRINK}))
    if tiny:
        return out + (Sweep("v4", "4 disordered cells", None, voronoi=4),)
    return out + (Sweep("r3", "37 cells", 3), Sweep("v19", "19 disordered cells (Voronoi, seed 1)", None, voronoi=19))


def sweep_dir(out: Path, sw: Sweep) -> Path:
    return Path(out) / "tissue" / sw.name


def read_rows(path: Path) -> dict[str, dict[str, str]]:
    """Rows of a runner's csv by state name ({} if it does not exist)."""
    if not path.is_file():
        return {}
    with open(path) as fh:
        return {r["state"]: r for r in csv.DictReader(fh)}


def wanted_states(tiny: bool) -> list[str]:
    from ..runs.states import STATES
    return TINY_STATES.split(",") if tiny else [s.name for s in STATES]


def complete(out: Path, sw: Sweep, tiny: bool) -> bool:
    """Whether the sweep's table holds every state it should."""
    rows = read_rows(sweep_dir(out, sw) / sw.csv)
    return all(s in rows for s in wanted_states(tiny))


def command(out: Path, sw: Sweep, tiny: bool) -> list[str]:
    cmd = [str(BIN / "cellsph-run-states"), "--nw", str(NW), "--out", str(sweep_dir(out, sw)), "--quiet"]
    if sw.rings is not None:
        cmd += ["--tissue", str(sw.rings)]
    if sw.voronoi is not None:
        cmd += ["--voronoi", str(sw.voronoi), "--tissue-seed", "1"]
    var = dict(TINY_VARS, **sw.var) if tiny else dict(sw.var)
    for k, v in var.items():
        cmd += ["--var", k, v]
    if tiny:
        cmd += ["--states", TINY_STATES]
    return cmd


def bench_command(out: Path, tiny: bool) -> list[str]:
    cmd = [sys.executable, str(REPO_ROOT / "scripts" / "bench_tissue.py"), "--nw", str(NW),
           "--json", str(Path(out) / "tissue" / "bench.json"), "-o", str(Path(out) / "tissue" / "bench.md"),
           "--steady", str(Path(out) / "tissue")]
    if tiny:
        cmd += ["--steps", "100", "--cell-steps", "500", "--repeats", "1", "--rings", "1", "--big-rings", "2",
                "--big-steps", "50", "--weak-rings", "1", "2"]
    return cmd


def run(out: Path, tiny: bool) -> list[str]:
    """Run what part 4 lacks (the sweeps, then the benchmark alone); returns the failures."""
    failed = []
    todo = [sw for sw in sweeps(tiny) if not complete(out, sw, tiny)]
    bench = not (Path(out) / "tissue" / "bench.json").is_file()
    print(f"cellsph-report: part 4: {len(sweeps(tiny))} tissue sweeps, {len(todo)} to run"
          f"{', and the tissue benchmark' if bench else ''}", flush=True)
    for sw in todo:
        print(f"cellsph-report: part 4: {sw.name} ({sw.title}): {' '.join(command(out, sw, tiny))}", flush=True)
        p = subprocess.run(command(out, sw, tiny), cwd=REPO_ROOT, capture_output=True, text=True)
        if p.returncode != 0:
            failed.append(f"{sw.name}: {(p.stderr or p.stdout).strip().splitlines()[-1:]}")
    if bench:
        p = subprocess.run(bench_command(out, tiny), cwd=REPO_ROOT, capture_output=True, text=True)
        if p.returncode != 0:
            failed.append(f"bench: {(p.stderr or p.stdout).strip().splitlines()[-1:]}")
    for f in failed:
        print(f"cellsph-report: part 4: failed: {f}", file=sys.stderr, flush=True)
    return failed


@dataclass
class Part4:
    """What part 4 read from its sweeps."""

    rows: dict[str, dict[str, dict[str, str]]]      #: sweep name -> state -> csv row
    states: list[str]                               #: the states in the runner's order
    sweeps: tuple[Sweep, ...]
    bench: dict                                     #: bench.json ({} if missing)
    pictures: dict[str, Path]                       #: sweep name -> its picture
    missing: int = 0                                #: sweeps (and the benchmark) without all their results
    stamps: tuple[str, ...] = ()                    #: the decks' and styles' hashes the states were run with
    wall: float = 0.0                               #: the states' wall times, summed (s)


def compute(out: Path, tiny: bool) -> Part4:
    sws = sweeps(tiny)
    states = wanted_states(tiny)
    rows = {sw.name: read_rows(sweep_dir(out, sw) / sw.csv) for sw in sws}
    missing = sum(1 for sw in sws if not complete(out, sw, tiny))
    bpath = Path(out) / "tissue" / "bench.json"
    bench = json.loads(bpath.read_text()) if bpath.is_file() else {}
    missing += 0 if bench else 1
    pics = {}
    for sw in sws:
        p = sweep_dir(out, sw) / ("tissue.png" if sw.tissue else "states.png")
        if p.is_file():
            pics[sw.name] = p
    stamps = set()
    for sw in sws:
        for st in rows[sw.name]:
            f = sweep_dir(out, sw) / st / "settings.json"
            if f.is_file():
                stamps.add(json.loads(f.read_text()).get("sources", "?"))
    wall = sum(float(x.get("wall_time_s") or 0.0) for t in rows.values() for x in t.values())
    return Part4(rows, states, sws, bench, pics, missing, tuple(sorted(stamps)), wall)


def _f(x: object, spec: str = ".3f") -> str:
    try:
        return format(float(x), spec)
    except (TypeError, ValueError):
        return "-"


def toward(want: str | None, model: float, ref: float) -> str:
    """How ``model`` stands against ``ref`` for a measured direction ``want`` (see :data:`MEASURED`)."""
    if want is None:
        return "-"
    if want == "one":
        a, b = abs(model - 1.0), abs(ref - 1.0)
    elif want == "lower":
        a, b = model, ref
    else:
        a, b = -model, -ref
    if abs(a - b) < 0.005:          # within the medians' third digit: no move
        return "no move"
    return "towards" if a < b else "away"


def tissue_table(t: dict[str, dict[str, str]], c: dict[str, dict[str, str]], states: Sequence[str]) -> list[str]:
    """Per state: the cells' medians (quartiles) beside the single cell's value."""
    lines = ["| state | X/X0 | " + " | ".join(f"{q} tissue | {q} cell" for q in QUANT)
             + " | tissue A/A0 | steady (tissue / cell) |",
             "|---|---|" + "---|---|" * len(QUANT) + "---|---|"]
    for k in states:
        if k not in t:
            continue
        r, rc = t[k], c.get(k, {})
        cols = " | ".join(f"{_f(r[q + '_median'])} ({_f(r[q + '_q1'])}-{_f(r[q + '_q3'])}) | {_f(rc.get(q))}"
                          for q in QUANT)
        lines.append(f"| {k} | {_f(r['X/X0'])} | {cols} | {_f(r['tissue_A/A0'])} | {r['steady']} / "
                     f"{rc.get('steady', '-')} |")
    return lines


def interior_table(t: dict[str, dict[str, str]], states: Sequence[str]) -> list[str]:
    lines = ["| state | " + " | ".join(f"{q} interior | {q} boundary" for q in QUANT) + " |",
             "|---|" + "---|---|" * len(QUANT)]
    for k in states:
        if k in t:
            r = t[k]
            lines.append(f"| {k} | " + " | ".join(f"{_f(r[q + '_interior'])} | {_f(r[q + '_boundary'])}"
                                                  for q in QUANT) + " |")
    return lines


def _kpa(v: str | float | None) -> float | None:
    """A pressure column (Pa) in kPa; None (printed '-') where a table written before it lacks it."""
    try:
        return float(v) / 1e3
    except (TypeError, ValueError):
        return None


def integrity_table(t: dict[str, dict[str, str]], states: Sequence[str]) -> list[str]:
    lines = ["| state | fluid outside its cell | fluid in another | wall in another | largest mass deviation | "
             "mean P (kPa) | median cell's P (kPa) | steps | wall time (s) |", "|---|---|---|---|---|---|---|---|---|"]
    for k in states:
        if k in t:
            r = t[k]
            lines.append(f"| {k} | {r['fluid_outside']} | {r['fluid_in_other']} | {r['wall_in_other']} | "
                         f"{_f(r['mass_deviation'], '.2e')} | {_f(float(r['Pmean_Pa']) / 1e3, '.1f')} | "
                         f"{_f(_kpa(r.get('Pcell_median_Pa')), '.1f')} | {r['steps']} | "
                         f"{_f(r.get('wall_time_s'), '.0f')} |")
    return lines


def violations(t: dict[str, dict[str, str]]) -> int:
    """Fluid particles outside their cell or in another, walls inside another cell, over all states."""
    return sum(int(r[k]) for r in t.values() for k in ("fluid_outside", "fluid_in_other", "wall_in_other"))


def comparison(r: Part4, tissue: str = "7 cells") -> list[str]:
    """X/X0 = 0.2: the single cell, the tissues with and without wall contraction, against the measured
    directions (``tissue``: the name of the ``r1`` sweep's column; a column whose sweep is absent is left out)."""
    c, t1, ts = (r.rows.get(n, {}).get("moisture_020") for n in ("cell40", "r1", "r1_shrink"))
    t3 = r.rows.get("r3", {}).get("moisture_020")
    tv = next((r.rows.get(sw.name, {}).get("moisture_020") for sw in r.sweeps if sw.voronoi), None)
    if not (c and t1):
        return [f"(X/X0 = 0.2 is missing from the single cell or the {tissue} tissue.)"]
    # (header, row of moisture_020 or None) of the optional columns
    extra = [(h, row) for h, row in ((f"{tissue}, contraction", ts), ("37 cells", t3), ("disordered", tv))
             if row is not None]
    head = ["quantity at X/X0 = 0.2", "measured", "single cell", tissue] + [h for h, _ in extra] + ["tissue vs cell"]
    if ts:
        head.append("contraction vs none")
    lines = [f"Measured directions: {SOURCE} (convective drying at 70 C, cells imaged through the drying). The "
             "values are this source's and the paper's figures only, so the comparison is of directions: does "
             "a model change move the median towards what the measurements show?", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for q, (what, want) in MEASURED.items():
        vc, v1 = float(c[q]), float(t1[q + "_median"])
        cols = [q, what, f"{vc:.3f}", f"{v1:.3f}"] + [_f(float(row[q + "_median"])) for _, row in extra]
        cols.append(toward(want, v1, vc))
        if ts:
            cols.append(toward(want, float(ts[q + "_median"]), v1))
        lines.append("| " + " | ".join(cols) + " |")
    return lines


def write(r: Part4, outdir: Path, stem: str) -> list[str]:
    """The lines of part 4; copies the pictures next to the report."""
    c = r.rows.get("cell40", {})
    lines = ["## 4. A tissue of cells", "",
             f"`cellsph-run-states --tissue` at n_w = {NW} per cell, Table 1 values, every state from the cold start; "
             "each ratio of a cell is to the same cell in the fresh state; the tissue columns are medians over its "
             "cells with the quartiles in brackets. The single cell is `cellsph-run-states --nw 40`. A state that "
             "reaches its 10^6-step guard is not steady (0 in the last column), as the single cell's stage-2 "
             "states are not.", "",
             f"The sweeps are in `{'<out>'}/tissue/` of the report's cache; every state was run with the decks and "
             f"styles that hash to {', '.join(f'`{x}`' for x in r.stamps) or '(none yet)'} (its settings.json; the "
             f"runner refuses to resume a state run with others). Wall time {r.wall:.0f} s ({r.wall / 3600:.2f} h) "
             "summed over the states' own wall times (a state that ran beside others shared the 2 cores with them).", ""]
    for sw in r.sweeps:
        if not sw.tissue:
            continue
        t = r.rows.get(sw.name, {})
        lines += [f"### {sw.title[0].upper() + sw.title[1:]}", ""]
        if not t:
            lines += ["(not run yet: `cellsph-report --parts 4` runs it)", ""]
            continue
        lines += tissue_table(t, c, r.states) + [""]
        lines += ["Interior cells (surrounded by their lamellae: docs/tissue.md) and boundary cells, medians:", ""]
        lines += interior_table(t, r.states) + [""]
        lines += [f"Integrity: {violations(t)} violations over the states (fluid outside its cell or inside "
                  "another, wall inside another cell). Mass deviation: the largest |X/X0 / target - 1| over the "
                  "cells (target: the state's X/X0 in stage 2, 1 in stage 1, where it measures how far the "
                  "turgor moved the water).", ""]
        lines += integrity_table(t, r.states) + [""]
        if sw.name in r.pictures:
            name = f"{stem}_tissue_{sw.name}.png"
            shutil.copyfile(r.pictures[sw.name], Path(outdir) / name)
            lines += [f"![{sw.title} at each state]({name})", ""]
    lines += ["### Against the apple-tissue measurements", ""] + comparison(r) + [""]
    b = r.bench
    lines += ["### Cost and scaling", ""]
    if b:
        lines += [f"`scripts/bench_tissue.py` ({b.get('repeats')} interleaved repeats, medians of LAMMPS' loop "
                  "times, alone on the machine):", "",
                  "| run | cells | atoms | ranks | us per step | ns per atom-step (x ranks) | ghosts per rank | Comm |",
                  "|---|---|---|---|---|---|---|---|"]
        for row in b.get("rows", []):
            lines.append(f"| {row['run']} | {row['cells']} | {row['atoms']} | {row['ranks']} | {row['us_step']:.1f} | "
                         f"{row['ns_atom_step']:.1f} | {row['ghosts']:.0f} | {100 * row['comm']:.1f} % |")
        lines += ["", f"* Per atom-step, the {b['cells']}-cell tissue costs **{b['ratio']:.2f}x** the single cell on "
                  f"1 rank from the built cells (cold start; paired: {', '.join(f'{x:.2f}' for x in b['ratios'])})."]
        if b.get("steady_ratio") is not None:
            lines.append(f"* From the steady fresh states of the sweeps: **{b['steady_ratio']:.2f}x** (paired: "
                         f"{', '.join(f'{x:.2f}' for x in b['steady_ratios'])}).")
        if b.get("ladder"):
            lad = ", ".join(f"{x['cells']} cells {x['ratio']:.2f}x" for x in b["ladder"])
            lines.append(f"* Cells that never meet (5 x0 apart, no lamellae), against their number: {lad}, "
                         f"{b['cells']} cells {b['apart_ratio']:.2f}x the single cell; the tissue costs "
                         f"{b['ratio'] / b['apart_ratio']:.2f}x its cells set apart (their interactions: lamellae, "
                         "wall-wall contacts, the neighbour lists of cells that touch).")
        lines += [
                  f"* Strong scaling, {b['big_atoms']} atoms: 2-rank speed-up **{b['speedup']:.2f}**, parallel "
                  f"efficiency **{100 * b['speedup'] / 2:.0f} %**.",
                  f"* Weak scaling (cells per rank fixed): efficiency **{100 * b['weak']:.0f} %**.", ""]
    else:
        lines += ["(not measured yet: `cellsph-report --parts 4` runs `scripts/bench_tissue.py`)", ""]
    return lines


def headline(r: Part4) -> str:
    """One line for the report's head."""
    bits = []
    for sw in r.sweeps:
        t = r.rows.get(sw.name, {})
        if not sw.tissue or not t:
            continue
        dev = max(float(x["mass_deviation"]) for k, x in t.items() if x["stage"] == "2") \
            if any(x["stage"] == "2" for x in t.values()) else float("nan")
        bits.append(f"{sw.title}: {len(t)} states, {violations(t)} integrity violations, stage-2 masses on target "
                    f"to {dev:.1e}")
    if r.bench:
        steady = r.bench.get("steady_ratio")
        bits.append(f"cost {r.bench['ratio']:.2f}x the single cell per atom-step"
                    + (f" ({steady:.2f}x from the steady states)" if steady is not None else "") + ", 2-rank speed-up "
                    f"{r.bench['speedup']:.2f} at {r.bench['big_atoms']} atoms")
    return "tissue: " + ("; ".join(bits) if bits else "not run")
