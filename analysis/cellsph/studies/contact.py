"""The wall-fluid contact study (``cellsph-contact``): each contact variant against the model the
study started from ('today') and the decks' defaults.

For every variant (a set of deck variables: ``contactref``, ``virtual``, a data file of another layout,
...) it runs, through :mod:`cellsph.runs.states`, the fresh state at several resolutions and the stage-2
states at one, and writes one table (Markdown and CSV) with

* the steady fresh cell's consistency error, mean and spread over the steady window, against n_w;
* whether the fresh state is stable and steady at larger time steps;
* per stage-2 state: the fraction of the wall beyond the attraction's reach (2 h0), the curvature sign
  changes, A/A0, R/R0, EL/EL0, C/C0, the steady mean and the lowest particle pressure, and whether the
  state reached steady state before the guard.

Runs are kept under ``--runs`` (one directory per variant, resolution and time step) and reused: the
runner skips finished states and resumes interrupted ones, so an interrupted study continues where it
stopped.  ``--quick`` runs a miniature (n_w = 40, short guards) to test the pipeline.
"""

from __future__ import annotations

import argparse
import csv
import math
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cellsph.measure.cell import detached_fraction
from cellsph.measure.io import Dump
from cellsph.measure.table import measure_dump
from cellsph.model.params import deck_dt, deck_stage, deck_xfrac, param

REPO = Path(__file__).resolve().parents[3]


@dataclass(frozen=True)
class Variant:
    """A contact variant: a name, the deck variables that make it, and what it changes."""

    name: str
    var: dict[str, str] = field(default_factory=dict)
    what: str = ""
    build: dict[str, str] = field(default_factory=dict)    #: cellsph-build-cell options (--layout, ...)

    def datafile(self, root: Path, nw: int) -> Path:
        """The cell this variant starts from, made by the builder with this variant's options and the
        shipped cells' jitter (kept in ``root``/data and reused)."""
        tag = "_".join(f"{k}{v}" for k, v in sorted(self.build.items())) or "default"
        path = root / "data" / f"cell_nw{nw}_{tag}.data"
        if not path.is_file():
            path.parent.mkdir(parents=True, exist_ok=True)
            cmd = [sys.executable, "-m", "cellsph.model.builder", "-o", str(path), "--nw", str(nw),
                   "--jitter", "0.01"]
            for k, v in self.build.items():
                cmd += [f"--{k}", str(v)]
            subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL)
        return path


#: the model the study started from (the decks' defaults before 2026-12-14): the square grid with equal
#: masses 0.2 x0 inside the wall, Table 1's contact strengths at every n_w, the plain SPH gradient, a
#: transfer at fixed velocities, every state from the cell as built (stage 2 without the transfer, at 1e-9 s).
#: The variants built on it name it in full, whatever the defaults now are.
LEGACY_VAR = {"sphmoment": "no", "contactscale": "no", "transfermomentum": "free", "start": "cold",
              "virtual": "yes", "r0fwratio": "1.15"}
LEGACY_BUILD = {"layout": "grid", "volumes": "uniform", "eps": "0.2"}
#: the cell of the decks' defaults since 2026-12-14 (cellsph-build-cell's defaults, inputs/params.lmp)
RINGS = {"layout": "rings", "volumes": "cells", "eps": "0.5"}
#: the decks' model since 2026-12-21 but for its contact, named in full (inputs/params.lmp)
DECKS_VAR = {"sphmoment": "yes", "contactscale": "yes", "transfermomentum": "keep", "start": "stretched",
             "contactref": "none", "r0fwratio": "1.0"}


def legacy(name: str, var: dict[str, str], what: str, build: dict[str, str] | None = None) -> Variant:
    """A variant of the study's starting model: its settings, then ``var`` and ``build`` on top."""
    return Variant(name, {**LEGACY_VAR, **var}, what, {**LEGACY_BUILD, **(build or {})})


