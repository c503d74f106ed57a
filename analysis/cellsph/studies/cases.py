"""The studies of the report: which runs each one needs, and the plan of a report call.

* Part 1, speed against error (fresh state, the decks' own steady-state criterion):
  resolution n_w = 40..160 on 1 and 2 ranks, h0/x0 (15-26 neighbours), eps0/x0 = 1 .. 0.1,
  time step 0.5 .. 8 x 1e-9 s.
* Part 2, hard cases: a matrix of hard runs, each given a verdict.
* Part 3, the paper's sensitivity studies (Fig. 8-17): the dryness states for each variant of
  one parameter, run with the *sensitivity protocol* below.

Sensitivity protocol (cheaper than the decks' defaults, checked against them in the report):
six states (fresh, 100 kPa, 0 kPa; X/X0 = 0.6, 0.4, 0.2), steady-state tolerance 1e-2
instead of the decks' 1e-3 (the drift bound over the baseline, docs/decks.md), stage 1 capped at 0.3 ms, stage 2 ramping the
mass over 2e5 steps (0.2 ms) and capped at 0.35 ms.  Every run of part 1 and 3 uses one MPI rank (two side by side) except
the resolution axis' 2-rank runs, which run alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..model.params import deck_dt, deck_stage, deck_xfrac, param, run_steps
from ..runs.cache import EPS0_DEFAULT, Run, make_run

#: Table 1's resolution n_w
NW = int(param("nw"))


def times(name: str, factor: float) -> str:
    """Deck text of ``factor`` x the parameter ``name`` of inputs/params.lmp, as a short
    exponent (``times("Lp", 100)`` = '2.5e-4')."""
    mantissa, exp = f"{factor * param(name):.6e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exp)}"

#: output cadence of every study run (not part of a run's key)
IO = {"dumpevery": "100000", "restartevery": "50000", "thermoevery": "10000"}
#: Part 1: the guard of the fresh-state runs (model time, s: 800 000 steps at 1e-9 s)
GUARD = 8e-4


#: a batch job's wall time: part 1's measured 1-rank cost (about 160 ns per particle-step, n_w = 40..160,
#: docs/results/report.md) times this margin for a slower or shared cluster core, at least 15 minutes
WALL_NS_PER_PARTICLE_STEP = 160
WALL_MARGIN = 3.0


def walltime_hours(run: Run) -> float:
    """The wall time (h) to request for ``run`` as a batch job: its guard in steps (the decks' default
    maxtime / dt without one) x its particles (n_w + about 0.08 n_w^2 fluid) x the measured cost,
    with no speed-up assumed for more ranks."""
    steps = run_steps("maxsteps", {"nw": str(run.nw), **run.vars}, deck_stage(run.deck), deck_xfrac(run.deck))
    particles = run.nw + 0.08 * run.nw ** 2
    return max(0.25, round(WALL_MARGIN * steps * particles * WALL_NS_PER_PARTICLE_STEP * 1e-9 / 3600, 2))


def fresh(nw: int = NW, nprocs: int = 1, eps0: float = EPS0_DEFAULT, **var: object) -> Run:
    """The fresh state with the decks' steady-state criterion and part 1's guard (model time)."""
    var.setdefault("maxtime", GUARD)
    return make_run("fresh", nw, nprocs, eps0, IO, **var)


@dataclass(frozen=True)
class Point:
    """One point of a part-1 axis."""

    axis: str
    value: float
    label: str
    run: Run


RESOLUTIONS = (40, 60, 80, 100, 120, 140, 160)
#: the part-1 axis of the resolutions with the fluid-wall strengths left at Table 1's values
FIXED_CONTACT_AXIS = "n_w, f0_rf fixed (1 rank)"
H0_RATIOS = (1.1, 1.2, 1.3, 1.4, 1.45)
EPS0_RATIOS = (1.0, 0.5, 0.2, 0.1)
TIME_STEPS = (0.5e-9, 1e-9, 2e-9, 4e-9, 8e-9)


def part1_points(resolutions=RESOLUTIONS, h0=H0_RATIOS, eps0=EPS0_RATIOS, dts=TIME_STEPS, nw: int = NW,
                 guard: float = GUARD) -> list[Point]:
    """Every run of part 1 (the base setting appears on every axis; it is one run)."""
    pts: list[Point] = []
    for n in resolutions:
        for p in (1, 2):
            pts.append(Point(f"n_w ({p} rank{'s' if p > 1 else ''})", n, f"n_w = {n}",
                             fresh(n, p, maxtime=guard)))
    # the decks scale the contact strength with the load per fluid particle (contactscale yes:
    # f0 ~ x0^2, Table 1 at n_w = 100); against it, Table 1's f0 at every n_w (contactscale no)
    for n in resolutions:
        run = fresh(n, 1, maxtime=guard) if n == nw else fresh(n, 1, maxtime=guard, contactscale="no")
        pts.append(Point(FIXED_CONTACT_AXIS, n, f"n_w = {n}, Table 1's f0 (unscaled)", run))
    for p in (1, 2):
        ranks = f" ({p} rank{'s' if p > 1 else ''})"
        for r in h0:
            run = fresh(nw, p, maxtime=guard) if r == param("h0ratio") else fresh(nw, p, maxtime=guard, h0ratio=r)
            pts.append(Point("h0/x0" + ranks, r, f"h0/x0 = {r:g}", run))
        for e in eps0:
            pts.append(Point("eps0/x0" + ranks, e, f"eps0/x0 = {e:g}", fresh(nw, p, eps0=e, maxtime=guard)))
    dt0 = deck_dt({"nw": str(nw)}, stage=1)    # the fresh deck's own step at this n_w (dtstage1's rule)
    for dt in sorted(set(dts) | {dt0}):
        if dt == dt0:
            run = fresh(nw, maxtime=guard)
        elif dt > dt0:   # beyond the deck's step: the hard-case runs (their guard)
            run = hard_case(f"dt_{dt:.0e}".replace("e-0", "e-")).run()
        else:             # the decks' sampling and guard are model times: the same at any dt
            run = fresh(nw, maxtime=guard, dt=f"{dt:.0e}")
        pts.append(Point("dt (1 rank)", dt, f"dt = {dt:g} s", run))
        if dt < dt0:     # the stable steps also on 2 ranks (the unstable ones fail the same way)
            pts.append(Point("dt (2 ranks)", dt, f"dt = {dt:g} s", run.with_(nprocs=2)))
        elif dt == dt0:
            pts.append(Point("dt (2 ranks)", dt, f"dt = {dt:g} s", fresh(nw, 2, maxtime=guard)))
    return pts


#: steps of a throughput timing (alone on the machine, no steady-state halt)
BENCH_STEPS = 20000


def bench(nw: int, nprocs: int, steps: int = BENCH_STEPS) -> Run:
    """A timing of the fresh deck: ``steps`` steps alone on the machine on ``nprocs`` ranks."""
    return make_run("fresh", nw, nprocs, io={"dumpevery": str(10 * steps), "restartevery": str(10 * steps),
                                            "thermoevery": str(steps)}, alone=True,
                    maxsteps=steps, minsteps=10 * steps)


# ---------------------------------------------------------------- part 2
@dataclass(frozen=True)
class Case:
    """A hard case: a deck with overrides, what it tests, the stage-2 target if any."""

    name: str
    deck: str
    what: str
    var: dict[str, str] = field(default_factory=dict)
    xfrac: float | None = None
    nw: int = NW
    remedy: str = ""            #: the failure mechanism found and what stabilises it
    guard: float | None = None  #: this case's own guard (model time, s), else the matrix's

    def run(self, guard: float = 7e-4) -> Run:
        return make_run(self.deck, self.nw, 1, io=IO, maxtime=self.guard or guard, **self.var)


# mechanisms and remedies found for the hard cases (docs/results/report.md, part 2)
_JUMP = ('Setting rho = X rho0 at once gives P = K (X^7 - 1), about -20 MPa: the wall tears (an element beyond'
    " 1.5 L0) or a density goes negative. Built-in remedy: the stage-2 decks' mass ramp (`fix "
    'cellfluid/drying ramp`), which keeps the suction at a few hundred Pa.')
_RAMP = ('With the ramp the wall holds and the fluid stays inside at the target mass; the fluid detaches from '
    'the wall and is left under strong suction, so the cell stops contracting (stronger attraction would '
    'keep it attached).')
_LP = ('Stable: a larger L_p relaxes the pressures faster and raises the consistency error (the figures); '
    'beyond the explicit step\'s limit, `-var implicit yes` (below).')
_LP_EXPLICIT = ("The explicit Eq. 17 step takes more than a particle's mass in one step (the fix stops with an error "
    'naming L_p). Remedy built: `transfer Lp Pi implicit` (`-var implicit yes`), backward-Euler Eq. 17 '
    'per particle.')
_LP_IMPLICIT = ('The remedy of lp_x100 / lp_x200.')
_STAGE2_SLOW = ('Keeps every invariant; 0.4 of the 0.7 ms are the ramp and the softer or stiffer wall settles slowly: '
    'the same case with a 1.5 ms guard (next rows) tells whether a longer run finishes it.')
_RESOLUTION = ('The coarsest and finest cells of the study with the decks\' contact (its strengths scaled as x0^2, '
    'contactscale yes); their consistency errors beside the other resolutions: part 1, n_w axis.')
_DT = ("The fresh deck runs at its stage-1 step, min(4e-9 s, 0.24 h0/c) = 3.93e-9 s at n_w = 100; pair "
    'sph/cellfluid warns above the fluid\'s acoustic limit 0.25 h/c (4.09e-9 s at n_w = 100). The verdict says '
    'whether the cell holds at this step.')
_DT_STAGE2 = ('From the built cell at P_T = 0 (start cold) the first steps stir the fluid to a few m/s, and at '
    '2e-9 s that start-up is what breaks or inflates the cell (docs/results/timestep.md); from the built cell the '
    "stage-2 decks keep Table 1's 1e-9 s. Their default, the flaccid start with Eq. 17 beside the ramp, runs at "
    'min(2e-9 s, 0.24 h0 sqrt(X/X0)/c) (docs/decks.md, \'Stage 2\').')
_LONGER = 'Does a longer run reach the steady state? (the verdict says)'
_FOLD = ('Does a longer run reach the steady state? At 10 f0_a the attraction folds the wall onto itself (the '
    "paper's self-folding) and a fold can pass through another part of the wall: the point wall-wall contacts "
    'leave a finite barrier between two bonded wall atoms (the crossing atom of part 3\'s 10 f0_a cell at '
    'X/X0 = 0.2 sits 0.51 element lengths from both ends of the element it crossed). Remedy built: '
    '`-var wallseg yes`, the wall-wall repulsion through the elements\' lines (next row).')
_WALLSEG = ('The remedy of fa_10_long: pair cellwall/lj wallseg yes, against whose lines a wall atom cannot pass '
    '(docs/styles/pair_cellwall_lj.md).')

HARD_CASES = (
    Case("jump_x020", "moisture_020", "X/X0 = 0.2 set at once (rho = 0.2 rho0) on the full cell",
         {"rampsteps": "1", "start": "cold"}, 0.2,
         remedy=_JUMP),
    Case("jump_x010", "moisture_020", "X/X0 = 0.1 set at once on the full cell",
         {"xfrac": "0.1", "rampsteps": "1", "start": "cold"}, 0.1,
         remedy=_JUMP),
    Case("ramp_x010", "moisture_020", "X/X0 = 0.1 by the decks' 0.4 ms mass ramp", {"xfrac": "0.1"}, 0.1,
         remedy=_RAMP),
    *(Case(f"lp_x{k}", "fresh", f"fresh cell, L_p x {k}", {"Lp": times("Lp", k)}, remedy=_LP)
      for k in (2, 5, 10, 20)),
    # the explicit step's limit falls as 1/dt: about 120 x Table 1 at 1e-9 s, 30 x at the stage-1 decks' 3.93e-9 s
    Case("lp_x50", "fresh", "fresh cell, L_p x 50 (explicit Eq. 17)", {"Lp": times("Lp", 50)},
         remedy=_LP_EXPLICIT),
    Case("lp_x100", "fresh", "fresh cell, L_p x 100 (explicit Eq. 17)", {"Lp": times("Lp", 100)},
         remedy=_LP_EXPLICIT),
    Case("lp_x200", "fresh", "fresh cell, L_p x 200 (explicit Eq. 17)", {"Lp": times("Lp", 200)},
         remedy=_LP_EXPLICIT),
    Case("lp_x100_implicit", "fresh", "fresh cell, L_p x 100, implicit Eq. 17 (the remedy)",
         {"Lp": times("Lp", 100), "implicit": "yes"},
         remedy=_LP_IMPLICIT),
    Case("lp_x200_implicit", "fresh", "fresh cell, L_p x 200, implicit Eq. 17 (the remedy)",
         {"Lp": times("Lp", 200), "implicit": "yes"},
         remedy=_LP_IMPLICIT),
    Case("stiff_8E", "moisture_020", "X/X0 = 0.2, wall stiffness 8 E", {"G": times("G", 8)}, 0.2,
         remedy=_STAGE2_SLOW),
    Case("kb_0.01", "moisture_040", "X/X0 = 0.4, bending 0.01 k_b", {"kb": times("kb", 0.01)}, 0.4,
         remedy=_STAGE2_SLOW),
    Case("kb_100", "moisture_040", "X/X0 = 0.4, bending 100 k_b", {"kb": times("kb", 100)}, 0.4,
         remedy=_STAGE2_SLOW),
    Case("fa_10", "moisture_040", "X/X0 = 0.4, attraction 10 f0_a", {"f0a": times("f0a", 10)}, 0.4,
         remedy=_STAGE2_SLOW),
    Case("stiff_8E_long", "moisture_020", "stiff_8E with a 1.5 ms guard", {"G": times("G", 8)}, 0.2,
         remedy=_LONGER, guard=1.5e-3),
    Case("kb_0.01_long", "moisture_040", "kb_0.01 with a 1.5 ms guard", {"kb": times("kb", 0.01)}, 0.4,
         remedy=_LONGER, guard=1.5e-3),
    Case("kb_100_long", "moisture_040", "kb_100 with a 1.5 ms guard", {"kb": times("kb", 100)}, 0.4,
         remedy=_LONGER, guard=1.5e-3),
    Case("fa_10_long", "moisture_040", "fa_10 with a 1.5 ms guard", {"f0a": times("f0a", 10)}, 0.4,
         remedy=_FOLD, guard=1.5e-3),
    Case("fa_10_long_wallseg", "moisture_040", "fa_10_long, the wall-wall repulsion through the elements",
         {"f0a": times("f0a", 10), "wallseg": "yes"}, 0.4, remedy=_WALLSEG, guard=1.5e-3),
    Case("nw40", "fresh", "fresh cell, n_w = 40", {}, None, 40,
         remedy=_RESOLUTION),
    Case("nw160", "fresh", "fresh cell, n_w = 160", {}, None, 160,
         remedy=_RESOLUTION),
    Case("dt_2e-9_x060", "moisture_060", "X/X0 = 0.6 from the built cell (start cold), dt = 2e-9 s",
         {"dt": "2e-9", "start": "cold"}, 0.6, remedy=_DT_STAGE2),
    Case("dt_4e-9", "fresh", "fresh cell, dt = 4e-9 s (the acoustic limit 0.25 h/c)", {"dt": "4e-9"},
         remedy=_DT),
    Case("dt_8e-9", "fresh", "fresh cell, dt = 8e-9 s (twice the acoustic limit)", {"dt": "8e-9"},
         remedy=_DT),
)


# ---------------------------------------------------------------- part 3
#: (deck, X/X0 or None for stage 1) of the sensitivity protocol
SENS_STATES = (("fresh", None), ("turgor_100", None), ("turgor_000", None),
               ("moisture_060", 0.6), ("moisture_040", 0.4), ("moisture_020", 0.2))
SENS_STAGE1 = {"tol": "1e-2", "maxtime": "3e-4"}
SENS_STAGE2 = {"tol": "1e-2", "maxtime": "3.5e-4", "ramptime": "2e-4"}


@dataclass(frozen=True)
class Variant:
    label: str
    value: float              #: the varied quantity (multiple of Table 1, or n_w)
    var: dict[str, str] = field(default_factory=dict)
    nw: int = NW
    base: bool = False        #: Table 1 (the reference variant)


@dataclass(frozen=True)
class Study:
    """A sensitivity study: one figure pair of the paper."""

    name: str
    title: str
    figures: str              #: the paper's figure numbers
    variants: tuple[Variant, ...]
    paper: str                #: the paper's finding, in one sentence

    def runs(self, v: Variant, states=SENS_STATES, stage1=None, stage2=None) -> list[tuple[str, float | None, Run]]:
        out = []
        for deck, x in states:
            proto = dict((stage1 or SENS_STAGE1) if x is None else (stage2 or SENS_STAGE2))
            proto.update(v.var)
            out.append((deck, x, make_run(deck, v.nw, 1, io=IO, **proto)))
        return out


BASE = Variant("Table 1", 1.0, base=True)


def _scaled(label: str, name: str, factors) -> tuple[Variant, ...]:
    """Variants with the parameter ``name`` at ``factors`` x its Table-1 value (1: the base)."""
    return tuple(BASE if f == 1 else Variant(f"{f:g} {label}", f, {name: f"{param(name) * f:.6g}"}) for f in factors)


STUDIES = (
    Study("attraction_bending", "With and without wall bending stiffness (WBS) and wall-fluid attraction (WFAF)",
          "8-9",
          (Variant("WBS + WFAF", 1.0, base=True), Variant("no WBS", 2.0, {"kb": "0"}),
           Variant("no WFAF", 3.0, {"f0a": "0"}), Variant("neither", 4.0, {"kb": "0", "f0a": "0"})),
          "Without WBS the cell loses circularity and forms sharp local edges when dry; without WFAF the fluid "
          "separates from the wall at X/X0 = 0.2 and the cell does not shrink at 0.4-0.85; fresh cells hardly differ."),
    Study("f0a", "Wall-fluid attraction strength f0_a", "10-11", _scaled("f0_a", "f0a", (0.01, 0.1, 1, 5, 10)),
          "Weak attraction lets the fluid lose contact with the wall; strong attraction gives more area and diameter "
          "reduction, local wall collapse and self-folding, lower roundness; the perimeter is hardly affected."),
    Study("kb", "Wall bending stiffness k_b", "12-13", _scaled("k_b", "kb", (0.01, 0.1, 1, 10, 100)),
          "Low k_b gives sharp local bends; high k_b gives wall collapse or self-folding, a faster fall of area, "
          "diameter and roundness; the perimeter is hardly affected."),
    Study("E", "Wall stiffness E (through G = E/3)", "14-15", _scaled("E", "G", (1, 2, 4, 6, 8)),
          "Stiffer walls resist the fall of area and diameter at early and intermediate dryness (not at the end), "
          "clearly resist the perimeter reduction, wrinkle more when dry; elongation and compactness barely change."),
    Study("resolution", "Particle resolution n_w (n_f from the builder)", "16-17",
          tuple(Variant("Table 1 (n_w = 100)", 100.0, base=True) if n == NW else Variant(f"n_w = {n}", float(n), nw=n)
                for n in RESOLUTIONS),
          "Low resolutions respond less to the moisture reduction (area and diameter fall less, the cell stays round, "
          "no wrinkles); high resolutions follow the n_w = 100 model; the perimeter is the same for all."),
)


def hard_case(name: str) -> Case:
    return next(c for c in HARD_CASES if c.name == name)


# ---------------------------------------------------------------- the plan of a report call
@dataclass(frozen=True)
class Plan:
    """What one report call runs and reports (built by :func:`cellsph.studies.report.plan`)."""

    part1: tuple[Point, ...]                      #: part 1's points
    bench: tuple[Run, ...]                        #: part 1's timings, alone on the machine
    hard: tuple[Case, ...]                        #: part 2's cases
    hard_guard: float                             #: part 2's guard (model time, s), unless a case has its own
    studies: tuple[Study, ...]                    #: part 3's studies
    states: tuple[tuple[str, float | None], ...]  #: part 3's (deck, X/X0) per variant
    stage1: dict[str, str]                        #: part 3's protocol of the stage-1 states
    stage2: dict[str, str]                        #: part 3's protocol of the stage-2 states
    runs: tuple[Run, ...]                         #: every run of the requested parts
    tiny: bool = False                            #: the CI miniature

    def study_runs(self, st: Study, v: Variant) -> list[tuple[str, float | None, Run]]:
        """The (deck, X/X0, run) of variant ``v`` of study ``st`` under this plan's protocol."""
        return st.runs(v, self.states, self.stage1, self.stage2)
