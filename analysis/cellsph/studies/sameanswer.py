"""The same-answer check of two state tables (``states.csv`` of two ``cellsph-run-states`` outputs).

The tolerances are those a faster way of reaching a state must meet against a reference run of the
same model: stage 1 X/X0, A/A0, D/D0, P/P0, R/R0 within 0.1 % (relative), the consistency error
(steady-window mean) within 0.05 percentage points; stage 2 A/A0, D/D0, P/P0 within 1 %, R/R0, EL/EL0,
C/C0 within 0.02 (absolute).  Used by ``scripts/compare_states.py`` (a page of two runs), the stage-2
studies and part 6 of the report; :func:`ensemble` is the same check over realizations of the built cell
(jitter seeds), paired by seed (``scripts/packing_ensemble.py``, part 6).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

REL1 = ("X/X0", "A/A0", "D/D0", "P/P0", "R/R0")          #: stage 1, relative tolerance TOL1
REL2 = ("A/A0", "D/D0", "P/P0")                           #: stage 2, relative tolerance TOL2
ABS2 = ("R/R0", "EL/EL0", "C/C0")                         #: stage 2, absolute tolerance TOLABS2
TOL1, TOL2, TOLABS2, TOLCERR = 1e-3, 1e-2, 0.02, 0.05


def rows(path: Path) -> dict[str, dict[str, str]]:
    """The rows of a state table by state name: ``path`` is an output directory (its ``states.csv``) or the
    CSV file itself."""
    path = Path(path)
    with open(path / "states.csv" if path.is_dir() else path) as fh:
        return {r["state"]: r for r in csv.DictReader(fh)}


def compare(a: dict[str, str], b: dict[str, str]) -> list[tuple[str, float, float, bool]]:
    """(quantity, a, b, within tolerance) for one state."""
    out = []
    stage = int(a["stage"])
    for k in (REL1 if stage == 1 else REL2):
        x, y = float(a[k]), float(b[k])
        out.append((k, x, y, abs(y / x - 1.0) <= (TOL1 if stage == 1 else TOL2)))
    if stage == 2:
        for k in ABS2:
            x, y = float(a[k]), float(b[k])
            out.append((k, x, y, abs(y - x) <= TOLABS2))
    ca, cb = a.get("consistency_error_mean_pct", ""), b.get("consistency_error_mean_pct", "")
    if ca and cb:
        out.append(("cerr (%)", float(ca), float(cb), abs(float(cb) - float(ca)) <= TOLCERR))
    return out


def tolerances_text() -> str:
    """The tolerances in words, as the pages state them."""
    return (f"stage 1 X/X0, A/A0, D/D0, P/P0, R/R0 within {100 * TOL1:g} %, the consistency error (steady-window "
            f"mean) within {TOLCERR} points; stage 2 A/A0, D/D0, P/P0 within {100 * TOL2:g} %, R/R0, EL/EL0, C/C0 "
            f"within {TOLABS2}")


def side_by_side(ra: dict[str, dict[str, str]], rb: dict[str, dict[str, str]], na: str, nb: str) \
        -> tuple[list[str], int, int]:
    """Markdown lines of the two tables side by side (every quantity of the states both hold, then their
    steps, wall times and steady flags), the number of quantities compared and the number beyond the
    tolerances."""
    lines = [f"| state | quantity | {na} | {nb} | difference | within |", "|---|---|---|---|---|---|"]
    summary, n, bad = [], 0, 0
    for s, a in ra.items():
        if s not in rb:
            continue
        b = rb[s]
        for k, x, y, ok in compare(a, b):
            d = f"{y - x:+.3f}" if k in ABS2 or k.startswith("cerr") else f"{100 * (y / x - 1):+.3f} %"
            lines.append(f"| {s} | {k} | {x:.5g} | {y:.5g} | {d} | {'yes' if ok else 'no'} |")
            n += 1
            bad += not ok
        summary.append(f"| {s} | {a['steps']} | {b['steps']} | {float(a['wall_time_s']):.1f} | "
                       f"{float(b['wall_time_s']):.1f} | {a['steady']} | {b['steady']} |")
    ta = sum(float(r["wall_time_s"]) for r in ra.values())
    tb = sum(float(rb[s]["wall_time_s"]) for s in ra if s in rb)
    lines += ["", f"| state | steps {na} | steps {nb} | wall (s) {na} | wall (s) {nb} | steady {na} | steady {nb} |",
              "|---|---|---|---|---|---|---|"] + summary + \
             ["", f"Wall time of the runs, all states: {na} {ta:.0f} s, {nb} {tb:.0f} s."]
    return lines, n, bad


@dataclass
class EnsembleRow:
    """One quantity of one state over an ensemble of realizations (built cells of other jitter seeds),
    a reference start against another, paired by realization."""

    state: str
    quantity: str
    n: int                  #: realizations
    ref_mean: float
    ref_sd: float           #: spread of single runs: how well one run defines the state
    mean: float
    sd: float
    diff: float             #: mean paired difference: relative (fraction) or absolute, as the tolerance
    se: float               #: its standard error, sd of the differences / sqrt(n)
    tol: float
    relative: bool

    @property
    def within(self) -> bool:
        return abs(self.diff) <= self.tol

    @property
    def resolved(self) -> bool:
        """The ensemble tells a difference of the tolerance apart: 2 standard errors below it."""
        return 2.0 * self.se < self.tol


def fmt_diff(value: float, relative: bool) -> str:
    """A difference (or its standard error) as the tolerances take it: relative in %, else absolute."""
    return f"{100 * value:+.3f} %" if relative else f"{value:+.3f}"


def _quantities(stage: int) -> list[tuple[str, float, bool]]:
    """(column, tolerance, relative) of the same-answer check for a stage."""
    if stage == 1:
        q = [(k, TOL1, True) for k in REL1]
    else:
        q = [(k, TOL2, True) for k in REL2] + [(k, TOLABS2, False) for k in ABS2]
    return q + [("consistency_error_mean_pct", TOLCERR, False)]


def mean_sd(v: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (nan for a single value)."""
    m = sum(v) / len(v)
    return m, (math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan"))


def ensemble(ref: list[dict[str, dict[str, str]]], other: list[dict[str, dict[str, str]]]) -> list[EnsembleRow]:
    """The same-answer check over realizations: ``ref[i]`` and ``other[i]`` are the state tables (by state
    name) of realization i with the two starts.  For every state that every table holds and every quantity
    of its stage: both ensembles' mean and spread and the mean of the paired differences with its standard
    error (relative for the tolerances in %, absolute for the others)."""
    if len(ref) != len(other) or not ref:
        raise ValueError(f"ensemble: {len(ref)} reference tables against {len(other)}; need the same number > 0")
    names = [s for s in ref[0] if all(s in t for t in ref + other)]
    out = []
    for s in names:
        for k, tol, rel in _quantities(int(ref[0][s]["stage"])):
            if not all(t[s].get(k, "") for t in ref + other):
                continue
            xs = [float(t[s][k]) for t in ref]
            ys = [float(t[s][k]) for t in other]
            ds = [(y / x - 1.0) if rel else (y - x) for x, y in zip(xs, ys)]
            (mx, sx), (my, sy), (md, sd) = mean_sd(xs), mean_sd(ys), mean_sd(ds)
            label = "cerr (%)" if k == "consistency_error_mean_pct" else k
            out.append(EnsembleRow(s, label, len(xs), mx, sx, my, sy, md, sd / math.sqrt(len(ds)), tol, rel))
    return out
