"""pair_style cellwall/lj 'ref': per-pair reference distances (fix cellwall/ref).

Each fluid-wall pair within refcut at the first run acts relative to its own distance then: the law,
its energy (finite differences), the store surviving a restart and a move to the other rank, and
1 = 2 ranks."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from helpers import INPUTS, lmp_error, run_lmp
from wall_helpers import F0A, F0RF, F0RW, X0, custom_cell, energy_forces, fd_check, open_system

CUT = 2.6 * X0     # 2 h0: the attraction's cut-off and the default refcut


def law(r: float, f0: float, a: float) -> float:
    """|F| of Eq. 6 with reference distance a, > 0 repulsive."""
    return f0 * ((a / r) ** 8 - (a / r) ** 4) / r


def phi(r: float, a: float) -> float:
    return (a / r) ** 4 / 4 - (a / r) ** 8 / 8


def styles(ref: str, extra: str = "") -> list[str]:
    return ["bond_style zero", f"bond_coeff * {X0!r}", "angle_style zero", "angle_coeff *",
            "special_bonds lj 0 1 1",
            f"pair_style cellwall/lj {CUT!r} ref {ref}{extra}", f"pair_coeff 1 1 0 0 {X0!r}",
            f"pair_coeff 1 2 {F0RF} {F0A} {X0!r} {CUT!r}", f"pair_coeff 2 2 {F0RW} 0 {X0!r}"]


E = np.array([math.cos(0.4), math.sin(0.4)])


def pair_at(r: float) -> np.ndarray:
    return np.array([-0.5 * r * E, 0.5 * r * E])


def recorded_pair(lmp_factory, tmp_path: Path, ref: str, d0: float):
    """A fluid (1) and a wall (2) atom recorded at distance d0 by a first run 0."""
    cell = custom_cell(pair_at(d0), [1, 2])
    lmp = open_system(lmp_factory, cell, tmp_path, styles(ref))
    lmp.command("run 0")
    return lmp


def expected(ref: str, d0: float, r: float) -> tuple[float, float]:
    """(force > 0 repulsive, energy) of the pair recorded at d0 (d0 >= CUT: not recorded)."""
    known = d0 < CUT
    a = min(d0, X0) if (ref in ("repel", "both") and known) else X0
    if ref in ("attract", "both"):
        att, b = known, (max(d0, a) if known else a)
    else:
        att, b = True, max(X0, a)
    att = att and CUT > b
    well = F0A * (phi(CUT, b) - 0.125) if att else 0.0
    if r <= a:
        return law(r, F0RF, a), F0RF * (0.125 - phi(r, a)) + well
    if att and b < r < CUT:
        return law(r, F0A, b), F0A * (phi(CUT, b) - phi(r, b))
    return 0.0, (well if att and r <= b else 0.0)


CASES = [("both", 0.5, r) for r in (0.4, 0.5, 0.8, 1.5, 2.7)] + \
        [("attract", 1.5, r) for r in (0.9, 1.2, 1.8)] + \
        [("attract", 0.5, r) for r in (0.45, 0.8, 1.3)] + \
        [("repel", 0.5, r) for r in (0.4, 0.7, 1.3)] + \
        [("both", 2.8, r) for r in (0.8, 1.5)] + [("attract", 2.8, r) for r in (0.8, 1.5)]


@pytest.mark.parametrize("ref,d0,rr", CASES)
def test_law_of_a_recorded_pair(lmp_factory, tmp_path, ref: str, d0: float, rr: float) -> None:
    lmp = recorded_pair(lmp_factory, tmp_path, ref, d0 * X0)
    pe, f = energy_forces(lmp, pair_at(rr * X0))
    fm, eref = expected(ref, d0 * X0, rr * X0)
    np.testing.assert_allclose(f[1, :2], fm * E, rtol=1e-12, atol=1e-30)
    np.testing.assert_allclose(f[0, :2], -fm * E, rtol=1e-12, atol=1e-30)     # Newton's third law
    assert pe == pytest.approx(eref, rel=1e-12, abs=1e-40)


def test_hand_values() -> None:
    # recorded at 0.5 x0 ('both'): no force at the start distance, attraction just beyond
    assert expected("both", 0.5 * X0, 0.5 * X0)[0] == 0.0
    # at r = 2 d0: (1/2)^8 - (1/2)^4 = -15/256
    assert expected("both", 0.5 * X0, X0)[0] == pytest.approx(F0A * (-15 / 256) / X0, rel=1e-14)
    # 'attract' recorded at 1.5 x0: no attraction before 1.5 x0, global repulsion below x0
    assert expected("attract", 1.5 * X0, 1.2 * X0)[0] == 0.0
    assert expected("attract", 1.5 * X0, 0.5 * X0)[0] == pytest.approx(240 * F0RF / (0.5 * X0), rel=1e-14)


@pytest.mark.parametrize("ref,d0,rr", [("both", 0.5, 0.45), ("both", 0.5, 0.7), ("attract", 1.5, 1.8),
                                       ("repel", 0.6, 1.2), ("both", 1.1, 1.6)])
def test_finite_difference(lmp_factory, tmp_path, ref: str, d0: float, rr: float) -> None:
    lmp = recorded_pair(lmp_factory, tmp_path, ref, d0 * X0)
    assert fd_check(lmp, pair_at(rr * X0), [0, 1], h=1e-6 * X0) < 1e-6


@pytest.mark.parametrize("layout,kick", [("grid", (0.5, 2.0)), ("rings", (3e-4, 6e-4))])
def test_start_is_force_free(lmp_factory, tmp_path, layout: str, kick: tuple[float, float]) -> None:
    """'ref both' on a built cell: every recorded pair starts at its own distance, so the contacts
    exert no force at all at t = 0.  The global r0 = 1.15 x0 kicks the nearest fluid particle: on the
    paper's grid (0.215 x0 from a midpoint) with 0.9 N; on the decks' rings, 0.5 x0 inside the wall
    line, with 4e-4 N, 4.5 times the load 200 kPa puts on a wall particle (P x0 Z = 9.4e-5 N)."""
    from cellsph.model.builder import CellSpec, build_cell
    eps = 0.2 if layout == "grid" else 0.5
    vol = "uniform" if layout == "grid" else "cells"
    cell = build_cell(CellSpec(n_w=100, jitter=0.01, layout=layout, eps_ratio=eps, volumes=vol))
    # the pair style with the decks' virtual midpoints (r0v = 1.15 x0); no wall-wall contact closer
    # than x0 in the ring
    st = styles("both").copy()
    st[5] = f"pair_style cellwall/lj {CUT!r} virtual yes ref both refvirtual yes"
    st[7] = f"pair_coeff 1 2 {F0RF} {F0A} {1.15 * X0!r} {CUT!r} {1.15 * X0!r}"
    lmp = open_system(lmp_factory, cell, tmp_path, st)
    lmp.command("run 0")
    _, f = energy_forces(lmp)
    # zero up to the round-off of (d0/d)^2 with d = sqrt(d^2) (~1e-22 N, against a 0.9 N kick below)
    assert np.abs(f).max() < 1e-18
    (tmp_path / "g").mkdir()
    st[5] = f"pair_style cellwall/lj {CUT!r} virtual yes"
    lmp2 = open_system(lmp_factory, cell, tmp_path / "g", st)
    _, f2 = energy_forces(lmp2)
    assert kick[0] < np.abs(f2).max() < kick[1]      # the start-up kick of the global r0 (N)


DECK = """# a n_w = 40 cell under pair cellwall/lj ref ${ref}: record, displace, then forces
variable nw index 40
include {inputs}/params.lmp
variable datafile index {inputs}/data/cell_nw40.data
variable restartfile index ${rf}
processors * 1 1
include {inputs}/cell_setup.lmp
if "${restart} == none" then "jump SELF styles" else "jump SELF forces"
label styles
special_bonds lj 0 1 1
bond_style zero
bond_coeff * $(v_x0)
angle_style zero
angle_coeff *
pair_style cellwall/lj $(2.0*v_h0) virtual yes ref ${ref} refvirtual yes
pair_coeff 1 1 0 0 $(v_x0)
pair_coeff 1 2 ${f0rf} ${f0a} $(v_r0fwratio*v_x0) $(2.0*v_h0) $(v_r0fwratio*v_x0)
pair_coeff 2 2 ${f0rw} 0 $(v_x0)
run 0
if "${dosave} == yes" then "write_restart ${save}"
label forces
# (after read_restart the stores come back at the first run: LAMMPS allows no displace_atoms before it)
if "${restart} != none" then "run 0"
displace_atoms fluid random $(0.25*v_x0) $(0.25*v_x0) 0 4711 units box
# on 2 ranks: move the rank boundary so that a third of the atoms change rank with their stores
if "${balance} == yes" then "balance 1.0 x 0.3"
run 0
write_dump all custom ${dump} id fx fy modify sort id format float %.17g
"""


def forces(tmp_path: Path, name: str, nprocs: int = 1, **var) -> np.ndarray:
    deck = tmp_path / "ref.lmp"
    deck.write_text(DECK.replace("{inputs}", str(INPUTS)))
    v = {"ref": "both", "rf": "none", "restart": "none", "save": "none", "balance": "no",
         "dump": tmp_path / f"{name}.txt"}
    v.update(var)
    v["dosave"] = "no" if v["save"] == "none" else "yes"
    run_lmp(deck, v, nprocs=nprocs)
    return np.loadtxt(tmp_path / f"{name}.txt", skiprows=9)[:, 1:]


def test_one_and_two_ranks_and_migration(tmp_path) -> None:
    f1 = forces(tmp_path, "one")
    f2 = forces(tmp_path, "two", nprocs=2, balance="yes")
    assert np.abs(f1).max() > 0
    np.testing.assert_allclose(f2, f1, rtol=0, atol=1e-12 * np.abs(f1).max())


def test_restart_keeps_the_references(tmp_path) -> None:
    whole = forces(tmp_path, "whole", save=tmp_path / "rec.restart")
    resumed = forces(tmp_path, "resumed", restart="a", rf=tmp_path / "rec.restart")
    # had the partners not come back, the run after the displacement would record them there
    assert np.array_equal(resumed, whole)


def test_resumed_on_two_ranks(tmp_path) -> None:
    whole = forces(tmp_path, "whole1", save=tmp_path / "rec.restart")
    resumed = forces(tmp_path, "resumed2", nprocs=2, restart="a", rf=tmp_path / "rec.restart", balance="yes")
    np.testing.assert_allclose(resumed, whole, rtol=0, atol=1e-12 * np.abs(whole).max())


@pytest.mark.parametrize("setting,message", [
    ("ref sometimes", "ref = sometimes must be none, attract, repel or both"),
    ("ref both refcut -1", "refcut = -1 must be > 0"),
    ("ref both refcut 1e-4", "refcut = 0.0001 exceeds the cut-off"),
    ("ref both refmax 0", "refmax = 0 must be >= 1"),
    ("ref both refmax 2", "has more than refmax = 2 partners"),
    ("ref none hcut -1", "hcut h0 = -1 must be > 0"),
    ("ref none hcut 1e-5", "hcut needs pair sph/cellfluid"),
])
def test_bad_settings(tmp_path, setting: str, message: str) -> None:
    deck = tmp_path / "bad.lmp"
    deck.write_text(DECK.replace("{inputs}", str(INPUTS)).replace("ref ${ref}", setting))
    proc = run_lmp(deck, {"ref": "both", "rf": "none", "restart": "none", "save": "none", "balance": "no",
                          "dosave": "no", "dump": tmp_path / "x.txt"}, check=False)
    err = lmp_error(proc)
    assert proc.returncode != 0 and message in err, err


@pytest.mark.parametrize("dd", [0.5, 1.2, 1.7, 2.4])
def test_virtual_attract(lmp_factory, tmp_path, dd: float) -> None:
    """'virtual attract': the midpoint of an element also attracts beyond r0v, up to the cut-off,
    with the direct law's form; its force is shared by the element's two atoms."""
    r0v = X0
    xy = np.array([[-0.5 * X0, 0.0], [0.5 * X0, 0.0], [0.1 * X0, dd * X0]])
    cell = custom_cell(xy, [2, 2, 1], bonds=[[1, 2]])
    st = styles("none").copy()
    st[5] = f"pair_style cellwall/lj {CUT!r} virtual attract"
    lmp = open_system(lmp_factory, cell, tmp_path, st)
    pe, f = energy_forces(lmp)
    fref, eref = np.zeros((3, 2)), 0.0
    for k in (0, 1):                         # the direct contacts (no 'ref': the global r0 = X0)
        dv = xy[2] - xy[k]
        fm, e = expected("none", 10 * X0, np.linalg.norm(dv))
        fref[2] += fm * dv / np.linalg.norm(dv)
        fref[k] -= fm * dv / np.linalg.norm(dv)
        eref += e
    dv = xy[2] - 0.5 * (xy[0] + xy[1])
    d = np.linalg.norm(dv)
    well = F0A * (phi(CUT, r0v) - 0.125)
    if d <= r0v:
        fm, e = law(d, F0RF, r0v), F0RF * (0.125 - phi(d, r0v)) + well
    else:
        fm, e = law(d, F0A, r0v), F0A * (phi(CUT, r0v) - phi(d, r0v))
    fref[2] += fm * dv / d
    fref[:2] -= 0.5 * fm * dv / d
    eref += e
    np.testing.assert_allclose(f[:, :2], fref, rtol=1e-12, atol=1e-12 * np.abs(fref).max())
    assert pe == pytest.approx(eref, rel=1e-12)
    assert fd_check(lmp, xy, [0, 1, 2], h=1e-6 * X0) < 1e-6


@pytest.mark.parametrize("rr", [1.5, 2.2, 2.45])
def test_hcut_follows_the_smoothing_length(lmp_factory, tmp_path, rr: float) -> None:
    """'hcut h0': the attraction's cut-off is cut * h / h0 with h pair sph/cellfluid's smoothing
    length (here 0.9 h0: cut-off 2.34 x0 instead of 2.6 x0)."""
    h0 = 1.3 * X0
    cell = custom_cell(pair_at(rr * X0), [1, 2])
    st = ["bond_style zero", f"bond_coeff * {X0!r}", "angle_style zero", "angle_coeff *",
          "special_bonds lj 0 1 1", "comm_modify vel yes",
          f"pair_style hybrid/overlay sph/cellfluid {0.9 * h0!r} 100e-6 cellwall/lj {CUT!r} hcut {h0!r}",
          "pair_coeff 1 1 sph/cellfluid 1000 20e6 200e3 0.1",
          f"pair_coeff 1 2 cellwall/lj {F0RF} {F0A} {X0!r} {CUT!r}", f"pair_coeff 2 2 cellwall/lj {F0RW} 0 {X0!r}"]
    lmp = open_system(lmp_factory, cell, tmp_path, st)
    pe, f = energy_forces(lmp)
    cut = 0.9 * CUT
    r = rr * X0
    fm = law(r, F0A, X0) if r < cut else 0.0
    eref = F0A * (phi(cut, X0) - phi(r, X0)) if r < cut else 0.0
    np.testing.assert_allclose(f[1, :2], fm * E, rtol=1e-12, atol=1e-30)
    assert pe == pytest.approx(eref, rel=1e-12, abs=1e-40)


@pytest.mark.parametrize("ref,d0,dd", [("both", 0.4, 0.3), ("both", 0.4, 0.6), ("repel", 0.5, 0.45),
                                       ("attract", 0.4, 0.3)])
def test_midpoint_reference(lmp_factory, tmp_path, ref: str, d0: float, dd: float) -> None:
    """Under 'ref repel|both' each (fluid atom, element) closer than r0v at the start repels only below
    its own start distance; 'ref attract' leaves the midpoints' global r0v."""
    r0v = X0
    def system(d: float) -> np.ndarray:
        return np.array([[-0.5 * X0, 0.0], [0.5 * X0, 0.0], [0.0, d * X0]])
    cell = custom_cell(system(d0), [2, 2, 1], bonds=[[1, 2]])
    st = styles(ref).copy()
    st[5] = f"pair_style cellwall/lj {CUT!r} virtual yes ref {ref} refvirtual yes"
    st[7] = f"pair_coeff 1 2 {F0RF} 0 {X0!r} {CUT!r} {r0v!r}"      # no attraction: the midpoint alone
    lmp = open_system(lmp_factory, cell, tmp_path, st)
    lmp.command("run 0")
    xy = system(dd)
    pe, f = energy_forces(lmp, xy)
    a = min(d0 * X0, r0v) if ref in ("repel", "both") else r0v
    d = dd * X0
    fm = law(d, F0RF, a) if d <= a else 0.0
    em = F0RF * (0.125 - phi(d, a)) if d <= a else 0.0
    # the direct pairs (wall atoms 0.5 x0 aside): their own references under repel|both
    fd, ed = np.zeros(2), 0.0
    for k in (0, 1):
        dv = xy[2] - xy[k]
        r = np.linalg.norm(dv)
        r_start = np.linalg.norm(system(d0)[2] - system(d0)[k])
        ak = min(r_start, X0) if ref in ("repel", "both") else X0
        if r <= ak:
            fd += law(r, F0RF, ak) * dv / r
            ed += F0RF * (0.125 - phi(r, ak))
    np.testing.assert_allclose(f[2, :2], fd + np.array([0.0, fm]), rtol=1e-12, atol=1e-30)
    assert pe == pytest.approx(ed + em, rel=1e-12, abs=1e-40)


def test_state_deck_resumes_bit_for_bit_with_references(tmp_path) -> None:
    """The fresh deck under 'ref both' with attracting midpoints, on 2 ranks: a run resumed from its
    restart file repeats the uninterrupted run bit for bit (the per-pair references come back)."""
    from helpers import whole_and_resumed
    whole, part, resumed = whole_and_resumed(tmp_path, contactref="both", virtual="attract")
    assert part["step"] == 2000 and resumed["step"] == 4000
    assert (resumed["outdir"] / "final.txt").read_text() == (whole["outdir"] / "final.txt").read_text()
    assert (resumed["outdir"] / "final.data").read_bytes() == (whole["outdir"] / "final.data").read_bytes()
    # and the references matter: without them the same steps end elsewhere
    (tmp_path / "none").mkdir()
    plain = whole_and_resumed(tmp_path / "none")[0]
    assert (plain["outdir"] / "final.txt").read_text() != (whole["outdir"] / "final.txt").read_text()