VARIANTS: dict[str, Variant] = {v.name: v for v in [
    legacy("today", {}, "the starting model: one global r0 = 1.15 x0 for every fluid-wall pair, repelling "
           "midpoints, the square grid with equal masses"),
    legacy("ref-both", {"contactref": "both"},
           "per-pair references for repulsion and attraction (pairs within 2 h0 at the start)"),
    legacy("ref-attract", {"contactref": "attract"}, "per-pair reference for the attraction only"),
    legacy("ref-repel", {"contactref": "repel"}, "per-pair reference for the repulsion only"),
    legacy("ref-both-vattract", {"contactref": "both", "virtual": "attract"},
           "ref-both, and the virtual midpoints also attract"),
    legacy("vattract", {"virtual": "attract"}, "today's contact, and the virtual midpoints also attract"),
    legacy("ref-both-cells", {"contactref": "both"}, "ref-both on the grid with particle volumes = the "
           "areas they stand for (builder --volumes cells)", {"volumes": "cells"}),
    legacy("ref-repel-cells", {"contactref": "repel"}, "per-pair repulsion references (the global attraction "
           "band kept) on the grid with volumes = areas (builder --volumes cells)", {"volumes": "cells"}),
    legacy("ref-both-rings", {"contactref": "both"}, "ref-both on boundary-conforming rings, gap eps0 = 0.45 x0, "
           "volumes = areas (builder --layout rings --volumes cells --eps 0.45)",
           {"layout": "rings", "volumes": "cells", "eps": "0.45"}),
    legacy("cells", {}, "today's contact on the grid with particle volumes = the areas they stand for",
           {"volumes": "cells"}),
    legacy("rings", {}, "today's contact on the rings of ref-both-rings",
           {"layout": "rings", "volumes": "cells", "eps": "0.45"}),
    legacy("rings-moment", {"sphmoment": "yes"}, "today's contact on rings whose outermost lies x0/2 inside the "
           "wall line (the fluid's volume reaches the wall line), and the SPH's kernel gradient divided by its "
           "mean lattice moment (pair sph/cellfluid moment yes)", RINGS),
    legacy("rings-moment-scaled", {"sphmoment": "yes", "contactscale": "yes", "transfermomentum": "keep"},
           "rings-moment with the fluid-wall strengths scaled as x0^2 (Table 1 at n_w = 100) and a transfer "
           "that keeps the momentum: the decks' defaults from 2026-12-14 (stage 2 from the built cell, as until "
           "2026-12-15)", RINGS),
    legacy("rings-moment-scaled-vattract", {"sphmoment": "yes", "contactscale": "yes", "transfermomentum": "keep",
                                            "virtual": "attract"},
           "rings-moment-scaled, and the virtual midpoints also attract", RINGS),
    legacy("today-s2t", {"s2transfer": "yes"}, "today's contact, stage 2 with Eq. 17 on at Pi = 0 beside the ramp"),
    legacy("vattract-s2t", {"virtual": "attract", "s2transfer": "yes"},
           "vattract, and stage 2 with Eq. 17 on at Pi = 0 beside the ramp"),
    legacy("vattract-ramp2x", {"virtual": "attract", "rampsteps": "800000", "maxsteps": "1500000"},
           "vattract with the stage-2 ramp twice as long (0.8 ms; guard 1.5e6 steps): half the suction rate"),
    legacy("ref-both-vattract-s2t", {"contactref": "both", "virtual": "attract", "s2transfer": "yes"},
           "ref-both-vattract, and stage 2 with Eq. 17 on at Pi = 0 beside the ramp"),
    Variant("segment", {**DECKS_VAR, "virtual": "segment"},
            "the wall elements push the fluid along their normals below r0 = x0, the fluid-wall pairs "
            "attract beyond it (pair cellwall/lj virtual segment): the decks' defaults since 2026-12-21", RINGS),
    Variant("segment-attract", {**DECKS_VAR, "virtual": "segment/attract"},
            "segment with the attraction through the elements too and no fluid-wall pairs "
            "(virtual segment/attract)", RINGS),
]}


def run_dir(root: Path, variant: Variant, nw: int, dt: float | None = None) -> Path:
    tag = f"{variant.name}_nw{nw}" + (f"_dt{dt:g}" if dt else "")
    return root / tag


