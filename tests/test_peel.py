"""The static peel test (cellsph.studies.peel, cellsph-peel): LAMMPS' traction of a wall strip lifted
off a frozen fluid slab against the independent hand calculation (the lattice sum of the contact law),
and the default contact's capacity."""

from __future__ import annotations

import dataclasses

import csv
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from cellsph.studies import peel as P

X0 = P.wall_spacing(100)       # the n_w = 100 cell's spacing
TOL = 1e-10

#: the point contacts' capacity (none/yes, offset 0.5 x0; any gap) (Pa): the hand calculation's value,
#: kept here so that a change of both LAMMPS and the hand calculation is still seen
DEFAULT_CAPACITY = 419.77653368748
#: the decks' segment contact's (none/segment, offset 0.5 x0; any gap), the same way
SEGMENT_CAPACITY = 446.4491053274395


def lammps_case(lmp_factory, strip: P.Strip, contact: P.Contact, ds: float = 0.01) -> P.Case:
    """run_case on an instance of the fixture (closed by it)."""
    rig = P.LammpsPeel(strip, contact, lmp=lmp_factory())
    curve = P.peel_curve(rig.traction, strip.x0, rig.s_max, ds)
    return P.Case(strip, contact, curve, curve.at(lambda v: P.hand_traction(strip, contact, v)))


def assert_matches(case: P.Case) -> None:
    """Every point of the curve to TOL of its pair terms' size, and the capacity to TOL."""
    assert not case.edge.any(), "a pair at the cut-off: the comparison would be ambiguous"
    assert np.all(case.deviation <= TOL), f"worst {case.deviation.max():.3e} at s = " \
        f"{case.lammps.s[int(np.argmax(case.deviation))] / X0:.4f} x0"
    assert case.lammps.capacity == pytest.approx(case.hand.capacity, rel=TOL)
    assert case.lammps.sigma0 == pytest.approx(case.hand.sigma0, rel=TOL)


def check_capacity(lmp_factory, strip: P.Strip, contact: P.Contact, bounds: tuple[float, float],
                   pinned: float) -> P.Case:
    """The LAMMPS curve against the hand one; its maximum against the hand traction's own maximum
    (found without the grid, in ``bounds`` / x0), a smooth peak, and the pinned capacity."""
    case = lammps_case(lmp_factory, strip, contact)
    assert_matches(case)
    best = minimize_scalar(lambda s: -P.hand_traction(strip, contact, s * X0), bounds=bounds,
                           method="bounded", options={"xatol": 1e-10})
    cap = case.lammps.capacity
    print(f"\n{contact.label}, g {strip.gap:g} x0, offset {strip.offset:g} x0: capacity {cap:.12g} Pa at "
          f"s = {case.lammps.s_peak / X0:.5f} x0 (hand maximum {-best.fun:.12g} Pa at {best.x:.5f} x0); "
          f"sigma(0) = {case.lammps.sigma0:.6g} Pa, W = {case.lammps.work:.6g} J/m^2")
    assert cap == pytest.approx(-best.fun, rel=1e-9)
    assert case.lammps.s_peak / X0 == pytest.approx(best.x, abs=1e-4)
    assert not case.lammps.peak_at_jump      # a smooth peak, not a pair leaving the cut-off
    assert cap == pytest.approx(pinned, rel=1e-9)
    return case


def test_default_capacity_against_hand(lmp_factory) -> None:
    """The decks' contact (virtual segment, r0 = r0_virtual = x0): the curve, its capacity and where
    it lies, against the hand calculation."""
    strip, contact = P.Strip(X0), P.deck_contact(X0, "none", "segment")
    assert (contact.ref, contact.virtual, strip.gap, strip.offset) == ("none", "segment", 0.49, 0.5)
    assert contact.r0 == contact.r0_virtual == pytest.approx(X0, rel=1e-15)
    case = check_capacity(lmp_factory, strip, contact, (0.3, 0.8), SEGMENT_CAPACITY)
    # the elements' repulsion (r0_virtual = x0 > g) pushes the wall away at the start; the direct
    # pairs beyond r0 = x0 pull it back a little
    direct, elements = P.hand_force_y(strip, contact, 0.0)
    assert direct < 0.0 < elements
    assert case.lammps.sigma0 < -1e5


