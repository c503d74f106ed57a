"""fix cellfluid/drying: mass conservation, the cell-height term of Eq. 14, mass transfer (Eq. 17), errors."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from cellsph.model.builder import CellSpec, build_cell, write_data
from helpers import lmp_error, run_lmp
from fluid_decks import Fluid, frozen_cell, lattice, write_deck


def _by_id(lmp, name: str) -> np.ndarray:
    n = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:n])
    vals = np.array(lmp.numpy.extract_atom(name)[:n], dtype=float)
    out = np.empty_like(vals)
    out[ids - 1] = vals
    return out


@pytest.fixture(scope="module")
def cell40(tmp_path_factory) -> Path:
    return write_data(build_cell(CellSpec(n_w=40)), tmp_path_factory.mktemp("cell") / "cell40.data")


def test_height_term_conserves_mass(lmp_factory) -> None:
    """Transfer off, Z ramped by +3 %: total mass fixed, rho * (area per particle) * Z / m fixed."""
    fl = Fluid()
    lmp = lmp_factory()
    nsteps = 50
    for c in lattice(fl, 10) + [
        f"variable zz equal {fl.Z!r}*(1.0+0.03*step/{nsteps})",
        "fix nve all nve", "fix fl all cellfluid/drying z variable v_zz", "fix 2d all enforce2d"]:
        lmp.command(c)
    m0 = _by_id(lmp, "rmass")
    lmp.command(f"run {nsteps}")
    rho = _by_id(lmp, "d_rho")
    m = _by_id(lmp, "rmass")
    z = lmp.extract_fix("fl", 0, 1, 2)
    assert z == pytest.approx(1.03 * fl.Z, rel=1e-14)
    np.testing.assert_array_equal(m, m0)
    # the lattice stays a lattice (uniform state), so the area per particle is dx^2
    np.testing.assert_allclose(rho * fl.dx**2 * z / m, 1.0, rtol=1e-13)
    assert rho.mean() == pytest.approx(fl.rho0 / 1.03, rel=1e-13)    # taller cell: lower density
    # the pair's pressures of the last force call belong to the Z of the step before (Z lags a step)
    zlag = 1.0 + 0.03 * (nsteps - 1) / nsteps
    assert lmp.extract_fix("fl", 0, 1, 5) == pytest.approx(fl.PT + fl.K * ((1 / zlag) ** 7 - 1), rel=1e-10)


def test_total_mass_constant_without_transfer(lmp_factory, cell40) -> None:
    """A moving fluid (free surface at P_T, no wall forces) keeps its mass to the last bit."""
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40) + ["fix nve fluid nve", "fix fl fluid cellfluid/drying", "fix 2d all enforce2d"]:
        lmp.command(c)
    lmp.command("run 0")
    m0 = lmp.extract_fix("fl", 0, 1, 0)
    lmp.command("run 100")
    assert lmp.extract_fix("fl", 0, 1, 0) == m0
    assert lmp.extract_fix("fl", 0, 1, 1) == 1.0
    # something did move: otherwise this test would be empty
    v = lmp.numpy.extract_atom("v")
    assert np.max(np.abs(v[: lmp.extract_global("nlocal")])) > 1e-6


def _one_transfer_step(lmp_factory, cell40, lp: float, pi: float, extra: str = "", seed: int = 3):
    """Static fluid of the frozen n_w = 40 cell with scattered densities, one step of Eq. 17 (no fix nve:
    positions stay put).  Returns (lmp, fluid indices, m0, m1, rho0, rho1, area, perimeter)."""
    fl = Fluid()
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40, fl):
        lmp.command(c)
    rng = np.random.default_rng(seed)
    nl = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:nl])
    types = np.array(lmp.numpy.extract_atom("type")[:nl])
    rho = lmp.numpy.extract_atom("d_rho")
    rho[:nl][types == 1] = fl.rho0 * (1 + 2e-4 * rng.standard_normal(np.count_nonzero(types == 1)))
    for c in [f"fix fl fluid cellfluid/drying geometry geo transfer {lp!r} {pi!r} {extra}", "run 0"]:
        lmp.command(c)
    rho0, m0 = _by_id(lmp, "d_rho"), _by_id(lmp, "rmass")
    area, perim = lmp.extract_compute("geo", 0, 1)[0], lmp.extract_compute("geo", 0, 1)[1]
    lmp.command("run 1")
    fluid = np.sort(ids[types == 1]) - 1
    return lmp, fluid, m0, _by_id(lmp, "rmass"), rho0, _by_id(lmp, "d_rho"), area, perim


def test_one_step_of_mass_transfer_is_eq17(lmp_factory, cell40) -> None:
    """Static fluid with scattered densities: each particle gains exactly -dt A_c L_p rho_i (P_i + Pi)/n_f."""
    fl = Fluid()
    lp, pi, dt = 2.5e-6, -250e3, 1e-9
    lmp, fluid, m0, m1, rho0, rho1, area, perim = _one_transfer_step(lmp_factory, cell40, lp, pi)
    nf = len(fluid)
    ac = perim * fl.Z + 2 * area
    p = fl.PT + fl.K * ((rho0 / fl.rho0) ** 7 - 1)
    dm = -dt * ac * lp * rho0 * (p + pi) / nf
    assert lmp.extract_fix("fl", 0, 1, 6) == pytest.approx(ac, rel=1e-14)
    np.testing.assert_allclose((m1 - m0)[fluid], dm[fluid], rtol=1e-9)
    assert np.ptp(dm[fluid]) > 0.5 * np.mean(np.abs(dm[fluid]))        # each P_i drives its own dm
    np.testing.assert_allclose(rho1[fluid], (rho0 * m1 / m0)[fluid], rtol=1e-14)
    assert lmp.extract_fix("fl", 0, 1, 4) == pytest.approx(np.sum(dm[fluid]) / dt, rel=1e-9)


@pytest.mark.parametrize("extra", ["share mass", "implicit share mass"])
def test_shared_transfer_keeps_mass_ratios(lmp_factory, cell40, extra: str) -> None:
    """transfer ... share mass: the particles' Eq. 17 rates are summed and given out in proportion
    to the masses.  The total is that of 'share particle' (the paper's), every mass ratio is kept,
    and each density follows its mass."""
    fl = Fluid()
    lp, pi, dt = 2.5e-6, -250e3, 1e-9
    implicit = "implicit " if extra.startswith("implicit") else ""
    _, fluid, m0, m1p, *_ = _one_transfer_step(lmp_factory, cell40, lp, pi, implicit.strip())
    lmp, fluid, m0, m1, rho0, rho1, area, perim = _one_transfer_step(lmp_factory, cell40, lp, pi, extra)
    total = np.sum((m1p - m0)[fluid])
    assert abs(total) > 0
    assert np.sum((m1 - m0)[fluid]) == pytest.approx(total, rel=1e-9)
    np.testing.assert_allclose((m1 - m0)[fluid], m0[fluid] * total / np.sum(m0[fluid]), rtol=1e-9)
    np.testing.assert_allclose((m1 / m0)[fluid], (m1 / m0)[fluid][0], rtol=1e-13)     # ratios kept
    np.testing.assert_allclose(rho1[fluid], (rho0 * m1 / m0)[fluid], rtol=1e-14)
    assert lmp.extract_fix("fl", 0, 1, 4) == pytest.approx(total / dt, rel=1e-9)


@pytest.mark.parametrize("extra", ["", "ramp 0.9 50"])
def test_momentum_keep_takes_back_what_the_transfer_changes(lmp_factory, cell40, extra: str) -> None:
    """A moving fluid, one step of Eq. 17 (no fix nve, so only the fix changes masses and velocities).
    'momentum free': the fluid's momentum changes by exactly sum dm_i v_i.  'momentum keep': it does
    not change, and every velocity is shifted by the same vector, sum dm_i v_i / M'."""
    fl = Fluid()
    out = {}
    for mode in ("free", "keep"):
        lmp = lmp_factory()
        for c in frozen_cell(cell40, 40, fl):
            lmp.command(c)
        nl = lmp.extract_global("nlocal")
        types = np.array(lmp.numpy.extract_atom("type")[:nl])
        rng = np.random.default_rng(9)
        rho = lmp.numpy.extract_atom("d_rho")
        rho[:nl][types == 1] = fl.rho0 * (1 + 2e-4 * rng.standard_normal(np.count_nonzero(types == 1)))
        v = lmp.numpy.extract_atom("v")
        v[:nl, :2][types == 1] = 0.5 + rng.standard_normal((np.count_nonzero(types == 1), 2))
        for c in [f"fix fl fluid cellfluid/drying geometry geo transfer 2.5e-5 -250e3 {extra} momentum {mode}",
                  "run 0"]:
            lmp.command(c)
        fluid = _by_id(lmp, "type") == 1
        m0, v0 = _by_id(lmp, "rmass")[fluid], _by_id(lmp, "v")[fluid, :2]
        lmp.command("run 1")
        m1, v1 = _by_id(lmp, "rmass")[fluid], _by_id(lmp, "v")[fluid, :2]
        out[mode] = (m0, v0, m1, v1)
    m0, v0, m1, v1 = out["free"]
    p0 = (m0[:, None] * v0).sum(0)
    np.testing.assert_array_equal(v1, v0)
    dp = ((m1 - m0)[:, None] * v0).sum(0)
    assert np.max(np.abs(dp)) > 1e-6 * np.max(np.abs(p0))      # the transfer does change it
    np.testing.assert_allclose((m1[:, None] * v1).sum(0) - p0, dp, rtol=1e-9)
    m0k, v0k, m1k, v1k = out["keep"]
    np.testing.assert_array_equal(m1k, m1)                        # the masses are those of 'free'
    np.testing.assert_allclose((m1k[:, None] * v1k).sum(0), p0, rtol=1e-13)
    shift = v1k - v0k
    np.testing.assert_allclose(shift, np.broadcast_to(-dp / m1.sum(), shift.shape), rtol=1e-9)


def test_transfer_beside_a_ramp_only_moves_mass_between_particles(lmp_factory, cell40) -> None:
    """transfer Lp 0 + ramp 0.5 100 (stage 2 with s2transfer yes): one step of Eq. 17 with Pi = 0, then
    the ramp scales every mass by one factor to its target.  The total is the ramp's, to the last
    digits; what is left of the transfer is a zero-sum exchange, (T/(M+dM)) (dm_i - m_i dM/M)."""
    fl = Fluid()
    lp, dt, n = 2.5e-6, 1e-9, 100
    lmp, fluid, m0, m1, rho0, rho1, area, perim = _one_transfer_step(lmp_factory, cell40, lp, 0.0,
                                                                      f"ramp 0.5 {n}")
    nf = len(fluid)
    ac = perim * fl.Z + 2 * area
    p = fl.PT + fl.K * ((rho0 / fl.rho0) ** 7 - 1)
    dm = (-dt * ac * lp * rho0 * p / nf)[fluid]
    m0f, m1f = m0[fluid], m1[fluid]
    total0, target = m0f.sum(), m0f.sum() * (1 + (0.5 - 1) / n)
    assert m1f.sum() == pytest.approx(target, rel=1e-14)               # the ramp's schedule
    np.testing.assert_allclose(m1f, (m0f + dm) * target / (total0 + dm.sum()), rtol=1e-12)
    # the exchange: the step minus the ramp's uniform scaling; sums to zero, nonzero per particle
    exchange = m1f - m0f * target / total0
    ref = target / (total0 + dm.sum()) * (dm - m0f * dm.sum() / total0)
    np.testing.assert_allclose(exchange, ref, rtol=1e-6, atol=1e-9 * np.abs(ref).max())
    assert abs(exchange.sum()) < 1e-13 * total0 and np.abs(exchange).max() > 1e-3 * np.abs(dm).max()
    np.testing.assert_allclose(rho1[fluid], (rho0 * m1 / m0)[fluid], rtol=1e-14)   # density follows
    assert lmp.extract_fix("fl", 0, 1, 4) * dt == pytest.approx(target - total0, rel=1e-9)   # dM/dt


def test_relaxation_converges_to_target_pressure(lmp_factory, cell40) -> None:
    """Frozen wall and fluid, fixed Z, Pi = -P_target: P relaxes to P_target (tau = V/(7 K A_c L_p) = 60 ns)."""
    fl = Fluid()
    target = 100e3
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40, Fluid(PT=200e3)) + ["set type 1 d_rho 999.9",
              f"fix fl fluid cellfluid/drying geometry geo transfer 2.5e-6 {-target!r}", "run 0"]:
        lmp.command(c)
    p_start = lmp.extract_fix("fl", 0, 1, 5)
    assert p_start == pytest.approx(200e3 - 7 * 20e6 * 1e-4, rel=1e-3)
    lmp.command("run 1500")
    p = _pressures_of(lmp)
    assert np.max(np.abs(p / target - 1)) < 1e-6
    assert lmp.extract_fix("fl", 0, 1, 1) < 1.0                        # mass left the cell


