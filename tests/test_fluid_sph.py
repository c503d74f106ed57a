"""pair sph/cellfluid: kernel (Eq. 11), lattice equilibrium, viscosity (Taylor-Green), EOS (Eq. 13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fluid_decks import Fluid, lattice


def _arrays(lmp, name: str, n: int, cols: int = 3) -> np.ndarray:
    a = lmp.numpy.extract_atom(name)
    return np.array(a[:n], dtype=float).reshape(n, -1)[:, :cols] if cols else np.array(a[:n], dtype=float)


def _by_id(lmp, name: str, cols: int = 3) -> np.ndarray:
    n = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:n])
    if cols:
        vals = np.array(lmp.numpy.extract_atom(name)[:n], dtype=float).reshape(n, -1)[:, :cols]
    else:
        vals = np.array(lmp.numpy.extract_atom(name)[:n], dtype=float)
    out = np.empty_like(vals)
    out[ids - 1] = vals
    return out


def dwdr_exact(r: np.ndarray, h: float) -> np.ndarray:
    s = r / h
    return 15.0 / (7.0 * math.pi * h**2) / h * (-2.25 * s + 2.375 * s**2 - 0.625 * s**3) * (s <= 2)


def pair_forces(lmp_factory, fl: Fluid, seps: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Isolated pairs (i at x=0, j at x=r) at rest: the x-forces on i and on j."""
    gap = 3.0 * 2.0 * fl.h * fl.hmax_ratio
    n = len(seps)
    lmp = lmp_factory()
    for c in ["units si", "dimension 2", "boundary p p p", "atom_style atomic", "atom_modify map array",
              "newton on", "comm_modify vel yes",
              f"region box block {-gap!r} {gap!r} 0 {n * gap!r} -1e-6 1e-6", "create_box 1 box"]:
        lmp.command(c)
    for k, r in enumerate(seps):
        y = (k + 0.5) * gap
        lmp.command(f"create_atoms 1 single 0.0 {y!r} 0.0 units box")
        lmp.command(f"create_atoms 1 single {float(r)!r} {y!r} 0.0 units box")
    for c in ["fix cp all property/atom rmass d_rho ghost yes", f"set type 1 mass {fl.mass!r}",
              f"set type 1 d_rho {fl.rho0!r}", f"neighbor {0.3 * fl.dx!r} bin", *fl.pair_lines(), "run 0"]:
        lmp.command(c)
    f = _by_id(lmp, "f")
    return f[0::2, 0], f[1::2, 0]


def test_kernel_normalised_antisymmetric_compact(lmp_factory) -> None:
    fl = Fluid(hmax_ratio=1.6)
    h = fl.h
    # force on i = m^2 (2 P_T / rho0^2) / Z * dW/dr (Eq. 9 with x_ij = -r e_x)
    c = fl.mass**2 * 2.0 * fl.PT / fl.rho0**2 / fl.Z
    xg, wg = np.polynomial.legendre.leggauss(6)
    r = h * (xg + 1.0)                       # Gauss nodes on [0, 2h]
    beyond = [2.0 * h * (1 + 1e-9), 2.5 * h, 3.1 * h]
    fi, fj = pair_forces(lmp_factory, fl, list(r) + beyond)
    dw = fi[: len(r)] / c
    # integral over the plane of W = -pi int_0^2h r^2 W'(r) dr (by parts): Gauss is exact for it
    integral = -math.pi * np.sum(wg * h * r**2 * dw)
    assert integral == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(dw, dwdr_exact(r, h), rtol=1e-12)
    # grad_i W_ij = -grad_j W_ji: Newton's third law pair by pair
    np.testing.assert_array_equal(fi, -fj)
    # compact support: nothing beyond 2h although the neighbour cut-off 2 hmax reaches further
    assert np.all(fi[len(r):] == 0.0) and np.all(fj[len(r):] == 0.0)


