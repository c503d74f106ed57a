"""The steady-state criterion: the Python reference (cellsph.runs.steady) on synthetic series, and
the deck's variables (inputs/steady.lmp) against it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cellsph.runs.steady import Criterion, Series, drift, first_steady, parse_check, read_steady
from cellsph.model.params import steady_from
from helpers import INPUTS, run_lmp, run_state

# the decks' sampling: a sample every 2000 steps, 100 samples in the fit (198 000 steps)
CRIT = Criterion(tol=1e-3, k=3.0, baseline=100, vtol=2e-2, minsteps=20000, check=2000)
SPAN = (CRIT.baseline - 1) * CRIT.check


def _series(y: np.ndarray, check: int = CRIT.check) -> Series:
    steps = np.arange(len(y), dtype=float) * check
    return Series(steps, y, np.ones_like(y), np.full(len(y), 1e-3))


def _stop(y: np.ndarray) -> float | None:
    i = first_steady(_series(y), CRIT)
    return None if i is None else i * CRIT.check


def test_drift_of_a_line_and_its_standard_error() -> None:
    t = np.arange(50, dtype=float) * 10
    d = drift(t, 2.0 + 1e-3 * t, k=3)
    assert d.drift == pytest.approx(1e-3 * 490 / np.mean(2.0 + 1e-3 * t), rel=1e-12)
    assert d.se < 1e-12                                      # no scatter about a line
    rng = np.random.default_rng(1)
    # SE against the scatter of D over many noisy windows: the formula is the estimator's spread
    ds = [drift(t, 1.0 + 1e-2 * rng.standard_normal(t.size), k=3) for _ in range(2000)]
    spread = np.std([x.drift for x in ds])
    assert np.mean([x.se for x in ds]) == pytest.approx(spread, rel=0.05)
    assert spread == pytest.approx(1e-2 * 490 / math.sqrt(np.sum((t - t.mean()) ** 2)), rel=0.05)


@pytest.mark.parametrize("tau", [SPAN / 2, SPAN])
def test_relaxation_with_noise_stops_within_a_few_relaxation_times(tau) -> None:
    rng = np.random.default_rng(2)
    steps = np.arange(1000) * CRIT.check
    # a 5 % relaxation plus white noise of 1e-4 (10 % of tol) on a value of 1
    y = 1.0 + 0.05 * np.exp(-steps / tau) + 1e-4 * rng.standard_normal(steps.size)
    stop = _stop(y)
    assert stop is not None
    assert SPAN <= stop <= 6 * tau + SPAN / 2             # not before the baseline is full
    assert 0.05 * math.exp(-stop / tau) < 0.6 * CRIT.tol   # the derived bound on what is left


def test_slow_drift_below_the_noise_per_window_never_stops() -> None:
    rng = np.random.default_rng(3)
    sigma = 0.5 * CRIT.tol              # noise the criterion accepts (below tol / (k sqrt(12/n)))
    n = 4000                            # 8e6 steps, 40 baselines
    per_window = 0.3 * sigma            # drift over 10 samples (20 000 steps): well inside the noise
    noise = sigma * rng.standard_normal(n)
    drifting = 1.0 + per_window * np.arange(n) / 10 + noise
    assert _stop(drifting) is None
    assert _stop(1.0 + noise) is not None   # the same noise without the drift stops


def test_noise_above_the_tolerance_never_stops() -> None:
    rng = np.random.default_rng(4)
    z = rng.standard_normal(4000)
    assert _stop(1.0 + 2 * CRIT.tol * z) is None
    assert _stop(1.0 + 0.3 * CRIT.tol * z) == SPAN        # small noise: at the first full baseline


def test_speed_and_minsteps_gate_the_stop() -> None:
    y = np.ones(200)
    s = _series(y)
    assert first_steady(s, CRIT) == CRIT.baseline - 1
    fast = Series(s.steps, s.mass, s.area, np.full(200, 3e-2))
    assert first_steady(fast, CRIT) is None
    late = Criterion(CRIT.tol, CRIT.k, CRIT.baseline, CRIT.vtol, 300000, CRIT.check)
    assert first_steady(s, late) == 150


def test_criterion_defaults_are_the_decks() -> None:
    c = Criterion.from_params()
    assert (c.tol, c.k, c.baseline, c.check, c.minsteps) == (1e-3, 3.0, 100, 2000, 20000)
    # a stage-1 deck samples at the same model times in fewer steps (dtstage1 auto: 3.93e-9 s at n_w = 100,
    # 4e-9 s at n_w = 40)
    c1 = Criterion.from_params(stage=1)
    assert (c1.check, c1.minsteps) == (509, 5091)
    assert (Criterion.from_params({"nw": "40"}, stage=1).check) == 500
    assert Criterion.from_params({"dt": "5e-10"}, stage=1).check == 4000
    assert Criterion.from_params({"tol": "1e-2", "baseline": 7}).tol == 1e-2
    # a stage-2 deck: no stop before a full baseline after the 0.4 ms mass ramp
    # (3.043e-9 s at X/X0 = 0.6, n_w = 100: check 657, rampsteps 131 439)
    c2 = Criterion.from_params(stage=2, xfrac=0.6)
    assert (c2.tol, c2.check, c2.minsteps) == (1e-3, 657, 131439 + 99 * 657)
    assert Criterion.from_params({"ramptime": "1e-5", "dt": "2e-9"}, stage=2).minsteps == 5000 + 99 * 1000


def test_parse_check_reads_both_line_formats() -> None:
    old = "steady-state check: step 2000 dM/M 1.000e-03 dA/A 2.000e-04 vrms 1.000e-02 m/s"
    assert parse_check(old) == {"step": 2000, "dM": 1e-3, "dA": 2e-4, "vrms": 1e-2}
    new = old + " n 7 M 1.5e-09 A 1.9e-08 driftM -1e-04 seM 2e-05 driftA 3e-05 seA 1e-06"
    rec = parse_check(new)
    assert rec["n"] == 7 and rec["M"] == 1.5e-9 and rec["seA"] == 1e-6 and rec["step"] == 2000
    assert parse_check("# Fix print output for fix steadylog") is None


# ---------------------------------------------------------------- the deck's variables

BOX = ["units si", "dimension 2", "boundary f f p", "atom_style atomic", "region b block 0 1 0 1 -0.5 0.5",
       "create_box 1 b", "mass 1 1.0", "timestep 1.0", "fix nve all nve", "create_atoms 1 single 0.5 0.5 0"]
# deterministic pseudo-noise in [-1, 1) from the step (random() would differ between evaluations)
NOISE = "(2*(sin({s}*12.9898)*43758.5453-floor(sin({s}*12.9898)*43758.5453))-1)"


@pytest.mark.parametrize("ramp, first", [("no", 150), ("yes", 300 + 19 * 5)])
def test_deck_variables_decide_as_the_reference(tmp_path: Path, ramp: str, first: int) -> None:
    """inputs/steady.lmp on a relaxing series with noise: its bounds and decision at every check
    equal the Python reference's from the same samples; behind a mass ramp (300 steps) no stop
    before a full baseline after its end."""
    var = {"check": 5, "baseline": 20, "tol": 2e-3, "steadyk": 3, "vtol": 0.1, "minsteps": 150,
           "ramp": ramp, "rampsteps": 300}
    body = BOX + [f"variable {k} index {v}" for k, v in var.items()] + [
        f"variable steadyM equal 2e-9*(1+0.05*exp(-step/60)+3e-5*{NOISE.format(s='step')})",
        f"variable steadyA equal 3e-8*(1-0.02*exp(-step/40)+1e-4*{NOISE.format(s='(step+7)')})",
        f"variable steadyE equal 1.5*(1+0.03*exp(-step/100)+2e-4*{NOISE.format(s='(step+3)')})",
        "variable vrms equal 0.5*(step<200)+0.01",
        f"include {INPUTS / 'steady.lmp'}",
        "fix p all print 5 \"S $(step) $(v_steadyM:%.17g) $(v_steadyA:%.17g) $(v_vrms:%.17g) $(v_dM:%.17g) "
        "$(v_dA:%.17g) $(v_driftM:%.17g) $(v_seM:%.17g) $(v_bn) $(v_steady) $(v_steadyE:%.17g) $(v_dE:%.17g)\"",
        "run 700"]
    deck = tmp_path / "s.lmp"
    deck.write_text("\n".join(body) + "\n")
    rows = [[float(t) for t in l.split()[1:]] for l in run_lmp(deck).stdout.splitlines() if l.startswith("S ")]
    crit = Criterion(tol=2e-3, k=3, baseline=20, vtol=0.1, minsteps=first, check=5)
    assert crit.minsteps == steady_from({k: str(v) for k, v in var.items()}, stage=2)
    a = np.array(rows)
    steps, m, ar, v, el = a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 10]
    decisions, without_el = [], []
    for i in range(len(a)):
        j = i + 1
        dm, da = crit.bounds(steps[:j], m[:j], ar[:j])
        assert a[i, 8] == min(j, crit.baseline)
        if j >= 3:
            assert a[i, 4] == pytest.approx(dm.bound, rel=1e-9)
            assert a[i, 5] == pytest.approx(da.bound, rel=1e-9)
            assert a[i, 6] == pytest.approx(dm.drift, rel=1e-9, abs=1e-15)
            assert a[i, 7] == pytest.approx(dm.se, rel=1e-9, abs=1e-15)
            assert a[i, 11] == pytest.approx(drift(steps[:j][-20:], el[:j][-20:], 3).bound, rel=1e-9)
        ref = crit.steady(steps[:j], m[:j], ar[:j], v[i], el[:j])
        assert bool(a[i, 9]) == ref, f"step {steps[i]}"
        decisions.append(ref)
        without_el.append(crit.steady(steps[:j], m[:j], ar[:j], v[i]))
    # the series passes through both answers, so the comparison means something
    assert any(decisions) and not all(decisions)
    # the speed holds it to step 200, the drift bound beyond: both parts of the decision are compared
    # (behind the ramp, the ramp's end decides: the series is steady enough before it)
    stop = steps[decisions.index(True)]
    assert stop > 200 + 10 * crit.check
    assert (stop == first) == (ramp == "yes")
    # the elongation, which relaxes last, holds the stop back where no ramp does
    assert (steps[without_el.index(True)] < stop) == (ramp == "no")


def test_real_run_steady_lines_replay_to_the_same_bounds(tmp_path: Path) -> None:
    """A short fresh run: every steady.txt line's bounds follow from the samples the lines carry."""
    f = run_state(tmp_path, "fresh", nprocs=1, maxsteps=3000, check=100, baseline=8, minsteps=0)
    recs = read_steady(f["outdir"] / "steady.txt")
    assert len(recs) >= 30 and all("M" in r for r in recs)
    crit = Criterion.from_params({"check": 100, "baseline": 8, "minsteps": 0})
    steps = np.array([r["step"] for r in recs], dtype=float)
    m = np.array([r["M"] for r in recs])
    a = np.array([r["A"] for r in recs])
    for i, r in enumerate(recs):
        if i < 2:
            continue
        dm, da = crit.bounds(steps[:i + 1], m[:i + 1], a[:i + 1])
        assert r["n"] == min(i + 1, 8)
        assert r["dM"] == pytest.approx(dm.bound, rel=2e-3) and r["dA"] == pytest.approx(da.bound, rel=2e-3)
        assert r["driftM"] == pytest.approx(dm.drift, rel=2e-3, abs=1e-12)
    assert f["steady"] == 0          # 3000 steps of a relaxing fresh cell are far from steady