def _pressures_of(lmp) -> np.ndarray:
    rho = _by_id(lmp, "d_rho")
    types = _by_id(lmp, "type")
    return 200e3 + 20e6 * ((rho[types == 1] / 1000.0) ** 7 - 1)


BAD = [
    ("pair_style sph/cellfluid -1e-6 1e-4", "h = -1e-06"),
    ("pair_style sph/cellfluid 6e-6 0", "Z = 0"),
    ("pair_style sph/cellfluid 6e-6 1e-4 hmax 5e-6", "hmax = 5e-06"),
    ("pair_coeff 1 1 0 20e6 200e3 0.1", "rho0 = 0"),
    ("pair_coeff 1 1 1000 -20e6 200e3 0.1", "K = -20000000"),
    ("pair_coeff 1 1 1000 20e6 200e3 0", "mu = 0"),
    ("fix fl all cellfluid/drying transfer 2.5e-6 -200e3", "geometry"),
    ("fix fl all cellfluid/drying z wall 1e-4", "height_stretch"),
    ("fix fl all cellfluid/drying transfer 2.5e-6 -200e3 share volume", "share volume"),
    ("fix fl all cellfluid/drying momentum still", "momentum still"),
    ("pair_style sph/cellfluid 6e-6 1e-4 moment maybe", "maybe"),
    ("pair_style sph/cellfluid 6e-6 1e-4 hfollow 0.9", "hfollow = 0.9"),
    ("fix fl all cellfluid/drying h adapt 0 1.5e-4 geometry g", "h0 = 0"),
    ("fix fl all cellfluid/drying pt 150e3", "pt needs v_name"),
    ("fix fl all cellfluid/drying pt v_nosuch", "pt variable nosuch does not exist"),
    ("fix fl all cellfluid/drying pt v_atomvar", "pt variable atomvar is not equal-style"),
    ("fix fl all cellfluid/drying hguard 0.9 1e-5 10", "hguard factor F = 0.9"),
    ("fix fl all cellfluid/drying hguard 1.02 0 10", "hguard bound H = 0"),
    ("fix fl all cellfluid/drying hguard 1.02 1e-5 0", "hguard every N = 0"),
    ("fix fl all cellfluid/drying hguard 1.02 1e-5", "hguard F H N"),
]


