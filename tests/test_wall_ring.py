"""Wall rings with all three wall styles: conservation laws, Young-Laplace, bending, contact,
MPI decomposition independence, restart and data-file round trips."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from cellsph.model.builder import CellSpec, build_cell
from helpers import INPUTS, cell_setup_commands, run_lmp
from wall_helpers import (KB, R0, X0, Z0, by_id, cell_setup_newton, data_file, energy_forces, open_system,
                          ring_only, segments_cross, tension, turning_angles, wall_styles)

N = 100


def wavy_ring(n: int = N) -> np.ndarray:
    """A smooth, stretched, non-round ring (low modes only: Verlet error stays small)."""
    phi = 2 * math.pi * np.arange(n) / n
    r = R0 * (1.02 + 0.01 * np.cos(2 * phi) + 0.005 * np.sin(3 * phi))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)])


def test_newton_third_law_isolated_ring(lmp_factory, tmp_path) -> None:
    cell = ring_only(N)
    rng = np.random.default_rng(3)
    cell.xy = wavy_ring() + rng.normal(0, 0.05 * X0, (N, 2))
    cell.xy[10] = 0.5 * (cell.xy[40] + cell.xy[41]) + [0.3 * X0, 0.0]   # a non-bonded wall-wall contact
    lmp = open_system(lmp_factory, cell, tmp_path, wall_styles(kb=KB, gamma=5e-6))
    v = lmp.numpy.extract_atom("v")
    v[:N, :2] = rng.normal(0, 1.0, (N, 2))
    _, f = energy_forces(lmp)
    x = by_id(lmp, "x")
    fmax = np.abs(f).max()
    assert fmax > 1e-4
    assert np.abs(f.sum(axis=0)).max() < 1e-14 * fmax * N
    torque = np.sum(x[:, 0] * f[:, 1] - x[:, 1] * f[:, 0])
    assert abs(torque) < 1e-14 * fmax * N * R0


def _energy_series(lmp_factory, tmp_path, gamma: float, steps: int, every: int) -> np.ndarray:
    cell = ring_only(N)
    cell.xy = wavy_ring()
    lmp = open_system(lmp_factory, cell, tmp_path, wall_styles(kb=KB, gamma=gamma) +
                      ["timestep ${dt}", "fix nve all nve", "fix e2d all enforce2d"])
    lmp.command("run 0")
    es = [lmp.get_thermo("pe") + lmp.get_thermo("ke")]
    for _ in range(steps // every):
        lmp.command(f"run {every} pre no post no")
        es.append(lmp.get_thermo("pe") + lmp.get_thermo("ke"))
    return np.array(es)


def test_energy_conserved_without_damping(lmp_factory, tmp_path) -> None:
    e = _energy_series(lmp_factory, tmp_path, 0.0, 10000, 100)
    assert e[0] > 1e-9                                        # strain energy of the wavy ring (J)
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-4


def test_damping_removes_energy_monotonically(lmp_factory, tmp_path) -> None:
    e = _energy_series(lmp_factory, tmp_path, 5e-6, 10000, 20)
    assert np.all(np.diff(e) < 0.0)
    assert e[-1] < 0.9 * e[0]


# --- Young-Laplace -----------------------------------------------------------------------------

def _pressurised_ring(lmp_factory, tmp_path, p: float, follower: bool) -> float:
    """Settle a ring under outward pressure p over height Z0; returns the mean stretch.

    follower: the force of a uniform pressure on the current polygon, p Z0 grad(A) (each element
    pushed along its normal with p Z0 L, shared by its two atoms).  Otherwise the same direction
    with the magnitudes of the undeformed ring's elements (p Z0 L0).
    """
    n = N
    cell = ring_only(n)
    lmp = open_system(lmp_factory, cell, tmp_path, wall_styles(gamma=5e-6) + [
        "timestep ${dt}", "fix nve all nve", "fix visc all viscous 1e-5",
        "fix ext all external pf/callback 1 1", "fix e2d all enforce2d",
        "compute wt all cellwall/tension"])
    l0 = 2 * R0 * math.sin(math.pi / n)

    def load(caller, step, nlocal, tag, x, f):
        xy = np.zeros((n, 2))
        xy[tag[:nlocal] - 1] = x[:nlocal, :2]
        nxt, prv = np.roll(xy, -1, axis=0), np.roll(xy, 1, axis=0)
        grad_a = 0.5 * np.column_stack([nxt[:, 1] - prv[:, 1], prv[:, 0] - nxt[:, 0]])
        scale = 1.0
        if not follower:
            scale = n * l0 / np.sum(np.hypot(*(nxt - xy).T))
        f[:nlocal, :2] = p * Z0 * scale * grad_a[tag[:nlocal] - 1]
        f[:nlocal, 2] = 0.0

    lmp.set_fix_external_callback("ext", load, lmp)
    lmp.command("run 6000")
    lam = lmp.extract_compute("wt", 0, 1)[0]
    assert lmp.extract_compute("wt", 0, 1)[5] - lmp.extract_compute("wt", 0, 1)[4] < 1e-9   # round
    assert lmp.get_thermo("ke") < 1e-18
    return lam


@pytest.mark.parametrize("p,expect", [(200e3, 1.036), (100e3, 1.018)])
def test_young_laplace(lmp_factory, tmp_path, p: float, expect: float) -> None:
    # exact roots of G Z0 T0 (lam - 1/(alpha^2 lam^5)) = P r Z0
    root_current = brentq(lambda l: tension(l) - p * R0 * l * Z0, 1.0, 1.2, xtol=1e-15)   # r = lam R0
    root_initial = brentq(lambda l: tension(l) - p * R0 * Z0, 1.0, 1.2, xtol=1e-15)       # r = R0
    # the polygon's own balance: 2 T sin(pi/n) = p Z0 r sin(2 pi/n), i.e. T = p Z0 r cos(pi/n)
    c = math.cos(math.pi / N)
    poly_current = brentq(lambda l: tension(l) - p * R0 * l * Z0 * c, 1.0, 1.2, xtol=1e-15)
    poly_initial = brentq(lambda l: tension(l) - p * R0 * Z0 * c, 1.0, 1.2, xtol=1e-15)

    lam_f = _pressurised_ring(lmp_factory, tmp_path, p, follower=True)
    lam_d = _pressurised_ring(lmp_factory, tmp_path, p, follower=False)
    print(f"P = {p:.0f} Pa: follower lam = {lam_f:.7f} (root {root_current:.7f}); "
          f"reference-length load lam = {lam_d:.7f} (root {root_initial:.7f})")
    assert lam_f == pytest.approx(poly_current, rel=1e-6)
    assert lam_f == pytest.approx(root_current, rel=1e-3)
    assert lam_d == pytest.approx(poly_initial, rel=1e-6)
    assert lam_d == pytest.approx(root_initial, rel=1e-3)
    # the figures of docs/model.md, 'Wall element' (3 significant figures) hold for r = R0 in the Laplace law
    assert round(lam_d, 3) == expect
    assert round(root_initial, 3) == expect


# --- bending -----------------------------------------------------------------------------------

def _kinked_ring_after(lmp_factory, tmp_path, kb: float) -> tuple[float, float]:
    cell = ring_only(N)
    cell.xy[0] *= (R0 - 0.5 * X0) / R0          # one joint pushed inward by x0/2
    lmp = open_system(lmp_factory, cell, tmp_path, wall_styles(kb=kb, gamma=5e-6) +
                      ["timestep ${dt}", "fix nve all nve", "fix visc all viscous 1e-6", "fix e2d all enforce2d"])
    lmp.command("run 30000")
    xy = by_id(lmp, "x")[:, :2]
    r = np.hypot(*(xy - xy.mean(axis=0)).T)
    return float(np.max(np.abs(turning_angles(xy) - 2 * math.pi / N))), float((r.max() - r.min()) / r.mean())


def test_bending_restores_round_shape(lmp_factory, tmp_path) -> None:
    dev0 = np.max(np.abs(turning_angles(np.where(np.arange(N)[:, None] == 0,
                                                 ring_only(N).xy * (R0 - 0.5 * X0) / R0, ring_only(N).xy))
                         - 2 * math.pi / N))
    assert dev0 > 0.5
    dev_b, spread_b = _kinked_ring_after(lmp_factory, tmp_path, 10 * KB)
    dev_0, spread_0 = _kinked_ring_after(lmp_factory, tmp_path, 0.0)
    assert dev_b < 0.01 and spread_b < 0.01       # round again: joint angles within 0.6 deg of 360/n
    assert dev_0 > 0.5 and spread_0 > 0.03        # no bending stiffness: the kink stays


# --- wall-wall contact -------------------------------------------------------------------------

def stadium(n: int = N, half_width: float = 1.5 * X0) -> np.ndarray:
    """n points a distance X0 apart (along the curve) on a stadium of perimeter n X0."""
    a = half_width
    lf = (n * X0 - 2 * math.pi * a) / 2
    pts = []
    for k in range(n):
        s = k * X0
        if s < lf:
            pts.append((-lf / 2 + s, -a))
            continue
        s -= lf
        if s < math.pi * a:
            t = -math.pi / 2 + s / a
            pts.append((lf / 2 + a * math.cos(t), a * math.sin(t)))
            continue
        s -= math.pi * a
        if s < lf:
            pts.append((lf / 2 - s, a))
            continue
        s -= lf
        t = math.pi / 2 + s / a
        pts.append((-lf / 2 + a * math.cos(t), a * math.sin(t)))
    return np.array(pts)


def _fold(lmp_factory, tmp_path, f0rw: float) -> tuple[bool, float]:
    xy = stadium()
    cell = ring_only(N)
    cell.xy = xy
    lmp = open_system(lmp_factory, cell, tmp_path, wall_styles(kb=KB, gamma=5e-6, f0rw=f0rw) +
                      ["timestep ${dt}", "fix nve all nve", "fix e2d all enforce2d"])
    flat = np.abs(xy[:, 0]) < 0.5 * (N * X0 - 3 * math.pi * X0) / 2 - X0
    v = lmp.numpy.extract_atom("v")
    v[:N, 1] = np.where(flat, -5.0 * np.sign(xy[:, 1]), 0.0)     # the two flat sides collide at 5 m/s
    lmp.command("run 0")
    crossed, dmin = False, np.inf
    up, lo = flat & (xy[:, 1] > 0), flat & (xy[:, 1] < 0)
    for _ in range(60):
        lmp.command("run 50 pre no post no")
        p = by_id(lmp, "x")[:, :2]
        crossed |= segments_cross(p)
        dmin = min(dmin, np.min(np.linalg.norm(p[up][:, None] - p[lo][None], axis=2)))
    return crossed, dmin / X0


def test_wall_wall_repulsion_prevents_crossing(lmp_factory, tmp_path) -> None:
    crossed, dmin = _fold(lmp_factory, tmp_path, 1e-12)
    assert not crossed and dmin > 0.3
    crossed0, _ = _fold(lmp_factory, tmp_path, 0.0)       # the same impact without f0_rw
    assert crossed0


# --- decomposition, restart, data file ---------------------------------------------------------

DECK = """
include {inputs}/params.lmp
include {inputs}/cell_setup.lmp
comm_modify     vel yes
special_bonds   lj 0 1 1
bond_style      cellwall/neohookean
bond_coeff      1 ${{G}} ${{Z0}} ${{T0}} $(v_x0) ${{beta}} ${{gamma}}
angle_style     cellwall/bending
angle_coeff     1 ${{kb}} $(360.0/v_nw)
pair_style      cellwall/lj $(2.0*v_h0) virtual yes
pair_coeff      1 1 0 0 $(v_x0)
# r0: the smallest initial fluid-wall gap of the builder's cell (0.404 x0 at n_w = 100; midpoints 0.215 x0)
pair_coeff      1 2 ${{f0rf}} ${{f0a}} $(0.4*v_x0) $(2.0*v_h0) $(0.2*v_x0)
pair_coeff      2 2 ${{f0rw}} 0 $(v_x0)
variable        vx atom 0.3*sin(2.0e5*y)
variable        vy atom 0.3*cos(1.7e5*x)
velocity        all set v_vx v_vy 0.0
fix             nve all nve
fix             e2d all enforce2d
timestep        ${{dt}}
compute         wt all cellwall/tension
thermo_style    custom step pe ke ebond eangle evdwl c_wt[1] c_wt[3]
thermo_modify   format float %.17g
dump            d all custom 20 ${{out}} id fx fy fz
dump_modify     d sort id format float %.17g
run             40
"""


def _cell_data(tmp_path: Path) -> Path:
    cell = build_cell(CellSpec(n_w=N))
    rng = np.random.default_rng(11)
    cell.xy += rng.normal(0, 0.05 * X0, cell.xy.shape)
    return data_file(cell, tmp_path / "cell.data")


def _dump_forces(path: Path) -> list[np.ndarray]:
    frames = path.read_text().split("ITEM: TIMESTEP")[1:]
    return [np.loadtxt(fr.split("ITEM: ATOMS id fx fy fz")[1].strip().splitlines()) for fr in frames]


@pytest.mark.parametrize("virtual", ["yes", "segment"])
def test_one_and_two_ranks_identical(tmp_path, virtual: str) -> None:
    data = _cell_data(tmp_path)
    deck = tmp_path / "mpi.lmp"
    deck.write_text(DECK.format(inputs=INPUTS).replace("virtual yes", f"virtual {virtual}"))
    out = {}
    for np_ in (1, 2):
        dump = tmp_path / f"f{np_}.dump"
        proc = run_lmp(deck, {"datafile": data, "out": dump}, nprocs=np_)
        out[np_] = (_dump_forces(dump), proc.stdout)
    f1, f2 = out[1][0], out[2][0]
    assert len(f1) == 3
    # Newton's third law with fluid, contacts and virtual midpoints (no external force)
    for a in f1:
        assert np.abs(a[:, 1:].sum(axis=0)).max() < 1e-13 * np.abs(a[:, 1:]).max() * len(a)
    for a, b in zip(f1, f2):
        scale = np.abs(a[:, 1:]).max()
        assert scale > 0
        np.testing.assert_array_equal(a[:, 0], b[:, 0])
        np.testing.assert_allclose(b[:, 1:], a[:, 1:], rtol=0, atol=1e-12 * scale)
    # the reduced wall statistics agree too
    t1 = [l for l in out[1][1].splitlines() if re.match(r"\s+40\s", l)]
    t2 = [l for l in out[2][1].splitlines() if re.match(r"\s+40\s", l)]
    v1, v2 = np.array(t1[0].split(), float), np.array(t2[0].split(), float)
    np.testing.assert_allclose(v2, v1, rtol=1e-12)


@pytest.mark.parametrize("newton,virtual", [("on off", "yes"), ("off", "no")])
def test_newton_off_on_one_and_two_ranks(tmp_path, newton: str, virtual: str) -> None:
    """newton_bond off (and newton_pair off, which the virtual midpoints refuse) gives the forces
    and the reduced wall statistics of newton on, on 1 and 2 ranks: each bond counts once."""
    data = _cell_data(tmp_path)
    stats = "c_wt[1] c_wt[2] c_wt[3] c_wt[4] c_wt[5] c_wt[6] c_wt[7]"
    text = DECK.format(inputs=INPUTS).replace("virtual yes", f"virtual {virtual}").replace(
        "c_wt[1] c_wt[3]", stats)
    ref_deck = tmp_path / "on.lmp"
    ref_deck.write_text(text)
    off_deck = tmp_path / "off.lmp"
    off_deck.write_text(text.replace(f"include {INPUTS}/cell_setup.lmp",
                                     f"include {cell_setup_newton(tmp_path / 'setup.lmp', newton)}"))

    def run(deck: Path, nprocs: int, tag: str) -> tuple[list[np.ndarray], np.ndarray]:
        dump = tmp_path / f"{tag}.dump"
        proc = run_lmp(deck, {"datafile": data, "out": dump}, nprocs=nprocs)
        line = [l for l in proc.stdout.splitlines() if re.match(r"\s+40\s", l)][0]
        return _dump_forces(dump), np.array(line.split(), float)

    f_ref, t_ref = run(ref_deck, 1, "on")
    assert t_ref[-1] == N                        # c_wt[7]: every bond of the ring once
    assert abs(t_ref[9]) > 0                     # c_wt[4]: a mean tension to compare
    for nprocs in (1, 2):
        f_off, t_off = run(off_deck, nprocs, f"off{nprocs}")
        assert len(f_off) == len(f_ref) == 3
        for a, b in zip(f_ref, f_off):
            scale = np.abs(a[:, 1:]).max()
            np.testing.assert_array_equal(a[:, 0], b[:, 0])
            np.testing.assert_allclose(b[:, 1:], a[:, 1:], rtol=0, atol=1e-12 * scale)
        assert t_off[-1] == N
        np.testing.assert_allclose(t_off, t_ref, rtol=1e-12)


def _full_system(lmp_factory, data: Path, extra: list[str] | None = None, virtual: str = "yes"):
    lmp = lmp_factory()
    for c in cell_setup_commands(data, N):
        lmp.command(c)
    for line in DECK.format(inputs=INPUTS).replace("virtual yes", f"virtual {virtual}").splitlines():
        if line.startswith(("include", "dump", "run", "thermo_style", "thermo_modify")) or not line.strip():
            continue
        lmp.command(line)
    lmp.command("thermo_style custom step pe")
    lmp.command("run 10")
    # forces at the stored (full-step) velocities, as a restarted run 0 sees them (the dashpot)
    lmp.command("run 0")
    return lmp


@pytest.mark.parametrize("virtual", ["yes", "segment"])
def test_restart_round_trip(lmp_factory, tmp_path, virtual: str) -> None:
    data = _cell_data(tmp_path)
    lmp = _full_system(lmp_factory, data, virtual=virtual)
    f_ref, pe_ref = by_id(lmp, "f"), lmp.get_thermo("pe")
    lmp.command(f"write_restart {tmp_path / 'w.restart'}")
    lmp2 = lmp_factory()
    for c in [f"read_restart {tmp_path / 'w.restart'}", "fix cellprops all property/atom rmass d_rho ghost yes",
              f"neighbor {0.3 * X0!r} bin", "neigh_modify every 1 delay 0 check yes",
              "fix nve all nve", "fix e2d all enforce2d", "thermo_style custom step pe", "run 0"]:
        lmp2.command(c)
    np.testing.assert_array_equal(by_id(lmp2, "f"), f_ref)
    assert lmp2.get_thermo("pe") == pe_ref


def test_data_file_round_trip(lmp_factory, tmp_path) -> None:
    data = _cell_data(tmp_path)
    lmp = _full_system(lmp_factory, data)
    f_ref, pe_ref = by_id(lmp, "f"), lmp.get_thermo("pe")
    out = tmp_path / "w.data"
    lmp.command(f"write_data {out} pair ij")
    # per-type masses are unused (rmass from fix property/atom) and written as 0: drop them
    text = re.sub(r"\nMasses\n\n(?:\d+ 0\n)+", "\n", out.read_text())
    out.write_text(text)
    lmp2 = lmp_factory()
    for c in ["units si", "dimension 2", "boundary f f p", "atom_style angle", "atom_modify map array",
              "newton on", f"neighbor {0.3 * X0!r} bin", "neigh_modify every 1 delay 0 check yes",
              "comm_modify vel yes", "special_bonds lj 0 1 1",
              "fix cellprops all property/atom rmass d_rho ghost yes",
              "bond_style cellwall/neohookean", "angle_style cellwall/bending",
              f"pair_style cellwall/lj {2.0 * 1.3 * X0!r} virtual yes",
              f"read_data {out} fix cellprops NULL cellprops",
              "fix nve all nve", "fix e2d all enforce2d", "thermo_style custom step pe", "run 0"]:
        lmp2.command(c)
    np.testing.assert_array_equal(by_id(lmp2, "f"), f_ref)
    assert lmp2.get_thermo("pe") == pytest.approx(pe_ref, rel=1e-15)


def test_hybrid_overlay_matches_standalone(lmp_factory, tmp_path) -> None:
    """cellwall/lj beside another style (here zero, standing in for the fluid) acts on its pairs only."""
    data = _cell_data(tmp_path)
    lmp = _full_system(lmp_factory, data)
    x0, h0 = X0, 1.3 * X0
    for c in [f"pair_style hybrid/overlay cellwall/lj {2 * h0!r} virtual yes zero {2 * h0!r}",
              "pair_coeff 1 1 zero", f"pair_coeff 1 2 cellwall/lj 1e-12 2e-12 {0.4 * x0!r} {2 * h0!r} {0.2 * x0!r}",
              f"pair_coeff 2 2 cellwall/lj 1e-12 0 {x0!r}", "run 0"]:
        lmp.command(c)
    # the reference: the standalone style at the same (deterministic) state
    ref = by_id(_full_system(lmp_factory, data), "f")
    np.testing.assert_allclose(by_id(lmp, "f"), ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())