def run_states(out: Path, variant: Variant, nw: int, states: list[str], nprocs: int,
               extra: dict[str, str] | None = None, quiet: bool = True, run: bool = True) -> dict[str, dict[str, str]]:
    """Run ``states`` of one variant through ``cellsph-run-states`` into ``out``; its table rows
    (a failed state has no row).  ``run=False``: only the rows of what is there already."""
    if not run:
        table = out / "states.csv"
        return {r["state"]: r for r in csv.DictReader(open(table))} if table.is_file() else {}
    extra = {**(extra or {}), "datafile": str(variant.datafile(out.parent, nw))}
    cmd = [sys.executable, "-m", "cellsph.runs.states", "--nw", str(nw), "--np", str(nprocs),
           "--states", ",".join(states), "--out", str(out), "--no-figures"]
    if quiet:
        cmd.append("--quiet")
    for k, v in {**variant.var, **(extra or {})}.items():
        cmd += ["--var", k, str(v)]
    subprocess.run(cmd, cwd=REPO, check=False)
    table = out / "states.csv"
    if not table.is_file():
        return {}
    return {r["state"]: r for r in csv.DictReader(open(table))}


def stage2_figures(out: Path, state: str, nw: int, row: dict[str, str], variant: Variant) -> dict[str, float]:
    """Shape, wall detachment and pressures of a finished stage-2 state."""
    dump = out / state / "final.lammpstrj"
    data = variant.datafile(out.parent, nw)
    geo = measure_dump(dump, data, quiet=True)[-1]
    frame = Dump(dump).frame(-1)
    x0 = 2.0 * 0.5 * param("D0") * math.sin(math.pi / nw)
    fl = frame.types == 1
    return {
        "detached_pct": 100.0 * detached_fraction(frame, 2.0 * param("h0ratio") * x0),
        "sign_changes": float(geo["curv_sign_changes"]),
        "A/A0": float(row["A/A0"]), "R/R0": float(row["R/R0"]), "EL/EL0": float(row["EL/EL0"]),
        "C/C0": float(row["C/C0"]), "Pmean_kPa": float(row["Pmean_Pa"]) / 1e3,
        "Pmin_kPa": float(np.min(frame.pressure[fl])) / 1e3 if frame.pressure is not None else math.nan,
        "steady": float(row["steady"]), "steps": float(row["steps"]),
    }


def fresh_figures(row: dict[str, str]) -> dict[str, float]:
    return {"cerr_mean_pct": float(row["consistency_error_mean_pct"]),
            "cerr_std_pct": float(row["consistency_error_std_pct"]),
            "steady": float(row["steady"]), "steps": float(row["steps"]),
            "Pvir_over_P": float(row["Pvirial_Pa"]) / float(row["Pmean_Pa"])}


FRESH_KEYS = ("cerr_mean_pct", "cerr_std_pct", "steady", "steps", "Pvir_over_P")
STAGE2_KEYS = ("detached_pct", "sign_changes", "A/A0", "R/R0", "EL/EL0", "C/C0", "Pmean_kPa", "Pmin_kPa",
               "steady", "steps")


def keep_rows(path: Path, names: set[str]) -> tuple[dict, dict, dict]:
    """The fresh, time-step and stage-2 figures of ``names`` from an earlier report's CSV (the tables
    write_report writes), keyed as main() keys the runs' own; a time step that broke is None."""
    fresh: dict = {}
    dts: dict = {}
    stage2: dict = {}
    for r in csv.DictReader(open(path)):
        if r["variant"] not in names:
            continue
        num = lambda keys: {k: float(r[k]) for k in keys if r.get(k, "") != ""}  # noqa: E731
        if r["kind"] == "fresh":
            fresh[(r["variant"], int(r["nw"]))] = num(FRESH_KEYS)
        elif r["kind"] == "fresh-dt":
            dts[(r["variant"], float(r["dt"]))] = None if r.get("broke") else num(FRESH_KEYS)
        else:
            stage2[(r["variant"], r["kind"])] = num(STAGE2_KEYS)
    return fresh, dts, stage2