def test_uniform_lattice_is_at_rest(lmp_factory) -> None:
    fl = Fluid()
    lmp = lmp_factory()
    for c in lattice(fl, 12, 10) + ["fix nve all nve", "fix fl all cellfluid/drying", "fix 2d all enforce2d",
                                    "run 20"]:
        lmp.command(c)
    n = lmp.extract_global("nlocal")
    f = _arrays(lmp, "f", n)
    x = _arrays(lmp, "x", n)
    rho = np.array(lmp.numpy.extract_atom("d_rho")[:n])
    # scale of a single pair's pressure force: m^2 (2P/rho^2)/Z |W'|max
    fscale = fl.mass**2 * 2 * fl.PT / fl.rho0**2 / fl.Z * np.max(np.abs(dwdr_exact(np.linspace(0, 2 * fl.h, 200), fl.h)))
    assert np.max(np.abs(f)) < 1e-12 * fscale
    assert np.max(np.abs(rho / fl.rho0 - 1.0)) < 1e-13
    # nobody moved off its node by more than round-off
    frac = x[:, :2] / fl.dx - 0.5
    assert np.max(np.abs(frac - np.round(frac))) < 1e-9
    assert lmp.extract_fix("fl", 0, 1, 5) == pytest.approx(fl.PT, rel=1e-12)


def taylor_green_rate(lmp_factory, n: int = 36, nsteps: int = 400, dt: float = 1e-9,
                      hratio: float = 1.8, pt: float = 0.0) -> tuple[float, float]:
    """Measured and exact decay rate of the velocity amplitude of a periodic Taylor-Green vortex.

    P_T = 0 by default: with a background pressure the distorted particle lattice resists
    shear like a solid of modulus ~P_T (an SPH artefact), which over t ~ mu/P_T = 0.5 us adds
    to the viscous decay (docs/styles/pair_sph_cellfluid.md, 'Background pressure')."""
    fl = Fluid(hratio=hratio, PT=pt)
    L = n * fl.dx
    k = 2 * math.pi / L
    U = 1e-4      # m/s: Re = U L / nu ~ 1e-4, Stokes flow
    lmp = lmp_factory()
    for c in lattice(fl, n) + [f"timestep {dt!r}", "fix nve all nve", "fix fl all cellfluid/drying",
                               "fix 2d all enforce2d"]:
        lmp.command(c)
    nl = lmp.extract_global("nlocal")
    x = _arrays(lmp, "x", nl)
    v = lmp.numpy.extract_atom("v")
    sx, cx = np.sin(k * x[:, 0]), np.cos(k * x[:, 0])
    sy, cy = np.sin(k * x[:, 1]), np.cos(k * x[:, 1])
    v[:nl, 0] = U * sx * cy
    v[:nl, 1] = -U * cx * sy

    def amplitude() -> float:
        x = _arrays(lmp, "x", nl)
        vv = _arrays(lmp, "v", nl)
        ex = np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])
        ey = -np.cos(k * x[:, 0]) * np.sin(k * x[:, 1])
        return float(np.sum(vv[:, 0] * ex + vv[:, 1] * ey) / np.sum(ex**2 + ey**2))

    times, amps = [0.0], [amplitude()]
    lmp.command("run 0 post no")
    chunk = nsteps // 8
    for m in range(8):
        lmp.command(f"run {chunk} pre no post no")
        times.append((m + 1) * chunk * dt)
        amps.append(amplitude())
    slope = -np.polyfit(times, np.log(amps), 1)[0]
    nu = fl.mu / fl.rho0
    return float(slope), 2.0 * nu * k**2


def test_taylor_green_decay_rate(lmp_factory) -> None:
    measured, exact = taylor_green_rate(lmp_factory)
    err = measured / exact - 1.0
    print(f"Taylor-Green: measured {measured:.6g} 1/s, exact 2 nu k^2 = {exact:.6g} 1/s, error {100 * err:+.3f} %")
    assert abs(err) < 0.03


def lattice_moment(hratio: float) -> float:
    """sum_j dx^2 r_j W'(r_j) / (-2) over a square lattice: 1 for a continuum (integral by parts).

    It is the factor by which the SPH continuity rate (Eq. 15) of an affine compression differs
    from -rho div v on that lattice: 0.9775 at the paper's h/dx = 1.3, 1.0015 at 1.8."""
    h = hratio
    i = np.arange(-6, 7)
    gx, gy = np.meshgrid(i, i)
    r = np.hypot(gx, gy).ravel()
    r = r[r > 0]
    return float(np.sum(r * dwdr_exact(r, h)) / -2.0)


