"""Writes ``docs/results/report.md`` and its figures from the cached runs (see :mod:`cellsph.studies.report`).

Every number in the report is read from a run's ``final.txt``, ``final.lammpstrj``,
``log.lammps`` or ``meta.json``; every sentence that compares with the paper is made from
checks on those numbers (:data:`CLAIMS`), so a rerun with other results rewrites it.
"""

from __future__ import annotations

import calendar
import csv
import json
import math
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from . import cases as S
from ..model.builder import CellSpec
from ..runs.cache import M0, TABLE1, Cache, Result, Run, machine

PAPER_ERROR_PCT = 0.07       #: the paper's consistency error at n_w = 100 (Section 5.1)
DESCRIPTORS = ("A", "D", "P", "R", "EL", "C")


# ---------------------------------------------------------------- helpers
def _f(x: float, fmt: str = ".4g") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    """A markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def grid_neighbours(h_over_x: float) -> int:
    """Neighbours of a node of the square grid within the kernel support 2h (self excluded)."""
    k = int(math.ceil(2 * h_over_x)) + 1
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    return int(np.count_nonzero(np.hypot(i, j) < 2 * h_over_x)) - 1


def timing_breakdown(log: Path) -> dict[str, float]:
    """Percent of the loop time per section of LAMMPS' task timing table (the last run in the log)."""
    text = log.read_text() if log.is_file() else ""
    blocks = text.split("MPI task timing breakdown:")
    if len(blocks) < 2:
        return {}
    out = {}
    for line in blocks[-1].splitlines()[3:12]:
        parts = [p.strip() for p in line.split("|")]
        if len(parts) >= 6 and parts[0] and parts[0][0].isalpha():
            try:
                out[parts[0]] = float(parts[5])
            except ValueError:
                pass
    return out


@dataclass
class Fresh:
    """Part-1 figures of one fresh-state run."""

    res: Result

    @property
    def ok(self) -> bool:
        return self.res.ok

    def get(self, k: str) -> float:
        return float(self.res.final[k]) if self.ok else math.nan

    @property
    def steps(self) -> int:
        return int(self.get("step")) if self.ok else self.res.last_step()

    @property
    def steady(self) -> bool:
        return self.ok and bool(self.res.final["steady"])

    @property
    def wall(self) -> float:
        return self.res.loop_s

    @property
    def us_per_step(self) -> float:
        return 1e6 * self.wall / self.steps if self.steps else math.nan


def spans(cache: Cache) -> dict[str, tuple[float, float]]:
    """(start, end) in seconds since the epoch of every run in the cache that recorded its end."""
    out = {}
    for meta_path in cache.root.glob("*/meta.json"):
        m = json.loads(meta_path.read_text())
        if "end_epoch" in m:     # the last call of the run (a resumed run: its final call)
            out[meta_path.parent.name] = (float(m["start_epoch"]), float(m["end_epoch"]))
        elif "date" in m:
            end = calendar.timegm(time.strptime(m["date"], "%Y-%m-%d %H:%M:%S UTC"))
            out[meta_path.parent.name] = (end - float(m.get("wall_s", 0.0)), end)
    return out


def shared_fraction(key: str, sp: dict[str, tuple[float, float]]) -> float:
    """Fraction of a run's duration during which another run of the cache was running (NaN if unknown).
    Runs of different processes count, as the 2 cores are what they share."""
    if key not in sp:
        return math.nan
    s0, e0 = sp[key]
    if e0 <= s0:
        return 0.0
    cover = sorted((max(s, s0), min(e, e0)) for k, (s, e) in sp.items() if k != key and e > s0 and s < e0)
    total, cur_s, cur_e = 0.0, None, None
    for s, e in cover:
        if cur_e is None or s > cur_e:
            total += (cur_e - cur_s) if cur_e is not None else 0.0
            cur_s, cur_e = s, e
        else:
            cur_e = max(cur_e, e)
    total += (cur_e - cur_s) if cur_e is not None else 0.0
    return total / (e0 - s0)