@pytest.mark.parametrize("line,expect", BAD)
def test_bad_input_is_a_named_error(tmp_path, line: str, expect: str) -> None:
    fl = Fluid()
    cmds = lattice(fl, 6, pair=False)
    if line.startswith("pair_style"):
        cmds += [line, f"pair_coeff 1 1 1000 20e6 200e3 0.1"]
    elif line.startswith("pair_coeff"):
        cmds += [fl.pair_lines()[0], line]
    else:
        cmds += fl.pair_lines() + ["variable atomvar atom x"] + [line]
    cmds += ["fix nve all nve", "run 1"]
    proc = run_lmp(write_deck(tmp_path / "bad.lmp", cmds), check=False)
    err = lmp_error(proc)
    assert proc.returncode != 0 and expect in err, err or proc.stdout[-2000:]


def test_fluid_atom_without_mass_is_an_error(tmp_path, cell40) -> None:
    """A zero mass in the data file names the atom; no per-atom masses at all names the fix to add."""
    text = cell40.read_text().splitlines()
    k = text.index("CellProperties") + 2 + 40          # first fluid atom, ID 41
    assert text[k].startswith("41 ")
    text[k] = "41 0.0 1000.0"
    data = tmp_path / "nomass.data"
    data.write_text("\n".join(text) + "\n")
    cmds = frozen_cell(data, 40) + ["fix nve fluid nve", "fix fl fluid cellfluid/drying", "run 1"]
    proc = run_lmp(write_deck(tmp_path / "nomass.lmp", cmds), check=False)
    err = lmp_error(proc)
    assert proc.returncode != 0 and "fluid atom 41 has mass 0 kg" in err, err or proc.stdout[-2000:]

    fl = Fluid()
    cmds = [c for c in lattice(fl, 6) if "property/atom" not in c and "set type" not in c]
    cmds += ["mass 1 1e-12", "fix nve all nve", "run 1"]
    proc = run_lmp(write_deck(tmp_path / "normass.lmp", cmds), check=False)
    assert proc.returncode != 0 and "needs per-atom masses" in lmp_error(proc)


