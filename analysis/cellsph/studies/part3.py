"""Part 3 of the report: the paper's sensitivity studies (Fig. 8-17).

:func:`compute` measures every state of every variant once, normalises it by the variant's own
fresh state, compares the Table-1 variant with the full decks (the protocol uncertainty, a
:class:`ProtocolCheck`) and checks the paper's findings (:data:`CLAIMS`) against those numbers
and that uncertainty; :func:`write` turns the :class:`Part3` into markdown and figures.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..measure.table import RunSpec
from ..model.builder import CellSpec
from ..model.params import param, parameters
from ..runs.cache import TABLE1, Cache, Result
from . import cases as S
from .common import md_table, num

DESCRIPTORS = ("A", "D", "P", "R", "EL", "C")
UNDECIDED = "undecided"

#: per variant label, per deck: X/X0, the six descriptors over the fresh state's, dump figures
Table = dict[str, dict[str, dict[str, float]]]


# ---------------------------------------------------------------- measuring
@dataclass
class StateFig:
    """The descriptors of one state of one variant (raw, not normalised)."""

    deck: str
    x: float | None
    res: Result
    geo: dict | None = None
    detached: float = math.nan

    @property
    def ok(self) -> bool:
        return self.res.ok


def measure_state(deck: str, x: float | None, res: Result, reach: float) -> StateFig:
    """The state's last dump frame measured; ``reach``: the wall-fluid attraction's range (m)."""
    from ..measure.io import Dump
    from ..measure.cell import detached_fraction
    from ..measure.table import measure_dump

    sf = StateFig(deck, x, res)
    if not sf.ok:
        return sf
    sf.geo = measure_dump(res.dump, res.data, quiet=True)[-1]
    d = Dump(str(res.dump))
    sf.detached = detached_fraction(d.frame(-1), reach)
    d.close()
    return sf


def normalised(states: dict[str, StateFig]) -> dict[str, dict[str, float]]:
    """Per state: X/X0 and the six descriptors over the variant's own fresh state, plus dump figures."""
    ref = states.get("fresh")
    if ref is None or not ref.ok:
        return {}
    rf = ref.res.final
    out = {}
    for deck, sf in states.items():
        if not sf.ok:
            continue
        f = sf.res.final
        row = {"X": f["mass"] / rf["mass"] if sf.x is None else sf.x, "steady": int(f["steady"]),
               "step": int(f["step"])}
        for k in DESCRIPTORS:
            row[k] = f[k] / rf[k]
        row["detached"] = 100 * sf.detached
        g = sf.geo or {}
        row["outside"] = g.get("n_outside", math.nan)
        row["crossings"] = g.get("n_self_intersections", math.nan)
        row["signs"] = g.get("curv_sign_changes", math.nan)
        row["kappa_max"] = g.get("kappa_max_per_m", math.nan) * TABLE1.d0 / 2     # in units of 1/R0
        out[deck] = row
    return out


# ---------------------------------------------------------------- the protocol uncertainty
@dataclass(frozen=True)
class ProtocolCheck:
    """The sensitivity protocol's Table-1 states against the full decks' (docs/results/states.csv)."""

    rows: list[tuple[str, list[tuple[float, float]]]]   #: per state, per descriptor (this protocol, full decks)
    uncertainty: dict[str, float]                        #: per descriptor, the largest stage-2 difference


def protocol_check(base: dict | None, path: Path | None = None) -> ProtocolCheck:
    from .. import REPO_ROOT

    path = path or REPO_ROOT / "docs" / "results" / "states.csv"
    if not base or not path.is_file():
        return ProtocolCheck([], {})
    with open(path) as fh:
        full = {r["state"]: r for r in csv.DictReader(fh)}
    rows, u = [], {}
    for deck, r in base.items():
        if deck in full and deck != "fresh":
            pairs = [(r[k], float(full[deck][f"{k}/{k}0"])) for k in DESCRIPTORS]
            rows.append((deck, pairs))
            if deck.startswith("moisture"):
                for k, (a, b) in zip(DESCRIPTORS, pairs):
                    u[k] = max(u.get(k, 0.0), abs(a - b))
    return ProtocolCheck(rows, u)


# ---------------------------------------------------------------- the paper's findings
def value(tab: Table, label: str, deck: str, key: str) -> float:
    return tab.get(label, {}).get(deck, {}).get(key, math.nan)


def trend(tab: Table, st: S.Study, deck: str, key: str) -> float:
    """Spearman-like sign of the trend of ``key`` at ``deck`` with the varied value (+1 up, -1 down)."""
    pts = [(v.value, value(tab, v.label, deck, key)) for v in st.variants]
    pts = [q for q in pts if math.isfinite(q[1])]
    if len(pts) < 3:
        return math.nan
    x = np.argsort(np.argsort([q[0] for q in pts])).astype(float)
    y = np.argsort(np.argsort([q[1] for q in pts])).astype(float)
    return float(np.corrcoef(x, y)[0, 1])