# ---------------------------------------------------------------- part 1
def part1(cache: Cache, p: dict, figdir: Path, stem: str) -> tuple[list[str], dict]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    pts: list[S.Point] = p["part1"]
    lines = ["## 1. Speed against error (fresh state; the paper's Fig. 4, extended)", "",
             "Each run is the fresh deck (`inputs/fresh.lmp`, Table 1) from the built cell until the decks' steady "
             "state (docs/decks.md) or the guard; one setting changed per axis from the base (n_w = 100, h0/x0 = 1.3, "
             "eps0/x0 = 0.2, dt = 1e-9 s). Consistency error and density fluctuation as in the paper's footnotes 5-6 "
             "(docs/decks.md); wall time = LAMMPS' loop time to the last step; shared = the part of a run's time another "
             "run used the other core (- = not recorded: runs imported from the previous session, made alone when "
             "on 2 ranks).", ""]
    sp = spans(cache)
    rows, front_pts, missing, seen = [], [], 0, set()
    base_runs = {S.fresh(100, 1), S.fresh(100, 2)}
    axes: dict[str, list[tuple[S.Point, Fresh]]] = {}
    for pt in pts:
        fr = Fresh(cache.result(pt.run))
        if not fr.res.meta:
            missing += 1
            continue
        axes.setdefault(pt.axis, []).append((pt, fr))
    for axis, items in axes.items():
        for pt, fr in items:
            h = float(pt.run.vars.get("h0ratio", 1.3))
            if fr.ok:
                status = "steady" if fr.steady else "guard"
            else:
                err = re.sub(r"^ERROR on proc \d+: | \(/[^)]*\.cpp:\d+\)", "", fr.res.error)
                status = (f"**unstable** {'after step ' + str(fr.steps) if fr.steps else 'at once'}: "
                          f"{err[:80]}")
            rows.append([axis, _f(pt.value, "g"), fr.res.meta.get("n_f", ""),
                         f"{grid_neighbours(h)} / {math.pi * (2 * h) ** 2 - 1:.1f}", fr.steps, status,
                         _f(fr.get("cerr"), "+.3f"), _f(fr.get("rhofluc"), ".5f"), _f(fr.wall if fr.ok else math.nan, ".1f"),
                         pt.run.nprocs, _f(100 * shared_fraction(pt.run.key, sp), ".0f"),
                         _f(fr.steps / fr.wall if fr.ok and fr.wall else math.nan, ".0f"),
                         _f(fr.us_per_step if fr.ok else math.nan, ".0f")])
            if fr.ok and pt.run.key not in seen:
                seen.add(pt.run.key)
                label = "base" if pt.run in base_runs else pt.label
                front_pts.append((fr.wall, abs(fr.get("cerr")), f"{label}, {pt.run.nprocs} rank{'s' * (pt.run.nprocs > 1)}",
                                  fr.steady))
    lines += table(["axis", "value", "n_f", "neighbours within 2 h0: grid / pi(2h0/x0)^2-1", "steps", "end", "consistency error (%)",
                    "density fluctuation (%)", "wall time (s)", "ranks", "shared (%)", "steps/s", "us/step"], rows)
    lines.append("")
    # Pareto front: no other run is both faster and more accurate
    front = sorted([q for q in front_pts if not any(o[0] <= q[0] and o[1] < q[1] or o[0] < q[0] and o[1] <= q[1]
                                                     for o in front_pts)])
    within = sorted([q for q in front_pts if q[1] <= PAPER_ERROR_PCT])
    best = min(front_pts, key=lambda q: (q[1], q[0])) if front_pts else None
    if within:
        lines.append(f"**Cheapest setting within the paper's {PAPER_ERROR_PCT} %:** {within[0][2]}, "
                     f"|error| {within[0][1]:.3f} % in {within[0][0]:.1f} s.")
    elif best:
        lines.append(f"**No setting reaches the paper's {PAPER_ERROR_PCT} %.** The smallest error is {best[1]:.3f} % "
                     f"({best[2]}, {best[0]:.1f} s).")
    if front:
        lines.append("**Fastest to steady state for a given error (the Pareto front, fastest first):** "
                     + "; ".join(f"{q[2]}: {q[1]:.3g} % in {q[0]:.1f} s" for q in front) + ".")
    lines += contact_scaling(axes) + repeatability(axes)
    lines.append("")
    # figures: Pareto, error and time against resolution
    fig, ax = plt.subplots(1, 3, figsize=(13.5, 3.8))
    marks = {"n_w": "o", "h0/x0": "^", "eps0/x0": "v", "dt": "D"}
    for k, (axis, items) in enumerate(axes.items()):
        q = [(fr.wall, abs(fr.get("cerr"))) for _, fr in items if fr.ok]
        if q:
            hollow = "2 ranks" in axis      # 2-rank runs: hollow markers in their axis' colour
            ax[0].scatter(*zip(*q), marker=marks.get(axis.split(" (")[0].split(",")[0], "x"), label=axis, s=25,
                          facecolors="none" if hollow else f"C{k}", edgecolors=f"C{k}")
    if front:
        ax[0].plot([q[0] for q in front], [q[1] for q in front], "k--", lw=0.8, label="Pareto front")
    ax[0].axhline(PAPER_ERROR_PCT, color="gray", lw=0.8, ls=":")
    ax[0].set_xscale("log"); ax[0].set_yscale("log")
    ax[0].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax[0].set_xlabel("wall time to steady state or guard (s)"); ax[0].set_ylabel("|consistency error| (%)")
    ax[0].legend(fontsize=7)
    for axis, mk in (("n_w (1 rank)", "o-"), ("n_w (2 ranks)", "s-"), ("n_w, f0_rf ~ x0^2 (1 rank)", "^--")):
        items = [(pt.value, fr) for pt, fr in axes.get(axis, []) if fr.ok]
        if items:
            ax[1].plot([v for v, _ in items], [abs(fr.get("cerr")) for _, fr in items], mk, label=axis)
            ax[2].plot([v for v, _ in items], [fr.wall for _, fr in items], mk, label=axis)
    ax[1].axhline(PAPER_ERROR_PCT, color="gray", lw=0.8, ls=":")
    ax[1].set_yscale("log"); ax[1].set_xlabel("n_w"); ax[1].set_ylabel("|consistency error| (%)")
    ax[2].set_xlabel("n_w"); ax[2].set_ylabel("wall time (s)"); ax[2].legend(fontsize=7)
    fig.tight_layout()
    png = figdir / f"{stem}_speed.png"
    fig.savefig(png, dpi=80, metadata={"Software": None})
    plt.close(fig)
    lines += [f"![Pareto front; error and wall time against resolution]({png.name})", ""]
    lines += throughput(cache, p, axes)
    return lines, {"missing": missing, "best": best, "within": within, "front": front}


