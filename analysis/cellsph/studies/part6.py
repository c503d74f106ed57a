"""Part 6 of the report: steady states in a fraction of the steps (the main job's cost and its answers).

Nothing is run here; the part reads what the runs and the benchmark wrote:

* ``docs/results/states.csv``: the README's main job (``scripts/validate_states.py`` copies it there);
* ``docs/results/cold_start.csv``: the stage-1 states started from the cell as built (``start cold``)
  and run long (``tol 1e-4``, a 2 ms guard), the reference a fast start must match
  (``cellsph-run-states --states fresh,turgor_150,turgor_100,turgor_050,turgor_000 --var start cold
  --var tol 1e-4 --var maxtime 2e-3``, its ``states.csv``);
* ``docs/results/packing.csv``: ``scripts/packing_ensemble.py`` (the same comparison over built cells of
  eight jitter seeds, each seed's cold long run against its fast start; optional);
* ``docs/results/bench_cell.csv``: ``scripts/bench_cell.py --perf --csv`` (the cost per particle-step
  against LAMMPS' ``sph/taitwater``, the profiles and the MPI stack's message costs), run with
  ``.venv/bin/python`` (the PyPI wheel with MPICH);
* ``docs/results/bench_cell_openmpi.csv``: the same run with ``.venv-openmpi/bin/python`` (the site build
  with Open MPI), shown beside it.

The criterion's derivation is computed here from the deck's constants (``inputs/params.lmp``): the ratio
of what is left to relax after a baseline to the drift the least-squares fit measures across it, for an
exponential relaxation.  The drying paths are read from

* ``docs/results/dry.csv`` and ``dry_slow4.csv``: the ``dry.csv`` of ``cellsph-dry --out DIR --compare
  --states results`` (the default rate) and of the same with ``--label dry_slow4 --var dryprate 0.125
  --var drysteps2 1600000`` (a quarter of it), copied; each mark is set against the main job's state of
  its name with the same-answer tolerances (the full tables: the page ``docs/results/dry.md``).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .. import REPO_ROOT
from ..model.params import param
from .common import md_table
from .sameanswer import EnsembleRow, compare, ensemble, fmt_diff, rows, side_by_side, tolerances_text

RESULTS = REPO_ROOT / "docs" / "results"
STATES_CSV = RESULTS / "states.csv"
COLD_CSV = RESULTS / "cold_start.csv"
BENCH_CSV = RESULTS / "bench_cell.csv"
PACKING_CSV = RESULTS / "packing.csv"
BENCH_OMPI_CSV = RESULTS / "bench_cell_openmpi.csv"
STACK_NAMES = {"mpich": "MPICH (the PyPI wheel)", "openmpi": "Open MPI (the site build)"}
#: the drying paths (label, dry.csv of cellsph-dry) in the order the part shows them
DRY_CSVS = (("the default rate", RESULTS / "dry.csv"), ("a quarter of the default rate", RESULTS / "dry_slow4.csv"))
RATIOS = (0.25, 0.5, 1.0, 2.0)      #: tau / T of the derivation's table
#: the benchmark's runs besides taitwater, taitwater/morris, cellfluid and cell that need a word
RUN_NOTES = {
    "taitwater tiled": "`sph/taitwater` with `comm_style tiled`, the decks' communication pattern (LAMMPS' "
                       "default, `brick`, is the other fluid runs')",
    "cell commstyle=brick": "the cell with `brick` instead of the decks' `tiled`, interleaved with the rest",
}

#: what a 2-rank step synchronises on (scripts/mpi_census.py), beside sph/taitwater's (also bench_cell.py's page)
EXCHANGES = ("A step of the cell on 2 ranks makes four point-to-point exchanges (LAMMPS' forward and reverse, the "
             "fluid pair's density and mass forward and its rate reverse) and two Allreduces (the neighbour check, "
             "the fluid fix's sums); a step of `taitwater` makes two and one.")


def left_over_drift(ratio: float, n: int = 100) -> float:
    """For y = exp(-t/tau) sampled at n evenly spaced points over a baseline of length T (ratio = tau/T):
    what is left to relax after the last sample, y(T), over the drift b T of the least-squares line across
    the samples (the drift the criterion bounds)."""
    t = [k / (n - 1) for k in range(n)]
    y = [math.exp(-x / ratio) for x in t]
    mt, my = sum(t) / n, sum(y) / n
    b = sum((a - mt) * (c - my) for a, c in zip(t, y)) / sum((a - mt) ** 2 for a in t)
    return y[-1] / abs(b)


@dataclass
class Result:
    """What part 6 reports."""

    states: dict[str, dict[str, str]] = field(default_factory=dict)     #: the main job by state
    cold: dict[str, dict[str, str]] = field(default_factory=dict)       #: the cold-started long runs
    bench: list[dict[str, str]] = field(default_factory=list)           #: bench_cell.csv's rows
    bench_ompi: list[dict[str, str]] = field(default_factory=list)      #: bench_cell_openmpi.csv's (optional)
    dry: dict[str, dict[str, dict[str, str]]] = field(default_factory=dict)  #: path label -> its marks
    packing: list[EnsembleRow] = field(default_factory=list)            #: packing.csv's ensemble (optional)
    seeds: list[str] = field(default_factory=list)                      #: its seeds
    missing: int = 0                                                    #: tables not found


def read_packing(path: Path) -> tuple[list[str], list[EnsembleRow]]:
    """The seeds of ``scripts/packing_ensemble.py``'s CSV and its ensemble (cold long runs the reference)."""
    by: dict[tuple[str, str], dict[str, dict[str, str]]] = {}
    with open(path) as fh:
        for row in csv.DictReader(fh):
            by.setdefault((row["seed"], row["start"]), {})[row["state"]] = row
    seeds = list(dict.fromkeys(seed for seed, _ in by))
    missing = [f"{seed} {start}" for seed in seeds for start in ("cold", "fast") if (seed, start) not in by]
    if missing:
        raise ValueError(f"{path}: no rows of {', '.join(missing)}")
    return seeds, ensemble([by[(s, "cold")] for s in seeds], [by[(s, "fast")] for s in seeds])


