"""The steady-state criterion of the state decks (``inputs/steady.lmp``), in Python.

The decks sample the fluid mass M, the area A and the elongation EL every ``check`` steps and keep the last
``baseline`` samples (``fix cell/history``).  For each sampled quantity y the least-squares line
y = a + b t against the step t gives

* the drift across the samples' span, D = b (t_max - t_min), and
* its standard error from the residual scatter, SE = s (t_max - t_min) / sqrt(Sxx), with
  s^2 = sum of squared residuals / (n - 2) and Sxx = sum (t - mean t)^2.

A state is steady when, with the baseline full, (|D| + k SE) / |mean y| < ``tol`` for M, A and the
elongation EL (decks before 2026-12-24: M and A),
the r.m.s. speed is below ``vtol`` and at least ``minsteps`` steps have run (behind a stage-2 deck's
mass ramp: a full baseline after the ramp's end; docs/decks.md, 'Steady state and the guard', derives
the thresholds).  This module is the reference the deck is tested
against (tests/test_steady.py) and replays the criterion over the logs of finished runs
(:func:`replay`, ``scripts/steady_criterion.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..model.params import param, run_steps, steady_from


@dataclass(frozen=True)
class Drift:
    """The least-squares drift of one window of samples, relative to the window's mean."""

    drift: float        #: D / |mean|: relative change of the fitted line across the span
    se: float           #: SE(D) / |mean|: its standard error from the residual scatter
    k: float            #: standard errors added in :attr:`bound`

    @property
    def bound(self) -> float:
        """|D| + k SE, relative: the largest drift the window is compatible with."""
        return abs(self.drift) + self.k * self.se


def drift(steps: Sequence[float], values: Sequence[float], k: float) -> Drift:
    """:class:`Drift` of ``values`` sampled at ``steps`` (as the deck computes it: one or two samples
    have no scatter, and one sample no slope, so the deck's guards are reproduced here)."""
    t = np.asarray(steps, dtype=float)
    y = np.asarray(values, dtype=float)
    if t.shape != y.shape or t.size == 0:
        raise ValueError(f"steps and values must be non-empty and of one length, got {t.size} and {y.size}")
    n = t.size
    dt = t - t.mean()
    dy = y - y.mean()
    sxx = float(np.sum(dt * dt))
    sxx = sxx if sxx != 0.0 else 1.0
    b = float(np.sum(dt * dy)) / sxx
    r = dy - b * dt
    span = float(t.max() - t.min())
    mean = abs(float(y.mean()))
    se = math.sqrt(float(np.sum(r * r)) / (n - 2 if n > 2 else 1) / sxx) * span
    return Drift(b * span / mean, se / mean, k)


@dataclass(frozen=True)
class Criterion:
    """The thresholds of the criterion (defaults: ``inputs/params.lmp``)."""

    tol: float          #: relative bound on |D| + k SE, for M and for A
    k: float            #: standard errors added to the drift
    baseline: int       #: samples in the fit; no steady state before it is full
    vtol: float         #: r.m.s. speed (m/s)
    minsteps: int       #: no steady state before this step (behind a mass ramp: a baseline after its end)
    check: int          #: steps between samples

    @classmethod
    def from_params(cls, overrides: Mapping[str, object] | None = None, stage: int = 0,
                    xfrac: float | None = None) -> "Criterion":
        """The decks' criterion, with ``-var`` style ``overrides`` (name -> value), for a deck of ``stage``
        (1: a stage-1 state deck, whose step counts follow its time step dtstage1; 2: a stage-2 deck of
        X/X0 = ``xfrac``, whose step is dtstage2's)."""
        o = dict(overrides or {})

        def get(name: str) -> float:
            return float(o[name]) if name in o else float(param(name))

        svars = {k: str(v) for k, v in o.items()}
        return cls(tol=get("tol"), k=get("steadyk"), baseline=int(get("baseline")), vtol=get("vtol"),
                   minsteps=steady_from(svars, stage, xfrac), check=run_steps("check", svars, stage, xfrac))

    def bounds(self, steps: Sequence[float], mass: Sequence[float], area: Sequence[float]) -> tuple[Drift, Drift]:
        """(:class:`Drift` of the mass, of the area) over the newest ``baseline`` samples."""
        s = slice(-self.baseline, None)
        return (drift(steps[s], mass[s], self.k), drift(steps[s], area[s], self.k))

    def steady(self, steps: Sequence[float], mass: Sequence[float], area: Sequence[float], vrms: float,
               elong: Sequence[float] | None = None) -> bool:
        """The deck's ``v_steady`` at the newest sample, given the samples so far (oldest first);
        ``elong``, the elongation's samples (None: the criterion of older decks, on M and A alone)."""
        if len(steps) < self.baseline or steps[-1] < self.minsteps or not vrms < self.vtol:
            return False
        dm, da = self.bounds(steps, mass, area)
        if elong is not None and not drift(steps[-self.baseline:], elong[-self.baseline:], self.k).bound < self.tol:
            return False
        return dm.bound < self.tol and da.bound < self.tol


@dataclass(frozen=True)
class Series:
    """Samples of one run, oldest first (repeated samples of segment starts kept, as the deck keeps
    them in its window)."""

    steps: np.ndarray
    mass: np.ndarray
    area: np.ndarray
    vrms: np.ndarray
    source: str = ""    #: where they were read from
    elong: np.ndarray | None = None    #: the elongation's samples (None: a deck that did not sample it)


