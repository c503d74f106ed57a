"""Part 1 of the report: speed against error in the fresh state (the paper's Fig. 4, extended).

:func:`compute` gathers the runs of the plan into a :class:`Part1` (per axis the runs, the Pareto
front, the cheapest setting within the paper's error, the contact-scaling check, the timing noise,
the throughput); :func:`write` turns it into markdown and the figure.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.params import param, parameters, stage1_dt
from ..runs.cache import Cache
from . import cases as S
from .common import Fresh, Spans, md_table, num, shared_fraction
from .peel import StartupPush, startup_push, wall_spacing

PAPER_ERROR_PCT = 0.07       #: the paper's consistency error at n_w = 100 (Section 5.1)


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


# ---------------------------------------------------------------- computation
@dataclass(frozen=True, order=True)
class FrontPoint:
    """A successful run in the speed-error plane."""

    wall: float        #: wall time (s)
    error: float       #: |consistency error| (%)
    label: str
    steady: bool
    crossing: str = ""  #: where its axis' signed error changes sign next to it ("" if not)


Axes = dict[str, list[tuple[S.Point, Fresh]]]


@dataclass(frozen=True)
class ContactScaling:
    """The consistency error with the decks' contact (strength scaled as x0^2) against Table 1's
    unscaled strength at every n_w ('plain'), per n_w."""

    plain: dict[float, float]
    scaled: dict[float, float]
    both: list[float]             #: the n_w of both, without the base

    @property
    def worst(self) -> float:
        return max(self.both, key=lambda n: abs(self.scaled[n] - self.plain[n]))

    @property
    def change(self) -> float:
        return max(abs(self.scaled[n] - self.plain[n]) for n in self.both)

    def spread(self, d: dict[float, float]) -> float:
        return max(d[n] for n in self.both) - min(d[n] for n in self.both)

    @property
    def from_contact(self) -> bool:
        """Does most of the resolution dependence go with the scaled contact?"""
        return not self.spread(self.scaled) > 0.5 * self.spread(self.plain)


@dataclass(frozen=True)
class ThroughputRow:
    nw: int
    n_f: object
    alone1: float                 #: us/step on 1 rank alone
    alone2: float                 #: us/step on 2 ranks alone
    side: float                   #: us/step on 1 rank, side by side
    ns_particle: float            #: ns per particle-step on 1 rank alone


@dataclass(frozen=True)
class Throughput:
    steps: str                                        #: steps of a timing
    rows: list[ThroughputRow]
    profile: list[tuple[str, dict[str, float]]]       #: (run, percent of the loop time per section)


@dataclass(frozen=True)
class Part1:
    axes: Axes
    shared: dict[str, float]      #: run key -> shared fraction
    points: list[FrontPoint]      #: each successful run once
    front: list[FrontPoint]       #: the Pareto front, fastest first
    within: list[FrontPoint]      #: within the paper's error, fastest first
    best: FrontPoint | None       #: the smallest error
    contact: ContactScaling | None
    noise: list[dict[str, float]]  #: groups of runs with identical results: key -> wall time
    throughput: Throughput
    missing: int
    pushes: list[tuple[float, "StartupPush", bool]] = field(default_factory=list)  #: eps0/x0, push, ran stably


def pareto_front(pts: list[FrontPoint]) -> list[FrontPoint]:
    """The points no other is both faster and more accurate than, fastest first."""
    return sorted(q for q in pts if not any(o.wall <= q.wall and o.error < q.error
                                            or o.wall < q.wall and o.error <= q.error for o in pts))


def contact_scaling(axes: Axes) -> ContactScaling | None:
    """Does scaling the contact strength with x0^2 remove the resolution dependence of the error?"""
    scaled = {pt.value: fr.get("cerr") for pt, fr in axes.get("n_w (1 rank)", []) if fr.ok}
    plain = {pt.value: fr.get("cerr") for pt, fr in axes.get(S.FIXED_CONTACT_AXIS, []) if fr.ok}
    both = sorted(set(plain) & set(scaled) - {S.NW})
    return ContactScaling(plain, scaled, both) if both else None


def repeatability(axes: Axes) -> list[dict[str, float]]:
    """Runs with different settings that computed the same thing (identical final.txt): their wall
    times measure the timing noise of the machine."""
    groups: dict[tuple, dict[str, float]] = {}
    for items in axes.values():
        for pt, fr in items:
            if fr.ok:
                f = fr.res.final           # the same trajectory: same halt step, area and mass
                same = (pt.run.nprocs, int(f["step"]), f"{f['A']:.10e}", f"{f['mass']:.10e}")
                groups.setdefault(same, {})[pt.run.key] = fr.wall
    return [g for g in groups.values() if len(g) > 1]


def throughput(cache: Cache, plan: S.Plan, sp: Spans) -> Throughput:
    """Cost per step alone on 1 and 2 ranks, side by side on 1 rank, and the profile."""
    bench = {(r.nw, r.nprocs): Fresh(cache.result(r)) for r in plan.bench}
    side = {}
    for st in plan.studies:
        if st.name == "resolution":
            for v in st.variants:
                _, _, run = plan.study_runs(st, v)[0]
                fr = Fresh(cache.result(run))
                if fr.ok and shared_fraction(run.key, sp) > 0.9:
                    side[v.nw] = fr.us_per_step
    rows = []
    for nw in sorted({k[0] for k in bench}):
        b1, b2 = bench.get((nw, 1)), bench.get((nw, 2))
        rows.append(ThroughputRow(
            nw, b1.res.meta.get("n_f", "") if b1 else "",
            b1.us_per_step if b1 and b1.ok else math.nan, b2.us_per_step if b2 and b2.ok else math.nan,
            side.get(nw, math.nan),
            1e3 * (b1.us_per_step if b1.ok else math.nan) / (nw + float(b1.res.meta.get("n_f", 0))) if b1 else math.nan))
    prof = []
    for key in sorted(bench):
        if key[0] == S.NW or key == max(bench):
            tb = timing_breakdown(bench[key].res.dir / "log.lammps")
            if tb:
                prof.append((f"n_w = {key[0]}, {key[1]} rank{'s' if key[1] > 1 else ''}", tb))
    return Throughput(plan.bench[0].vars["maxsteps"], rows, prof)


def sign_changes(axes: Axes) -> dict[str, str]:
    """Run key -> the axis and the two values between which that axis' signed consistency error changes
    sign, for the runs on either side: a small |error| there is a trend passing through zero."""
    out: dict[str, str] = {}
    for axis, items in axes.items():
        ok = sorted(((pt.value, pt.run.key, fr.get("cerr")) for pt, fr in items if fr.ok), key=lambda t: t[0])
        for (v1, k1, e1), (v2, k2, e2) in zip(ok, ok[1:]):
            if e1 * e2 < 0:
                text = f"the {axis} axis, whose error changes sign between {v1:g} and {v2:g}"
                out.setdefault(k1, text)
                out.setdefault(k2, text)
    return out


def compute(cache: Cache, plan: S.Plan, sp: Spans) -> Part1:
    missing, seen, pts = 0, set(), []
    base_runs = {S.fresh(nprocs=1), S.fresh(nprocs=2)}
    axes: Axes = {}
    for pt in plan.part1:
        fr = Fresh(cache.result(pt.run))
        if not fr.res.meta:
            missing += 1
            continue
        axes.setdefault(pt.axis, []).append((pt, fr))
    crossings = sign_changes(axes)
    for items in axes.values():
        for pt, fr in items:
            if fr.ok and pt.run.key not in seen:
                seen.add(pt.run.key)
                label = "base" if pt.run in base_runs else pt.label
                pts.append(FrontPoint(fr.wall, abs(fr.get("cerr")),
                                      f"{label}, {pt.run.nprocs} rank{'s' * (pt.run.nprocs > 1)}", fr.steady,
                                      crossings.get(pt.run.key, "")))
    shared = {pt.run.key: shared_fraction(pt.run.key, sp) for items in axes.values() for pt, _ in items}
    # the contact's push on each built cell of the eps0 axis (one rank: the same cells as on two)
    pushes = [(float(pt.value), startup_push(fr.res.data, pt.run.nw), fr.ok)
              for pt, fr in axes.get("eps0/x0 (1 rank)", [])]
    return Part1(axes, shared, pts, pareto_front(pts), sorted(q for q in pts if q.error <= PAPER_ERROR_PCT),
                 min(pts, key=lambda q: (q.error, q.wall)) if pts else None,
                 contact_scaling(axes), repeatability(axes), throughput(cache, plan, sp), missing,
                 sorted(pushes, key=lambda t: -t[0]))


# ---------------------------------------------------------------- writing
def _end(fr: Fresh) -> str:
    if fr.ok:
        return "steady" if fr.steady else "guard"
    err = re.sub(r"^ERROR on proc \d+: | \(/[^)]*\.cpp:\d+\)", "", fr.res.error)
    return f"**unstable** {'after step ' + str(fr.steps) if fr.steps else 'at once'}: {err[:80]}"


def _base_setting() -> str:
    t = parameters()
    return (f"n_w = {t['nw'].text}, h0/x0 = {t['h0ratio'].text}, eps0/x0 = {t['eps0ratio'].text}, "
            f"dt = {stage1_dt({}):.3g} s, the stage-1 decks' step")


def write(r: Part1, figdir: Path, stem: str) -> list[str]:
    lines = ["## 1. Speed against error (fresh state; the paper's Fig. 4, extended)", "",
             "Each run is the fresh deck (`inputs/fresh.lmp`, Table 1) from the built cell until the decks' steady "
             f"state (docs/decks.md) or the guard; one setting changed per axis from the base ({_base_setting()}). "
             "Consistency error and density fluctuation as in the paper's footnotes 5-6 "
             "(docs/decks.md); wall time = LAMMPS' loop time to the last step; shared = the part of a run's time another "
             "run used the other core.", ""]
    rows = []
    for axis, items in r.axes.items():
        for pt, fr in items:
            h = float(pt.run.vars.get("h0ratio", param("h0ratio")))
            rows.append([axis, num(pt.value, "g"), fr.res.meta.get("n_f", ""),
                         f"{grid_neighbours(h)} / {math.pi * (2 * h) ** 2 - 1:.1f}", fr.steps, _end(fr),
                         num(fr.get("cerr"), "+.3f"), num(fr.get("rhofluc"), ".5f"),
                         num(fr.wall if fr.ok else math.nan, ".1f"),
                         pt.run.nprocs, num(100 * r.shared[pt.run.key], ".0f"),
                         num(fr.steps / fr.wall if fr.ok and fr.wall else math.nan, ".0f"),
                         num(fr.us_per_step if fr.ok else math.nan, ".0f")])
    lines += md_table(["axis", "value", "n_f", "neighbours within 2 h0: grid / pi(2h0/x0)^2-1", "steps", "end",
                       "consistency error (%)", "density fluctuation (%)", "wall time (s)", "ranks", "shared (%)",
                       "steps/s", "us/step"], rows)
    lines.append("")
    if r.within:
        q = r.within[0]
        lines.append(f"**Cheapest setting within the paper's {PAPER_ERROR_PCT} %:** {q.label}, "
                     f"|error| {q.error:.3f} % in {q.wall:.1f} s{_crossing(q)}.")
    elif r.best:
        lines.append(f"**No setting reaches the paper's {PAPER_ERROR_PCT} %.** The smallest error is "
                     f"{r.best.error:.3f} % ({r.best.label}, {r.best.wall:.1f} s){_crossing(r.best)}.")
    if r.front:
        lines.append("**Fastest to steady state for a given error (the Pareto front, fastest first):** "
                     + "; ".join(f"{q.label}: {q.error:.3g} % in {q.wall:.1f} s" for q in r.front) + ".")
    lines += _contact_lines(r.contact) + _push_lines(r.pushes) + _noise_lines(r.noise)
    lines.append("")
    png = figure(r, figdir / f"{stem}_speed.png")
    lines += [f"![Pareto front; error and wall time against resolution]({png.name})", ""]
    lines += _throughput_lines(r.throughput)
    return lines


def _contact_words() -> str:
    """The decks' fluid-wall contact in words (inputs/params.lmp's ``virtual`` and ``r0fwratio``)."""
    virtual, r0 = str(param("virtual")), f"{param('r0fwratio'):g} x0"
    if virtual == "segment":
        return f"the decks' contact: the wall elements repel along their normals within r0 = {r0}, wall atoms " \
               "attract from r0 out to 2 h0"
    if virtual == "segment/attract":
        return f"the decks' contact: the wall elements repel within r0 = {r0} and attract out to 2 h0"
    return f"the decks' contact: wall atoms and element midpoints repel within r0 = {r0}, wall atoms attract " \
           "out to 2 h0"


def _push_lines(pushes: list[tuple[float, StartupPush, bool]]) -> list[str]:
    if not pushes:
        return []
    load = param("PT") * wall_spacing(S.NW) * param("Z0")
    parts = [f"eps0/x0 = {e:g}: {p.force:.2g} N ({p.load_ratio:.2g} x, nearest {p.nearest:.2f} x0; "
             f"{'runs' if ok else 'breaks'})" for e, p, ok in pushes]
    return ["", f"**The contact's push on the built cell (eps0/x0 axis):** the largest net fluid-wall force on one "
            f"fluid particle before the first step ({_contact_words()}), against the turgor load of one wall "
            f"particle, P_T x0 Z0 = {load:.2g} N: " + "; ".join(parts) + ". The repulsion grows as (r0/r)^8 inside "
            "the contact's one distance r0, so a fluid built closer to the wall than the contact holds it starts "
            "with a push many orders above the load. In the paper the contact distance is each pair's own start "
            "distance (Section 2.2), under which any built gap starts without a push."]


def _crossing(q: FrontPoint) -> str:
    return f", on {q.crossing}: a trend passing through zero, not a converged error" if q.crossing else ""


def _contact_lines(c: ContactScaling | None) -> list[str]:
    if c is None:
        return []
    w = c.worst
    return ["", f"**Contact scaled with the load (f0_rf ~ x0^2, the decks' default) against Table 1's f0 at every "
            f"n_w:** the consistency error changes by at most "
            f"{c.change:.2f} points (n_w = {w:.0f}: {c.plain[w]:+.2f} -> {c.scaled[w]:+.2f} %); its spread over "
            f"n_w = {', '.join(f'{n:.0f}' for n in c.both)} goes from {c.spread(c.plain):.2f} to "
            f"{c.spread(c.scaled):.2f} points. "
            + ("Most of the resolution dependence comes from the contact strength." if c.from_contact else
               "The contact strength is not what makes the error depend on resolution.")]


def _noise_lines(same: list[dict[str, float]]) -> list[str]:
    if not same:
        return []
    return ["", "**Timing noise:** runs that computed the same cell (identical results, the same run key "
            "reached by two axes) took " + "; ".join(
                " and ".join(f"{t:.1f} s" for t in g.values())
                + f" ({next(iter(g)).split('-')[2].replace('np', '')} rank(s))" for g in same)
            + ": wall times differ by this much between machine loads."]


def _throughput_lines(t: Throughput) -> list[str]:
    lines = ["### Where the time goes, and how to use the 2 cores", "",
             f"Timings of {t.steps} steps of the fresh deck from the built cell, each alone on "
             "the machine (`alone` runs of the cache). Side by side = a fresh-state run of the resolution study "
             "(part 3) while another 1-rank run used the other core. Throughput gain = two side-by-side 1-rank runs "
             "against one 2-rank run after the other (> 1: run two 1-rank jobs).", ""]
    rows = [[w.nw, w.n_f, num(w.alone1, ".0f"), num(w.alone2, ".0f"), num(w.alone1 / w.alone2, ".2f"),
             num(w.side, ".0f"), num(2 * w.alone2 / w.side, ".2f"), num(w.ns_particle, ".0f")] for w in t.rows]
    lines += md_table(["n_w", "n_f", "1 rank alone (us/step)", "2 ranks alone (us/step)", "2-rank speed-up",
                       "1 rank side by side (us/step)", "throughput gain of 2 x 1 rank", "ns per particle-step (1 rank)"],
                      rows)
    lines.append("")
    if t.profile:
        lines += ["Profile (percent of the loop time, LAMMPS' task timing table; Bond includes the angle style; "
                  "Modify = the fluid fix with its per-step geometry gather, nve, enforce2d and the steady-state "
                  "bookkeeping):", ""]
        lines += md_table(["run", "Pair", "Bond+Angle", "Neigh", "Comm", "Modify", "Other"],
                          [[run] + [num(tb.get(k, math.nan), ".1f") for k in ("Pair", "Bond", "Neigh", "Comm", "Modify",
                                                                               "Other")] for run, tb in t.profile])
        lines.append("")
    return lines


def figure(r: Part1, png: Path) -> Path:
    """The Pareto front; error and wall time against resolution."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, ax = plt.subplots(1, 3, figsize=(13.5, 3.8))
    marks = {"n_w": "o", "h0/x0": "^", "eps0/x0": "v", "dt": "D"}
    for k, (axis, items) in enumerate(r.axes.items()):
        q = [(fr.wall, abs(fr.get("cerr"))) for _, fr in items if fr.ok]
        if q:
            hollow = "2 ranks" in axis      # 2-rank runs: hollow markers in their axis' colour
            ax[0].scatter(*zip(*q), marker=marks.get(axis.split(" (")[0].split(",")[0], "x"), label=axis, s=25,
                          facecolors="none" if hollow else f"C{k}", edgecolors=f"C{k}")
    if r.front:
        ax[0].plot([q.wall for q in r.front], [q.error for q in r.front], "k--", lw=0.8, label="Pareto front")
    ax[0].axhline(PAPER_ERROR_PCT, color="gray", lw=0.8, ls=":")
    ax[0].set_xscale("log"); ax[0].set_yscale("log")
    ax[0].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax[0].set_xlabel("wall time to steady state or guard (s)"); ax[0].set_ylabel("|consistency error| (%)")
    ax[0].legend(fontsize=7)
    for axis, mk in (("n_w (1 rank)", "o-"), ("n_w (2 ranks)", "s-"), (S.FIXED_CONTACT_AXIS, "^--")):
        items = [(pt.value, fr) for pt, fr in r.axes.get(axis, []) if fr.ok]
        if items:
            ax[1].plot([v for v, _ in items], [abs(fr.get("cerr")) for _, fr in items], mk, label=axis)
            ax[2].plot([v for v, _ in items], [fr.wall for _, fr in items], mk, label=axis)
    ax[1].axhline(PAPER_ERROR_PCT, color="gray", lw=0.8, ls=":")
    ax[1].set_yscale("log"); ax[1].set_xlabel("n_w"); ax[1].set_ylabel("|consistency error| (%)")
    ax[2].set_xlabel("n_w"); ax[2].set_ylabel("wall time (s)"); ax[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=80, metadata={"Software": None})
    plt.close(fig)
    return png