def compute(states_csv: Path = STATES_CSV, cold_csv: Path = COLD_CSV, bench_csv: Path = BENCH_CSV,
            dry_csvs: tuple[tuple[str, Path], ...] = DRY_CSVS, bench_ompi_csv: Path | None = BENCH_OMPI_CSV,
            packing_csv: Path | None = PACKING_CSV) -> Result:
    """Read the tables (a missing one is counted, not an error; a missing drying path, Open MPI benchmark or
    packing ensemble is left out)."""
    r = Result()
    if packing_csv is not None and Path(packing_csv).is_file():
        r.seeds, r.packing = read_packing(Path(packing_csv))
    for path, attr in ((states_csv, "states"), (cold_csv, "cold")):
        if Path(path).is_file():
            setattr(r, attr, rows(Path(path)))
        else:
            r.missing += 1
    if Path(bench_csv).is_file():
        with open(bench_csv) as fh:
            r.bench = list(csv.DictReader(fh))
    else:
        r.missing += 1
    if bench_ompi_csv is not None and Path(bench_ompi_csv).is_file():
        with open(bench_ompi_csv) as fh:
            r.bench_ompi = list(csv.DictReader(fh))
    for label, path in dry_csvs:
        if Path(path).is_file():
            r.dry[label] = rows(Path(path))
    return r


def path_against_states(marks: dict[str, dict[str, str]], states: dict[str, dict[str, str]]) \
        -> list[tuple[str, str, int, list[tuple[str, float, float, bool]]]]:
    """(mark, its state, the state's stage, the same-answer comparison) for every mark of a drying path
    that has a state of its name in the main job (the mark after the hold, ``<state>_held``, against that
    state).  The state is the reference: relative differences are of the path's value to the state's."""
    out = []
    for name, m in marks.items():
        s = states.get(name.removesuffix("_held"))
        if s is not None:
            out.append((name, s["state"], int(s["stage"]), compare(s, m)))
    return out


def _diff(k: str, x: float, y: float, stage: int) -> str:
    """y against x as the tolerances take it: absolute for stage 2's R/R0, EL/EL0, C/C0 and for the
    consistency error, relative (%) otherwise."""
    absolute = (stage == 2 and k in ("R/R0", "EL/EL0", "C/C0")) or k.startswith("cerr")
    return f"{y - x:+.3f}" if absolute else f"{100 * (y / x - 1):+.2f} %"