def repeatability(axes: dict) -> list[str]:
    """Runs with different settings that computed the same thing (identical final.txt): their wall
    times measure the timing noise of the machine."""
    groups: dict[tuple[int, str], dict[str, float]] = {}
    for items in axes.values():
        for pt, fr in items:
            if fr.ok:
                f = fr.res.final           # the same trajectory: same halt step, area and mass
                same = (pt.run.nprocs, int(f["step"]), f"{f['A']:.10e}", f"{f['mass']:.10e}")
                groups.setdefault(same, {})[pt.run.key] = fr.wall
    same = [g for g in groups.values() if len(g) > 1]
    if not same:
        return []
    return ["", "**Timing noise:** runs that computed the same cell (identical results, e.g. eps0/x0 = 0.1 and "
            "0.2 build the same n_w = 100 cell) took " + "; ".join(
                " and ".join(f"{t:.1f} s" for t in g.values())
                + f" ({next(iter(g)).split('-')[2].replace('np', '')} rank(s))" for g in same)
            + ": wall times differ by this much between sessions and machine loads."]


def contact_scaling(axes: dict) -> list[str]:
    """Does scaling the contact strength with x0^2 remove the resolution dependence of the error?"""
    plain = {pt.value: fr.get("cerr") for pt, fr in axes.get("n_w (1 rank)", []) if fr.ok}
    scaled = {pt.value: fr.get("cerr") for pt, fr in axes.get("n_w, f0_rf ~ x0^2 (1 rank)", []) if fr.ok}
    both = sorted(set(plain) & set(scaled) - {100})
    if not both:
        return []
    change = max(abs(scaled[n] - plain[n]) for n in both)
    worst = max(both, key=lambda n: abs(scaled[n] - plain[n]))
    spread = lambda d: max(d[n] for n in both) - min(d[n] for n in both)  # noqa: E731
    return ["", f"**Contact scaled with the load (f0_rf ~ x0^2):** the consistency error changes by at most "
            f"{change:.2f} points (n_w = {worst:.0f}: {plain[worst]:+.2f} -> {scaled[worst]:+.2f} %); its spread over "
            f"n_w = {', '.join(f'{n:.0f}' for n in both)} goes from {spread(plain):.2f} to {spread(scaled):.2f} points. "
            + ("The contact strength is not what makes the error depend on resolution."
               if spread(scaled) > 0.5 * spread(plain) else
               "Most of the resolution dependence comes from the contact strength.")]