def compressed_pressure(lmp_factory, hratio: float) -> tuple[float, float]:
    """Mean pressure excess after a 0.1 % area compression, and the EOS excess at m/(Z area)."""
    fl = Fluid(hratio=hratio)
    n, nsteps, dt = 12, 400, 1e-9
    lmp = lmp_factory()
    for c in lattice(fl, n):
        lmp.command(c)
    L = n * fl.dx
    s = math.sqrt(0.999)          # area compressed by 0.1 %
    rate = (s - 1.0) / (nsteps * dt)   # engineering strain rate of each side
    nl = lmp.extract_global("nlocal")
    x = _arrays(lmp, "x", nl)
    v = lmp.numpy.extract_atom("v")
    # affine velocity field that matches the box deformation (fix deform remaps ghost velocities)
    v[:nl, 0] = rate * x[:, 0]
    v[:nl, 1] = rate * x[:, 1]
    for c in [f"timestep {dt!r}", "fix nve all nve", "fix fl all cellfluid/drying",
              f"fix dfm all deform 1 x scale {s!r} y scale {s!r} remap v", "fix 2d all enforce2d",
              f"run {nsteps}"]:
        lmp.command(c)
    assert lmp.extract_box()[1][0] - lmp.extract_box()[0][0] == pytest.approx(L * s, rel=1e-12)
    p = lmp.extract_fix("fl", 0, 1, 5)
    p_eos = fl.PT + fl.K * ((1 / 0.999) ** 7 - 1.0)
    return p - fl.PT, p_eos - fl.PT


def test_compressed_box_reaches_eos_pressure(lmp_factory) -> None:
    dp, dp_eos = compressed_pressure(lmp_factory, 1.8)
    print(f"compression h/dx=1.8: P - P_T = {dp:.6g} Pa, EOS {dp_eos:.6g} Pa, error {100 * (dp / dp_eos - 1):+.3f} %")
    assert dp == pytest.approx(dp_eos, rel=0.01)


def test_compression_at_paper_resolution_follows_lattice_moment(lmp_factory) -> None:
    """At h/dx = 1.3 the continuity rate of a lattice is 2.25 % low; the pressure shows exactly that."""
    dp, dp_eos = compressed_pressure(lmp_factory, 1.3)
    mom = lattice_moment(1.3)
    assert mom == pytest.approx(0.9775, abs=1e-4)
    drho = mom * (1 / 0.999 - 1.0)            # density excess the discrete continuity gives
    assert dp == pytest.approx(20e6 * ((1 + drho) ** 7 - 1.0), rel=2e-3)


def test_newton_off_matches_newton_on(lmp_factory) -> None:
    """Both halves of the neighbour-list bookkeeping give the same forces and density rates."""
    out = {}
    for newton in ("on", "off"):
        fl = Fluid()
        lmp = lmp_factory()
        cmds = [c.replace("newton on", f"newton {newton}") for c in lattice(fl, 10)]
        for c in cmds + ["velocity all create 1e-20 7 loop geom", "fix nve all nve",
                         "fix fl all cellfluid/drying", "fix 2d all enforce2d"]:
            lmp.command(c)
        nl = lmp.extract_global("nlocal")
        rng = np.random.default_rng(11)
        v = lmp.numpy.extract_atom("v")
        v[:nl, :2] = 1e-2 * rng.standard_normal((nl, 2))
        lmp.command("run 20")
        out[newton] = np.hstack([_by_id(lmp, "x"), _by_id(lmp, "v"), _by_id(lmp, "d_rho", 0)[:, None]])
    scale = np.max(np.abs(out["on"]), axis=0)
    assert np.all(np.abs(out["off"] - out["on"]) <= 1e-12 * scale)
    assert np.ptp(out["on"][:, -1]) > 0          # the densities did change


@pytest.mark.parametrize("pairs,header,line", [
    ("ii", "Pair Coeffs # sph/cellfluid", "\n1 1000 20000000 123000 0.070000000000000007\n"),
    ("ij", "PairIJ Coeffs # sph/cellfluid", "\n1 1 1000 20000000 123000 0.070000000000000007\n")])