def test_h_beyond_hmax_is_an_error(tmp_path, cell40) -> None:
    """h adapt with D0 half the real diameter doubles h: beyond hmax = 1.1 h0, a clear error."""
    cmds = frozen_cell(cell40, 40) + ["fix fl fluid cellfluid/drying geometry geo h adapt ${h0} $(0.5*v_D0)", "run 2"]
    proc = run_lmp(write_deck(tmp_path / "hmax.lmp", cmds), check=False)
    assert proc.returncode != 0 and "exceeds the pair's hmax" in lmp_error(proc)


def _moving_wall_cell(lmp_factory, cell40, hfollow: float, speed: float, log: Path):
    """The frozen cell with its wall ring moving radially at ``speed`` (m/s, > 0 outwards), h adapt, and
    pair_style sph/cellfluid hmax 1.1 h0 hfollow ``hfollow``; after a ``run 0``; LAMMPS' log in ``log``."""
    lmp = lmp_factory(("-log", str(log), "-screen", "none", "-nocite"))
    cmds = [c if not c.startswith("pair_style") else c + f" hfollow {hfollow}" for c in frozen_cell(cell40, 40)]
    for c in cmds + ["fix mv wall nve", "fix fl fluid cellfluid/drying geometry geo h adapt ${h0} ${D0}", "run 0"]:
        lmp.command(c)
    n = lmp.extract_global("nlocal")
    x = lmp.numpy.extract_atom("x")
    v = lmp.numpy.extract_atom("v")
    w = np.array(lmp.numpy.extract_atom("type")[:n]) == 2
    r = np.hypot(x[:n, 0], x[:n, 1])
    v[:n, 0][w] = speed * x[:n, 0][w] / r[w]
    v[:n, 1][w] = speed * x[:n, 1][w] / r[w]
    return lmp