@dataclass(frozen=True)
class Check:
    """One of the paper's findings checked: True, False or UNDECIDED, and what was compared."""

    verdict: bool | str
    text: str


@dataclass(frozen=True)
class Evidence:
    """The numbers a study's findings are checked on."""

    tab: Table
    study: S.Study
    uncertainty: dict[str, float] = field(default_factory=dict)

    def u(self, key: str) -> float:
        return self.uncertainty.get(key, 0.0)

    def spread(self, deck: str, key: str) -> float:
        ys = [value(self.tab, v.label, deck, key) for v in self.study.variants]
        ys = [y for y in ys if math.isfinite(y)]
        return max(ys) - min(ys) if len(ys) > 1 else math.nan

    @property
    def base(self) -> S.Variant:
        return next(v for v in self.study.variants if v.base)

    @property
    def ends(self) -> tuple[S.Variant, S.Variant]:
        vs = sorted(self.study.variants, key=lambda v: v.value)
        return vs[0], vs[-1]

    def compare(self, a: S.Variant, b: S.Variant, deck: str, key: str, greater: bool, what: str) -> Check | None:
        """The paper's 'key of a is greater (or smaller) than of b' at ``deck``."""
        if a is b:
            return None
        x, y = value(self.tab, a.label, deck, key), value(self.tab, b.label, deck, key)
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        text = f"{what}: {key} {x:.3g} ({a.label}) vs {y:.3g} ({b.label})"
        if abs(x - y) <= self.u(key):
            return Check(UNDECIDED, f"{text}, within the protocol uncertainty {self.u(key):.2g}")
        return Check((x > y) == greater, text)

    def trend_claim(self, deck: str, key: str, sign: int, what: str) -> Check | None:
        """The paper's 'key rises (sign +1) or falls (-1) with the varied value' at ``deck``."""
        t = trend(self.tab, self.study, deck, key)
        if not math.isfinite(t):
            return None
        text = f"{what}: rank correlation {t:+.2f}"
        u, spread = self.u(key), self.spread(deck, key)
        if spread <= u:
            return Check(UNDECIDED, f"{text}, spread {spread:.2g} within the protocol uncertainty {u:.2g}")
        return Check(t * sign > 0, text)

    def perimeter_flat(self) -> Check | None:
        """The paper's 'the perimeter is hardly affected': P/P0 at X/X0 = 0.2 within 2 % over the variants."""
        s = self.spread("moisture_020", "P")
        return Check(s < 0.02, f"perimeter hardly affected: P/P0 spread at 0.2 {s:.3g}") if math.isfinite(s) else None


def claims_attraction_bending(ev: Evidence) -> list[Check | None]:
    v = {x.label: x for x in ev.study.variants}
    if not {"WBS + WFAF", "no WBS", "no WFAF"} <= set(v):
        return []
    base, nowbs, nowfaf = v["WBS + WFAF"], v["no WBS"], v["no WFAF"]
    out = [ev.compare(nowfaf, base, "moisture_020", "detached", True, "without WFAF more wall detached at 0.2 (%)"),
           ev.compare(nowbs, base, "moisture_020", "kappa_max", True,
                      "without WBS sharper bends at 0.2 (max curvature x R0)"),
           ev.compare(nowbs, base, "moisture_020", "R", False, "without WBS less round at 0.2"),
           ev.compare(nowfaf, base, "moisture_060", "A", True, "without WFAF less shrinkage at 0.6")]
    fa = [abs(value(ev.tab, x.label, "turgor_100", "A") - value(ev.tab, base.label, "turgor_100", "A"))
          for x in ev.study.variants]
    fa = [q for q in fa if math.isfinite(q)]
    if fa:
        out.append(Check(max(fa) < 0.01, f"stage 1 hardly differs: largest A/A0 difference at 100 kPa {max(fa):.3g}"))
    return out


def claims_f0a(ev: Evidence) -> list[Check | None]:
    lo, hi = ev.ends
    return [ev.compare(lo, hi, "moisture_020", "detached", True, "weak attraction detaches more wall at 0.2 (%)"),
            ev.trend_claim("moisture_020", "A", -1, "area at 0.2 falls with f0_a"),
            ev.perimeter_flat(),
            ev.compare(hi, ev.base, "moisture_020", "R", False, "strong attraction lowers roundness at 0.2")]