def test_segment_attract_is_the_sum_over_rows(lmp_factory) -> None:
    """segment/attract on a straight wall: the element weights sum to 1 at every fluid particle, so the
    traction is each fluid row's law at its distance to the wall line, -sum_k F(g + k x0 + s) / (x0 Z0),
    whatever the offset (a one-dimensional sum, independent of the lattice sum)."""
    c = P.deck_contact(X0, "none", "segment/attract")

    def law(d: float) -> float:           # |F| > 0 repulsive: Eq. 6 about r0_virtual, attraction to cut
        q = (c.r0_virtual / d) ** 4
        f0 = c.f0_rep if d <= c.r0_virtual else (c.f0_att if d < c.cut else 0.0)
        return f0 * (q * q - q) / d

    for offset in (0.0, 0.25, 0.5):
        strip = P.Strip(X0, offset=offset)
        rig = P.LammpsPeel(strip, c, lmp=lmp_factory())
        for s in (0.0, 0.3, 0.6, 1.1):
            rows = [(strip.gap + k) * X0 + s * X0 for k in range(strip.rows)]
            want = -sum(law(d) for d in rows) / (X0 * strip.z0)
            assert rig.traction(s * X0) == pytest.approx(want, rel=1e-10), (offset, s)


def test_work_of_adhesion_is_the_energy_difference(lmp_factory) -> None:
    """sigma = dE/ds per unit area: the integral of the LAMMPS traction over [s1, s2] equals LAMMPS'
    own energy difference (the work of adhesion rests on it), for segment and point contacts."""
    for virtual, start in (("segment", 0.3), ("yes", 0.8)):    # from beyond each one's repulsion
        c = P.deck_contact(X0, "none", virtual)
        rig = P.LammpsPeel(P.Strip(X0), c, lmp=lmp_factory())
        s1, s2 = start * X0, 2.0 * X0
        s = np.linspace(s1, s2, 1001)
        sigma = np.array([rig.traction(float(v)) for v in s])
        integral = float(np.sum(0.5 * (sigma[1:] + sigma[:-1]) * np.diff(s)))
        assert integral == pytest.approx(rig.energy(s2) - rig.energy(s1), rel=2e-4), virtual
        assert integral > 0.0


def test_turgor_gap_carries_the_turgor(lmp_factory) -> None:
    """The gap at which the segment contact carries P_T (the fresh cell's load): LAMMPS' traction there
    is -P_T, and the gap is the 0.504 x0 the fresh cell measures."""
    strip, c = P.Strip(X0), P.deck_contact(X0, "none", "segment")
    case = lammps_case(lmp_factory, strip, c, ds=0.05)
    g = P._turgor_gap(case)
    rig = P.LammpsPeel(strip, c, lmp=lmp_factory())
    assert rig.traction(g - strip.gap * X0) == pytest.approx(-200e3, rel=1e-9)
    assert 0.50 < g / X0 < 0.51


def test_segments_refuse_ref() -> None:
    with pytest.raises(ValueError, match="ref 'both'"):
        P.deck_contact(X0, "both", "segment")


def test_fold_radius_by_hand() -> None:
    """b = kb x0 / (2 Z0) from the joint energy kb dtheta^2/4 (its second derivative kb/2 checked by
    finite differences), the ring's buckling unit 0.56 Pa, and rho_min = sqrt(b / (2 W))."""
    kb, z0, r0 = 1e-11, 100e-6, 75e-6
    e = lambda t: -2.0 * kb * math.log(math.cos(0.5 * t))
    h = 1e-4
    assert (e(h) - 2 * e(0.0) + e(-h)) / h ** 2 == pytest.approx(0.5 * kb, rel=1e-6)
    b = P.bending_stiffness(X0)
    assert b == pytest.approx(kb * X0 / (2 * z0), rel=1e-15)
    assert b / r0 ** 3 == pytest.approx(P.BUCKLING_UNIT, rel=0.01)
    assert P.fold_radius(1e-3, X0) == pytest.approx(math.sqrt(b / 2e-3), rel=1e-15)
    assert P.elastocapillary_length(1e-3, X0) == pytest.approx(math.sqrt(b / 1e-3), rel=1e-15)


def test_points_capacity_against_hand(lmp_factory) -> None:
    """The point contacts of the decks until 2026-12-21 (ref none, virtual yes): the curve, its
    capacity and where it lies."""
    strip, contact = P.Strip(X0, gap=0.404), P.deck_contact(X0)
    assert (contact.ref, contact.virtual, strip.gap, strip.offset) == ("none", "yes", 0.404, 0.5)
    case = check_capacity(lmp_factory, strip, contact, (0.6, 1.0), DEFAULT_CAPACITY)
    # the start: r0 = r0_virtual = 1.15 x0 > g pushes the wall away
    assert case.lammps.sigma0 < -1e6


@pytest.mark.parametrize("offset", [0.5, 0.0])
@pytest.mark.parametrize("ref,virtual", [("none", "yes"), ("both", "yes"), ("both", "attract"),
                                         ("none", "segment/attract")])
def test_variant_against_hand(lmp_factory, ref: str, virtual: str, offset: float) -> None:
    case = lammps_case(lmp_factory, P.Strip(X0, offset=offset), P.deck_contact(X0, ref, virtual), ds=0.02)
    assert_matches(case)
    assert case.lammps.capacity > 0


