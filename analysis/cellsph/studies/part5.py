"""Part 5 of the report: the wall-fluid contact's variants in one table, against the targets the contact is
held to, and the variant the decks use.

Nothing is run here: the figures are those of ``cellsph-contact`` (:mod:`.contact`, its CSV
``docs/results/contact.csv``: the steady fresh cell at n_w = 40 ... 160, the fresh cell at larger time
steps, the stage-2 states at n_w = 100) and of ``cellsph-peel`` (:mod:`.peel`, ``docs/results/peel.csv``:
each contact's capacity in the static peel test).  Each target is checked on those numbers; a target
whose figures were not measured for a variant is counted as not met and marked unmeasured.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .. import REPO_ROOT
from .common import md_table, num

CONTACT_CSV = REPO_ROOT / "docs" / "results" / "contact.csv"
PEEL_CSV = REPO_ROOT / "docs" / "results" / "peel.csv"
#: the variant of :data:`cellsph.studies.contact.VARIANTS` that names the decks' defaults in full
#: (tests/test_contact_study.py checks it against inputs/params.lmp)
DECKS = "segment"
NW_RANGE = (60, 80, 100, 120, 140, 160)     #: the resolutions of the first target
STAGE2 = ("moisture_060", "moisture_040", "moisture_020")
X_OF = {"moisture_060": "0.6", "moisture_040": "0.4", "moisture_020": "0.2"}


@dataclass
class Figures:
    """What the two CSVs hold of one variant."""

    name: str
    cerr: dict[int, tuple[float, float]] = field(default_factory=dict)    #: n_w -> (mean, spread) (%)
    steady_at: dict[int, bool] = field(default_factory=dict)               #: n_w -> the fresh cell was steady
    dt: dict[float, str] = field(default_factory=dict)                     #: dt -> 'steady' | 'guard' | 'breaks'
    stage2: dict[str, dict[str, float]] = field(default_factory=dict)      #: state -> its figures
    capacity: tuple[float, float] | None = None                            #: peel capacity, min and max (Pa)


def read(contact_csv: Path = CONTACT_CSV, peel_csv: Path = PEEL_CSV) -> list[Figures]:
    """Every variant of ``contact_csv`` in the order of its first row, with its peel capacity (the range
    over the peel test's gaps and offsets of the same ``ref`` and ``virtual``) where ``peel_csv`` has it."""
    from .contact import VARIANTS, keep_rows

    with open(contact_csv) as fh:
        names = list(dict.fromkeys(r["variant"] for r in csv.DictReader(fh)))
    # the CSV as cellsph-contact reads it back (--keep): fresh by (variant, n_w), time steps by (variant, dt),
    # stage 2 by (variant, state)
    fresh, dts, stage2 = keep_rows(Path(contact_csv), set(names))
    figs = {n: Figures(n) for n in names}
    for (name, nw), f in fresh.items():
        figs[name].cerr[nw] = (f["cerr_mean_pct"], f["cerr_std_pct"])
        figs[name].steady_at[nw] = f.get("steady") == 1.0
    for (name, dt), f in dts.items():
        figs[name].dt[dt] = "breaks" if f is None else "steady" if f.get("steady") == 1.0 else "guard"
    for (name, state), f in stage2.items():
        figs[name].stage2[state] = f
    caps: dict[tuple[str, str], list[float]] = defaultdict(list)
    if Path(peel_csv).is_file():
        with open(peel_csv) as fh:
            for r in csv.DictReader(fh):
                caps[(r["ref"], r["virtual"])].append(float(r["capacity_Pa"]))
    for f in figs.values():
        v = VARIANTS.get(f.name)
        if v is not None:
            c = caps.get((v.var.get("contactref", "none"), v.var.get("virtual", "yes")))
            if c:
                f.capacity = (min(c), max(c))
    return list(figs.values())


@dataclass(frozen=True)
class Target:
    """One target: a label, and a check that gives True / False, or None when not measured."""

    key: str
    label: str
    check: Callable[[Figures], bool | None]


def _cerr_all(f: Figures) -> bool | None:
    if any(n not in f.cerr for n in NW_RANGE):
        return None
    return max(abs(f.cerr[n][0]) for n in NW_RANGE) <= 0.5


def _cerr_100(f: Figures) -> bool | None:
    return None if 100 not in f.cerr else abs(f.cerr[100][0]) <= 0.1


def _dt2(f: Figures) -> bool | None:
    return None if 2e-9 not in f.dt else f.dt[2e-9] == "steady"


def _s2(f: Figures, states: tuple[str, ...], test: Callable[[dict[str, float]], bool]) -> bool | None:
    if any(s not in f.stage2 for s in states):
        return None
    return all(test(f.stage2[s]) for s in states)


TARGETS = (
    Target("T1", "|e| <= 0.5 % at every n_w from 60 to 160", _cerr_all),
    Target("T2", "|e| <= 0.1 % at n_w = 100", _cerr_100),
    Target("T3", "the fresh cell stable and steady at dt = 2e-9 s", _dt2),
    Target("T4", "< 2 % of the wall beyond the attraction's reach at every stage-2 state",
           lambda f: _s2(f, STAGE2, lambda s: s["detached_pct"] < 2.0)),
    Target("T5", ">= 30 curvature sign changes at X/X0 = 0.2",
           lambda f: _s2(f, ("moisture_020",), lambda s: s["sign_changes"] >= 30)),
    Target("T6", "EL/EL0 <= 1.6 and C/C0 >= 0.85 at X/X0 = 0.4",
           lambda f: _s2(f, ("moisture_040",), lambda s: s["EL/EL0"] <= 1.6 and s["C/C0"] >= 0.85)),
    Target("T7", "every stage-2 state steady before its guard",
           lambda f: _s2(f, STAGE2, lambda s: s["steady"] == 1.0)),
    Target("T8", "no stage-2 state's mean fluid pressure below -10 kPa",
           lambda f: _s2(f, STAGE2, lambda s: s["Pmean_kPa"] >= -10.0)),
)


def score(f: Figures) -> tuple[list[str], list[str]]:
    """(the targets met, the targets not measured) of one variant, by key."""
    met, unknown = [], []
    for t in TARGETS:
        ok = t.check(f)
        if ok is None:
            unknown.append(t.key)
        elif ok:
            met.append(t.key)
    return met, unknown


def protocol(name: str) -> str:
    """How a variant's stage-2 states start: from the flaccid cell (the decks' 'start stretched') or the cell
    as built, with or without Eq. 17 (Pi = 0) beside the mass ramp ('s2transfer', 'auto' = with the flaccid
    start)."""
    from .contact import VARIANTS

    v = VARIANTS.get(name)
    if v is None:
        return "-"
    start = v.var.get("start", "stretched")
    transfer = v.var.get("s2transfer", "auto")
    if transfer == "auto":
        transfer = "yes" if start == "stretched" else "no"
    return ("flaccid cell" if start == "stretched" else "built cell") + (", Eq. 17" if transfer == "yes" else "")


def _cap(c: tuple[float, float] | None) -> str:
    if c is None:
        return "-"
    return f"{c[0]:.0f}" if c[1] - c[0] < 0.5 else f"{c[0]:.0f}-{c[1]:.0f}"


def _pair(f: Figures, key: str, states: tuple[str, ...], spec: str) -> str:
    return " / ".join(num(f.stage2[s][key], spec) if s in f.stage2 else "-" for s in states)


@dataclass
class Result:
    """Part 5's figures: the variants, and the decks' variant (None if the CSV lacks it)."""

    figures: list[Figures]
    decks: Figures | None
    missing: int = 0


def compute(contact_csv: Path = CONTACT_CSV, peel_csv: Path = PEEL_CSV) -> Result:
    if not Path(contact_csv).is_file():
        return Result([], None, 1)
    figs = read(contact_csv, peel_csv)
    return Result(figs, next((f for f in figs if f.name == DECKS), None))


def headline(r: Result) -> str:
    if r.decks is None:
        return "contact: no variants' table (run cellsph-contact)"
    met, _ = score(r.decks)
    best = max(len(score(f)[0]) for f in r.figures)
    return f"contact: the decks' `{DECKS}` meets {len(met)} of {len(TARGETS)} targets (the most any of " \
           f"{len(r.figures)} variants meets: {best})"


def write(r: Result) -> list[str]:
    """The section's lines."""
    L = ["## 5. The wall-fluid contact: the variants and the decks' defaults", ""]
    if not r.figures:
        return L + ["(not measured yet: `cellsph-contact` writes docs/results/contact.csv)", ""]
    L += ["Nothing is run for this part: it reads `docs/results/contact.csv` (`cellsph-contact`, Table 1 values, "
          "2 MPI ranks: the steady fresh cell at n_w = 40 ... 160, the fresh cell at larger time steps and the "
          "stage-2 states at n_w = 100, each variant's settings named in full on its page "
          "[contact.md](contact.md)) and `docs/results/peel.csv` (`cellsph-peel`: the capacity of each law in "
          "the static peel test, the range over its gaps and offsets; [peel.md](peel.md)). The consistency "
          "error e is the steady-window mean. The targets:", ""]
    L += [f"* {t.key}: {t.label}" for t in TARGETS] + [""]
    rows = []
    for f in r.figures:
        met, unknown = score(f)
        rng = [abs(f.cerr[n][0]) for n in NW_RANGE if n in f.cerr]
        e100 = f"{f.cerr[100][0]:+.3f} +- {f.cerr[100][1]:.3f}" if 100 in f.cerr else "-"
        cap = _cap(f.capacity)
        s2 = [s for s in STAGE2 if s in f.stage2]
        pmin = min((f.stage2[s]["Pmean_kPa"] for s in s2), default=math.nan)
        rows.append([f"**{f.name}** (decks)" if f.name == DECKS else f.name, e100,
                     (f"{max(rng):.3f}" + ("" if len(rng) == len(NW_RANGE) else f" ({len(rng)} of {len(NW_RANGE)})"))
                     if rng else "-",
                     f.dt.get(2e-9, "-"), f.dt.get(3e-9, "-"), cap, protocol(f.name) if s2 else "-",
                     _pair(f, "detached_pct", STAGE2, ".0f"), _pair(f, "sign_changes", ("moisture_020",), ".0f"),
                     _pair(f, "EL/EL0", ("moisture_040", "moisture_020"), ".2f"),
                     _pair(f, "C/C0", ("moisture_040", "moisture_020"), ".2f"),
                     num(pmin, ".1f"), f"{sum(1 for s in s2 if f.stage2[s]['steady'] == 1.0)} of {len(s2)}" if s2 else "-",
                     f"{len(met)}: {', '.join(met) or 'none'}" + (f" ({', '.join(unknown)} not measured)" if unknown else "")])
    L += md_table(["variant", "e at n_w = 100 (%)", "largest abs(e), n_w 60-160 (%)", "dt 2e-9 s", "dt 3e-9 s",
                   "peel capacity (Pa)", "stage 2 from", "detached at X/X0 0.6 / 0.4 / 0.2 (%)", "sign changes at 0.2",
                   "EL/EL0 at 0.4 / 0.2", "C/C0 at 0.4 / 0.2", "lowest mean P, stage 2 (kPa)", "stage 2 steady",
                   "targets met"], rows)
    L.append("")
    L += _verdict(r)
    return L + [""]


def _verdict(r: Result) -> list[str]:
    """The sentences that read the table: what the decks' variant meets, which variants meet as many or
    more, and how they compare where no variant meets the targets."""
    if r.decks is None:
        return [f"The decks' variant `{DECKS}` is not in the table."]
    d = r.decks
    met, _ = score(d)
    out = [f"The decks use `{DECKS}` (inputs/params.lmp): it meets {', '.join(met) or 'none'} ({len(met)} of "
           f"{len(TARGETS)})."]
    never = [t.key for t in TARGETS if not any(t.check(f) for f in r.figures)]
    if never:
        out.append(f"No variant meets {', '.join(never)}.")
    rivals = [f for f in r.figures if f is not d and len(score(f)[0]) >= len(met)]
    for f in rivals:
        fm, _ = score(f)
        more = [k for k in fm if k not in met]
        less = [k for k in met if k not in fm]
        s = (f"`{f.name}` meets {len(fm)} ({', '.join(fm) or 'none'})"
             + (f": also {', '.join(more)}" if more else "") + (f", not {', '.join(less)}" if less else "") + ".")
        cmp = []
        if all(s2 in f.stage2 and s2 in d.stage2 for s2 in ("moisture_040", "moisture_020")):
            same = protocol(f.name) == protocol(d.name)
            cmp.append(f"at X/X0 = 0.4 / 0.2 `{DECKS}` leaves {_pair(d, 'detached_pct', ('moisture_040', 'moisture_020'), '.0f')} % "
                       f"of the wall detached against {_pair(f, 'detached_pct', ('moisture_040', 'moisture_020'), '.0f')} %"
                       + ("" if same else f" (stage 2 from the {protocol(f.name)} against the {protocol(d.name)}: "
                                          "not one protocol)"))
        if d.capacity and f.capacity:
            cmp.append(f"its peel capacity is {_cap(d.capacity)} Pa against {_cap(f.capacity)} Pa")
        if 100 in f.cerr and 100 in d.cerr:
            cmp.append(f"e at n_w = 100 is {d.cerr[100][0]:+.3f} +- {d.cerr[100][1]:.3f} % against "
                       f"{f.cerr[100][0]:+.3f} +- {f.cerr[100][1]:.3f} %")
        out.append(s + (" Beside it " + "; ".join(cmp) + "." if cmp else ""))
    if not any(all(t.check(f) for t in TARGETS[3:7]) for f in r.figures):
        strongest = d.capacity is not None and all(f.capacity is None or f.capacity[1] <= d.capacity[1]
                                                   for f in rivals)
        out.append("No variant meets every stage-2 target (T4-T7) at Table 1's f0_a; how much more attraction holds the wall is "
                   "measured in [stage2_adhesion.md](stage2_adhesion.md)"
                   + (f", and of the variants that meet as many targets `{DECKS}` pulls the hardest." if strongest and rivals
                      else "."))
    return [" ".join(out)]