def throughput(cache: Cache, p: dict, axes: dict) -> list[str]:
    """Cost per step alone on 1 and 2 ranks, side by side on 1 rank, and the profile."""
    bench = {(r.nw, r.nprocs): Fresh(cache.result(r)) for r in p["bench"]}
    side = {}
    sp = spans(cache)
    for st in p["studies"]:
        if st.name == "resolution":
            for v in st.variants:
                deck, _, run = st.runs(v, p["states"])[0]
                fr = Fresh(cache.result(run))
                if fr.ok and shared_fraction(run.key, sp) > 0.9:
                    side[v.nw] = fr.us_per_step
    lines = ["### Where the time goes, and how to use the 2 cores", "",
             f"Timings of {p['bench'][0].vars['maxsteps']} steps of the fresh deck from the built cell, each alone on "
             "the machine (`alone` runs of the cache). Side by side = a fresh-state run of the resolution study "
             "(part 3) while another 1-rank run used the other core. Throughput gain = two side-by-side 1-rank runs "
             "against one 2-rank run after the other (> 1: run two 1-rank jobs).", ""]
    rows = []
    for nw in sorted({k[0] for k in bench}):
        b1, b2 = bench.get((nw, 1)), bench.get((nw, 2))
        t1 = b1.us_per_step if b1 and b1.ok else math.nan
        t2 = b2.us_per_step if b2 and b2.ok else math.nan
        ts = side.get(nw, math.nan)
        rows.append([nw, b1.res.meta.get("n_f", "") if b1 else "", _f(t1, ".0f"), _f(t2, ".0f"), _f(t1 / t2, ".2f"),
                     _f(ts, ".0f"), _f(2 * t2 / ts, ".2f"),
                     _f(1e3 * t1 / (nw + float(b1.res.meta.get("n_f", 0))) if b1 else math.nan, ".0f")])
    lines += table(["n_w", "n_f", "1 rank alone (us/step)", "2 ranks alone (us/step)", "2-rank speed-up",
                    "1 rank side by side (us/step)", "throughput gain of 2 x 1 rank", "ns per particle-step (1 rank)"],
                   rows)
    lines.append("")
    prof = []
    for key in sorted(bench):
        if key[0] == 100 or key == max(bench):
            tb = timing_breakdown(bench[key].res.dir / "log.lammps")
            if tb:
                prof.append([f"n_w = {key[0]}, {key[1]} rank{'s' if key[1] > 1 else ''}"]
                            + [_f(tb.get(k, math.nan), ".1f") for k in ("Pair", "Bond", "Neigh", "Comm", "Modify", "Other")])
    if prof:
        lines += ["Profile (percent of the loop time, LAMMPS' task timing table; Bond includes the angle style; "
                  "Modify = the fluid fix with its per-step geometry gather, nve, enforce2d and the steady-state "
                  "bookkeeping):", ""]
        lines += table(["run", "Pair", "Bond+Angle", "Neigh", "Comm", "Modify", "Other"], prof)
        lines.append("")
    return lines


# ---------------------------------------------------------------- part 2
def part2(cache: Cache, p: dict) -> tuple[list[str], dict]:
    from ..measure.table import measure_dump

    lines = ["## 2. Stability on hard cases", "",
             f"Each case: one deck with overrides, 1 rank, guard {p['hard_guard']} steps, checked for a clean LAMMPS "
             "exit, finite values, no fluid particle outside the wall polygon, no wall self-crossing, fluid mass "
             "within 1 % of its target (stage 2) and the steady state before the guard.", ""]
    rows, fails, slow, missing = [], [], [], 0
    for c in p["hard"]:
        r = cache.result(c.run(p["hard_guard"]))
        if not r.meta:
            missing += 1
            rows.append([c.name, c.what, "not run", "", c.remedy])
            continue
        wall = r.meta.get("wall_s", math.nan)
        if not r.ok:
            err = re.sub(r" \(/[^)]*\.cpp:\d+\)", "", r.error)     # drop the source location
            last = r.last_step()
            at = f"after step {last}" if last else "before the first thermo output"
            verdict, why = "FAIL", f"LAMMPS stopped {at}: {err} ({wall:.0f} s)"
        else:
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
            verdict = "PASS" if not probs else ("FAIL (stable, not steady)" if only_slow else "FAIL")
            why = "; ".join(probs + [figs])
        if verdict == "FAIL":
            fails.append(c.name)
        elif verdict != "PASS":
            slow.append(c.name)
        rows.append([c.name, c.what, verdict, why.replace("|", "/"), c.remedy])
    lines += table(["case", "what", "verdict", "checks and figures", "mechanism and remedy"], rows)
    lines.append("")
    return lines, {"fails": fails, "slow": slow, "missing": missing}


