"""pair sph/cellfluid 'moment yes': the kernel gradient divided by the mean full-support lattice moment.

The discrete moment M_i = -(1/2) sum_j V_j x_ij . grad_i W_ij is 1 in the continuum and 0.9775 on a
square lattice at h/dx = 1.3, so without the correction the fluid's mechanical (virial) pressure is
M times its EOS pressure.  These tests check the moment against an independent lattice sum, that the
virial pressure then equals the EOS pressure, that the surface layer is left out of the mean, and the
bookkeeping (Newton's third law, 1 = 2 ranks, restart).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fluid_decks import Fluid, lattice, write_deck
from helpers import run_lmp, lmp_error
from test_fluid_sph import _by_id, dwdr_exact, lattice_moment, restarted

FULL = 0.85      # the style's full-support threshold (pair_sph_cellfluid.cpp, MOMENT_FULL)


def _moment_lines(fl: Fluid, moment: str) -> list[str]:
    return [f"pair_style sph/cellfluid {fl.h!r} {fl.Z!r} hmax {fl.h * fl.hmax_ratio!r} moment {moment}",
            f"pair_coeff 1 1 {fl.rho0!r} {fl.K!r} {fl.PT!r} {fl.mu!r}"]


def _lattice_run(lmp_factory, fl: Fluid, moment: str, n: int = 12, rho: float = 1000.4,
                 jitter: float = 0.0):
    lmp = lmp_factory()
    for c in lattice(fl, n, rho=rho, pair=False) + _moment_lines(fl, moment):
        lmp.command(c)
    if jitter:
        lmp.command(f"displace_atoms all random {jitter * fl.dx!r} {jitter * fl.dx!r} 0 17 units box")
    for c in ["compute pm all pair sph/cellfluid", "compute pv all pressure NULL virial",
              "thermo_style custom step c_pm[1] c_pm[2] c_pv", "run 0"]:
        lmp.command(c)
    return lmp


def _moment(lmp) -> tuple[float, float]:
    """compute pair's vector: the mean full-support moment and the factor applied."""
    vec = lmp.extract_compute("pm", 0, 1)
    return float(vec[0]), float(vec[1])


def _python_moments(x: np.ndarray, vol: np.ndarray, h: float, box: tuple[float, float] | None) -> np.ndarray:
    """M_i = -(1/2) sum_j V_j r_ij dW/dr(r_ij), all pairs within 2h (minimum image if periodic)."""
    d = x[:, None, :] - x[None, :, :]
    if box is not None:
        d -= np.array(box) * np.round(d / np.array(box))
    r = np.hypot(d[..., 0], d[..., 1])
    w = np.where(r < 2 * h, dwdr_exact(r, h), 0.0)      # the self term has r = 0 and adds nothing
    return -0.5 * np.sum(vol[None, :] * r * w, axis=1)


def test_square_lattice_moment_and_virial_pressure(lmp_factory) -> None:
    """On a uniform periodic square lattice at h/dx = 1.3: M = the lattice sum 0.9775; without the
    correction the virial pressure is M times the EOS pressure, with it the EOS pressure itself."""
    fl = Fluid()
    rho = 1000.4
    p_eos = fl.PT + fl.K * ((rho / fl.rho0) ** 7 - 1.0)
    out = {}
    for moment in ("no", "yes"):
        lmp = _lattice_run(lmp_factory, fl, moment, rho=rho)
        # compute pressure divides the 2-d virial by 2 lx ly; the fluid's volume is sum m/(rho Z)
        # = lx ly Z rho0/rho
        out[moment] = (*_moment(lmp), lmp.extract_compute("pv", 0, 0) / fl.Z * rho / fl.rho0)
    m_exact = lattice_moment(1.3) * fl.rho0 / rho       # V_j = m / (rho Z) = dx^2 rho0 / rho
    assert out["no"][:2] == (0.0, 1.0)
    assert out["yes"][0] == pytest.approx(m_exact, rel=1e-11)
    assert out["yes"][1] == pytest.approx(1.0 / m_exact, rel=1e-11)
    assert out["no"][2] == pytest.approx(m_exact * p_eos, rel=1e-10)
    assert out["yes"][2] == pytest.approx(p_eos, rel=1e-10)