@pytest.mark.parametrize("hfollow", [0.0, 1.02])
def test_hfollow_bounds_each_run_by_the_h_it_starts_with(lmp_factory, cell40, tmp_path, hfollow: float) -> None:
    """A shrinking cell (wall ring moving in at 5 m/s, h = h0 D/D0 falling 7 % in 1000 steps): with hfollow F,
    each run's neighbour cut-off is 2 F h(run start) + skin; with hfollow 0 it stays 2 hmax + skin."""
    log = tmp_path / "log.lammps"
    lmp = _moving_wall_cell(lmp_factory, cell40, hfollow, -5.0, log)
    h0, skin = lmp.extract_variable("h0"), 0.3 * lmp.extract_variable("x0")
    hs, bounds = [], []
    for steps in (1000, 1000):
        hs.append(lmp.extract_fix("fl", 0, 1, 3))      # the h this run starts with
        lmp.command(f"run {steps}")
        bounds.append(lmp.extract_pair("hmax"))        # the bound the run had
    lmp.command("log none")
    assert hs[1] < 0.95 * hs[0]                        # the cell did shrink
    for b, h in zip(bounds, hs):
        assert b == pytest.approx(min(1.1 * h0, hfollow * h) if hfollow else 1.1 * h0, rel=1e-14)
    # and the neighbour list used it: LAMMPS' report of the last run's cut-off (8 digits)
    cut = float(re.findall(r"master list distance cutoff = (\S+)", log.read_text())[-1])
    assert cut == pytest.approx(2.0 * bounds[-1] + skin, rel=1e-7)


def test_h_beyond_the_hfollow_bound_is_an_error(tmp_path, cell40) -> None:
    """A growing cell (wall ring moving out at 5 m/s): h passes 1.02 x the run's start well within hmax; an ERROR
    names the bound, while the same run with hfollow 0 (bound hmax = 1.1 h0) goes on."""
    def deck(hfollow: float) -> list[str]:
        return ([c if not c.startswith("pair_style") else c + f" hfollow {hfollow}" for c in frozen_cell(cell40, 40)]
                + ["fix mv wall nve", "velocity wall ramp vx -5 5 x $(-v_R0) ${R0} sum yes units box",
                   "velocity wall ramp vy -5 5 y $(-v_R0) ${R0} sum yes units box",
                   "fix fl fluid cellfluid/drying geometry geo h adapt ${h0} ${D0}", "run 600"])
    proc = run_lmp(write_deck(tmp_path / "grow.lmp", deck(1.02)), check=False)
    err = lmp_error(proc)
    assert proc.returncode != 0 and "exceeds the pair's hmax" in err and "hfollow" in err, err
    proc = run_lmp(write_deck(tmp_path / "grow0.lmp", deck(0.0)), check=False)
    assert proc.returncode == 0, lmp_error(proc)


@pytest.mark.parametrize("guard", ["fix", "halt"])
def test_hguard_stops_the_run_where_fix_halt_would(lmp_factory, cell40, guard: str) -> None:
    """A growing cell (wall ring moving out at 5 m/s) with hfollow 1.05: the fix's hguard 1.02 ends the run on
    the first 10th step where 1.02 h reaches the run's bound, the step fix halt stops at on the same test
    of a variable, with the same atoms; a second run goes on from there."""
    ends = {}
    for how in ("fix", "halt"):
        lmp = lmp_factory()
        hmax = "$(1.1*v_h0)"
        cmds = [c if not c.startswith("pair_style") else c + " hfollow 1.05" for c in frozen_cell(cell40, 40)]
        cmds += ["fix mv wall nve", "velocity wall ramp vx -5 5 x $(-v_R0) ${R0} sum yes units box",
                 "velocity wall ramp vy -5 5 y $(-v_R0) ${R0} sum yes units box"]
        if how == "fix":
            cmds += [f"fix fl fluid cellfluid/drying geometry geo h adapt ${{h0}} ${{D0}} hguard 1.02 {hmax} 10"]
        else:
            cmds += ["fix fl fluid cellfluid/drying geometry geo h adapt ${h0} ${D0}",
                     f"variable hnear equal (f_fl[4]*1.02>=f_fl[9])&&(f_fl[9]<0.999999*{hmax})",
                     "fix hg all halt 10 v_hnear == 1 error continue message no"]
        for c in cmds + ["run 1000"]:
            lmp.command(c)
        step = lmp.extract_global("ntimestep")
        h, bound = lmp.extract_fix("fl", 0, 1, 3), lmp.extract_pair("hmax")
        x = np.array(lmp.numpy.extract_atom("x")[: lmp.extract_global("nlocal")])
        ends[how] = (step, x)
        if how == guard:
            assert 0 < step < 1000 and step % 10 == 0
            assert 1.02 * h >= bound > 0.95 * 1.02 * h    # stopped near the bound, not past it
            lmp.command("run 5")                           # a later run goes on
            assert lmp.extract_global("ntimestep") == step + 5
    assert ends["fix"][0] == ends["halt"][0]
    assert np.array_equal(ends["fix"][1], ends["halt"][1])