# ---------------------------------------------------------------- part 3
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


def measure_state(sf: StateFig, reach: float) -> None:
    from ..measure.io import Dump
    from ..measure.cell import detached_fraction
    from ..measure.table import measure_dump

    if not sf.ok:
        return
    sf.geo = measure_dump(sf.res.dump, sf.res.data, quiet=True)[-1]
    d = Dump(str(sf.res.dump))
    sf.detached = detached_fraction(d.frame(-1), reach)
    d.close()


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


Claim = Callable[[dict[str, dict[str, dict[str, float]]], S.Study], tuple[bool, str] | None]


def _v(tab, label, deck, key):
    return tab.get(label, {}).get(deck, {}).get(key, math.nan)


def _trend(tab, st: S.Study, deck: str, key: str) -> float:
    """Spearman-like sign of the trend of ``key`` at ``deck`` with the varied value (+1 up, -1 down)."""
    pts = [(v.value, _v(tab, v.label, deck, key)) for v in st.variants]
    pts = [q for q in pts if math.isfinite(q[1])]
    if len(pts) < 3:
        return math.nan
    x = np.argsort(np.argsort([q[0] for q in pts])).astype(float)
    y = np.argsort(np.argsort([q[1] for q in pts])).astype(float)
    return float(np.corrcoef(x, y)[0, 1])


def _spread(tab, st, deck, key) -> float:
    ys = [_v(tab, v.label, deck, key) for v in st.variants]
    ys = [y for y in ys if math.isfinite(y)]
    return max(ys) - min(ys) if len(ys) > 1 else math.nan


def _base(st):
    return next(v for v in st.variants if v.base)


def _ends(st):
    vs = sorted(st.variants, key=lambda v: v.value)
    return vs[0], vs[-1]


#: per descriptor, the largest stage-2 difference between the sensitivity protocol and the full decks
#: for Table 1 (set by :func:`part3`): a difference between variants below it decides nothing
UNCERTAINTY: dict[str, float] = {}
UNDECIDED = "undecided"


def _cmp(tab, a, b, deck, key, greater: bool, what: str):
    if a is b:
        return None
    x, y = _v(tab, a.label, deck, key), _v(tab, b.label, deck, key)
    if not (math.isfinite(x) and math.isfinite(y)):
        return None
    text = f"{what}: {key} {x:.3g} ({a.label}) vs {y:.3g} ({b.label})"
    u = UNCERTAINTY.get(key, 0.0)
    if abs(x - y) <= u:
        return UNDECIDED, f"{text}, within the protocol uncertainty {u:.2g}"
    return (x > y) == greater, text


def _trend_claim(tab, st, deck, key, sign: int, what: str):
    """The paper's 'key rises (sign +1) or falls (-1) with the varied value' at ``deck``."""
    t = _trend(tab, st, deck, key)
    if not math.isfinite(t):
        return None
    text = f"{what}: rank correlation {t:+.2f}"
    u, spread = UNCERTAINTY.get(key, 0.0), _spread(tab, st, deck, key)
    if spread <= u:
        return UNDECIDED, f"{text}, spread {spread:.2g} within the protocol uncertainty {u:.2g}"
    return t * sign > 0, text


def _perimeter_flat(tab, st):
    """The paper's 'the perimeter is hardly affected': P/P0 at X/X0 = 0.2 within 2 % over the variants."""
    s = _spread(tab, st, "moisture_020", "P")
    return (s < 0.02, f"perimeter hardly affected: P/P0 spread at 0.2 {s:.3g}") if math.isfinite(s) else None