def test_forces_scale_by_independent_mean(lmp_factory) -> None:
    """A jittered periodic lattice: the corrected forces are the plain ones over the mean moment,
    computed here from the positions and volumes, and they still sum to zero (Newton's third law)."""
    fl = Fluid()
    lmp_no = _lattice_run(lmp_factory, fl, "no", n=10, jitter=0.08)
    lmp_yes = _lattice_run(lmp_factory, fl, "yes", n=10, jitter=0.08)
    x = _by_id(lmp_yes, "x")[:, :2]
    rho = _by_id(lmp_yes, "d_rho", 0)
    mass = _by_id(lmp_yes, "rmass", 0)
    L = 10 * fl.dx
    mom = _python_moments(x, mass / (rho * fl.Z), fl.h, (L, L))
    assert np.ptp(mom) > 1e-3 and mom.min() >= FULL       # the jitter spreads M_i; all full support
    mbar = float(np.mean(mom))
    assert _moment(lmp_yes)[0] == pytest.approx(mbar, rel=1e-10)
    f_no, f_yes = _by_id(lmp_no, "f"), _by_id(lmp_yes, "f")
    fmax = np.max(np.abs(f_no))
    assert fmax > 0
    np.testing.assert_allclose(f_yes, f_no / mbar, rtol=0, atol=1e-11 * fmax)
    assert np.max(np.abs(f_yes.sum(axis=0))) < 1e-12 * fmax * len(f_yes)


def test_surface_layer_left_out_of_the_mean(lmp_factory) -> None:
    """A square patch of fluid in an empty box: its outer particles lack part of their support
    (M_i < 0.85) and do not enter the mean; the mean is that of the others."""
    fl = Fluid()
    lmp = lmp_factory()
    cmds = [c for c in lattice(fl, 20, pair=False) if not c.startswith("create_atoms")]
    cmds.insert(cmds.index("create_box 1 box") + 1, "region patch block 4 16 4 16 -0.5 0.5")
    cmds.insert(cmds.index("create_box 1 box") + 2, "create_atoms 1 region patch")
    for c in cmds + _moment_lines(fl, "yes") + [
            "compute pm all pair sph/cellfluid", "thermo_style custom step c_pm[1]", "run 0"]:
        lmp.command(c)
    x = _by_id(lmp, "x")[:, :2]
    mass = _by_id(lmp, "rmass", 0)
    mom = _python_moments(x, mass / (fl.rho0 * fl.Z), fl.h, None)
    full = mom >= FULL
    assert 0 < np.count_nonzero(~full) < len(mom) and np.max(mom[~full]) < 0.8
    assert _moment(lmp)[0] == pytest.approx(float(np.mean(mom[full])), rel=1e-10)
    assert _moment(lmp)[0] > float(np.mean(mom))


def test_restart_keeps_moment(lmp_factory, tmp_path) -> None:
    """The restart keeps "moment yes": the same corrected forces to the bit (without it they differ)."""
    fl = Fluid()
    lmp = _lattice_run(lmp_factory, fl, "yes", n=8, jitter=0.05)
    f_ref = _by_id(lmp, "f")
    lmp2 = restarted(lmp_factory, lmp, fl, tmp_path / "m.restart")
    np.testing.assert_array_equal(_by_id(lmp2, "f"), f_ref)