def claims_kb(ev: Evidence) -> list[Check | None]:
    lo, hi = ev.ends
    return [ev.compare(lo, ev.base, "moisture_020", "kappa_max", True,
                       "low k_b sharper bends at 0.2 (max curvature x R0)"),
            ev.compare(hi, ev.base, "moisture_020", "A", False, "high k_b smaller area at 0.2"),
            ev.perimeter_flat(),
            ev.compare(hi, ev.base, "moisture_020", "R", False, "high k_b lowers roundness at 0.2")]


def claims_E(ev: Evidence) -> list[Check | None]:
    out = [ev.trend_claim("moisture_060", "A", 1, "stiffer wall keeps more area at 0.6"),
           ev.trend_claim("moisture_060", "P", 1, "stiffer wall keeps more perimeter at 0.6"),
           ev.trend_claim("turgor_000", "P", 1, "stiffer wall keeps more perimeter at 0 kPa")]
    s = ev.spread("moisture_020", "C")
    if math.isfinite(s):
        u = ev.u("C")
        text = f"compactness barely changes: C/C0 spread at 0.2 {s:.3g}"
        out.append(Check(UNDECIDED, f"{text}, within the protocol uncertainty {u:.2g}") if 0.1 <= s <= u
                   else Check(s < 0.1, text))
    return out


def claims_resolution(ev: Evidence) -> list[Check | None]:
    lo, _ = ev.ends
    return [ev.compare(lo, ev.base, "moisture_020", "A", True, "lowest resolution shrinks less at 0.2"),
            ev.compare(lo, ev.base, "moisture_020", "R", True, "lowest resolution stays rounder at 0.2"),
            ev.perimeter_flat()]


#: per study, the checks of the paper's findings
CLAIMS: dict[str, Callable[[Evidence], list[Check | None]]] = {
    "attraction_bending": claims_attraction_bending, "f0a": claims_f0a, "kb": claims_kb, "E": claims_E,
    "resolution": claims_resolution}


def check_claims(ev: Evidence) -> list[Check]:
    return [c for c in CLAIMS[ev.study.name](ev) if c is not None] if ev.study.name in CLAIMS else []


# ---------------------------------------------------------------- computation
@dataclass(frozen=True)
class StudyResult:
    study: S.Study
    tab: Table
    snaps: list[RunSpec]          #: the variants' states at X/X0 = 0.2
    checks: list[Check]

    @property
    def counts(self) -> tuple[int, int, int]:
        """(findings that hold, undecided, checked)."""
        return (sum(c.verdict is True for c in self.checks), sum(c.verdict == UNDECIDED for c in self.checks),
                len(self.checks))


@dataclass(frozen=True)
class Part3:
    stage1: dict[str, str]
    stage2: dict[str, str]
    states: tuple[tuple[str, float | None], ...]
    protocol: ProtocolCheck
    studies: list[StudyResult]
    missing: int


def compute(cache: Cache, plan: S.Plan) -> Part3:
    # measure every state once (the Table-1 variant is shared by the studies)
    measured: dict[str, StateFig] = {}
    missing, tables = 0, []
    for st in plan.studies:
        tab: Table = {}
        snaps = []
        for v in st.variants:
            states = {}
            for deck, x, run in plan.study_runs(st, v):
                if run.key not in measured:
                    r = cache.result(run)
                    missing += 0 if r.meta else 1
                    # the attraction's reach 2 h0 = 2 (h0/x0) x0 of this resolution
                    measured[run.key] = measure_state(deck, x, r, 2 * param("h0ratio") * CellSpec(n_w=v.nw).x0)
                states[deck] = measured[run.key]
            tab[v.label] = normalised(states)
            sf = states.get("moisture_020")
            if sf is not None and sf.ok:
                snaps.append(RunSpec(v.label, 0.2, str(sf.res.dump), str(sf.res.data), st.name))
        tables.append((st, tab, snaps))
    base = next((tab.get(next(v for v in st.variants if v.base).label) for st, tab, _ in tables), None)
    proto = protocol_check(base)
    studies = [StudyResult(st, tab, snaps, check_claims(Evidence(tab, st, proto.uncertainty)))
               for st, tab, snaps in tables]
    return Part3(plan.stage1, plan.stage2, plan.states, proto, studies, missing)