def test_write_data_round_trip(lmp_factory, tmp_path, pairs: str, header: str, line: str) -> None:
    """write_data keeps the per-type coefficients (pair ij: the like pairs only, no mixing);
    reading them back gives the same forces."""
    fl = Fluid(PT=123e3, mu=0.07)
    lmp = lmp_factory()
    # a per-type mass (unused: rmass wins) so that write_data's Masses section can be read back
    for c in lattice(fl, 8, rho=1000.3) + ["mass 1 1.0", f"displace_atoms all random {0.05 * fl.dx!r} {0.05 * fl.dx!r} 0 5 units box",
                                        "run 0", f"write_data {tmp_path / 'f.data'} pair {pairs}"]:
        lmp.command(c)
    f_ref = _by_id(lmp, "f")
    text = (tmp_path / "f.data").read_text()
    assert header in text and line in text
    lmp2 = lmp_factory()
    for c in ["units si", "dimension 2", "boundary p p p", "atom_style atomic", "atom_modify map array",
              "newton on", "comm_modify vel yes", "fix cp all property/atom rmass d_rho ghost yes",
              f"pair_style sph/cellfluid {fl.h!r} {fl.Z!r} hmax {fl.h!r}",
              f"read_data {tmp_path / 'f.data'} fix cp NULL cp", f"neighbor {0.3 * fl.dx!r} bin", "run 0"]:
        lmp2.command(c)
    np.testing.assert_allclose(_by_id(lmp2, "f"), f_ref, rtol=0, atol=1e-12 * np.max(np.abs(f_ref)))
    assert np.max(np.abs(f_ref)) > 0


def _moving_lattice(lmp_factory, fl: Fluid):
    """An 8 x 8 lattice, displaced, with random velocities (so that mu matters), after 'run 0'."""
    lmp = lmp_factory()
    for c in lattice(fl, 8, rho=1000.3) + ["mass 1 1.0",
                                           f"displace_atoms all random {0.05 * fl.dx!r} {0.05 * fl.dx!r} 0 5 units box"]:
        lmp.command(c)
    nl = lmp.extract_global("nlocal")
    v = lmp.numpy.extract_atom("v")
    v[:nl, :2] = 1e-2 * np.random.default_rng(3).standard_normal((nl, 2))
    lmp.command("run 0")
    return lmp


def restarted(lmp_factory, lmp, fl: Fluid, path):
    """A new instance read from ``lmp``'s restart file at ``path``, after 'run 0' (the lattice
    decks' property/atom and neighbour settings given again: they are not in restart files)."""
    lmp.command(f"write_restart {path}")
    lmp2 = lmp_factory()
    for c in [f"read_restart {path}", "fix cp all property/atom rmass d_rho ghost yes",
              f"neighbor {0.3 * fl.dx!r} bin", "comm_modify vel yes", "run 0"]:
        lmp2.command(c)
    return lmp2


def test_restart_round_trip(lmp_factory, tmp_path) -> None:
    """A restart file keeps h, Z, hmax and the per-type coefficients: the same forces to the bit."""
    fl = Fluid(PT=-40e3, mu=0.13, hmax_ratio=1.2)
    lmp = _moving_lattice(lmp_factory, fl)
    f_ref = _by_id(lmp, "f")
    lmp2 = restarted(lmp_factory, lmp, fl, tmp_path / "f.restart")
    np.testing.assert_array_equal(_by_id(lmp2, "f"), f_ref)
    assert np.max(np.abs(f_ref)) > 0
    # the restarted pair writes the coefficients it was given
    lmp2.command(f"write_data {tmp_path / 'r.data'} pair ii")
    assert "\n1 1000 20000000 -40000 0.13\n" in (tmp_path / "r.data").read_text()


def test_three_dimensions_is_an_error(tmp_path) -> None:
    """The kernel (Eq. 11) and the pair loop are 2-D: a 3-D run stops with an ERROR naming the dimension."""
    from helpers import lmp_error, run_lmp

    deck = tmp_path / "in.3d"
    deck.write_text("\n".join([
        "units si", "dimension 3", "boundary p p p", "atom_style atomic", "atom_modify map array",
        "comm_modify vel yes", "region box block 0 1e-4 0 1e-4 0 1e-4", "create_box 1 box",
        "create_atoms 1 single 5e-5 5e-5 5e-5 units box",
        "fix cp all property/atom rmass d_rho ghost yes", "set type 1 mass 1e-12", "set type 1 d_rho 1000",
        "pair_style sph/cellfluid 1.3e-5 1e-4", "pair_coeff 1 1 1000 2e9 0 1e-3", "run 0"]) + "\n")
    proc = run_lmp(deck, check=False, cwd=tmp_path)
    assert proc.returncode != 0
    assert "2-D model: dimension = 3" in lmp_error(proc)
