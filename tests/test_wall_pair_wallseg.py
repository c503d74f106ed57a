"""pair_style cellwall/lj wallseg yes: the non-bonded wall-wall repulsion through the elements' lines.

With point contacts a wall atom that passes between two bonded wall atoms meets a finite barrier (the two
pairs' repulsions cancel along the element's normal at its midpoint); against the element's line the
repulsion grows without bound as the atom nears it.  Hand values on a straight wall, the bond exclusions,
finite differences, the barrier, restart and the error for a wrong combination.
"""

from __future__ import annotations

import numpy as np
import pytest

from test_wall_ring import N, stadium
from wall_helpers import (F0A, F0RF, F0RW, KB, X0, by_id, custom_cell, deck_error, energy_forces, fd_check, open_system,
                          ring_only, segments_cross, wall_styles)

CUT = 2.6 * X0     # 2 h0, as in the decks


def law(r: float, f0: float, r0: float = X0) -> float:
    """|F| of Eq. 6 (> 0 repulsive)."""
    return f0 * ((r0 / r) ** 8 - (r0 / r) ** 4) / r


def phi(r: float, r0: float = X0) -> float:
    return (r0 / r) ** 4 / 4 - (r0 / r) ** 8 / 8


def styles(wallseg: bool = True, mode: str = "segment") -> list[str]:
    kw = " wallseg yes" if wallseg else ""
    return ["bond_style zero", f"bond_coeff * {X0!r}", "angle_style zero", "angle_coeff *",
            "special_bonds lj 0 1 1",
            f"pair_style cellwall/lj {CUT!r} virtual {mode}{kw}", f"pair_coeff 1 1 0 0 {X0!r}",
            f"pair_coeff 1 2 {F0RF} {F0A} {X0!r} {CUT!r} {X0!r}", f"pair_coeff 2 2 {F0RW} 0 {X0!r}"]


def straight_wall_and_atom(s: float, d: float) -> np.ndarray:
    """Four bonded wall atoms on y = 0, x0 apart, and a fifth (unbonded) wall atom at (s x0, d x0)."""
    wall = [[(k - 1.5) * X0, 0.0] for k in range(4)]
    return np.array(wall + [[s * X0, d * X0]])


@pytest.mark.parametrize("s", [-0.5, -0.2, 0.0, 0.31, 0.5])
@pytest.mark.parametrize("d", [0.3, 0.6, 0.95])
def test_flat_wall_pushes_wall_atom_normal(lmp_factory, tmp_path, s: float, d: float) -> None:
    """Over a straight wall the elements' bumps sum to one: the free wall atom feels Eq. 6 with f0_rw at
    its distance d from the wall line, normal to it, wherever it stands along the middle element, and
    nothing from the wall atoms themselves; the wall takes the reaction."""
    xy = straight_wall_and_atom(s, d)
    cell = custom_cell(xy, [2] * 5, bonds=[[1, 2], [2, 3], [3, 4]])
    lmp = open_system(lmp_factory, cell, tmp_path, styles())
    pe, f = energy_forces(lmp)
    fref = law(d * X0, F0RW)
    assert fref > 0
    np.testing.assert_allclose(f[4, :2], [0.0, fref], rtol=1e-12, atol=1e-12 * fref)
    np.testing.assert_allclose(f[:4, :2].sum(axis=0), [0.0, -fref], rtol=1e-12, atol=1e-12 * fref)
    assert pe == pytest.approx(F0RW * (0.125 - phi(d * X0)), rel=1e-12)


def test_off_keeps_the_point_contacts(lmp_factory, tmp_path) -> None:
    """Without the keyword the same atom meets the wall atoms (the pairs' sum, a different force)."""
    s, d = 0.0, 0.6
    xy = straight_wall_and_atom(s, d)
    cell = custom_cell(xy, [2] * 5, bonds=[[1, 2], [2, 3], [3, 4]])
    lmp = open_system(lmp_factory, cell, tmp_path, styles(wallseg=False))
    _, f = energy_forces(lmp)
    fref = np.zeros(2)
    for w in xy[:4]:
        dv = xy[4] - w
        r = float(np.linalg.norm(dv))
        if r <= X0:
            fref += law(r, F0RW) * dv / r
    np.testing.assert_allclose(f[4, :2], fref, rtol=1e-12, atol=1e-12 * np.abs(fref).max())
    assert abs(fref[1] - law(d * X0, F0RW)) > 0.1 * law(d * X0, F0RW)