def _path_counts(cmp_: list[tuple[str, str, int, list[tuple[str, float, float, bool]]]]) \
        -> dict[int, tuple[int, int]]:
    """Per stage of the states: (figures within the tolerances, figures compared)."""
    out: dict[int, tuple[int, int]] = {}
    for _, _, st, c in cmp_:
        w, n = out.get(st, (0, 0))
        out[st] = (w + sum(ok for *_, ok in c), n + len(c))
    return out


def _ratio(bench: list[dict[str, str]], nprocs: int) -> dict[str, str] | None:
    return next((b for b in bench if b["kind"] == "cost" and b["run"] == "cell" and int(b["nprocs"]) == nprocs),
                None)


def _stack(bench: list[dict[str, str]]) -> str:
    """The MPI stack a benchmark table was measured with (tables without the column: the wheel's MPICH)."""
    if not bench:
        return ""
    key = bench[0].get("mpi") or "mpich"
    return STACK_NAMES.get(key, key)


def _cost_table(bench: list[dict[str, str]]) -> list[str]:
    """The cost rows of a benchmark table, by rank count and run."""
    costs = [b for b in bench if b["kind"] == "cost"]
    return md_table(["ranks", "run", "atoms", "us per step", "ns per particle-step", "/ taitwater",
                     "quartiles (range)"],
                    [[b["nprocs"], b["run"], b["atoms"], f"{float(b['us_per_step']):.1f}",
                      f"{float(b['ns_per_particle_step']):.1f}", f"{float(b['ratio']):.2f}",
                      f"{float(b['q1']):.2f}-{float(b['q3']):.2f} ({float(b['lo']):.2f}-{float(b['hi']):.2f})"]
                     for b in costs])


def _latency(bench: list[dict[str, str]]) -> dict[str, float]:
    """The stack's message costs (us per call) by name: 'p2p one-way', 'Allreduce'."""
    return {b["name"]: float(b["us_per_step"]) for b in bench if b["kind"] == "latency"}


def _by_ranks(rows_: list[dict[str, str]], label: str, cell: Callable[[dict[str, str]], str]) -> list[str]:
    """A table of bench rows by name (in their order) and rank count ('-' where a rank count lacks one)."""
    names = list(dict.fromkeys(b["name"] for b in rows_))
    ranks = sorted({b["nprocs"] for b in rows_}, key=int)
    by = {(b["nprocs"], b["name"]): b for b in rows_}
    return md_table([label] + [f"{n} rank(s)" for n in ranks],
                    [[s] + [cell(by[(n, s)]) if (n, s) in by else "-" for n in ranks] for s in names])


def headline(r: Result) -> str:
    """One line for the report's head."""
    parts = []
    if r.states:
        steady = sum(s["steady"] == "1" for s in r.states.values())
        wall = sum(float(s["wall_time_s"]) for s in r.states.values())
        parts.append(f"{steady} of {len(r.states)} states steady before the guard ({wall:.0f} s of runs)")
    if r.states and r.cold:
        _, n, bad = side_by_side(r.cold, r.states, "cold", "fast")
        parts.append(f"fast start against cold-started long runs: {n - bad} of {n} figures within the tolerances")
    if r.packing:
        parts.append(f"over {len(r.seeds)} built cells: {sum(e.within for e in r.packing)} of {len(r.packing)} "
                     "mean differences within")
    ratios = [(n, _ratio(r.bench, n)) for n in (1, 2)]
    if all(b for _, b in ratios):
        other = [_ratio(r.bench_ompi, n) for n in (1, 2)]
        parts.append("per particle-step " + " / ".join(f"{float(b['ratio']):.2f}x" for _, b in ratios)
                     + " `sph/taitwater` (1 / 2 ranks"
                     + ("; Open MPI " + " / ".join(f"{float(b['ratio']):.2f}x" for b in other) if all(other) else "")
                     + ")")
    if r.states and r.dry:
        for label, marks in r.dry.items():
            cnt = _path_counts(path_against_states(marks, r.states))
            parts.append(f"drying path ({label}) against the states: " + ", ".join(
                f"stage {st} {w} of {n} figures within" for st, (w, n) in sorted(cnt.items())))
    return "steady states: " + ("; ".join(parts) if parts else "no tables (see part 6)")