def write_report(path: Path, variants: list[Variant], fresh: dict, dts: dict, stage2: dict,
                 nws: list[int], dtlist: list[float], states: list[str], nw2: int, notes: str = "") -> None:
    """The Markdown table (and a CSV beside it) of everything measured; ``notes`` (Markdown, e.g. the
    findings read from the tables) goes after the list of variants."""
    L = ["# The wall-fluid contact: variants, the starting model ('today') and the decks' defaults", "",
         "Written by `cellsph-contact` (analysis/cellsph/studies/contact.py) from the runs it made; Table 1",
         "values, fresh cell and stage-2 states as the state decks run them (2 MPI ranks). Command:", "",
         "```", "cellsph-contact " + " ".join(sys.argv[1:]), "```", "",
         "| variant | deck variables | what it changes |", "|---|---|---|"]
    for v in variants:
        deck = ' '.join(f'{k}={x}' for k, x in v.var.items()) or '(defaults)'
        if v.build:
            deck += "; builder " + " ".join(f"--{k} {x}" for k, x in v.build.items())
        L.append(f"| {v.name} | {deck} | {v.what} |")
    if notes:
        L += ["", notes.strip()]
    L += ["", "## Consistency error of the steady fresh cell (%, mean +- spread over the steady window)", "",
          "| variant | " + " | ".join(f"n_w = {n}" for n in nws) + " |", "|---|" + "---|" * len(nws)]
    rows_csv = []
    for v in variants:
        cells = []
        for n in nws:
            f = fresh.get((v.name, n))
            if f is None:
                cells.append("-")
                continue
            s = f"{f['cerr_mean_pct']:+.3f} +- {f['cerr_std_pct']:.3f}" + ("" if f["steady"] else " (guard)")
            cells.append(s)
            rows_csv.append({"variant": v.name, "kind": "fresh", "nw": n, "dt": deck_dt({"nw": str(n), **v.var}, stage=1), **f})
        L.append(f"| {v.name} | " + " | ".join(cells) + " |")
    if dtlist:
        L += ["", f"## Larger time steps (fresh cell, n_w = {nw2}): stable and steady?", "",
              "| variant | " + " | ".join(f"dt = {d:g} s" for d in dtlist) + " |", "|---|" + "---|" * len(dtlist)]
        for v in variants:
            cells = []
            for d in dtlist:
                f = dts.get((v.name, d), "-")
                if f == "-":
                    cells.append("-")
                elif f is None:
                    cells.append("breaks")
                    rows_csv.append({"variant": v.name, "kind": "fresh-dt", "nw": nw2, "dt": d, "broke": 1})
                else:
                    cells.append(("steady" if f["steady"] else "guard") + f", {f['steps']:.0f} steps, "
                                 f"cerr {f['cerr_mean_pct']:+.3f} %")
                    rows_csv.append({"variant": v.name, "kind": "fresh-dt", "nw": nw2, "dt": d, **f})
            L.append(f"| {v.name} | " + " | ".join(cells) + " |")
    cols = ["detached_pct", "sign_changes", "A/A0", "R/R0", "EL/EL0", "C/C0", "Pmean_kPa", "Pmin_kPa", "steady"]
    L += ["", f"## Stage 2 at n_w = {nw2}", "",
          "detached: % of the wall particles with no fluid particle within 2 h0 (the attraction's reach); "
          "sign changes: of the wall polygon's curvature; Pmin: the lowest particle pressure; "
          "steady: before the 1e6-step guard; - : not run.", "",
          "| variant | state | " + " | ".join(cols) + " |", "|---|---|" + "---|" * len(cols)]
    for v in variants:
        for s in states:
            f = stage2.get((v.name, s))
            if f is None:
                L.append(f"| {v.name} | {s} | - |" + " |" * (len(cols) - 1))
                continue
            vals = [f"{f[c]:.1f}" if c in ("detached_pct", "Pmean_kPa", "Pmin_kPa") else
                    f"{f[c]:.0f}" if c in ("sign_changes",) else
                    ("yes" if f[c] else "no") if c == "steady" else f"{f[c]:.3f}" for c in cols]
            L.append(f"| {v.name} | {s} | " + " | ".join(vals) + " |")
            rows_csv.append({"variant": v.name, "kind": s, "nw": nw2, "dt": deck_dt(v.var, deck_stage(s), deck_xfrac(s)), **f})
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(L) + "\n")
    keys = sorted({k for r in rows_csv for k in r}, key=lambda k: (k not in ("variant", "kind", "nw", "dt"), k))
    with open(path.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows_csv)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="cellsph-contact", description=__doc__.splitlines()[0])
    ap.add_argument("--variants", default="today,ref-both", help="comma-separated: " + ", ".join(VARIANTS))
    ap.add_argument("--nw", default="40,60,80,100,120,140,160", help="resolutions of the fresh cell")
    ap.add_argument("--dt", default="", help="larger time steps to try on the fresh cell (e.g. 2e-9,3e-9)")
    ap.add_argument("--stage2", default="moisture_060,moisture_040,moisture_020", help="stage-2 states")
    ap.add_argument("--nw2", type=int, default=100, help="resolution of the stage-2 and time-step runs")
    ap.add_argument("--np", type=int, default=2, dest="nprocs", help="MPI ranks per run")
    ap.add_argument("--runs", default="runs/contact", help="where the runs are kept (reused when present)")
    ap.add_argument("-o", "--output", default="docs/results/contact.md", help="report (a .csv beside it)")
    ap.add_argument("--quick", action="store_true", help="a miniature: n_w = 40, short guards")
    ap.add_argument("--no-run", action="store_true", help="write the table from the runs there are; run nothing")
    ap.add_argument("--notes", default="", help="a Markdown file whose text goes into the report after the variants")
    ap.add_argument("--keep", default="", help="an earlier report's CSV: its figures stand in for the runs "
                    "that are not in --runs (variants measured before, whose runs are gone)")
    ns = ap.parse_args(argv)
    try:
        variants = [VARIANTS[v] for v in ns.variants.split(",") if v]
    except KeyError as exc:
        ap.error(f"unknown variant {exc}; known: {', '.join(VARIANTS)}")
    nws = [int(n) for n in ns.nw.split(",") if n]
    dtlist = [float(d) for d in ns.dt.split(",") if d]
    states = [s for s in ns.stage2.split(",") if s]
    extra: dict[str, str] = {}
    nw2 = ns.nw2
    if ns.quick:
        nws, nw2 = [40], 40
        extra = {"maxsteps": "30000", "rampsteps": "10000", "minsteps": "2000"}
    root = REPO / ns.runs if not Path(ns.runs).is_absolute() else Path(ns.runs)
    fresh, dts, stage2 = {}, {}, {}
    kept_names = {r["variant"] for r in csv.DictReader(open(ns.keep))} if ns.keep else set()
    for v in variants:
        run = not ns.no_run and v.name not in kept_names     # kept variants: their runs only if present
        for n in nws:
            rows = run_states(run_dir(root, v, n), v, n, ["fresh"], ns.nprocs, extra, run=run)
            if "fresh" in rows:
                fresh[(v.name, n)] = fresh_figures(rows["fresh"])
        for d in dtlist:
            rows = run_states(run_dir(root, v, nw2, d), v, nw2, ["fresh"], ns.nprocs, {**extra, "dt": f"{d:g}"},
                              run=run)
            if "fresh" in rows:
                dts[(v.name, d)] = fresh_figures(rows["fresh"])
            elif (run_dir(root, v, nw2, d) / "fresh" / "log.lammps").is_file():
                dts[(v.name, d)] = None     # ran and stopped with an error (e.g. 'Lost atoms')
        if states:
            out = run_dir(root, v, nw2)
            # the table's ratios need the fresh state of the same directory (done above when nw2 is in nws)
            rows = run_states(out, v, nw2, ["fresh"] + states, ns.nprocs, extra, run=run)
            for s in states:
                if s in rows:
                    stage2[(v.name, s)] = stage2_figures(out, s, nw2, rows[s], v)
    if ns.keep:
        kept = keep_rows(Path(ns.keep), {v.name for v in variants})
        for table, old in zip((fresh, dts, stage2), kept):
            for key, val in old.items():
                table.setdefault(key, val)
    write_report(REPO / ns.output if not Path(ns.output).is_absolute() else Path(ns.output),
                 variants, fresh, dts, stage2, nws, dtlist, states, nw2,
                 Path(ns.notes).read_text() if ns.notes else "")
    print(f"cellsph-contact: wrote {ns.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
