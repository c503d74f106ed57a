"""Wall contraction with moisture (fix cellfluid/drying shrink, params.lmp wallshrink): each cell's wall
elements rest at s L0, s = 1 - c (1 - min(1, X/X0)); against a hand calculation, in a cell and per cell
of a tissue."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from cellsph.model import tissue as T
from cellsph.model.builder import CellSpec
from helpers import INPUTS
from wall_helpers import tension

NW = 40
C = 0.25


def _commands(datafile: Path, cells: str, extra: list[str]) -> list[str]:
    return [f"variable cells index {cells}", f"variable nw index {NW}", f"variable datafile string {datafile}",
            "variable PT index 0", "variable Pi index 0", "variable transfer index no", "variable start index cold",
            f"variable wallshrink index {C}"] + extra + [
            f"include {INPUTS / 'params.lmp'}", f"include {INPUTS / 'cell_setup.lmp'}",
            f"include {INPUTS / 'cell_forces.lmp'}",
            # every wall element: its first atom's molecule, length, force and energy (single())
            "compute bmol all property/local batom1 btype", "compute bl all bond/local dist force engpot"]


def _bonds(lmp) -> tuple[np.ndarray, np.ndarray]:
    lmp.command("run 0")
    ids = np.asarray(lmp.numpy.extract_compute("bmol", 2, 2))
    loc = np.asarray(lmp.numpy.extract_compute("bl", 2, 2))
    return ids.copy(), loc.copy()


def _hand(r: np.ndarray, s: float, x0: float, energy: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Eq. 2 at the stretch r / (s x0) and (energy) its energy s x0 int_1^lam F_e."""
    lam = r / (s * x0)
    f = np.array([tension(l) for l in lam])
    if not energy:
        return f, None
    e = np.array([s * x0 * integrate.quad(tension, 1.0, l, epsabs=0, epsrel=1e-13)[0] for l in lam])
    return f, e


def _ramped_cell(lmp_factory):
    """The n_w = 40 cell 100 steps after a 300-step ramp to X/X0 = 0.6, with wallshrink C."""
    lmp = lmp_factory()
    for c in _commands(INPUTS / "data" / f"cell_nw{NW}.data", "no",
                       ["variable ramp index yes", "variable xfrac index 0.6", "variable rampsteps index 300"]):
        lmp.command(c)
    lmp.command("run 400")
    return lmp


def test_one_cell_after_a_ramp_to_06(lmp_factory) -> None:
    """X/X0 = 0.6 after a short ramp: every element rests at (1 - 0.25 x 0.4) x0 = 0.9 x0."""
    lmp = _ramped_cell(lmp_factory)
    assert lmp.extract_fix("fl", 0, 1, 1) == pytest.approx(0.6, rel=1e-12)
    _, loc = _bonds(lmp)
    x0 = CellSpec(n_w=NW).x0
    f, e = _hand(loc[:, 0], 1.0 - C * 0.4, x0)
    np.testing.assert_allclose(np.abs(loc[:, 1]), np.abs(f), rtol=1e-11)
    np.testing.assert_allclose(loc[:, 2], e, rtol=1e-9, atol=1e-12 * np.abs(e).max())
    # stage 2 leaves the wall near its rest length: contracted, the elements pull
    assert np.all(loc[:, 0] / x0 > 0.9) and np.abs(f).max() > 1e-4


def test_energy_derivative_is_the_force_with_contraction(lmp_factory) -> None:
    """Central differences of one element's energy against its force, at s = 0.9."""
    lmp = _ramped_cell(lmp_factory)
    ids, loc = _bonds(lmp)
    x = np.asarray(lmp.numpy.extract_atom("x"))
    tags = np.asarray(lmp.numpy.extract_atom("id")).ravel()
    a = int(ids[0, 0])
    # the element a -> a+1 (the builder's ring): move a+1 along the element
    pa, pb = x[tags == a][0, :2].copy(), x[tags == a + 1][0, :2].copy()
    e_hat = (pb - pa) / np.linalg.norm(pb - pa)
    d = 1e-6 * CellSpec(n_w=NW).x0

    def energy_at(shift: float) -> float:
        p = pb + shift * e_hat
        lmp.command(f"set atom {a + 1} x {float(p[0])!r} y {float(p[1])!r}")
        _, l = _bonds(lmp)
        return float(l[0, 2])

    ep, em = energy_at(d), energy_at(-d)
    energy_at(0.0)
    assert abs(loc[0, 1]) == pytest.approx(abs((ep - em) / (2 * d)), rel=1e-6)


def test_each_cell_of_a_tissue_contracts_with_its_own_moisture(lmp_factory, tmp_path: Path) -> None:
    """A 7-cell tissue whose cell 3 holds half its fluid: cell 3's elements rest at (1 - 0.25 x 0.5) x0,
    every other cell's at x0 (X/X0 = 1: no contraction above the fresh moisture)."""
    t = T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=NW), rings=1))
    half = (t.molecule == 3) & (t.types == T.FLUID_TYPE)
    t.mass[half] *= 0.5
    t.rho[half] *= 0.5
    data = T.write_data(t, tmp_path / "t.data")
    lmp = lmp_factory()
    for c in _commands(data, "yes", []):
        lmp.command(c)
    ids, loc = _bonds(lmp)
    mol = t.molecule[ids[:, 0].astype(int) - 1]
    ring = ids[:, 1] == T.RING_BOND
    x0 = CellSpec(n_w=NW).x0
    for m, s in ((3, 1.0 - C * 0.5), (1, 1.0), (5, 1.0)):
        sel = ring & (mol == m)
        f, _ = _hand(loc[sel, 0], s, x0, energy=False)
        # (the uncontracted cells rest at lam = 1: a force of round-off against G Z0 T0 = 1.08e-2 N)
        np.testing.assert_allclose(np.abs(loc[sel, 1]), np.abs(f), rtol=1e-11, atol=1e-12 * 1.08e-2,
                                   err_msg=f"cell {m}")
    assert np.abs(loc[ring & (mol == 3), 1]).min() > 1e-3        # cell 3 pulls: lam = 1/0.875