def packing_lines(r: Result) -> list[str]:
    """The same comparison over built cells of other jitter seeds (``packing.csv``)."""
    n = len(r.seeds)
    L = [f"Over {n} built cells (the fluid jittered by up to 0.01 x0 with the seeds {', '.join(r.seeds)}; the "
         "shipped cell is 12345), each seed's cold long run against its fast start (`scripts/packing_ensemble.py`, "
         "`packing.csv`; the page `docs/results/packing.md` has every seed): each quantity's mean and spread over "
         "the seeds, and the mean of the paired differences with its standard error. The spread says how well one "
         "run defines a state (the outermost fluid layer packs differently in each cell); a mean difference many "
         "standard errors from zero is systematic.", ""]
    L += md_table(["state", "quantity", "cold mean", "cold spread", "fast mean", "fast spread", "fast - cold",
                   "standard error", "within"],
                  [[e.state, e.quantity, f"{e.ref_mean:.5g}", f"{e.ref_sd:.2g}", f"{e.mean:.5g}", f"{e.sd:.2g}",
                    fmt_diff(e.diff, e.relative), fmt_diff(e.se, e.relative), "yes" if e.within else "no"]
                   for e in r.packing])
    return L + ["", f"{sum(e.within for e in r.packing)} of {len(r.packing)} mean differences are within the "
                "tolerances.", ""]


