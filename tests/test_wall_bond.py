"""bond_style cellwall/neohookean (Eq. 2-4) and compute cellwall/tension."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from helpers import INPUTS, lmp_error, run_lmp
from wall_helpers import BETA, G, T0, X0, Z0, alpha, custom_cell, energy_forces, fd_check, open_system, tension


def dimer(lmp_factory, tmp_path, lam: float, beta: float = BETA, gamma: float = 0.0, angle_deg: float = 30.0):
    """Two wall atoms at distance lam*X0 along a tilted line, one bond."""
    e = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    xy = np.array([[0.0, 0.0], lam * X0 * e])
    cell = custom_cell(xy - xy.mean(axis=0), [2, 2], bonds=[[1, 2]])
    lmp = open_system(lmp_factory, cell, tmp_path, [
        "bond_style cellwall/neohookean", f"bond_coeff 1 {G} {Z0} {T0} {X0!r} {beta} {gamma}",
        "angle_style zero", "angle_coeff *", f"pair_style zero {X0}", "pair_coeff * *",
        "comm_modify vel yes", "compute wt all cellwall/tension"], nw=100)
    return lmp, xy - xy.mean(axis=0), e


def test_alpha_and_tension_hand_values() -> None:
    # Eq. 3 at beta = 0.5: alpha(1) = 1; alpha(1.036)^2 = (0.5 + sqrt(0.25 + 2/1.036^6))/2
    assert alpha(1.0) == 1.0
    assert alpha(1.036) == pytest.approx(math.sqrt((0.5 + math.sqrt(0.25 + 2 / 1.036**6)) / 2), rel=1e-15)
    assert tension(1.0) == 0.0
    # G Z0 T0 = 18e6 * 1e-4 * 6e-6 = 1.08e-2 N; slope dF/dlam at lam = 1 is 4 G Z0 T0 (beta = 0.5)
    assert (tension(1 + 1e-7) - tension(1 - 1e-7)) / 2e-7 == pytest.approx(4 * 1.08e-2, rel=1e-6)


@pytest.mark.parametrize("lam", [0.7, 0.95, 1.0, 1.018, 1.036, 1.3, 2.0])
def test_force_energy_analytic(lmp_factory, tmp_path, lam: float) -> None:
    lmp, xy, e = dimer(lmp_factory, tmp_path, lam)
    pe, f = energy_forces(lmp)
    fe = tension(lam)
    # F_e > 0 is tension: pulls atom 2 back towards atom 1
    np.testing.assert_allclose(f[1, :2], -fe * e, rtol=1e-12, atol=1e-12 * abs(fe) + 1e-30)
    np.testing.assert_allclose(f[0, :2] + f[1, :2], 0.0, atol=1e-15 * max(abs(fe), 1e-3))
    ref, _ = integrate.quad(tension, 1.0, lam, epsabs=0, epsrel=1e-13)
    assert pe == pytest.approx(ref * X0, rel=1e-11, abs=1e-30)
    # single() through compute bond/local; extract through the tension compute
    lmp.command("compute bl all bond/local engpot force dist")
    lmp.command("run 0")
    loc = np.atleast_2d(lmp.numpy.extract_compute("bl", 2, 2))[0]
    assert loc[0] == pytest.approx(pe, rel=1e-13, abs=1e-30)
    assert loc[2] == pytest.approx(lam * X0, rel=1e-13)
    assert abs(loc[1]) == pytest.approx(abs(fe), rel=1e-12, abs=1e-30)
    vec = [lmp.extract_compute("wt", 0, 1)[k] for k in range(7)]
    a = alpha(lam)
    assert vec[0] == pytest.approx(lam, rel=1e-14)
    assert vec[1] == pytest.approx(a * lam, rel=1e-14)
    assert vec[2] == pytest.approx(Z0 * a * lam, rel=1e-14)
    assert vec[3] == pytest.approx(fe, rel=1e-12, abs=1e-30)
    assert vec[4] == pytest.approx(lam, rel=1e-14) and vec[5] == pytest.approx(lam, rel=1e-14)
    assert vec[6] == 1


@pytest.mark.parametrize("beta", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("lam", [0.8, 1.036, 1.5])
def test_finite_difference(lmp_factory, tmp_path, beta: float, lam: float) -> None:
    lmp, xy, _ = dimer(lmp_factory, tmp_path, lam, beta=beta)
    assert fd_check(lmp, xy, [0, 1], h=1e-5 * X0) < 1e-6


def test_damping_along_element(lmp_factory, tmp_path) -> None:
    """Eq. 4 as a dashpot along the element: -gamma (v_rel . e) e; a sliding motion is not damped."""
    gamma = 5e-6
    lmp, xy, e = dimer(lmp_factory, tmp_path, 1.0, gamma=gamma)
    t = np.array([-e[1], e[0]])
    v = lmp.numpy.extract_atom("v")
    v[0, :2] = 0.0
    v[1, :2] = 2.0 * e + 3.0 * t           # 2 m/s stretching, 3 m/s sliding
    _, f = energy_forces(lmp)
    np.testing.assert_allclose(f[1, :2], -gamma * 2.0 * e, rtol=1e-12)
    np.testing.assert_allclose(f[0, :2], gamma * 2.0 * e, rtol=1e-12)


def test_extract_from_python(lmp_factory, tmp_path) -> None:
    lmp, _, _ = dimer(lmp_factory, tmp_path, 1.036)
    lmp.command("run 0")
    # the contract of docs/architecture.md: mean alpha*lam through Bond::extract, via the compute
    lmp.command("variable zs equal c_wt[2]")
    assert lmp.extract_variable("zs") == pytest.approx(alpha(1.036) * 1.036, rel=1e-14)


BAD = [("G", "-1 1e-4 6e-6 4.7e-6"), ("G", "0 1e-4 6e-6 4.7e-6"), ("Z0", "18e6 0 6e-6 4.7e-6"),
       ("T0", "18e6 1e-4 -6e-6 4.7e-6"), ("L0", "18e6 1e-4 6e-6 0"), ("beta", "18e6 1e-4 6e-6 4.7e-6 1.5"),
       ("beta", "18e6 1e-4 6e-6 4.7e-6 -0.1"), ("gamma", "18e6 1e-4 6e-6 4.7e-6 0.5 -1e-6")]


@pytest.mark.parametrize("name,args", BAD)
def test_bad_coefficients(tmp_path, name: str, args: str) -> None:
    deck = tmp_path / "bad.lmp"
    deck.write_text("units si\ndimension 2\nboundary f f p\natom_style angle\n"
                    "region b block -1e-4 1e-4 -1e-4 1e-4 -1e-6 1e-6 units box\n"
                    "create_box 2 b bond/types 1 angle/types 1\n"
                    f"bond_style cellwall/neohookean\nbond_coeff 1 {args}\n")
    proc = run_lmp(deck, check=False)
    err = lmp_error(proc)
    assert proc.returncode != 0 and f"{name} = " in err, err


def test_gamma_needs_ghost_velocities(tmp_path) -> None:
    from wall_helpers import data_file, ring_only
    path = data_file(ring_only(20), tmp_path / "r.data")
    deck = tmp_path / "d.lmp"
    deck.write_text(f"include {INPUTS / 'params.lmp'}\ninclude {INPUTS / 'cell_setup.lmp'}\n"
                    "comm_modify vel no\n"  # cell_setup.lmp turns it on; the style must insist
                    f"bond_style cellwall/neohookean\nbond_coeff 1 18e6 1e-4 6e-6 $(v_x0) 0.5 5e-6\n"
                    "angle_style zero\nangle_coeff *\npair_style zero 1e-5\npair_coeff * *\nrun 0\n")
    proc = run_lmp(deck, {"datafile": path, "nw": 20}, check=False)
    assert "comm_modify vel yes" in lmp_error(proc)
