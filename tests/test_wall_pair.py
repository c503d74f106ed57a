"""pair_style cellwall/lj: Eq. 5-6 contacts, attraction beyond r0, virtual midpoint particles."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from wall_helpers import (F0A, F0RF, F0RW, X0, custom_cell, data_file, deck_error, energy_forces, fd_check,
                          open_system)

CUT = 2.6 * X0     # 2 h0: the SPH support


def law(r: float, f0: float, r0: float = X0) -> float:
    """|F| of Eq. 6 in the dimensionally consistent reading, > 0 repulsive."""
    return f0 * ((r0 / r) ** 8 - (r0 / r) ** 4) / r


def phi(r: float, r0: float = X0) -> float:
    return (r0 / r) ** 4 / 4 - (r0 / r) ** 8 / 8


def pair_styles(f0a: float = F0A, virtual: bool = False, r0v: float = X0) -> list[str]:
    v = " virtual yes" if virtual else ""
    return ["bond_style zero", f"bond_coeff * {X0!r}", "angle_style zero", "angle_coeff *",
            "special_bonds lj 0 1 1",
            f"pair_style cellwall/lj {CUT!r}{v}", f"pair_coeff 1 1 0 0 {X0!r}",
            f"pair_coeff 1 2 {F0RF} {f0a} {X0!r} {CUT!r} {r0v!r}", f"pair_coeff 2 2 {F0RW} 0 {X0!r}"]


def two(lmp_factory, tmp_path, r: float, types=(1, 2), bonded: bool = False, f0a: float = F0A):
    e = np.array([math.cos(0.4), math.sin(0.4)])
    xy = np.array([-0.5 * r * e, 0.5 * r * e])
    cell = custom_cell(xy, list(types), bonds=[[1, 2]] if bonded else [])
    return open_system(lmp_factory, cell, tmp_path, pair_styles(f0a)), xy, e


def test_hand_values() -> None:
    # r = r0/2: F = f0 (2^8 - 2^4)/r = 240 f0 / (r0/2) = 480 f0 / r0
    assert law(0.5 * X0, F0RF) == pytest.approx(480 * F0RF / X0, rel=1e-14)
    assert law(X0, F0RF) == 0.0
    # the attraction's largest pull, at r = 2^(1/4) r0: |F| = f0/(4 r)
    rm = 2**0.25 * X0
    assert law(rm, F0A) == pytest.approx(-F0A / (4 * rm), rel=1e-14)


@pytest.mark.parametrize("rr", [0.6, 0.9, 1.0, 1.2, 1.8, 2.5, 2.7])
def test_fluid_wall_analytic(lmp_factory, tmp_path, rr: float) -> None:
    r = rr * X0
    lmp, xy, e = two(lmp_factory, tmp_path, r)
    pe, f = energy_forces(lmp)
    if r <= X0:
        fm = law(r, F0RF)
        eref = F0RF * (0.125 - phi(r)) + F0A * (phi(CUT) - 0.125)
    elif r < CUT:
        fm = law(r, F0A)
        eref = F0A * (phi(CUT) - phi(r))
    else:
        fm, eref = 0.0, 0.0
    # atom 2 (wall) is pushed along +e when repelled
    np.testing.assert_allclose(f[1, :2], fm * e, rtol=1e-12, atol=1e-30)
    np.testing.assert_allclose(f[0, :2], -fm * e, rtol=1e-12, atol=1e-30)
    assert pe == pytest.approx(eref, rel=1e-12, abs=1e-40)
    lmp.command("compute pl all pair/local eng force")
    lmp.command("run 0")
    if r < CUT:
        loc = np.atleast_2d(lmp.numpy.extract_compute("pl", 2, 2))[0]
        assert loc[0] == pytest.approx(eref, rel=1e-12, abs=1e-40)


@pytest.mark.parametrize("rr", [0.5, 0.8, 1.3])
def test_wall_wall_repulsion_only_if_not_bonded(lmp_factory, tmp_path, rr: float) -> None:
    r = rr * X0
    lmp, _, e = two(lmp_factory, tmp_path, r, types=(2, 2))
    _, f = energy_forces(lmp)
    fm = law(r, F0RW) if r <= X0 else 0.0       # f0_a of 2 2 is 0: no wall-wall attraction
    np.testing.assert_allclose(f[1, :2], fm * e, rtol=1e-12, atol=1e-30)
    (tmp_path / "bonded").mkdir()
    lmp2, _, _ = two(lmp_factory, tmp_path / "bonded", r, types=(2, 2), bonded=True)
    _, f2 = energy_forces(lmp2)
    assert np.all(f2 == 0.0)                    # special_bonds lj 0: bonded neighbours do not touch


def test_without_wfaf(lmp_factory, tmp_path) -> None:
    """f0_a = 0 switches the attraction off (the paper's runs without WFAF)."""
    lmp, _, _ = two(lmp_factory, tmp_path, 1.5 * X0, f0a=0.0)
    pe, f = energy_forces(lmp)
    assert np.all(f == 0.0) and pe == 0.0


@pytest.mark.parametrize("rr", [0.55, 0.85, 1.1, 1.5, 2.2])
def test_finite_difference(lmp_factory, tmp_path, rr: float) -> None:
    lmp, xy, _ = two(lmp_factory, tmp_path, rr * X0)
    assert fd_check(lmp, xy, [0, 1], h=1e-6 * X0) < 1e-6


def element_and_fluid(d: float, shift: tuple[float, float] = (0.0, 0.0), s: float = 0.3):
    """Wall element (atoms 1, 2) of length X0 on the x axis, fluid atom 3 at (s X0, d)."""
    xy = np.array([[-0.5 * X0, 0.0], [0.5 * X0, 0.0], [s * X0, d]]) + np.asarray(shift)
    return custom_cell(xy, [2, 2, 1], bonds=[[1, 2]]), xy


@pytest.mark.parametrize("dd,r0v", [(0.4, 1.0), (0.7, 1.0), (0.95, 1.0), (0.3, 0.5), (0.6, 0.5)])
def test_virtual_midpoint(lmp_factory, tmp_path, dd: float, r0v: float) -> None:
    cell, xy = element_and_fluid(dd * X0)
    lmp = open_system(lmp_factory, cell, tmp_path, pair_styles(f0a=0.0, virtual=True, r0v=r0v * X0))
    pe, f = energy_forces(lmp)
    # reference: the two direct contacts plus the midpoint's repulsion, split equally
    fref = np.zeros((3, 2))
    eref = 0.0
    for k, pos in ((0, xy[0]), (1, xy[1])):
        dv = xy[2] - pos
        r = np.linalg.norm(dv)
        if r <= X0:
            fv = law(r, F0RF) * dv / r
            fref[2] += fv
            fref[k] -= fv
            eref += F0RF * (0.125 - phi(r))
    mid = 0.5 * (xy[0] + xy[1])
    dv = xy[2] - mid
    r = np.linalg.norm(dv)
    if r <= r0v * X0:
        fv = law(r, F0RF, r0v * X0) * dv / r
        fref[2] += fv
        fref[0] -= 0.5 * fv
        fref[1] -= 0.5 * fv
        eref += F0RF * (0.125 - phi(r, r0v * X0))
    np.testing.assert_allclose(f[:, :2], fref, rtol=1e-12, atol=1e-12 * np.abs(fref).max())
    assert pe == pytest.approx(eref, rel=1e-12)
    assert fd_check(lmp, xy, [0, 1, 2], h=1e-6 * X0) < 1e-6


def test_virtual_across_periodic_boundary(lmp_factory, tmp_path) -> None:
    """An element cut by a periodic boundary gives the same forces as the same element inside the box."""
    def run(shift: float) -> np.ndarray:
        cell, xy = element_and_fluid(0.6 * X0, s=0.2)
        xy[:, 0] += shift
        half = cell.spec.d0
        xy[:, 0] = (xy[:, 0] + half) % (2 * half) - half      # wrap into the box
        cell.xy[:] = xy
        path = data_file(cell, tmp_path / f"p{shift}.data")
        lmp = lmp_factory()
        for c in ["units si", "dimension 2", "boundary p p p", "atom_style angle", "atom_modify map array",
                  "newton on", f"neighbor {0.3 * X0!r} bin",
                  "fix cellprops all property/atom rmass d_rho ghost yes",
                  f"read_data {path} fix cellprops NULL CellProperties"] + pair_styles(0.0, True):
            lmp.command(c)
        lmp.command("thermo_style custom step pe")
        return energy_forces(lmp)[1]
    inside = run(0.0)
    # put the boundary (x = +-D0) between atoms 1 and 2 and the fluid atom next to it
    cut = run(150e-6 - 0.1 * X0)
    np.testing.assert_allclose(cut, inside, rtol=1e-9, atol=1e-9 * np.abs(inside).max())
    assert np.abs(inside).max() > 0


BAD = [("f0_rep", "-1e-12 0 4.7e-6"), ("f0_att", "1e-12 -2e-12 4.7e-6"), ("r0", "1e-12 2e-12 0"),
       ("cut", "1e-12 0 4.7e-6 -1"), ("cut", "1e-12 2e-12 4.7e-6 4.0e-6"),
       ("r0_virtual", "1e-12 2e-12 4.7e-6 1.2e-5 0")]


@pytest.mark.parametrize("name,args", BAD)
def test_bad_coefficients(tmp_path, name: str, args: str) -> None:
    proc, err = deck_error(tmp_path, f"pair_style cellwall/lj 1.2e-5\npair_coeff 1 2 {args}\n")
    assert proc.returncode != 0 and f"{name} = " in err, err


def test_bad_cutoff_setting(tmp_path) -> None:
    assert "cutoff = 0" in deck_error(tmp_path, "pair_style cellwall/lj 0\n")[1]


@pytest.mark.parametrize("setting,extra,message", [
    ("load 3 geo", "", "load wall type 3 is not an atom type"),
    ("load 2", "", "'load' needs a wall atom type and a compute ID"),
    ("load 2 geo", "", "compute geo does not exist"),
    ("load 2 geo", "compute geo all ke\n", "compute geo is a ke, not a cell/geometry"),
])
def test_bad_load_setting(tmp_path, setting: str, extra: str, message: str) -> None:
    _, err = deck_error(tmp_path, "mass * 1e-12\n" + extra +
                        f"pair_style cellwall/lj 1.2e-5 {setting}\npair_coeff * * 1e-12 0 4.7e-6\nrun 0\n")
    assert message in err, err


def test_write_data_pair_ii_round_trip(lmp_factory, tmp_path) -> None:
    """write_data ... pair ii writes each type's own coefficients (all five, %.17g); with the
    unmixed 1-2 pair given again after read_data, the forces come back to the bit."""
    lmp, _, _ = two(lmp_factory, tmp_path, 1.2 * X0)
    _, f_ref = energy_forces(lmp)
    assert np.abs(f_ref).max() > 0
    lmp.command(f"write_data {tmp_path / 'w.data'} pair ii")
    text = (tmp_path / "w.data").read_text()
    block = text.split("Pair Coeffs # cellwall/lj\n\n")[1].split("\n\n")[0].splitlines()
    assert block == [f"1 0 0 {X0:.17g} {CUT:.17g} {X0:.17g}", f"2 {F0RW:.17g} 0 {X0:.17g} {CUT:.17g} {X0:.17g}"]
    # per-type masses are unused (rmass from fix property/atom) and written as 0: drop them
    (tmp_path / "w.data").write_text(re.sub(r"\nMasses\n\n(?:\d+ 0\n)+", "\n", text))
    lmp2 = lmp_factory()
    for c in ["units si", "dimension 2", "boundary f f p", "atom_style angle", "atom_modify map array",
              "newton on", f"neighbor {0.3 * X0!r} bin", "fix cellprops all property/atom rmass d_rho ghost yes",
              "special_bonds lj 0 1 1", f"pair_style cellwall/lj {CUT!r}",
              "bond_style zero", "angle_style zero",
              f"read_data {tmp_path / 'w.data'} fix cellprops NULL cellprops",
              f"pair_coeff 1 2 {F0RF} {F0A} {X0!r} {CUT!r} {X0!r}", "thermo_style custom step pe"]:
        lmp2.command(c)
    _, f_back = energy_forces(lmp2)
    np.testing.assert_array_equal(f_back, f_ref)


# --- 'virtual segment': the wall elements push (and attract) along their normals ---------------------

def segment_styles(f0a: float = F0A, r0v: float = X0, mode: str = "segment/attract") -> list[str]:
    return ["bond_style zero", f"bond_coeff * {X0!r}", "angle_style zero", "angle_coeff *",
            "special_bonds lj 0 1 1",
            f"pair_style cellwall/lj {CUT!r} virtual {mode}", f"pair_coeff 1 1 0 0 {X0!r}",
            f"pair_coeff 1 2 {F0RF} {f0a} {X0!r} {CUT!r} {r0v!r}", f"pair_coeff 2 2 {F0RW} 0 {X0!r}"]


def line_law(d: float, f0a: float, r0v: float = X0) -> tuple[float, float]:
    """(F, U) of the contact law at distance d from a straight wall: repulsion f0_rf below r0v, the
    attraction f0a beyond it up to CUT (U = integral_d^CUT F)."""
    well = f0a * (phi(CUT, r0v) - 0.125)
    if d <= r0v:
        return law(d, F0RF, r0v), F0RF * (0.125 - phi(d, r0v)) + well
    if d < CUT:
        return law(d, f0a, r0v), f0a * (phi(CUT, r0v) - phi(d, r0v))
    return 0.0, 0.0


@pytest.mark.parametrize("s", [-0.5, -0.37, -0.1, 0.0, 0.21, 0.5])
@pytest.mark.parametrize("d,f0a", [(0.45, 0.0), (0.8, 0.0), (0.45, F0A), (1.3, F0A), (2.2, F0A)])
def test_segment_flat_wall_pushes_normal(lmp_factory, tmp_path, s: float, d: float, f0a: float) -> None:
    """segment/attract: over a straight wall of three elements the elements' bumps sum to one, so a fluid
    atom at height d feels the contact law of its distance to the wall line, normal to it, wherever it
    stands along the middle element (hand values), and no direct contact with the wall atoms."""
    wall = [[(k - 1.5) * X0, 0.0] for k in range(4)]
    xy = np.array(wall + [[s * X0, d * X0]])
    cell = custom_cell(xy, [2, 2, 2, 2, 1], bonds=[[1, 2], [2, 3], [3, 4]])
    lmp = open_system(lmp_factory, cell, tmp_path, segment_styles(f0a))
    pe, f = energy_forces(lmp)
    fref, uref = line_law(d * X0, f0a)
    assert abs(fref) > 0
    np.testing.assert_allclose(f[4, :2], [0.0, fref], rtol=1e-12, atol=1e-12 * abs(fref))
    # the wall atoms take the reaction; wall-wall pairs 2 x0 and more apart are beyond r0 = x0
    np.testing.assert_allclose(f[:4, :2].sum(axis=0), [0.0, -fref], rtol=1e-12, atol=1e-12 * abs(fref))
    assert pe == pytest.approx(uref, rel=1e-12)


@pytest.mark.parametrize("s", [-0.4, 0.0, 0.3])
@pytest.mark.parametrize("d", [0.45, 0.8, 1.3, 2.2])
def test_segment_repels_pairs_attract(lmp_factory, tmp_path, s: float, d: float) -> None:
    """virtual segment (without /attract): the elements repel along their normal as above, and the
    attraction stays with the direct fluid-wall pairs beyond r0 (Eq. 5, the paper's pairs), whose
    repulsion below r0 the elements replace: hand values of force and energy on the straight wall."""
    wall = [[(k - 1.5) * X0, 0.0] for k in range(4)]
    xy = np.array(wall + [[s * X0, d * X0]])
    cell = custom_cell(xy, [2, 2, 2, 2, 1], bonds=[[1, 2], [2, 3], [3, 4]])
    lmp = open_system(lmp_factory, cell, tmp_path, segment_styles(F0A, mode="segment"))
    pe, f = energy_forces(lmp)
    fn, uref = line_law(d * X0, 0.0)            # the elements: repulsion only
    fref = np.array([0.0, fn])
    for w in wall:                              # the pairs: attraction only, U = integral to the cut
        dv = xy[4] - np.asarray(w)
        r = float(np.linalg.norm(dv))
        if r < CUT:
            if r > X0:
                fref += law(r, F0A) * dv / r
                uref += F0A * (phi(CUT) - phi(r))
            else:
                uref += F0A * (phi(CUT) - 0.125)
    np.testing.assert_allclose(f[4, :2], fref, rtol=1e-12, atol=1e-12 * np.abs(fref).max())
    assert pe == pytest.approx(uref, rel=1e-12)
    assert fd_check(lmp, xy, [0, 1, 2, 3, 4], h=1e-6 * X0) < 1e-6


@pytest.mark.parametrize("s,d", [(0.3, 0.5), (0.0, 0.7), (-0.8, 0.6), (0.9, 0.4), (0.45, 1.5), (-0.6, 2.0)])
@pytest.mark.parametrize("f0a,mode", [(0.0, "segment/attract"), (F0A, "segment/attract"), (F0A, "segment")])
def test_segment_tilted_element(lmp_factory, tmp_path, s: float, d: float, f0a: float, mode: str) -> None:
    """One tilted element and a fluid atom, inside and beyond the element's span (t from -0.3 to 1.3),
    in the repulsion and in the attraction: F = -dE/dx (finite differences), no net force or torque."""
    xy = np.array([[-0.5 * X0, 0.0], [0.5 * X0, 0.2 * X0], [s * X0, d * X0]])
    cell = custom_cell(xy, [2, 2, 1], bonds=[[1, 2]])
    lmp = open_system(lmp_factory, cell, tmp_path, segment_styles(f0a, mode=mode))
    _, f = energy_forces(lmp)
    scale = np.abs(f[:, :2]).max()
    if scale == 0.0:
        assert f0a == 0.0 and d > 1.0       # beyond the repulsion, and no attraction
        return
    assert np.abs(f[:, :2].sum(axis=0)).max() <= 1e-12 * scale
    torque = float(np.sum(xy[:, 0] * f[:, 1] - xy[:, 1] * f[:, 0]))
    assert abs(torque) <= 1e-11 * X0 * scale
    assert fd_check(lmp, xy, [0, 1, 2], h=1e-6 * X0) < 1e-6


@pytest.mark.parametrize("mode", ["segment", "segment/attract"])
def test_segment_refuses_references(tmp_path, mode: str) -> None:
    _, err = deck_error(tmp_path, f"pair_style cellwall/lj 1.2e-5 virtual {mode} ref both\n")
    assert "ref both needs the direct fluid-wall contacts, which virtual segment replaces" in err, err