def test_h_follows_diameter(lmp_factory, cell40) -> None:
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40) + ["fix fl fluid cellfluid/drying geometry geo h adapt ${h0} ${D0}", "run 1"]:
        lmp.command(c)
    d = lmp.extract_compute("geo", 0, 1)[2]
    h0 = lmp.extract_variable("h0")
    assert lmp.extract_fix("fl", 0, 1, 3) == pytest.approx(h0 * d / 150e-6, rel=1e-14)
    assert d < 150e-6          # the polygon is inside the circle


@pytest.mark.parametrize("every,last_eval", [(1, 7), (5, 6)])
def test_geometry_every_n_steps(lmp_factory, cell40, every: int, last_eval: int) -> None:
    """An expanding wall ring (radial speed 1 m/s, no forces): h = h0 D/D0 with D of the last evaluation."""
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40) + [
            "fix mv wall nve",
            f"fix fl fluid cellfluid/drying geometry geo every {every} h adapt ${{h0}} ${{D0}}", "run 0"]:
        lmp.command(c)
    n = lmp.extract_global("nlocal")
    x = lmp.numpy.extract_atom("x")
    v = lmp.numpy.extract_atom("v")
    types = np.array(lmp.numpy.extract_atom("type")[:n])
    w = types == 2
    r = np.hypot(x[:n, 0], x[:n, 1])
    v[:n, 0][w] = x[:n, 0][w] / r[w]
    v[:n, 1][w] = x[:n, 1][w] / r[w]
    d_start = lmp.extract_compute("geo", 0, 1)[2]
    lmp.command("run 7")
    r0 = CellSpec(n_w=40).r0
    d_eval = d_start * (1 + last_eval * 1e-9 / r0)
    h0 = lmp.extract_variable("h0")
    assert lmp.extract_fix("fl", 0, 1, 3) == pytest.approx(h0 * d_eval / 150e-6, rel=1e-12)


def test_mass_ramp_is_linear_and_scales_density(lmp_factory) -> None:
    """ramp 0.5 100: the total mass falls linearly to half over 100 steps and then holds; each
    particle's mass and density fall by the same factor (the mass term of Eq. 14)."""
    fl = Fluid()
    lmp = lmp_factory()
    for c in lattice(fl, 8) + ["fix nve all nve", "fix fl all cellfluid/drying ramp 0.5 100",
                               "fix 2d all enforce2d"]:
        lmp.command(c)
    m_start = _by_id(lmp, "rmass").copy()
    rho_start = _by_id(lmp, "d_rho").copy()
    lmp.command("run 40")
    m = _by_id(lmp, "rmass")
    assert m.sum() == pytest.approx(m_start.sum() * (1 - 0.5 * 40 / 100), rel=1e-13)
    np.testing.assert_allclose(m / m_start, 0.8, rtol=1e-13)
    # the uniform lattice does not move, so density changed by the mass term alone
    np.testing.assert_allclose(_by_id(lmp, "d_rho") / rho_start, 0.8, rtol=1e-12)
    lmp.command("run 100")
    assert _by_id(lmp, "rmass").sum() == pytest.approx(0.5 * m_start.sum(), rel=1e-13)
    assert lmp.extract_fix("fl", 0, 1, 1) == pytest.approx(0.5, rel=1e-13)   # X/X0 of the group