def test_no_contact_with_elements_of_bond_partners(lmp_factory, tmp_path) -> None:
    """A chain folded back on itself: atom 3, bonded to 2, lies 0.5 x0 from the line of element 1-2 and
    gets no force from it (nor from the pair 1-3); an unbonded atom at the same place does."""
    xy = np.array([[-1.0 * X0, 0.0], [0.0, 0.0], [-0.5 * X0, 0.5 * X0]])
    folded = custom_cell(xy, [2, 2, 2], bonds=[[1, 2], [2, 3]])
    lmp = open_system(lmp_factory, folded, tmp_path, styles(), name="folded.data")
    pe, f = energy_forces(lmp)
    assert pe == 0.0 and np.abs(f).max() == 0.0
    free = custom_cell(xy, [2, 2, 2], bonds=[[1, 2]])
    lmp2 = open_system(lmp_factory, free, tmp_path, styles(), name="free.data")
    _, f2 = energy_forces(lmp2)
    assert f2[2, 1] > 0.0
    np.testing.assert_allclose(f2[2, :2], [0.0, law(0.5 * X0, F0RW)], rtol=1e-12, atol=1e-12 * f2[2, 1])


@pytest.mark.parametrize("s", [0.0, -0.5, 0.3])
def test_lamella_partner_wall_still_repels(lmp_factory, tmp_path, s: float) -> None:
    """permolecule yes: a two-atom wall of cell 2 (atoms 5-6) 0.6 x0 above cell 1's straight wall (1-4),
    atom 5 bonded across the middle lamella to atom 2.  The lamella is no element, so the walls meet
    through their elements as if it were not there: the same forces and energy with and without it.
    (Excluding the elements that end at a lamella partner left the facing wall without a barrier
    two elements wide: the other elements' bumps vanish over them.)"""
    d = 0.6
    xy = np.vstack([straight_wall_and_atom(s, d), [[(s + 1.0) * X0, d * X0]]])
    perm = [c.replace("virtual segment wallseg yes", "virtual segment wallseg yes permolecule yes")
            for c in styles()]
    assert perm != styles()
    res = []
    for lamella in ([], [[2, 5]]):
        cell = custom_cell(xy, [2] * 6, bonds=[[1, 2], [2, 3], [3, 4], [5, 6]] + lamella)
        lmp = open_system(lmp_factory, cell, tmp_path, ["set atom 5*6 mol 2", "set atom 1*4 mol 1"] + perm,
                          name=f"lamella{len(lamella)}.data")
        res.append(energy_forces(lmp))
    (pe0, f0), (pe1, f1) = res
    assert f0[4, 1] > 0.0 and pe0 > 0.0    # the walls touch: atom 5 is pushed away from cell 1's wall
    np.testing.assert_allclose(f1[:, :2], f0[:, :2], rtol=0, atol=1e-12 * np.abs(f0).max())
    assert pe1 == pytest.approx(pe0, rel=1e-12)
    # with the lamella: no net force, and the force is the energy's derivative
    assert np.abs(f1[:, :2].sum(axis=0)).max() <= 1e-12 * np.abs(f1).max()
    assert fd_check(lmp, xy, [0, 1, 2, 3, 4, 5], h=1e-6 * X0) < 1e-6


@pytest.mark.parametrize("s,d", [(0.3, 0.5), (0.0, 0.7), (-0.8, 0.6), (0.9, 0.4), (1.2, 0.3)])
def test_finite_difference_and_balance(lmp_factory, tmp_path, s: float, d: float) -> None:
    """A bent chain of three elements and a free wall atom near it, inside and beyond the elements' spans:
    F = -dE/dx by central differences, no net force, no net torque."""
    xy = np.array([[-1.5 * X0, -0.3 * X0], [-0.5 * X0, 0.0], [0.5 * X0, 0.2 * X0], [1.4 * X0, -0.2 * X0],
                   [s * X0, d * X0]])
    cell = custom_cell(xy, [2] * 5, bonds=[[1, 2], [2, 3], [3, 4]])
    lmp = open_system(lmp_factory, cell, tmp_path, styles())
    _, f = energy_forces(lmp)
    scale = np.abs(f[:, :2]).max()
    assert scale > 0.0
    assert np.abs(f[:, :2].sum(axis=0)).max() <= 1e-12 * scale
    torque = float(np.sum(xy[:, 0] * f[:, 1] - xy[:, 1] * f[:, 0]))
    assert abs(torque) <= 1e-11 * X0 * scale
    assert fd_check(lmp, xy, [0, 1, 2, 3, 4], h=1e-6 * X0) < 1e-6