def claims_attraction_bending(tab, st):
    v = {x.label: x for x in st.variants}
    if not {"WBS + WFAF", "no WBS", "no WFAF"} <= set(v):
        return []
    base, nowbs, nowfaf = v["WBS + WFAF"], v["no WBS"], v["no WFAF"]
    out = [_cmp(tab, nowfaf, base, "moisture_020", "detached", True, "without WFAF more wall detached at 0.2 (%)"),
           _cmp(tab, nowbs, base, "moisture_020", "kappa_max", True, "without WBS sharper bends at 0.2 (max curvature x R0)"),
           _cmp(tab, nowbs, base, "moisture_020", "R", False, "without WBS less round at 0.2"),
           _cmp(tab, nowfaf, base, "moisture_060", "A", True, "without WFAF less shrinkage at 0.6")]
    fa = [abs(_v(tab, x.label, "turgor_100", "A") - _v(tab, base.label, "turgor_100", "A")) for x in st.variants]
    fa = [q for q in fa if math.isfinite(q)]
    if fa:
        out.append((max(fa) < 0.01, f"stage 1 hardly differs: largest A/A0 difference at 100 kPa {max(fa):.3g}"))
    return out


def claims_f0a(tab, st):
    lo, hi = _ends(st)
    out = [_cmp(tab, lo, hi, "moisture_020", "detached", True, "weak attraction detaches more wall at 0.2 (%)")]
    out.append(_trend_claim(tab, st, "moisture_020", "A", -1, "area at 0.2 falls with f0_a"))
    out.append(_perimeter_flat(tab, st))
    out.append(_cmp(tab, hi, _base(st), "moisture_020", "R", False, "strong attraction lowers roundness at 0.2"))
    return out


def claims_kb(tab, st):
    lo, hi = _ends(st)
    base = _base(st)
    out = [_cmp(tab, lo, base, "moisture_020", "kappa_max", True, "low k_b sharper bends at 0.2 (max curvature x R0)"),
           _cmp(tab, hi, base, "moisture_020", "A", False, "high k_b smaller area at 0.2")]
    out.append(_perimeter_flat(tab, st))
    out.append(_cmp(tab, hi, base, "moisture_020", "R", False, "high k_b lowers roundness at 0.2"))
    return out


def claims_E(tab, st):
    out = [_trend_claim(tab, st, "moisture_060", "A", 1, "stiffer wall keeps more area at 0.6"),
           _trend_claim(tab, st, "moisture_060", "P", 1, "stiffer wall keeps more perimeter at 0.6"),
           _trend_claim(tab, st, "turgor_000", "P", 1, "stiffer wall keeps more perimeter at 0 kPa")]
    s = _spread(tab, st, "moisture_020", "C")
    if math.isfinite(s):
        u = UNCERTAINTY.get("C", 0.0)
        text = f"compactness barely changes: C/C0 spread at 0.2 {s:.3g}"
        out.append((UNDECIDED, f"{text}, within the protocol uncertainty {u:.2g}") if 0.1 <= s <= u
                   else (s < 0.1, text))
    return out


def claims_resolution(tab, st):
    lo, _ = _ends(st)
    base = _base(st)
    out = [_cmp(tab, lo, base, "moisture_020", "A", True, "lowest resolution shrinks less at 0.2"),
           _cmp(tab, lo, base, "moisture_020", "R", True, "lowest resolution stays rounder at 0.2")]
    out.append(_perimeter_flat(tab, st))
    return out


CLAIMS: dict[str, Callable] = {"attraction_bending": claims_attraction_bending, "f0a": claims_f0a, "kb": claims_kb,
                               "E": claims_E, "resolution": claims_resolution}


