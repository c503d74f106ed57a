"""angle_style cellwall/bending: Eq. 7 as E = -2 k_b ln cos(dtheta/2), torque k_b tan(dtheta/2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import INPUTS
from wall_helpers import BOX_TYPES, X0, custom_cell, deck_error, energy_forces, fd_check, open_system

KB = 1e-11
CAP = 0.9 * math.pi


def trimer(lmp_factory, tmp_path, theta_deg: float, ref_deg: float = 3.6, l1: float = X0, l2: float = 1.1 * X0):
    th = math.radians(theta_deg)
    xy = np.array([[0.0, 0.0], [l1, 0.0], [l1 + l2 * math.cos(th), l2 * math.sin(th)]])
    xy -= xy.mean(axis=0)
    cell = custom_cell(xy, [2, 2, 2], bonds=[[1, 2], [2, 3]], angles=[[1, 2, 3]])
    lmp = open_system(lmp_factory, cell, tmp_path, [
        "bond_style zero", "bond_coeff *", "angle_style cellwall/bending", f"angle_coeff 1 {KB} {ref_deg}",
        f"pair_style zero {X0}", "pair_coeff * *"])
    return lmp, xy


def expected(theta_deg: float, ref_deg: float) -> tuple[float, float]:
    d = math.radians(theta_deg - ref_deg)
    if abs(d) <= CAP:
        return -2 * KB * math.log(math.cos(d / 2)), KB * math.tan(d / 2)
    tc = KB * math.tan(CAP / 2)
    return -2 * KB * math.log(math.cos(CAP / 2)) + tc * (abs(d) - CAP), math.copysign(tc, d)


@pytest.mark.parametrize("theta", [3.6, 10.0, -20.0, 45.0, 90.0, 150.0, 170.0, -175.0])
def test_analytic(lmp_factory, tmp_path, theta: float) -> None:
    lmp, xy = trimer(lmp_factory, tmp_path, theta)
    pe, f = energy_forces(lmp)
    e_ref, tau = expected(theta, 3.6)
    assert pe == pytest.approx(e_ref, rel=1e-12, abs=1e-30)
    th = math.radians(theta)
    l1, l2 = X0, 1.1 * X0
    # torque / L normal to each element (Eq. 7), equal and opposite on its two atoms
    f1 = np.array([0.0, -tau / l1])
    f3 = (tau / l2) * np.array([math.sin(th), -math.cos(th)])
    scale = abs(tau) / X0 + 1e-300
    np.testing.assert_allclose(f[0, :2], f1, rtol=1e-12, atol=1e-13 * scale)
    np.testing.assert_allclose(f[2, :2], f3, rtol=1e-12, atol=1e-13 * scale)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-14 * scale)
    # zero net torque about the origin (z component)
    tz = np.sum(xy[:, 0] * f[:, 1] - xy[:, 1] * f[:, 0])
    assert abs(tz) < 1e-14 * scale * X0
    # single() through compute angle/local
    lmp.command("compute al all angle/local eng")
    lmp.command("run 0")
    assert float(np.atleast_1d(lmp.numpy.extract_compute("al", 2, 1))[0]) == pytest.approx(e_ref, rel=1e-12, abs=1e-30)


def test_hand_values() -> None:
    # dtheta = 60 deg: E = -2 kb ln cos 30 deg = 2.8768e-12 J, torque = kb tan 30 deg = 5.7735e-12 N m
    e, t = expected(63.6, 3.6)
    assert e == pytest.approx(2.876820724517809e-12, rel=1e-12)
    assert t == pytest.approx(5.773502691896258e-12, rel=1e-12)


@pytest.mark.parametrize("theta", [3.6, 12.0, -30.0, 100.0, 171.0, -172.0])
def test_finite_difference(lmp_factory, tmp_path, theta: float) -> None:
    lmp, xy = trimer(lmp_factory, tmp_path, theta)
    if theta == 3.6:   # at the reference the force vanishes: perturb to get a scale
        xy = xy.copy()
        xy[2, 1] += 0.05 * X0
    assert fd_check(lmp, xy, [0, 1, 2], h=1e-6 * X0) < 1e-6


@pytest.mark.parametrize("args,name", [("-1e-11 3.6", "kb"), ("1e-11 180", "theta_ref"), ("1e-11 -200", "theta_ref")])
def test_bad_coefficients(tmp_path, args: str, name: str) -> None:
    proc, err = deck_error(tmp_path, f"angle_style cellwall/bending\nangle_coeff 1 {args}\n")
    assert proc.returncode != 0 and f"{name} = " in err, err


def trimer_atom(lmp_factory, tmp_path, theta_deg: float, ref_deg: float):
    """The trimer with its reference from the middle atom's thetaref (angle_coeff 1 kb atom)."""
    th = math.radians(theta_deg)
    l1, l2 = X0, 1.1 * X0
    xy = np.array([[0.0, 0.0], [l1, 0.0], [l1 + l2 * math.cos(th), l2 * math.sin(th)]])
    xy -= xy.mean(axis=0)
    cell = custom_cell(xy, [2, 2, 2], bonds=[[1, 2], [2, 3]], angles=[[1, 2, 3]])
    lmp = open_system(lmp_factory, cell, tmp_path, [
        "fix tref all property/atom d_thetaref ghost yes", f"set atom 2 d_thetaref {ref_deg}",
        "bond_style zero", "bond_coeff *", "angle_style cellwall/bending", f"angle_coeff 1 {KB} atom",
        f"pair_style zero {X0}", "pair_coeff * *"], name="atom.data")
    return lmp, xy


