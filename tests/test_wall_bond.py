"""bond_style cellwall/neohookean (Eq. 2-4) and compute cellwall/tension."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from helpers import INPUTS, lmp_error, run_lmp
from wall_helpers import (BETA, GAMMA, G, T0, X0, Z0, alpha, by_id, custom_cell, deck_error, energy_forces, fd_check,
                          open_system, ring_only, tension, wall_styles)


def dimer(lmp_factory, tmp_path, lam: float, beta: float = BETA, gamma: float = 0.0, angle_deg: float = 30.0,
          damp: str = ""):
    """Two wall atoms at distance lam*X0 along a tilted line, one bond (damp: the style's setting)."""
    e = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    xy = np.array([[0.0, 0.0], lam * X0 * e])
    cell = custom_cell(xy - xy.mean(axis=0), [2, 2], bonds=[[1, 2]])
    lmp = open_system(lmp_factory, cell, tmp_path, [
        f"bond_style cellwall/neohookean {damp}".strip(), f"bond_coeff 1 {G} {Z0} {T0} {X0!r} {beta} {gamma}",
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
    proc, err = deck_error(tmp_path, f"bond_style cellwall/neohookean\nbond_coeff 1 {args}\n")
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


# --- 'damp full': Eq. 4 on the whole relative velocity -------------------------------------------

def _elastic_and_total(lmp, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forces (by ID) at rest and with velocities v (rows by ID; the dimer's atoms are in ID order)."""
    vel = lmp.numpy.extract_atom("v")
    vel[:2, :] = 0.0
    _, f0 = energy_forces(lmp)
    vel[:2, :2] = v
    _, f = energy_forces(lmp)
    return f0, f


def test_full_damping_hand_values(lmp_factory, tmp_path) -> None:
    """F_d = -gamma (v_1 - v_2) on atom 1, the opposite on atom 2, on top of the element's tension."""
    gamma, lam = 5e-6, 1.036
    lmp, xy, e = dimer(lmp_factory, tmp_path, lam, gamma=gamma, damp="damp full")
    t = np.array([-e[1], e[0]])
    v = np.array([[0.5, -1.0], 2.0 * e + 3.0 * t])            # stretching and sliding
    f0, f = _elastic_and_total(lmp, v)
    fe = tension(lam)
    np.testing.assert_allclose(f0[0, :2], fe * e, rtol=1e-12)   # the tension pulls 1 towards 2
    vrel = v[0] - v[1]
    np.testing.assert_allclose(f[0, :2], fe * e - gamma * vrel, rtol=1e-12)
    np.testing.assert_allclose(f[1, :2], -fe * e + gamma * vrel, rtol=1e-12)
    assert np.all(f[:, 2] == 0.0)
    # Newton's third law and the dissipated power -F_d . v_rel = gamma |v_rel|^2 >= 0
    np.testing.assert_allclose(f[0] + f[1], 0.0, atol=1e-15 * np.abs(f).max())
    fd = f[0, :2] - f0[0, :2]
    assert -fd @ vrel == pytest.approx(gamma * vrel @ vrel, rel=1e-12) and -fd @ vrel > 0
    # the same motion with 'damp axial' (the default) damps the stretching part only
    lmp2, _, _ = dimer(lmp_factory, tmp_path / "ax", lam, gamma=gamma)
    f0a, fa = _elastic_and_total(lmp2, v)
    np.testing.assert_array_equal(f0a, f0)
    np.testing.assert_allclose(fa[0, :2], fe * e - gamma * (vrel @ e) * e, rtol=1e-12)


def test_full_damping_virial(lmp_factory, tmp_path) -> None:
    """The bond virial of the non-central force: W_ab = del_a F_b (del = x1 - x2, F on atom 1), LAMMPS'
    order xx yy zz xy xz yz (ev_tally_xyz: the upper triangle of the non-symmetric tensor)."""
    gamma, lam = 5e-6, 1.036
    lmp, xy, e = dimer(lmp_factory, tmp_path, lam, gamma=gamma, damp="damp full")
    t = np.array([-e[1], e[0]])
    v = np.array([[0.0, 0.0], 4.0 * t])                          # pure sliding: F_d normal to the bond
    lmp.command("compute pb all pressure NULL bond")
    lmp.command("thermo_style custom step pe c_pb[1] c_pb[2] c_pb[4] vol")
    _, f = _elastic_and_total(lmp, v)
    x = by_id(lmp, "x")
    d = x[0, :2] - x[1, :2]
    vol = lmp.get_thermo("vol")
    pb = lmp.numpy.extract_compute("pb", 0, 1)
    w = np.array([pb[0], pb[1], pb[3]]) * vol
    np.testing.assert_allclose(w, [d[0] * f[0, 0], d[1] * f[0, 1], d[0] * f[0, 1]], rtol=1e-10)
    assert d[0] * f[0, 1] != pytest.approx(d[1] * f[0, 0], rel=1e-3)   # really non-symmetric


def rotating_ring(lmp_factory, tmp_path, damp: str, omega: float, n: int = 40):
    """A round wall ring (bonds only) spinning rigidly at omega (rad/s); forces by ID and positions."""
    cell = ring_only(n)
    x0 = 2 * cell.spec.r0 * math.sin(math.pi / n)
    lmp = open_system(lmp_factory, cell, tmp_path, [
        f"bond_style cellwall/neohookean {damp}", f"bond_coeff 1 {G} {Z0} {T0} {x0!r} {BETA} {GAMMA}",
        "angle_style zero", "angle_coeff *", f"pair_style zero {x0!r}", "pair_coeff * *"], nw=n)
    x = by_id(lmp, "x")
    nloc = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:nloc]
    vel = lmp.numpy.extract_atom("v")
    vel[:nloc, 0] = -omega * x[ids - 1, 1]
    vel[:nloc, 1] = omega * x[ids - 1, 0]
    _, f = energy_forces(lmp)
    return f, x, cell


def test_full_damping_brakes_rigid_rotation(lmp_factory, tmp_path) -> None:
    """A rigid rotation: v_rel = omega x d is normal to each element.  'damp axial' does not see it,
    'damp full' brakes it with the torque -gamma omega sum |d|^2 (not rotation-invariant)."""
    omega = 1e4
    fa, x, cell = rotating_ring(lmp_factory, tmp_path / "a", "damp axial", omega)
    f0, _, _ = rotating_ring(lmp_factory, tmp_path / "0", "damp axial", 0.0)
    ff, _, _ = rotating_ring(lmp_factory, tmp_path / "f", "damp full", omega)
    scale = GAMMA * omega * 2 * cell.spec.r0 * math.sin(math.pi / len(x))
    np.testing.assert_allclose(fa, f0, rtol=0, atol=1e-9 * scale)      # round off in v_rel . e only
    d2 = sum(np.sum((x[i - 1, :2] - x[j - 1, :2]) ** 2) for i, j in cell.bonds)
    torque = np.sum(x[:, 0] * ff[:, 1] - x[:, 1] * ff[:, 0])
    assert torque == pytest.approx(-GAMMA * omega * d2, rel=1e-9)
    np.testing.assert_allclose(ff.sum(axis=0), 0.0, atol=1e-12 * np.abs(ff).max())
    # the power of the damping forces is -sum over bonds of gamma |v_rel|^2 = -gamma omega^2 sum |d|^2
    v = omega * np.column_stack([-x[:, 1], x[:, 0]])
    assert np.sum((ff - f0)[:, :2] * v) == pytest.approx(-GAMMA * omega**2 * d2, rel=1e-9)


def test_full_damping_power_on_a_random_ring(lmp_factory, tmp_path) -> None:
    """Random positions and velocities: sum over atoms of F_d . v = -gamma sum_bonds |v_i - v_j|^2."""
    n = 40
    cell = ring_only(n)
    rng = np.random.default_rng(7)
    x0 = 2 * cell.spec.r0 * math.sin(math.pi / n)
    cell.xy = cell.xy * 1.02 + rng.normal(0, 0.05 * x0, cell.xy.shape)
    lmp = open_system(lmp_factory, cell, tmp_path, [
        "bond_style cellwall/neohookean damp full", f"bond_coeff 1 {G} {Z0} {T0} {x0!r} {BETA} {GAMMA}",
        "angle_style zero", "angle_coeff *", f"pair_style zero {x0!r}", "pair_coeff * *"], nw=n)
    _, f0 = energy_forces(lmp)
    v = rng.normal(0, 1.0, (n, 2))
    nloc = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:nloc]
    lmp.numpy.extract_atom("v")[:nloc, :2] = v[ids - 1]
    _, f = energy_forces(lmp)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-13 * np.abs(f).max() * n)
    power = np.sum((f - f0)[:, :2] * v)
    ref = -GAMMA * sum(np.sum((v[i - 1] - v[j - 1]) ** 2) for i, j in cell.bonds)
    assert power == pytest.approx(ref, rel=1e-9) and power < 0


# the forces of ring_run("") after 200 steps, written by the plugin before 'damp' existed
AXIAL_REF = Path(__file__).parent / "data" / "bond_axial_ring_forces.txt"


def ring_run(lmp_factory, tmp_path, damp: str, steps: int = 200, n: int = 40) -> np.ndarray:
    """A stretched, wavy, shaking ring with every wall style (Table 1, gamma > 0): forces by ID."""
    cell = ring_only(n)
    phi = 2 * math.pi * np.arange(n) / n
    r = cell.spec.r0 * (1.02 + 0.01 * np.cos(2 * phi) + 0.005 * np.sin(3 * phi))
    cell.xy = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    styles = wall_styles(gamma=GAMMA, n=n)
    styles[0] = f"bond_style cellwall/neohookean {damp}".strip()
    lmp = open_system(lmp_factory, cell, tmp_path, styles + ["timestep ${dt}", "fix nve all nve",
                                                             "fix e2d all enforce2d"], nw=n)
    rng = np.random.default_rng(5)
    v = rng.normal(0, 1.0, (n, 2))
    nloc = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:nloc]
    lmp.numpy.extract_atom("v")[:nloc, :2] = v[ids - 1]
    lmp.command(f"run {steps}")
    return by_id(lmp, "f")[:, :2]


def test_axial_is_unchanged(lmp_factory, tmp_path) -> None:
    """The default and 'damp axial' give, bit for bit, the forces of the style before the setting."""
    f = ring_run(lmp_factory, tmp_path / "d", "")
    np.testing.assert_array_equal(ring_run(lmp_factory, tmp_path / "a", "damp axial"), f)
    np.testing.assert_array_equal(f, np.loadtxt(AXIAL_REF))
    assert not np.array_equal(ring_run(lmp_factory, tmp_path / "f", "damp full"), f)


def test_damp_setting_survives_a_restart(lmp_factory, tmp_path) -> None:
    """write_restart keeps 'damp full': the restarted dimer damps sliding (axial would not)."""
    gamma = 5e-6
    lmp, xy, e = dimer(lmp_factory, tmp_path, 1.0, gamma=gamma, damp="damp full")
    t = np.array([-e[1], e[0]])
    v = np.array([[0.0, 0.0], 3.0 * t])
    _, f = _elastic_and_total(lmp, v)
    np.testing.assert_allclose(f[1, :2], -gamma * 3.0 * t, rtol=1e-12)
    lmp.command(f"write_restart {tmp_path / 'd.restart'}")
    lmp2 = lmp_factory()
    for c in [f"read_restart {tmp_path / 'd.restart'}", "comm_modify vel yes",
              "fix cellprops all property/atom rmass d_rho ghost yes", f"neighbor {0.3 * X0!r} bin",
              "thermo_style custom step pe", "run 0"]:
        lmp2.command(c)
    np.testing.assert_array_equal(by_id(lmp2, "f"), f)
    # ... and a restart of 'damp axial' stays axial
    lmp3, _, _ = dimer(lmp_factory, tmp_path / "ax", 1.0, gamma=gamma, damp="damp axial")
    _, fa = _elastic_and_total(lmp3, v)
    lmp3.command(f"write_restart {tmp_path / 'a.restart'}")
    lmp4 = lmp_factory()
    for c in [f"read_restart {tmp_path / 'a.restart'}", "comm_modify vel yes",
              "fix cellprops all property/atom rmass d_rho ghost yes", f"neighbor {0.3 * X0!r} bin",
              "thermo_style custom step pe", "run 0"]:
        lmp4.command(c)
    np.testing.assert_array_equal(by_id(lmp4, "f"), fa)
    assert np.abs(fa).max() < 1e-12 * gamma * 3.0


@pytest.mark.parametrize("args,expect", [("damp sideways", "damp sideways is not axial or full"),
                                         ("damp", "damp needs a value"),
                                         ("dampen full", "unknown keyword dampen")])
def test_bad_damp_setting(tmp_path, args: str, expect: str) -> None:
    proc, err = deck_error(tmp_path, f"bond_style cellwall/neohookean {args}\n")
    assert proc.returncode != 0 and expect in err, err