def test_ref_both_starts_direct_pairs_force_free(lmp_factory) -> None:
    """Under 'ref both' every direct pair and every (fluid, midpoint) starts at its reference:
    sigma(0) = 0 with and without midpoints."""
    strip = P.Strip(X0, offset=0.0)
    bare = P.LammpsPeel(strip, P.deck_contact(X0, "both", "no"), lmp=lmp_factory())
    # Pa: each pair at its reference distance rr gets F/r from r^2 against rr^2 (equal to round-off)
    assert abs(bare.sigma0) < 1e-9
    contact = P.deck_contact(X0, "both", "yes")
    rig = P.LammpsPeel(strip, contact, lmp=lmp_factory())
    direct, virtual = P.hand_force_y(strip, contact, 0.0)
    # the midpoints keep their global r0v (the wall's seal): sigma(0) is theirs alone
    assert direct == 0.0 and virtual != 0.0
    assert rig.sigma0 == pytest.approx(-virtual / (X0 * strip.z0), rel=TOL)
    # with refvirtual the midpoints too start at their own references: no start-up push at all
    contact = dataclasses.replace(contact, refvirtual=True)
    rig = P.LammpsPeel(strip, contact, lmp=lmp_factory())
    direct, virtual = P.hand_force_y(strip, contact, 0.0)
    assert direct == 0.0 and virtual == 0.0
    assert abs(rig.sigma0) < 1e-9       # Pa: round-off of a sum of zeros


def test_strip_size_does_not_matter(lmp_factory) -> None:
    """The traction is per unit area of a periodic strip: 8 and 24 wall atoms give the same."""
    contact = P.deck_contact(X0, "both", "attract")
    s = 0.37 * X0
    small = P.LammpsPeel(P.Strip(X0, n=8), contact, lmp=lmp_factory()).traction(s)
    large = P.LammpsPeel(P.Strip(X0, n=24), contact, lmp=lmp_factory()).traction(s)
    assert small == pytest.approx(large, rel=TOL)


def test_references_follow_the_table() -> None:
    """(a, b, attracts) of a close pair (0.5 x0), one beyond r0 (1.5 x0) and an unrecorded one."""
    c = P.deck_contact(X0)
    r0, d0 = c.r0, np.array([0.5, 1.5, 2.7]) * X0
    expect = {"none": ([r0] * 3, [r0] * 3, [True, True, True]),
              "repel": ([d0[0], r0, r0], [r0] * 3, [True, True, True]),
              "attract": ([r0] * 3, [r0, d0[1], r0], [True, True, False]),
              "both": ([d0[0], r0, r0], [d0[0], d0[1], r0], [True, True, False])}
    for ref, (a, b, att) in expect.items():
        got = P.references(P.Contact(c.f0_rep, c.f0_att, c.r0, c.cut, c.r0_virtual, ref), d0)
        np.testing.assert_array_equal(got[0], a, err_msg=ref)
        np.testing.assert_array_equal(got[1], b, err_msg=ref)
        np.testing.assert_array_equal(got[2], att, err_msg=ref)


def test_cli_writes_the_report(tmp_path) -> None:
    out = tmp_path / "peel.md"
    rc = P.main(["--out", str(out), "--gaps", "0.404", "--offsets", "0.5", "--variants", "none/yes,both/attract",
                 "--ds", "0.05", "--quiet"])
    assert rc == 0
    text = out.read_text()
    assert "## Capacity (Pa)" in text and "`both/attract`" in text and "wrinkles" in text
    rows = list(csv.DictReader(open(tmp_path / "peel.csv")))
    assert [(r["ref"], r["virtual"]) for r in rows] == [("none", "yes"), ("both", "attract")]
    cap = float(rows[0]["capacity_Pa"])
    assert cap == pytest.approx(DEFAULT_CAPACITY, rel=1e-5)     # coarser grid, same refinement
    assert float(rows[0]["wrinkles"]) == pytest.approx(math.sqrt(cap / 0.56 + 1.0))
    assert P.main(["--out", str(out), "--variants", "none"]) == 2