def write(r: Result) -> list[str]:
    """The part's markdown lines."""
    tol, k, base, dt_check = param("tol"), param("steadyk"), int(param("baseline")), param("checktime")
    span = (base - 1) * dt_check
    L = ["## 6. Steady states in a fraction of the steps", "",
         "The README's main job (nine states, n_w = 100) against the cold-started long runs of the same model, its "
         "criterion, the cost of a step against LAMMPS' own SPH fluid, and a cell dried without stopping against "
         "the states. The tables are read from `docs/results/states.csv`, `cold_start.csv`, `packing.csv`, "
         "`bench_cell.csv`, `dry.csv` and `dry_slow4.csv` (the module's docstring, `cellsph.studies.part6`, says "
         "how each is made).", "",
         "### The steady-state criterion", "",
         f"Every {dt_check * 1e6:g} us of model time the deck samples the fluid mass, the area and the elongation of "
         f"the wall polygon and fits a least-squares line through the last {base} samples (a baseline of "
         f"T = {span * 1e3:.3g} ms). A state is steady when, for each of the three, the drift across the baseline "
         f"plus {k:g} standard errors of it is below {tol:g} of the mean (and the r.m.s. speed below "
         f"{param('vtol'):g} m/s). Noise widens the bound and never passes a drift: the {k:g}-sigma interval of "
         "the drift must lie within the tolerance. For a relaxation y = y_inf + c exp(-t/tau) what is left after "
         "the baseline, over the drift the fit sees across it:", ""]
    L += md_table(["tau / T", "left to relax / measured drift"],
                  [[f"{x:g}", f"{left_over_drift(x, base):.3f}"] for x in RATIOS])
    L += ["", f"So a stop puts each quantity within {left_over_drift(1.0, base):.2f} x {tol:g} of its asymptote "
          "for every relaxation up to the baseline's length; a slower one (tau > T) can stop short of it. "
          "The derivation in full: [decks.md](../decks.md), 'Steady state and the guard'.", ""]
    L += ["### The fast start against cold-started long runs", ""]
    if r.states and r.cold:
        table, n, bad = side_by_side(r.cold, r.states, "cold, long", "main job")
        L += [f"Reference: each stage-1 state from the cell as built, run to a ten times tighter tolerance or a 2 ms "
              f"guard (`cold_start.csv`); the main job starts each at its Young-Laplace stretch (`start stretched`). "
              f"Tolerances: {tolerances_text()}. {n - bad} of {n} figures are within them.", ""] + table + [""]
    else:
        L += ["(not measured yet: `docs/results/states.csv` or `cold_start.csv` is missing)", ""]
    if r.packing:
        L += packing_lines(r)
    L += ["### The main job", ""]
    if r.states:
        rows_ = []
        for name, s in r.states.items():
            rows_.append([name, s["stage"], s["steps"], f"{float(s['wall_time_s']):.1f}",
                          "yes" if s["steady"] == "1" else "no (guard)"])
        wall = sum(float(s["wall_time_s"]) for s in r.states.values())
        L += md_table(["state", "stage", "steps", "wall time (s)", "steady"], rows_)
        L += ["", f"{wall:.0f} s of runs; the runner lays them out two side by side on one rank each "
              "(the README gives its wall time).", ""]
    else:
        L += ["(not measured yet)", ""]
    L += ["### Cost per particle-step against `sph/taitwater`", ""]
    costs = [b for b in r.bench if b["kind"] == "cost"]
    if costs:
        day = costs[0]["date"]
        L += [f"`scripts/bench_cell.py` on {day} with {_stack(r.bench)} ({costs[0]['repeats']} interleaved repeats "
              f"of {costs[0]['steps']} steps; medians of LAMMPS loop times; the ratio is the median of runs paired "
              "within a repeat):", ""]
        L += _cost_table(r.bench)
        names = {b["run"] for b in r.bench + r.bench_ompi if b["kind"] == "cost"}
        notes = [f"`{run}`: {what}" for run, what in RUN_NOTES.items() if run in names]
        if notes:
            L += ["", "; ".join(notes) + "."]
        secs = [b for b in r.bench if b["kind"] == "section" and b["run"] == "cell"]
        if secs:
            L += ["", "LAMMPS' timing sections of the `cell` run (us per step, % of the loop):", ""]
            L += _by_ranks(secs, "section", lambda b: f"{float(b['us_per_step']):.1f} ({float(b['pct']):.0f} %)")
        styles = [b for b in r.bench if b["kind"] == "style"]
        if styles:
            L += ["", "Per style (`perf record`, % of the CPU samples of one more `cell` run, all ranks; a rank's "
                  "waiting in MPI is its own row):", ""]
            L += _by_ranks(styles, "style", lambda b: f"{float(b['pct']):.1f} %")
        o = [b for b in r.bench_ompi if b["kind"] == "cost"]
        if o:
            L += ["", f"The same runs with {_stack(r.bench_ompi)}, `bench_cell_openmpi.csv` ({o[0]['date']}, "
                  f"{o[0]['repeats']} repeats of {o[0]['steps']} steps):", ""]
            L += _cost_table(r.bench_ompi)
        lat = [(_stack(b), _latency(b)) for b in (r.bench, r.bench_ompi) if b and _latency(b)]
        if lat:
            L += ["", "Message costs of each stack on 2 ranks (`scripts/mpi_latency.c`: a point-to-point message of "
                  f"1600 bytes one way, an Allreduce of one int). {EXCHANGES}", ""]
            L += md_table(["MPI", "point-to-point (us)", "Allreduce (us)"],
                          [[name] + [f"{d.get(k, float('nan')):.2f}" for k in ("p2p one-way", "Allreduce")]
                           for name, d in lat])
        L += ["", "The history of these figures and what was tried: [bench_cell.md](bench_cell.md).", ""]
    else:
        L += ["(not measured yet: `scripts/bench_cell.py --perf --csv docs/results/bench_cell.csv`)", ""]
    L += ["### The drying path", ""]
    L += ["One cell dried without stopping (`cellsph-dry`: the turgor falls linearly to 0, then the mass to 0.2 M0, "
          "then a hold), each mark where it passes a state beside the main job's state of that name, with the "
          f"tolerances above ({tolerances_text()}; the consistency error where the path's turgor is above 0). The "
          "path's value is a moving state's: a figure beyond the tolerance says that the shape there depends on the "
          "way it was reached, at that rate. The full tables and the figures: [dry.md](dry.md).", ""]
    if r.states and r.dry:
        for label, marks in r.dry.items():
            cmp_ = path_against_states(marks, r.states)
            cnt = _path_counts(cmp_)
            L += [f"Path at {label}: " + "; ".join(f"stage {st}: {w} of {n} figures within"
                                                       for st, (w, n) in sorted(cnt.items())) + ".", ""]
            L += md_table(["mark", "step", "within", "beyond the tolerances (path against state)"],
                          [[name, marks[name]["steps"], f"{sum(ok for *_, ok in c)} of {len(c)}",
                            ", ".join(f"{k} {_diff(k, x, y, st)}" for k, x, y, ok in c if not ok) or "-"]
                           for name, _, st, c in cmp_])
            L += [""]
    else:
        L += ["(not measured yet: `docs/results/dry.csv`, `dry_slow4.csv` or `states.csv` is missing)", ""]
    return L