def part3(cache: Cache, p: dict, figdir: Path, stem: str) -> tuple[list[str], dict]:
    from ..measure.cli import _snapshots
    from ..measure.plots import states_figure, snapshot_figure
    from ..measure.table import RunSpec

    s1, s2 = p.get("protocol") or (S.SENS_STAGE1, S.SENS_STAGE2)
    lines = ["## 3. The paper's sensitivity studies (Fig. 8-17)", "",
             "Sensitivity protocol (`cellsph.studies.cases`): for each variant the states "
             + ", ".join(d for d, _ in p["states"]) + ", each from the built cell on 1 rank (two side by side), "
             f"steady-state tolerance {s1['tol']} (the decks: 1e-5), stage 1 guard {int(s1['maxsteps']):.1e} steps, "
             f"stage 2 mass ramp over {int(s2['rampsteps']):.1e} steps and guard {int(s2['maxsteps']):.1e} steps. "
             "Descriptors normalised by the variant's own fresh state; X/X0 of stage 1 = steady mass / fresh mass. "
             "Detached = wall particles with no fluid within the attraction's reach 2 h0. Max curvature in units "
             "of 1/R0.", ""]
    # measure every state once (the Table-1 variant is shared by the studies)
    measured: dict[str, StateFig] = {}
    missing, studies = 0, []
    for st in p["studies"]:
        tab: dict[str, dict[str, dict[str, float]]] = {}
        snaps = []
        for v in st.variants:
            states = {}
            for deck, x, run in st.runs(v, p["states"], *(p.get("protocol") or (None, None))):
                if run.key not in measured:
                    r = cache.result(run)
                    missing += 0 if r.meta else 1
                    measured[run.key] = StateFig(deck, x, r)
                    # the attraction's reach 2 h0 = 2 (h0/x0) x0 of this resolution
                    measure_state(measured[run.key], 2 * 1.3 * CellSpec(n_w=v.nw).x0)
                states[deck] = measured[run.key]
            tab[v.label] = normalised(states)
            sf = states.get("moisture_020")
            if sf is not None and sf.ok:
                snaps.append(RunSpec(v.label, 0.2, str(sf.res.dump), str(sf.res.data), st.name))
        studies.append((st, tab, snaps))
    base = next((tab.get(_base(st).label) for st, tab, _ in studies), None)
    UNCERTAINTY.clear()
    lines += protocol_check(base)       # sets UNCERTAINTY before the findings are checked
    summary = {}
    for st, tab, snaps in studies:
        rows = [{"variant": lab, "x_over_x0": row["X"], **{f"{k}_{k}0": row[k] for k in DESCRIPTORS},
                 **{f"{k}_{k}0_std": 0.0 for k in DESCRIPTORS}}
                for lab, states in tab.items() for row in states.values()]
        lines += [f"### {st.title} (paper Fig. {st.figures})", ""]
        if rows:
            png = states_figure(rows, figdir / f"{stem}_{st.name}.png", title=st.title, dpi=70)
            lines += [f"![six descriptors against X/X0]({png.name})", ""]
        if snaps:
            png = snapshot_figure(_snapshots(snaps, -1, None), figdir / f"{stem}_{st.name}_x020.png",
                                  ncols=min(len(snaps), 4), dpi=70)
            lines += [f"![snapshots at X/X0 = 0.2]({png.name})", ""]
        trows = []
        for v in st.variants:
            for deck in ("turgor_000", "moisture_060", "moisture_020"):
                r = tab.get(v.label, {}).get(deck)
                if r:
                    trows.append([v.label, f"{r['X']:.3f}"] + [f"{r[k]:.3f}" for k in DESCRIPTORS]
                                 + [f"{r['detached']:.0f}", _f(r["kappa_max"], ".3g"), int(r["signs"]),
                                    int(r["outside"]), int(r["crossings"]), "yes" if r["steady"] else f"guard {r['step']}"])
        lines += table(["variant", "X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0", "detached (%)",
                        "max curvature x R0", "curvature sign changes", "fluid outside", "crossings", "steady"], trows)
        lines.append("")
        summary[st.name] = claim_lines(lines, st, tab)
    return lines, {"missing": missing, "claims": summary}


def claim_lines(lines: list[str], st: S.Study, tab: dict) -> tuple[int, int, int]:
    """Append the paper's finding and the checks of it; returns (hold, undecided, checks)."""
    checks = [c for c in CLAIMS[st.name](tab, st) if c is not None] if st.name in CLAIMS else []
    agree = sum(ok is True for ok, _ in checks)
    undecided = sum(ok == UNDECIDED for ok, _ in checks)
    word = {True: "yes", False: "NO", UNDECIDED: "undecided"}
    lines += [f"*Paper:* {st.paper}", "",
              f"*Here:* {agree} of {len(checks)} of the paper's findings hold, {undecided} undecided"
              + (": " + "; ".join(f"{word[ok]} - {txt}" for ok, txt in checks) if checks else "") + ".", ""]
    return agree, undecided, len(checks)