def test_startup_push_against_a_hand_calculation(tmp_path) -> None:
    """One fluid particle a distance d below the middle of three bonded wall atoms: the middle atom
    and the two element midpoints repel it (within r0), the outer atoms attract it (r0 < r < 2 h0);
    the tangential parts cancel, so the net force is the sum of the normal components."""
    nw = 100
    x0 = P.wall_spacing(nw)
    c = P.deck_contact(x0)
    k = P.contact_scale(nw)
    d = 0.6 * x0
    atoms = [(1, 2, -x0, 0.0), (2, 2, 0.0, 0.0), (3, 2, x0, 0.0), (4, 1, 0.0, -d)]
    text = ["test cell", "", "4 atoms", "2 atom types", "2 bonds", "1 bond types", "",
            "-1e-4 1e-4 xlo xhi", "-1e-4 1e-4 ylo yhi", "-5e-5 5e-5 zlo zhi", "", "Atoms # bond", ""]
    text += [f"{i} 1 {t} {x!r} {y!r} 0.0" for i, t, x, y in atoms]
    text += ["", "Bonds", "", "1 1 1 2", "2 1 2 3", ""]
    data = tmp_path / "three.data"
    data.write_text("\n".join(text) + "\n")

    def law(r: float, f0: float, a: float) -> float:     # |F| > 0 repulsive, Eq. 6
        return f0 * ((a / r) ** 8 - (a / r) ** 4) / r

    r_mid, r_side = math.hypot(d, 0.5 * x0), math.hypot(d, x0)
    assert d < c.r0 and r_mid < c.r0 and c.r0 < r_side < c.cut     # the cases the sum below assumes
    want = (law(d, k * c.f0_rep, c.r0) + 2 * law(r_mid, k * c.f0_rep, c.r0) * d / r_mid
            + 2 * law(r_side, k * c.f0_att, c.r0) * d / r_side)
    p = P.startup_push(data, nw, c)
    assert p.force == pytest.approx(abs(want), rel=1e-12)
    assert p.nearest == pytest.approx(0.6, rel=1e-12)         # the middle atom (the midpoints: 0.78 x0)
    assert p.load_ratio == pytest.approx(abs(want) / (200e3 * x0 * 100e-6), rel=1e-12)

    # the decks' segment contact: the two elements' weights at the middle atom are 1/2 each, so they
    # push with F(d) along the normal (their weights' derivatives, +-1.5 u / x0 along the wall,
    # cancel); the middle atom (0.6 x0 < r0 = x0) does not attract, the outer ones (1.17 x0) do
    seg = P.deck_contact(x0, "none", "segment")
    assert str(P.param("virtual")) == "segment"
    assert d < seg.r0_virtual and seg.r0 < r_side < seg.cut
    want = law(d, k * seg.f0_rep, seg.r0_virtual) + 2 * law(r_side, k * seg.f0_att, seg.r0) * d / r_side
    p = P.startup_push(data, nw)                               # the decks' contact: segment
    assert p.force == pytest.approx(abs(want), rel=1e-12)
    assert p.nearest == pytest.approx(0.6, rel=1e-12)         # the element lines and the middle atom
    # off the middle the weights' derivative pushes along the wall: force = -grad U by finite differences
    shifted = tmp_path / "three_shifted.data"
    shifted.write_text(data.read_text().replace(f"4 1 1 0.0 {-d!r} 0.0", f"4 1 1 {0.3 * x0!r} {-d!r} 0.0"))
    assert shifted.read_text() != data.read_text()
    p = P.startup_push(shifted, nw)
    assert p.force == pytest.approx(segment_force_by_hand(x0, 0.3 * x0, -d, seg, k), rel=1e-6)


def segment_force_by_hand(x0: float, px: float, py: float, c: P.Contact, k: float) -> float:
    """|F| on a fluid particle at (px, py) below the three-atom wall (-x0, 0), (0, 0), (x0, 0) under the
    segment contact, as minus the central finite difference of its energy: the two elements'
    s(t) u(d) (u the repulsion's energy f0 [1/8 - phi(d)] below r0_virtual) and the wall atoms'
    attraction's energy (f0_a [phi(cut) - phi(r)] beyond r0, the well below it)."""
    def phi(a: float, r: float) -> float:
        q4 = (a / r) ** 4
        return 0.25 * q4 - 0.125 * q4 * q4

    def energy(x: float, y: float) -> float:
        e = 0.0
        for wx in (-x0, 0.0):                 # the elements (wx, 0) -> (wx + x0, 0)
            t = (x - wx) / x0
            dd = abs(y)
            if -0.5 < t < 1.5 and dd < c.r0_virtual:
                xx = t + 0.5 if t < 0.5 else 1.5 - t
                e += xx * xx * (3 - 2 * xx) * k * c.f0_rep * (0.125 - phi(c.r0_virtual, dd))
        for wx in (-x0, 0.0, x0):             # the atoms' attraction
            r = math.hypot(x - wx, y)
            if r < c.cut:
                e += k * c.f0_att * (phi(c.r0, c.cut) - phi(c.r0, max(r, c.r0)))
        return e

    h = 1e-6 * x0
    fx = -(energy(px + h, py) - energy(px - h, py)) / (2 * h)
    fy = -(energy(px, py + h) - energy(px, py - h)) / (2 * h)
    return math.hypot(fx, fy)