# ---------------------------------------------------------------- writing
def write(r: Part3, figdir: Path, stem: str) -> list[str]:
    from ..measure.cli import snapshots
    from ..measure.plots import snapshot_figure, states_figure

    s1, s2 = r.stage1, r.stage2
    lines = ["## 3. The paper's sensitivity studies (Fig. 8-17)", "",
             "Sensitivity protocol (`cellsph.studies.cases`): for each variant the states "
             + ", ".join(d for d, _ in r.states) + ", each from the built cell on 1 rank (two side by side), "
             f"steady-state tolerance {s1['tol']} (the decks: {parameters()['tol'].text}), stage 1 guard "
             f"{_guard(s1)}, "
             f"stage 2 mass ramp over {_ramp(s2)} and guard {_guard(s2)}. "
             "Descriptors normalised by the variant's own fresh state; X/X0 of stage 1 = steady mass / fresh mass. "
             "Detached = wall particles with no fluid within the attraction's reach 2 h0. Max curvature in units "
             "of 1/R0. Curvature sign changes are those of each run's last frame: the bends that form while the "
             "mass is taken out are shed during the hold at constant area (docs/results/states.md, 'Stage 2 in "
             "time'), so the counts compare the variants at one time after the ramp, not at a steady state.", ""]
    lines += _protocol_lines(r.protocol)
    for sr in r.studies:
        st, tab, snaps = sr.study, sr.tab, sr.snaps
        rows = [{"variant": lab, "x_over_x0": row["X"], **{f"{k}_{k}0": row[k] for k in DESCRIPTORS},
                 **{f"{k}_{k}0_std": 0.0 for k in DESCRIPTORS}}
                for lab, states in tab.items() for row in states.values()]
        lines += [f"### {st.title} (paper Fig. {st.figures})", ""]
        if rows:
            png = states_figure(rows, figdir / f"{stem}_{st.name}.png", title=st.title, dpi=70)
            lines += [f"![six descriptors against X/X0]({png.name})", ""]
        if snaps:
            png = snapshot_figure(snapshots(snaps, -1, None), figdir / f"{stem}_{st.name}_x020.png",
                                  ncols=min(len(snaps), 4), dpi=70)
            lines += [f"![snapshots at X/X0 = 0.2]({png.name})", ""]
        trows = []
        for v in st.variants:
            for deck in ("turgor_000", "moisture_060", "moisture_020"):
                x = tab.get(v.label, {}).get(deck)
                if x:
                    trows.append([v.label, f"{x['X']:.3f}"] + [f"{x[k]:.3f}" for k in DESCRIPTORS]
                                 + [f"{x['detached']:.0f}", num(x["kappa_max"], ".3g"), int(x["signs"]),
                                    int(x["outside"]), int(x["crossings"]), "yes" if x["steady"] else f"guard {x['step']}"])
        lines += md_table(["variant", "X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0", "detached (%)",
                           "max curvature x R0", "curvature sign changes", "fluid outside", "crossings", "steady"], trows)
        lines.append("")
        lines += _claim_lines(sr)
    return lines


def _ramp(proto: dict[str, str]) -> str:
    """The stage-2 protocol's ramp: its model time, or the steps it gives."""
    if "rampsteps" in proto:
        return f"{int(float(proto['rampsteps'])):.1e} steps"
    return f"{float(proto.get('ramptime', parameters()['ramptime'].text)) * 1e3:g} ms"


def _guard(proto: dict[str, str]) -> str:
    """A protocol's guard as the text of the report: a model time (maxtime) or a step count (maxsteps)."""
    if "maxtime" in proto:
        return f"{float(proto['maxtime']) * 1e3:g} ms"
    return f"{int(proto['maxsteps']):.1e} steps"


def _protocol_lines(pc: ProtocolCheck) -> list[str]:
    if not pc.rows:
        return []
    out = ["Protocol check, Table 1 at n_w = 100: sensitivity protocol / the full decks on 2 ranks "
           f"(docs/results/states.md, tolerance {parameters()['tol'].text}, guard {float(parameters()['maxtime'].text) * 1e3:g} ms, "
           f"ramp {float(parameters()['ramptime'].text) * 1e3:g} ms):", ""]
    out += md_table(["state", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0"],
                    [[deck] + [f"{a:.4f} / {b:.4f}" for a, b in pairs] for deck, pairs in pc.rows]) + [""]
    out += ["The stage-2 shape depends on the protocol (ramp speed, run length): the largest stage-2 difference "
            "per descriptor is taken as the protocol uncertainty, and a finding resting on a smaller difference "
            "between variants is reported as undecided: "
            + ", ".join(f"{k} {pc.uncertainty.get(k, 0.0):.3g}" for k in DESCRIPTORS) + ".", ""]
    return out


def _claim_lines(sr: StudyResult) -> list[str]:
    """The paper's finding and the checks of it."""
    agree, undecided, n = sr.counts
    word = {True: "yes", False: "NO", UNDECIDED: "undecided"}
    return [f"*Paper:* {sr.study.paper}", "",
            f"*Here:* {agree} of {n} of the paper's findings hold, {undecided} undecided"
            + (": " + "; ".join(f"{word[c.verdict]} - {c.text}" for c in sr.checks) if sr.checks else "") + ".", ""]