def first_steady(series: Series, crit: Criterion) -> int | None:
    """Index of the first sample at which ``crit`` stops the run (None: never)."""
    for i in range(len(series.steps)):
        j = i + 1
        el = None if series.elong is None else series.elong[:j]
        if crit.steady(series.steps[:j], series.mass[:j], series.area[:j], float(series.vrms[i]), el):
            return i
    return None


# ---------------------------------------------------------------- reading runs

def parse_check(line: str) -> dict[str, float] | None:
    """The numbers of one ``steady-state check:`` line of steady.txt: step, dM, dA, vrms and, from
    decks with this criterion, n, M, A, driftM, seM, driftA, seA and (since 2026-12-24) E, dE/E, driftE,
    seE of the elongation (None: not such a line)."""
    tok = line.split()
    if len(tok) < 10 or tok[0] != "steady-state" or tok[1] != "check:":
        return None
    try:
        rec: dict[str, float] = {"step": int(tok[3]), "dM": float(tok[5]), "dA": float(tok[7]),
                                 "vrms": float(tok[9])}
        for key, val in zip(tok[11::2], tok[12::2]):
            rec[key] = float(val)
    except ValueError:
        return None
    return rec


def read_steady(path: Path) -> list[dict[str, float]]:
    """Every check of a steady.txt, in file order."""
    return [r for r in (parse_check(l) for l in Path(path).read_text().splitlines()) if r is not None]


def series_from_steady(path: Path) -> Series | None:
    """The samples of a steady.txt written by a deck with this criterion (None for an older one,
    whose lines carry no samples)."""
    recs = read_steady(path)
    if not recs or "M" not in recs[0]:
        return None
    elong = np.array([r["E"] for r in recs]) if all("E" in r for r in recs) else None
    return Series(np.array([r["step"] for r in recs], dtype=float), np.array([r["M"] for r in recs]),
                  np.array([r["A"] for r in recs]), np.array([r["vrms"] for r in recs]), str(path), elong)


def series_from_log(path: Path) -> Series:
    """The thermo samples of a log.lammps (fluid mass f_fl[1], area c_geo[1], v_vrms), every
    ``thermoevery`` steps: coarser than the deck's checks, for runs of older decks."""
    from ..measure.io import thermo_series

    t = thermo_series(path)
    return Series(t.column("Step"), t.column("f_fl[1]"), t.column("c_geo[1]"), t.column("v_vrms"), str(path))


def thinned(crit: Criterion, every: int) -> Criterion:
    """``crit`` for samples every ``every`` steps instead of ``check``: the same baseline in steps."""
    n = max(3, int(round((crit.baseline - 1) * crit.check / every)) + 1)
    return Criterion(crit.tol, crit.k, n, crit.vtol, crit.minsteps, every)


@dataclass(frozen=True)
class Replay:
    """The criterion replayed over one finished run."""

    run: str
    end_step: int                 #: the run's last step
    old_stop: int | None          #: where the run's own criterion stopped it (None: the guard)
    new_stop: int | None          #: where ``crit`` would have (None: not within the run)
    dmass: float | None           #: M at new_stop / M at the run's last step - 1
    darea: float | None           #: A at new_stop / A at the end - 1
    sampling: int                 #: steps between the samples replayed
    source: str


def replay(outdir: Path, crit: Criterion, name: str | None = None) -> Replay:
    """Replay ``crit`` over the run in ``outdir``: from its steady.txt samples when the deck wrote
    them, else from the log's thermo rows (the baseline kept in steps)."""
    from .states import read_final

    s = series_from_steady(outdir / "steady.txt") if (outdir / "steady.txt").is_file() else None
    c = crit
    if s is None:
        s = series_from_log(outdir / "log.lammps")
        every = int(np.median(np.diff(s.steps)))
        c = thinned(crit, every)
    final = read_final(outdir / "final.txt") if (outdir / "final.txt").is_file() else {}
    old = int(final["step"]) if final.get("steady") == 1 else None
    i = first_steady(s, c)
    # the run's last values: final.txt's (the last step, past the last thermo row), else the last sample
    m_end = float(final.get("mass", s.mass[-1]))
    a_end = float(final.get("A", s.area[-1]))
    return Replay(name or str(outdir), int(final.get("step", s.steps[-1])), old,
                  None if i is None else int(s.steps[i]), None if i is None else float(s.mass[i] / m_end - 1),
                  None if i is None else float(s.area[i] / a_end - 1), c.check, s.source)


def table(rows: Iterable[Replay]) -> list[str]:
    """Markdown table lines of replays."""
    def step(x: int | None, none: str) -> str:
        return f"{x:,}".replace(",", " ") if x is not None else none

    def pct(x: float | None) -> str:
        return f"{100 * x:+.3f}" if x is not None else "-"

    out = ["| run | last step | old stop | new stop | M(new)/M(end) - 1 (%) | A(new)/A(end) - 1 (%) | samples every |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r.run} | {step(r.end_step, '-')} | {step(r.old_stop, 'guard')} | "
                   f"{step(r.new_stop, 'not in run')} | {pct(r.dmass)} | {pct(r.darea)} | {r.sampling} |")
    return out