def test_one_and_two_ranks_identical(tmp_path) -> None:
    """The moving, jittered lattice over 30 steps: 2 ranks repeat 1 rank to round-off (the mean is
    summed in fixed point, so it does not depend on how the atoms are split; the forces on an atom
    are summed in another order)."""
    fl = Fluid()
    out = {}
    for n in (1, 2):
        deck = write_deck(tmp_path / f"m{n}.lmp", lattice(fl, 12, rho=1000.4, pair=False) + _moment_lines(fl, "yes") + [
            # a jitter that does not depend on the rank count (displace_atoms random does)
            f"variable jx atom {0.05 * fl.dx!r}*sin(3.1e6*y+1.7e6*x)",
            f"variable jy atom {0.05 * fl.dx!r}*cos(2.3e6*x-1.1e6*y)",
            "displace_atoms all move v_jx v_jy 0 units box", "variable vx atom 1e-2*sin(1e6*x)*cos(2e6*y)",
            "velocity all set v_vx NULL NULL", "fix nve all nve", "fix fl all cellfluid/drying",
            "fix 2d all enforce2d", "run 30",
            f"write_dump all custom {tmp_path / f'm{n}.dump'} id x y vx vy fx fy d_rho modify sort id format float %.17g"])
        proc = run_lmp(deck, nprocs=n)
        assert proc.returncode == 0, lmp_error(proc)
        lines = (tmp_path / f"m{n}.dump").read_text().splitlines()
        a = np.array([[float(t) for t in l.split()] for l in lines[9:]])[:, 1:]
        # atom IDs follow the ranks' creation order: match the atoms by lattice site instead
        site = np.round(a[:, :2] / fl.dx - 0.5).astype(int)
        out[n] = a[np.lexsort((site[:, 0], site[:, 1]))]
    a, b = out[1], out[2]
    for col in range(a.shape[1]):
        scale = np.max(np.abs(a[:, col]))
        np.testing.assert_allclose(b[:, col], a[:, col], rtol=0, atol=1e-10 * scale, err_msg=f"column {col}")
    assert np.ptp(a[:, 6]) > 0


def test_bad_moment_value_is_an_error(tmp_path) -> None:
    fl = Fluid()
    deck = write_deck(tmp_path / "bad.lmp", lattice(fl, 6, pair=False) + _moment_lines(fl, "maybe") + ["run 0"])
    proc = run_lmp(deck, check=False)
    assert proc.returncode != 0 and "maybe" in lmp_error(proc)


def _held_lines(fl: Fluid, every: int) -> list[str]:
    return [f"pair_style sph/cellfluid {fl.h!r} {fl.Z!r} hmax {fl.h * fl.hmax_ratio!r} moment yes momentevery {every}",
            f"pair_coeff 1 1 {fl.rho0!r} {fl.K!r} {fl.PT!r} {fl.mu!r}"]


def _flowing_lattice(lmp_factory, fl: Fluid, every: int, steps: int):
    """A jittered periodic lattice in a strong shear flow (M moves from step to step), 'momentevery'."""
    lmp = lmp_factory()
    for c in lattice(fl, 10, rho=1000.4, pair=False) + _held_lines(fl, every) + [
            f"displace_atoms all random {0.08 * fl.dx!r} {0.08 * fl.dx!r} 0 17 units box",
            f"variable vx atom 5.0*sin({2 * np.pi / (10 * fl.dx)!r}*y)",
            "velocity all set v_vx NULL NULL", "fix nve all nve", "fix fl all cellfluid/drying",
            "fix 2d all enforce2d", "compute pm all pair sph/cellfluid", "thermo_style custom step c_pm[1]",
            f"run {steps}"]:
        lmp.command(c)
    return lmp