def test_mass_ramp_with_mref_ends_on_x_mref(lmp_factory) -> None:
    """ramp 0.5 100 with mref 1.25 M_s (a cell that starts above its reference mass, as a chained
    stage-2 state does): linear from M_s to 0.5 mref, not to 0.5 M_s."""
    fl = Fluid()
    lmp = lmp_factory()
    for c in lattice(fl, 8) + ["fix nve all nve", "fix 2d all enforce2d"]:
        lmp.command(c)
    m_start = _by_id(lmp, "rmass").sum()
    mref = float(1.25 * m_start)
    lmp.command(f"fix fl all cellfluid/drying mref {mref!r} ramp 0.5 100")
    lmp.command("run 40")
    assert _by_id(lmp, "rmass").sum() == pytest.approx(m_start + 0.4 * (0.5 * mref - m_start), rel=1e-13)
    lmp.command("run 100")
    assert _by_id(lmp, "rmass").sum() == pytest.approx(0.5 * mref, rel=1e-13)
    assert lmp.extract_fix("fl", 0, 1, 1) == pytest.approx(0.5, rel=1e-13)   # X/X0 against mref


@pytest.mark.parametrize("args,expect", [("ramp 0 100", "X = 0"), ("ramp 0.5 0", "N = 0")])
def test_bad_ramp_is_a_named_error(tmp_path, args: str, expect: str) -> None:
    fl = Fluid()
    deck = write_deck(tmp_path / "r.lmp", lattice(fl, 4) + [f"fix fl all cellfluid/drying {args}"])
    proc = run_lmp(deck, check=False)
    assert expect in lmp_error(proc), proc.stdout[-500:]


def test_implicit_transfer_is_eq17_at_small_rates(lmp_factory, cell40) -> None:
    """At Table 1's L_p the backward-Euler step equals the explicit one to first order in the rate."""
    _, f, m0, me, *_ = _one_transfer_step(lmp_factory, cell40, 2.5e-6, -250e3, "", seed=5)
    _, f, m0, mi, r0, ri, *_ = _one_transfer_step(lmp_factory, cell40, 2.5e-6, -250e3, "implicit", seed=5)
    dme, dmi = (me - m0)[f], (mi - m0)[f]
    # the relative mass change per step is ~1e-6 of the relaxation: first-order agreement
    np.testing.assert_allclose(dmi, dme, rtol=2e-2)
    assert not np.allclose(dmi, dme, rtol=1e-6, atol=0.0)    # and it is a different update
    np.testing.assert_allclose(ri[f], (r0 * mi / m0)[f], rtol=1e-14)   # density follows the mass


def test_implicit_transfer_relaxes_without_overshoot_at_huge_rates(lmp_factory, cell40) -> None:
    """L_p = 1 m/(Pa s) (4e5 x Table 1): the explicit step would overshoot by a factor ~7000; the
    implicit step goes 99.9 % of the way from P ~ 200 kPa to P = -Pi = 300 kPa in one step, from one
    side (no overshoot). The residual is backward Euler's own, (s - 1)/(a s), about 10 Pa here."""
    fl = Fluid()
    pi = -300e3
    _, f, m0, m1, r0, r1, *_ = _one_transfer_step(lmp_factory, cell40, 1.0, pi, "implicit", seed=5)
    p0 = fl.PT + fl.K * ((r0[f] / fl.rho0) ** 7 - 1)
    p1 = fl.PT + fl.K * ((r1[f] / fl.rho0) ** 7 - 1)
    assert np.all(p0 + pi < 0.0)
    assert np.all(p1 + pi < 0.0)                             # still below the target: no overshoot
    assert np.all(np.abs(p1 + pi) < 1e-3 * np.abs(p0 + pi))
    assert np.all(m1[f] > m0[f])


def test_variable_pi_and_pt_follow_their_variables(lmp_factory, cell40) -> None:
    """transfer Lp v_Pi and pt v_PT (a drying path): Pi is the variable's value at each step, and the
    pair's P_T (Eq. 13) of every fluid type too, so a particle's pressure at rho0 is the variable's
    P_T.  Variables that hold the numbers give the numbers' run bit for bit."""
    lp, pi = 2.5e-6, -250e3
    _, fluid, m0, m1, *_ = _one_transfer_step(lmp_factory, cell40, lp, pi)
    lmp_v = lmp_factory()
    fl = Fluid()
    for c in frozen_cell(cell40, 40, fl) + [f"variable piv equal {pi!r}", f"variable ptv equal {fl.PT!r}"]:
        lmp_v.command(c)
    rng = np.random.default_rng(3)
    nl = lmp_v.extract_global("nlocal")
    types = np.array(lmp_v.numpy.extract_atom("type")[:nl])
    rho = lmp_v.numpy.extract_atom("d_rho")
    rho[:nl][types == 1] = fl.rho0 * (1 + 2e-4 * rng.standard_normal(np.count_nonzero(types == 1)))
    for c in [f"fix fl fluid cellfluid/drying geometry geo transfer {lp!r} v_piv pt v_ptv", "run 0", "run 1"]:
        lmp_v.command(c)
    np.testing.assert_array_equal(_by_id(lmp_v, "rmass"), m1)

    # P_T falls with the step (no transfer, no motion: the densities stay): after 7 steps the pair's
    # pressures use P_T set at the end of step 6
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40, fl) + ["variable ptv equal 200e3-1000*step",
                                            "fix fl fluid cellfluid/drying pt v_ptv", "run 7"]:
        lmp.command(c)
    rho = _by_id(lmp, "d_rho")
    types = _by_id(lmp, "type")
    expect = 194e3 + fl.K * ((rho[types == 1] / fl.rho0) ** 7 - 1)
    assert lmp.extract_fix("fl", 0, 1, 5) == pytest.approx(np.mean(expect), rel=1e-12)


