"""Part 2 of the report: stability on hard cases.

:func:`compute` gives each case of the plan a :class:`Verdict` from its cached run; :func:`write`
turns the verdicts into the markdown table.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..runs.cache import M0, TABLE1, Cache
from . import cases as S
from .common import md_table

PASS, FAIL, SLOW, NOT_RUN = "PASS", "FAIL", "FAIL (stable, not steady)", "not run"


@dataclass(frozen=True)
class Verdict:
    case: S.Case
    verdict: str          #: PASS, FAIL, SLOW (stable, not steady by the guard) or NOT_RUN
    why: str = ""         #: the checks that failed and the run's figures


@dataclass(frozen=True)
class Part2:
    guard: float          #: the guard (model time, s)
    verdicts: list[Verdict]

    @property
    def missing(self) -> int:
        return sum(v.verdict == NOT_RUN for v in self.verdicts)

    @property
    def fails(self) -> list[str]:
        return [v.case.name for v in self.verdicts if v.verdict == FAIL]

    @property
    def slow(self) -> list[str]:
        return [v.case.name for v in self.verdicts if v.verdict == SLOW]


def judge(cache: Cache, c: S.Case, guard: float) -> Verdict:
    """The checks of one case: a clean LAMMPS exit, finite values, no fluid outside the wall, no wall
    self-crossing, the stage-2 mass within 1 % of its target, the steady state before the guard."""
    from ..measure.table import measure_dump

    r = cache.result(c.run(guard))
    if not r.meta:
        return Verdict(c, NOT_RUN)
    wall = r.meta.get("wall_s", math.nan)
    if not r.ok:
        err = re.sub(r" \(/[^)]*\.cpp:\d+\)", "", r.error)     # drop the source location
        last = r.last_step()
        at = f"after step {last}" if last else "before the first thermo output"
        return Verdict(c, FAIL, f"LAMMPS stopped {at}: {err} ({wall:.0f} s)")
    f = r.final
    bad = [k for k, v in f.items() if isinstance(v, float) and not math.isfinite(v)]
    g = measure_dump(r.dump, r.data, quiet=True)[-1]
    probs = [f"non-finite {', '.join(bad)}"] if bad else []
    if g["n_outside"]:
        probs.append(f"{int(g['n_outside'])} fluid outside the wall")
    if g["n_self_intersections"]:
        probs.append(f"{int(g['n_self_intersections'])} wall self-crossings")
    if c.xfrac is not None and abs(f["mass"] / (c.xfrac * M0) - 1) > 0.01:
        probs.append(f"mass {f['mass'] / (c.xfrac * M0) - 1:+.2%} off target")
    if not f["steady"]:
        probs.append(f"not steady by step {int(f['step'])}")
    figs = (f"{int(f['step'])} steps, {wall:.0f} s; D/D0 {f['D'] / TABLE1.d0:.4f}, R {f['R']:.4f}, "
            f"P {f['Pmean'] / 1e3:.2f} kPa" + (f", consistency error {f['cerr']:+.2f} %" if c.deck == "fresh" else ""))
    only_slow = len(probs) == 1 and probs[0].startswith("not steady")
    return Verdict(c, PASS if not probs else (SLOW if only_slow else FAIL), "; ".join(probs + [figs]))


def compute(cache: Cache, plan: S.Plan) -> Part2:
    return Part2(plan.hard_guard, [judge(cache, c, plan.hard_guard) for c in plan.hard])


def write(r: Part2) -> list[str]:
    lines = ["## 2. Stability on hard cases", "",
             f"Each case: one deck with overrides, 1 rank, guard {r.guard * 1e3:g} ms of model time, checked for a clean LAMMPS "
             "exit, finite values, no fluid particle outside the wall polygon, no wall self-crossing, fluid mass "
             "within 1 % of its target (stage 2) and the steady state before the guard.", ""]
    rows = [[v.case.name, v.case.what, v.verdict, v.why.replace("|", "/"), v.case.remedy] for v in r.verdicts]
    lines += md_table(["case", "what", "verdict", "checks and figures", "mechanism and remedy"], rows)
    lines.append("")
    return lines