@pytest.mark.parametrize("theta,ref", [(10.0, 3.6), (-20.0, 12.5), (150.0, 20.0)])
def test_per_atom_reference_is_the_type_reference(lmp_factory, tmp_path, theta: float, ref: float) -> None:
    # the same joint against the same reference, given per type or per atom: the same bits
    a, _ = trimer(lmp_factory, tmp_path, theta, ref_deg=ref)
    b, xy = trimer_atom(lmp_factory, tmp_path, theta, ref)
    pa, fa = energy_forces(a)
    pb, fb = energy_forces(b)
    assert pa == pb and np.array_equal(fa, fb)
    e_ref, _ = expected(theta, ref)
    assert pb == pytest.approx(e_ref, rel=1e-12)
    assert fd_check(b, xy, [0, 1, 2], h=1e-6 * X0) < 1e-6


def _polygon(n: int = 24) -> np.ndarray:
    """A closed counter-clockwise wall of n atoms around an irregular, rounded outline."""
    phi = 2.0 * math.pi * np.arange(n) / n
    r = 6.0 * X0 * (1.0 + 0.25 * np.cos(2 * phi) + 0.1 * np.sin(3 * phi))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)])


def test_irregular_ring_rests_as_built_and_round_trips(lmp_factory, tmp_path) -> None:
    from wall_helpers import turning_angles
    xy = _polygon()
    n = len(xy)
    ids = np.arange(1, n + 1)
    cell = custom_cell(xy, [2] * n, bonds=np.column_stack([ids, np.roll(ids, -1)]).tolist(),
                       angles=np.column_stack([np.roll(ids, 1), ids, np.roll(ids, -1)]).tolist())
    ref = np.degrees(turning_angles(xy))          # the turning angle at each atom
    cmds = ["fix tref all property/atom d_thetaref ghost yes"] + [f"set atom {k + 1} d_thetaref {float(ref[k])!r}" for k in range(n)]
    lmp = open_system(lmp_factory, cell, tmp_path, cmds + [
        "bond_style zero", "bond_coeff *", "angle_style cellwall/bending", f"angle_coeff 1 {KB} atom",
        f"pair_style zero {X0}", "pair_coeff * *"], name="ring.data")
    pe, f = energy_forces(lmp)
    # at its references the wall has no bending energy and no force
    assert abs(pe) < 1e-30 and np.abs(f).max() < 1e-14 * KB / X0     # round-off of the turning angles
    bent = xy.copy()
    bent[5] += [0.1 * X0, -0.05 * X0]
    pe2, f2 = energy_forces(lmp, bent)
    assert pe2 > 0 and np.abs(f2).max() > 1e-9
    assert fd_check(lmp, bent, [4, 5, 6], h=1e-6 * X0) < 1e-6
    # write_data writes 'atom' and the references; restart files keep the kind of every type
    lmp.command(f"write_data {tmp_path / 'out.data'}")
    text = (tmp_path / "out.data").read_text()
    coeffs = text.split("Angle Coeffs", 1)[1].split("\n\n", 2)[1]
    assert coeffs.split()[2] == "atom" and float(coeffs.split()[1]) == KB
    assert "\ntref # d_thetaref\n" in text
    lmp.command(f"write_restart {tmp_path / 'r.bin'}")
    lmp2 = lmp_factory()
    for c in ["variable nw index 100", f"include {INPUTS / 'params.lmp'}"]:
        lmp2.command(c)
    lmp2.command(f"read_restart {tmp_path / 'r.bin'}")
    lmp2.command("fix tref all property/atom d_thetaref ghost yes")
    for k in range(n):
        lmp2.command(f"set atom {k + 1} d_thetaref {float(ref[k])!r}")
    lmp2.command(f"pair_style zero {X0}")
    lmp2.command("pair_coeff * *")
    lmp2.command("thermo_style custom step pe")
    pe3, f3 = energy_forces(lmp2, bent)
    assert pe3 == pe2 and np.array_equal(f3, f2)


def test_per_atom_reference_errors(tmp_path) -> None:
    box = BOX_TYPES + " extra/angle/per/atom 1 extra/bond/per/atom 2"
    base = ("mass * 1e-12\n"
            "create_atoms 2 single 0 0 0\ncreate_atoms 2 single 1e-5 0 0\ncreate_atoms 2 single 2e-5 1e-6 0\n"
            "create_bonds single/angle 1 1 2 3\nneighbor 1e-6 bin\nbond_style zero\nbond_coeff *\npair_style zero 1e-5\npair_coeff * *\n"
            "angle_style cellwall/bending\nangle_coeff 1 1e-11 atom\n")
    _, err = deck_error(tmp_path, base + "run 0\n", box)
    assert "per-atom vector thetaref" in err, err
    _, err = deck_error(tmp_path, base.replace("angle_style", "fix tref all property/atom d_thetaref ghost yes\n"
                                               "set atom 2 d_thetaref 190\nangle_style") + "run 0\n", box)
    assert "atom 2 has thetaref = 190 degrees" in err, err