def test_ramp_start_mass_is_reported(lmp_factory, cell40) -> None:
    """f_ID[8]: the mass a ramp started from (kg), the number a drying path needs to place its marks."""
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40) + ["fix fl fluid cellfluid/drying ramp 0.5 100", "run 10"]:
        lmp.command(c)
    m_start = lmp.extract_fix("fl", 0, 1, 7)
    m_now = lmp.extract_fix("fl", 0, 1, 0)
    assert m_now == pytest.approx(m_start * (1 - 0.5 * 10 / 100), rel=1e-12)
    assert m_start > m_now


def test_explicit_transfer_stops_before_emptying_a_small_particle(tmp_path, lmp_factory, cell40) -> None:
    """The explicit Eq. 17 step is stable while q = 7 K dt A_c L_p / (n_f V_i) < 2, V_i = m_i / rho_i the
    particle's own volume: a particle much smaller than the mean breaks it first.  L_p set so that
    q = 0.1 for the mean particle: atom 41 at 1/500 of the mean mass has q = 50, and its mass error is
    multiplied by 1 - q = -49 each step until the step would empty it.  Explicit: an ERROR that names
    the atom, its mass, the change and L_p, and the way out; implicit: its pressure relaxes to -Pi
    from one side with a positive mass."""
    fl = Fluid()
    pi, dt = -150e3, 1e-9                    # P + Pi ~ 50 kPa: mass flows out
    small = ["set atom 41 mass $(mass[41]/500.0)"]
    lmp = lmp_factory()
    for c in frozen_cell(cell40, 40, fl) + small + ["fix fl fluid cellfluid/drying geometry geo", "run 0"]:
        lmp.command(c)
    m0, rho0 = _by_id(lmp, "rmass"), _by_id(lmp, "d_rho")
    types = np.array(lmp.numpy.extract_atom("type")[:lmp.extract_global("nlocal")])
    nf = int(np.count_nonzero(types == 1))
    area, perim = lmp.extract_compute("geo", 0, 1)[0], lmp.extract_compute("geo", 0, 1)[1]
    ac = perim * fl.Z + 2 * area
    vmean = float(np.median(m0[41:] / rho0[41:]))
    lp = 0.1 * nf * vmean / (7 * fl.K * dt * ac)
    assert m0[40] / rho0[40] == pytest.approx(vmean / 500.0, rel=2e-2)

    step = [f"fix fl fluid cellfluid/drying geometry geo transfer {lp!r} {pi!r}", "run 5"]
    proc = run_lmp(write_deck(tmp_path / "small.lmp", frozen_cell(cell40, 40, fl) + small + step), check=False)
    err = lmp_error(proc)
    assert proc.returncode != 0, proc.stdout[-2000:]
    hit = re.search(r"empties fluid atom 41 \(mass (\S+) kg, change (\S+) kg in one step\); L_p = (\S+) ", err)
    assert hit and "implicit" in err, err
    mass, change, named = (float(v) for v in hit.groups())
    assert 0.0 < mass and change < -mass and named == pytest.approx(lp, rel=1e-12)

    imp = lmp_factory()
    for c in frozen_cell(cell40, 40, fl) + small + [step[0] + " implicit", "run 5"]:
        imp.command(c)
    m1, rho1 = _by_id(imp, "rmass"), _by_id(imp, "d_rho")
    p0 = fl.PT + fl.K * ((rho0[40] / fl.rho0) ** 7 - 1)
    p1 = fl.PT + fl.K * ((rho1[40] / fl.rho0) ** 7 - 1)
    assert 0.0 < m1[40] < m0[40]
    assert p0 + pi > 0.0 and 0.0 <= p1 + pi < 1e-2 * (p0 + pi)      # relaxed, from one side