def protocol_check(base: dict | None) -> list[str]:
    """The sensitivity protocol's Table-1 states against the full protocol's (docs/results/states.csv)."""
    from .. import REPO_ROOT

    path = REPO_ROOT / "docs" / "results" / "states.csv"
    if not base or not path.is_file():
        return []
    with open(path) as fh:
        full = {r["state"]: r for r in csv.DictReader(fh)}
    rows = []
    for deck, r in base.items():
        if deck in full and deck != "fresh":
            rows.append([deck] + [f"{r[k]:.4f} / {float(full[deck][f'{k}/{k}0']):.4f}" for k in DESCRIPTORS])
            if deck.startswith("moisture"):
                for k in DESCRIPTORS:
                    d = abs(r[k] - float(full[deck][f"{k}/{k}0"]))
                    UNCERTAINTY[k] = max(UNCERTAINTY.get(k, 0.0), d)
    if not rows:
        return []
    out = ["Protocol check, Table 1 at n_w = 100: sensitivity protocol / the full decks on 2 ranks "
           "(docs/results/states.md, tolerance 1e-5, guard 1e6, ramp 4e5):", ""]
    out += table(["state", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0"], rows) + [""]
    out += ["The stage-2 shape depends on the protocol (ramp speed, run length): the largest stage-2 difference "
            "per descriptor is taken as the protocol uncertainty, and a finding resting on a smaller difference "
            "between variants is reported as undecided: "
            + ", ".join(f"{k} {UNCERTAINTY.get(k, 0.0):.3g}" for k in DESCRIPTORS) + ".", ""]
    return out


# ---------------------------------------------------------------- the report
def campaign_time(cache: Cache, runs: Sequence[Run]) -> tuple[float, float, int]:
    """(sum of the runs' wall times, elapsed from the first start to the last end of the runs this
    cache made (not those imported from earlier sessions), number of runs) over the runs that have
    a meta.json (s)."""
    sp = spans(cache)
    total, n, ends = 0.0, 0, []
    for r in dict.fromkeys(runs):
        m = cache.meta(r)
        if not m:
            continue
        n += 1
        total += float(m.get("wall_s", 0.0))
        if r.key in sp and "imported" not in m:
            ends.append(sp[r.key])
    elapsed = (max(e for _, e in ends) - min(s for s, _ in ends)) if ends else math.nan
    return total, elapsed, n


def write_report(cache: Cache, p: dict, parts: Sequence[int], output: Path, t_run: float) -> int:
    """Write the report; returns the number of runs it lacks."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    stem = output.stem
    commits = sorted({cache.meta(r).get("commit", "?") for r in p["runs"] if cache.meta(r)})
    total, elapsed, n = campaign_time(cache, p["runs"])
    n_imported = sum(1 for r in dict.fromkeys(p["runs"]) if "imported" in cache.meta(r))
    body, missing, heads = [], 0, []
    if 1 in parts:
        lines, info = part1(cache, p, output.parent, stem)
        body += lines
        missing += info["missing"]
        if info["best"]:
            heads.append(f"best consistency error {info['best'][1]:.3f} % ({info['best'][2]}, {info['best'][0]:.1f} s)")
    if 2 in parts:
        lines, info = part2(cache, p)
        body += lines
        missing += info["missing"]
        heads.append(f"hard cases that break: {', '.join(info['fails']) or 'none'}; stable but not steady by the "
                     f"guard: {', '.join(info['slow']) or 'none'}")
    if 3 in parts:
        lines, info = part3(cache, p, output.parent, stem)
        body += lines
        missing += info["missing"]
        heads.append("paper's findings that hold (of those checked; undecided in brackets): "
                     + ", ".join(f"{k} {a}/{n} ({u})" for k, (a, u, n) in info["claims"].items()))
    head = [f"# Results{' (tiny CI miniature: the numbers mean nothing)' if p['tiny'] else ''}", "",
            f"Written by `cellsph-report --parts {','.join(map(str, parts))}` from {n} cached runs "
            f"(`runs/report/`), made with commit(s) {', '.join(commits)} of this repository on {machine()}. "
            f"The model files (decks, data files, plugin sources, builder) hash to `{cache.model}`; every run "
            f"used here carries that hash, so a rerun only computes what changed.", "",
            f"Wall time of the whole study: {total:.0f} s ({total / 3600:.2f} h) summed over the runs; {elapsed:.0f} s "
            f"({elapsed / 3600:.2f} h) elapsed "
            f"from the first start to the last end of the {n - n_imported} runs made by `cellsph-report` (two 1-rank "
            f"runs side by side, 2-rank runs and timings alone; {n_imported} runs were imported from the previous "
            f"session's study scripts after checking that the model gives bit-identical results). This call computed "
            f"for {t_run:.0f} s."
            + (f" **{missing} runs are missing**: run `cellsph-report` to make them." if missing else ""), "",
            "Headlines: " + "; ".join(heads) + ".", ""]
    output.write_text("\n".join(head + body) + "\n")
    return missing