def test_barrier_between_two_wall_atoms(lmp_factory, tmp_path) -> None:
    """Pushing the free atom through the middle of element 2-3: with point contacts its energy at the
    element's midpoint is finite, twice one pair's at x0/2; against the line it has grown 1000-fold by
    d = x0/10, and it grows monotonically as d falls."""
    def energies(wallseg: bool, ds: list[float]) -> list[float]:
        out = []
        for k, d in enumerate(ds):
            cell = custom_cell(straight_wall_and_atom(0.0, d), [2] * 5, bonds=[[1, 2], [2, 3], [3, 4]])
            lmp = open_system(lmp_factory, cell, tmp_path, styles(wallseg), name=f"b{int(wallseg)}_{k}.data")
            out.append(energy_forces(lmp)[0])
        return out

    point_mid = energies(False, [0.0])[0]
    assert point_mid == pytest.approx(2 * F0RW * (0.125 - phi(0.5 * X0)), rel=1e-12)
    ds = [0.6, 0.4, 0.2, 0.1]
    line = energies(True, ds)
    assert all(a < b for a, b in zip(line, line[1:]))
    assert line[-1] > 1000 * point_mid


def test_restart_keeps_wallseg(lmp_factory, tmp_path) -> None:
    """write_restart / read_restart: the keyword comes back, and with it the forces, to the bit."""
    xy = straight_wall_and_atom(0.31, 0.6)
    cell = custom_cell(xy, [2] * 5, bonds=[[1, 2], [2, 3], [3, 4]])
    lmp = open_system(lmp_factory, cell, tmp_path, styles())
    _, f_ref = energy_forces(lmp)
    lmp.command(f"write_restart {tmp_path / 'w.restart'}")
    lmp2 = lmp_factory()
    for c in ["atom_modify map array", f"read_restart {tmp_path / 'w.restart'}",
              "fix cellprops all property/atom rmass d_rho ghost yes", f"neighbor {0.3 * X0!r} bin",
              "thermo_style custom step pe"]:
        lmp2.command(c)
    _, f_back = energy_forces(lmp2)
    np.testing.assert_array_equal(f_back, f_ref)
    assert f_back[4, 1] == pytest.approx(law(0.6 * X0, F0RW), rel=1e-12)


@pytest.mark.parametrize("virtual", ["yes", "attract", "no"])
def test_needs_segments(tmp_path, virtual: str) -> None:
    _, err = deck_error(tmp_path, f"pair_style cellwall/lj 1.2e-5 virtual {virtual} wallseg yes\n")
    assert f"wallseg yes needs virtual segment or segment/attract (the wall elements' lines), not virtual {virtual}" \
        in err, err


def _collide(lmp_factory, tmp_path, speed: float, wallseg: bool) -> bool:
    """The two flat sides of a wall stadium (Table 1's wall, 100 atoms) driven into each other at `speed`
    (m/s): True if the wall ever crosses itself."""
    cell = ring_only(N)
    cell.xy = stadium()
    kw = " wallseg yes" if wallseg else ""
    cmds = [c.replace(f"pair_style cellwall/lj {2.6 * X0!r}", f"pair_style cellwall/lj {2.6 * X0!r} virtual segment{kw}")
            for c in wall_styles(kb=KB, gamma=5e-6)]
    lmp = open_system(lmp_factory, cell, tmp_path, cmds + ["timestep 1e-9", "fix nve all nve", "fix e2d all enforce2d"],
                      name=f"stadium_{speed:g}_{int(wallseg)}.data")
    xy = cell.xy
    flat = np.abs(xy[:, 0]) < 0.5 * (N * X0 - 3 * np.pi * X0) / 2 - X0
    v = lmp.numpy.extract_atom("v")
    v[:N, 1] = np.where(flat, -speed * np.sign(xy[:, 1]), 0.0)
    lmp.command("run 0")
    crossed = False
    for _ in range(40):
        lmp.command("run 50 pre no post no")
        crossed |= segments_cross(by_id(lmp, "x")[:, :2])
    return crossed


def test_collision_does_not_pass_through(lmp_factory, tmp_path) -> None:
    """Driven together at 20 m/s (a wall atom's kinetic energy above the point contacts' barrier between
    two bonded wall atoms), the flat sides pass through each other with the point wall-wall contacts and
    not with wallseg, nor at 50 m/s; at 5 m/s (below the barrier) neither crosses."""
    assert _collide(lmp_factory, tmp_path, 20.0, False)
    assert not _collide(lmp_factory, tmp_path, 20.0, True)
    assert not _collide(lmp_factory, tmp_path, 50.0, True)
    assert not _collide(lmp_factory, tmp_path, 5.0, False)