def test_held_moment_scales_the_forces_by_the_mean_of_its_step(lmp_factory) -> None:
    """'momentevery 1000' against 'momentevery 1' from the same state: both take the mean at the
    set-up (step 0), so step 1 starts from the same positions; there the held run's forces are the
    other's times M_1/M_0 (the plain forces over M_0, not over step 1's own mean M_1)."""
    fl = Fluid()
    held, fresh = _flowing_lattice(lmp_factory, fl, 1000, 1), _flowing_lattice(lmp_factory, fl, 1, 1)
    m0, m1 = _moment(held)[0], _moment(fresh)[0]
    f_held, f_fresh = _by_id(held, "f"), _by_id(fresh, "f")
    fmax = np.max(np.abs(f_fresh))
    np.testing.assert_array_equal(_by_id(held, "x"), _by_id(fresh, "x"))
    assert abs(m1 / m0 - 1.0) > 1e-9        # the flow moved the mean in one step
    np.testing.assert_allclose(f_held, f_fresh * (m1 / m0), rtol=0, atol=1e-14 * fmax)
    assert np.max(np.abs(f_held - f_fresh)) > 1e2 * 1e-14 * fmax
    # Newton's third law holds with the held factor too
    assert np.max(np.abs(f_held.sum(axis=0))) < 1e-12 * fmax * len(f_held)


def _means_by_step(lmp, tmp_path, runs: list[str]) -> list[tuple[int, float]]:
    """compute pair's mean moment as fix print writes it every step of the given run commands (and
    at each run's set-up), in order."""
    out = tmp_path / "m.txt"
    lmp.command("variable mbar equal c_pm[1]")
    lmp.command(f'fix pr all print 1 "$(step) $(v_mbar:%.17g)" file {out} screen no')
    for r in runs:
        lmp.command(r)
    lmp.command("unfix pr")
    rows = [l.split() for l in out.read_text().splitlines() if l and not l.startswith("#")]
    return [(int(a), float(b)) for a, b in rows]


def test_held_moment_is_taken_on_multiples_of_n_and_at_setup(lmp_factory, tmp_path) -> None:
    """'momentevery 4': the mean changes at steps 4 and 8, at the set-up of a run that starts at
    step 10, and at step 12, and holds on every other step."""
    fl = Fluid()
    lmp = _flowing_lattice(lmp_factory, fl, 4, 0)
    rows = _means_by_step(lmp, tmp_path, ["run 10", "run 3"])
    steps = [s for s, _ in rows]
    assert steps == list(range(0, 11)) + list(range(10, 14)), steps
    changed = [rows[k][0] for k in range(1, len(rows)) if rows[k][1] != rows[k - 1][1]]
    assert changed == [4, 8, 10, 12], changed
    assert rows[10] == (10, rows[9][1]) and rows[11][0] == 10    # step 10 held, then its set-up


def test_held_moment_survives_a_restart(lmp_factory, tmp_path) -> None:
    """A restart file keeps 'momentevery': a run resumed at a multiple of N repeats the whole run to
    the bit (with the default of 1 after the restart it would not)."""
    fl = Fluid()
    whole = _flowing_lattice(lmp_factory, fl, 3, 6)
    whole.command("run 5")
    f_whole = _by_id(whole, "f")
    part = _flowing_lattice(lmp_factory, fl, 3, 6)
    resumed = restarted(lmp_factory, part, fl, tmp_path / "h.restart")
    for c in ["fix nve all nve", "fix fl all cellfluid/drying", "fix 2d all enforce2d", "run 5"]:
        resumed.command(c)
    np.testing.assert_array_equal(_by_id(resumed, "f"), f_whole)


@pytest.mark.parametrize("value", ["0", "-2", "2.5"])
def test_bad_momentevery_is_an_error(tmp_path, value: str) -> None:
    fl = Fluid()
    lines = [f"pair_style sph/cellfluid {fl.h!r} {fl.Z!r} moment yes momentevery {value}",
             f"pair_coeff 1 1 {fl.rho0!r} {fl.K!r} {fl.PT!r} {fl.mu!r}", "run 0"]
    proc = run_lmp(write_deck(tmp_path / "bad.lmp", lattice(fl, 6, pair=False) + lines), check=False)
    assert proc.returncode != 0 and "momentevery" in lmp_error(proc) and value in lmp_error(proc)
