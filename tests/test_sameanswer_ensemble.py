"""The same-answer check over an ensemble of realizations (cellsph.studies.sameanswer.ensemble)."""

from __future__ import annotations

import math

import pytest

from cellsph.studies.sameanswer import TOL1, TOLABS2, TOLCERR, ensemble


def _table(stage: int, cerr: float, x: float, el: float = 1.2) -> dict[str, dict[str, str]]:
    row = {"state": "s", "stage": str(stage), "X/X0": f"{x!r}", "A/A0": "0.9", "D/D0": "0.95", "P/P0": "0.95",
           "R/R0": "1.0", "EL/EL0": f"{el!r}", "C/C0": "0.9", "consistency_error_mean_pct": f"{cerr!r}"}
    return {"s": row}


def test_paired_means_spreads_and_standard_errors() -> None:
    cold_c = [-0.02, 0.04, -0.07, 0.01]
    fast_c = [-0.10, -0.01, -0.12, -0.05]           # paired differences -0.08, -0.05, -0.05, -0.06
    cold_x = [0.97, 0.98, 0.975, 0.972]
    fast_x = [x * (1 + d) for x, d in zip(cold_x, (1e-4, -2e-4, 3e-4, 2e-4))]
    rows = ensemble([_table(1, c, x) for c, x in zip(cold_c, cold_x)],
                    [_table(1, c, x) for c, x in zip(fast_c, fast_x)])
    by = {r.quantity: r for r in rows}
    assert set(by) == {"X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "cerr (%)"}     # stage 1: no shape columns
    c = by["cerr (%)"]
    assert c.n == 4 and not c.relative and c.tol == TOLCERR
    assert c.ref_mean == pytest.approx(-0.01)
    assert c.ref_sd == pytest.approx(math.sqrt(sum((v + 0.01) ** 2 for v in cold_c) / 3))
    assert c.mean == pytest.approx(-0.07)
    assert c.diff == pytest.approx(-0.06)
    d = [-0.08, -0.05, -0.05, -0.06]
    assert c.se == pytest.approx(math.sqrt(sum((v + 0.06) ** 2 for v in d) / 3) / 2)
    assert not c.within and c.resolved                  # 0.06 > 0.05, and 2 SE = 0.014 < 0.05
    x = by["X/X0"]
    assert x.relative and x.tol == TOL1
    assert x.diff == pytest.approx(1e-4)                # the mean of the paired relative differences
    assert x.within
    assert by["A/A0"].diff == 0.0 and by["A/A0"].se == 0.0


def test_a_noisy_ensemble_is_not_resolved_and_stage_2_is_absolute() -> None:
    cold = [_table(2, 0.0, 1.0, el) for el in (1.30, 1.40, 1.35)]
    fast = [_table(2, 0.0, 1.0, el) for el in (1.45, 1.31, 1.36)]    # differences +0.15, -0.09, +0.01
    el = next(r for r in ensemble(cold, fast) if r.quantity == "EL/EL0")
    assert not el.relative and el.tol == TOLABS2
    assert el.diff == pytest.approx(0.07 / 3)
    assert not el.within                                # 0.023 > 0.02
    assert not el.resolved                              # its standard error is 0.07


def test_unpaired_ensembles_are_refused() -> None:
    with pytest.raises(ValueError, match="2 reference tables against 1"):
        ensemble([_table(1, 0.0, 1.0)] * 2, [_table(1, 0.0, 1.0)])
