"""The dryness-state decks, short and coarse (n_w = 40): invariants of the coupled model.

The full-resolution steady runs are the runner's job (cellsph-run-states); these check that
the decks run on 1 and 2 ranks, conserve what they must, keep the fluid inside an uncrossed
wall, resume from restart files, and move the cell the way the physics says.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cellsph.measure.table import measure_dump
from helpers import INPUTS, REPO, run_lmp, run_state, whole_and_resumed

M0 = 1000.0 * math.pi * (75e-6) ** 2 * 100e-6
DATA40 = REPO / "inputs" / "data" / "cell_nw40.data"


def final_frame(f: dict) -> dict:
    return measure_dump(f["outdir"] / "final.lammpstrj", DATA40, quiet=True)[-1]


def test_fresh_inflates_round_and_takes_up_water(tmp_path) -> None:
    f = run_state(tmp_path, "fresh", maxsteps=20000)
    assert f["step"] == 20000 and f["steady"] == 0          # far from steady this early
    assert all(math.isfinite(v) for v in f.values() if isinstance(v, float))
    g = final_frame(f)
    assert g["n_wall"] == 40 and g["n_fluid"] == 127
    assert g["n_outside"] == 0 and g["n_self_intersections"] == 0
    assert f["R"] > 0.99                                     # turgid: stays round
    assert 1.01 < f["D"] / 150e-6 < 1.06                     # inflates by a few per cent
    assert f["mass"] > 1.05 * M0                             # water flowed in (Eq. 17; 1.10 M0 when steady)
    assert 140e3 < f["Pmean"] < 230e3                        # pressure recovers towards P_T
    # the wall height follows the wall: alpha*lambda ~ 1 + (lambda - 1)/40 near lambda = 1
    lam = f["stretch"]
    assert f["Z"] / 100e-6 - 1 == pytest.approx((lam - 1) * 0.025, rel=0.25)


def test_stage2_ramp_reaches_target_mass_inside_an_uncrossed_wall(tmp_path) -> None:
    from cellsph.measure.io import thermo_series

    f = run_state(tmp_path, "moisture_060", rampsteps=12000, maxsteps=16000, thermoevery=500)
    assert f["mass"] == pytest.approx(0.6 * M0, rel=1e-9)   # within 1 %: the ramp holds it exactly
    g = final_frame(f)
    assert g["n_outside"] == 0 and g["n_self_intersections"] == 0
    # the cell shrank: the fluid pulls the wall in (after this 24 us ramp A/A0 = 0.96 with the segment
    # contacts, 0.86 with the point contacts, whose attraction about r0 = 1.15 x0 is stronger at a given r)
    assert f["A"] / (math.pi * 75e-6**2) < 0.98
    assert g["P_m"] / (2 * math.pi * 75e-6) == pytest.approx(1.0, abs=0.05)  # perimeter kept
    # no tensile blow-up: this fast ramp (12 us) sets the cell breathing, with the mean pressure
    # swinging by about +-0.6 MPa; a jump of the mass to 0.6 M0 at rho = 0.6 rho0 gives -19 MPa
    p = thermo_series(f["outdir"] / "log.lammps").column("v_Pm")
    assert len(p) == 33 and np.abs(p).max() < 1e6


def _fluid_of_final_dump(f: dict) -> dict[str, np.ndarray]:
    lines = (f["outdir"] / "final.lammpstrj").read_text().split("ITEM: ATOMS")[1].splitlines()
    cols = lines[0].split()
    rows = np.array([l.split() for l in lines[1:]], float)
    fluid = rows[:, cols.index("type")] == 1
    return {c: rows[fluid, cols.index(c)] for c in ("mass", "d_rho", "d_pressure")}


def test_stage2_transfer_beside_the_ramp(tmp_path) -> None:
    """-var s2transfer yes from the built cell: Eq. 17 with Pi = 0 on during the ramp.  The total follows the ramp as
    without it (the transfer's net is taken off again); what remains moves mass between particles,
    from high to low pressure, so the pressure field is far less spread and less negative.  (The mean
    pressure of this fast ramp swings with the cell's breathing, by +-0.3 MPa, with or without it.)"""
    from cellsph.measure.io import thermo_series

    # a fast ramp: strong tension; from the built cell (start cold), where s2transfer auto is no
    run = dict(nprocs=1, rampsteps=6000, maxsteps=3000, thermoevery=500, start="cold")
    off = run_state(tmp_path, "moisture_060", **run)
    on = run_state(tmp_path / "on", "moisture_060", s2transfer="yes", **run)
    assert "transfer 2.5e-6 0 share particle ramp 0.6 6000" in (on["outdir"] / "log.lammps").read_text()
    assert "transfer no ramp 0.6 6000" in (off["outdir"] / "log.lammps").read_text()
    for f in (off, on):
        th = thermo_series(f["outdir"] / "log.lammps")
        step, mass = th.column("Step"), th.column("f_fl[1]")
        assert len(step) == 7
        np.testing.assert_allclose(mass, M0 * (1 - 0.4 * step / 6000), rtol=1e-9)   # the ramp's schedule
    assert on["mass"] == pytest.approx(off["mass"], rel=1e-11)
    assert on["mass"] == pytest.approx(0.8 * M0, rel=1e-9)
    a, b = _fluid_of_final_dump(off), _fluid_of_final_dump(on)
    # the built masses (the shipped cell's, id order): the particles' volumes differ by design
    from cellsph.model.builder import FLUID_TYPE, CellSpec, build_cell
    cell = build_cell(CellSpec(n_w=40, jitter=0.01))
    m0 = cell.mass[cell.types == FLUID_TYPE]
    ra, rb = a["mass"] / m0, b["mass"] / m0
    assert ra.std() < 1e-10 * ra.mean()       # the ramp alone scales every mass alike (the dump has 12 digits)
    assert rb.std() > 1e-3 * rb.mean()                           # the transfer moved mass between them
    assert b["mass"].sum() == pytest.approx(a["mass"].sum(), rel=1e-11)
    pa, pb = a["d_pressure"], b["d_pressure"]
    assert pb.std() < 0.25 * pa.std()
    assert pb.min() > 0.25 * pa.min() and pa.min() < -300e3


def test_same_cell_on_one_and_two_ranks(tmp_path) -> None:
    f1 = run_state(tmp_path, "fresh", nprocs=1, maxsteps=3000)
    f2 = run_state(tmp_path, "fresh", nprocs=2, maxsteps=3000)
    for k in ("A", "P", "D", "R", "mass", "Pmean", "Z", "stretch", "loadfw", "loadvm", "Pvir", "cerrmean"):
        assert f2[k] == pytest.approx(f1[k], rel=1e-8), k


def test_resume_from_restart_continues_the_run(tmp_path) -> None:
    whole, part, resumed = whole_and_resumed(tmp_path)
    assert part["step"] == 2000 and resumed["step"] == 4000
    # the deck runs in segments ending on restart steps: a resumed run repeats the whole one exactly
    assert (resumed["outdir"] / "final.txt").read_text() == (whole["outdir"] / "final.txt").read_text()
    assert (resumed["outdir"] / "final.data").read_bytes() == (whole["outdir"] / "final.data").read_bytes()


def test_missing_data_file_names_the_command_that_makes_it(tmp_path) -> None:
    proc = run_lmp(INPUTS / "fresh.lmp", {"nw": 60, "outdir": tmp_path / "o"}, check=False)
    assert proc.returncode != 0
    line = next(l for l in proc.stdout.splitlines() if l.startswith("ERROR"))
    assert "inputs/data/cell_nw60.data does not exist" in line
    assert "cellsph-build-cell -o inputs/data/cell_nw60.data --nw 60" in line


@pytest.mark.parametrize("dt, warned", [(1e-9, False), (4e-9, False), (6e-9, True), (1e-6, True)])
def test_time_step_past_the_stability_limit_is_warned_at_setup(tmp_path, dt, warned) -> None:
    proc = run_lmp(INPUTS / "fresh.lmp", {"nw": 100, "dt": dt, "maxsteps": 0, "outdir": tmp_path / "o"})
    lines = [l for l in proc.stdout.splitlines() if "stability limit" in l]
    assert bool(lines) == warned
    if warned:
        # the limit: 0.25 h/c with c = sqrt(7 K / rho0) and h = 1.3 x0 at n_w = 100, times the
        # Young-Laplace stretch of 200 kPa the fresh cell starts at (start stretched)
        from cellsph.model.wall import young_laplace_stretch

        x0 = 2 * 75e-6 * math.sin(math.pi / 100)
        limit = 0.25 * 1.3 * x0 * young_laplace_stretch(200e3) / math.sqrt(7 * 20e6 / 1000.0)
        assert f"stability limit {limit:.3g} s" in lines[0]
        assert len(lines) == 1                              # once, not once per run segment


@pytest.mark.parametrize("state,nw,extra,dt,steps", [
    ("turgor_150", 40, {}, 4e-9, 1500), ("moisture_080", 40, {}, 4e-9, 1500),
    ("moisture_080", 40, {"start": "cold"}, 1e-9, 6000), ("turgor_150", 160, {}, 2.45574811421e-09, 2443),
    ("moisture_080", 100, {}, 3.51402834661e-09, 1707), ("moisture_020", 100, {}, 1.7570141733e-09, 3415)])
def test_guard_is_a_model_time_over_the_decks_step(tmp_path, state: str, nw: int, extra: dict, dt: float,
                                                     steps: int) -> None:
    """maxtime 6 us: 1500 steps of a stage-1 deck at n_w = 40 (dtstage1 auto: dtstage1max = 4e-9 s), 2443 at
    n_w = 160 (0.24 h0/c = 2.456e-9 s); 1500 of a flaccid stage-2 deck at n_w = 40 (dtstage2 auto: dtstage2max
    = 4e-9 s), 1707 and 3415 of X/X0 = 0.8 and 0.2 at n_w = 100 (0.24 h0 sqrt(X/X0)/c = 3.514e-9 and
    1.757e-9 s), 6000 of a stage-2 deck started cold
    (1e-9 s); the Python rule (cellsph.model.params.deck_dt, run_steps) gives the same step and counts, and
    the checks come every 2 us."""
    from cellsph.model.params import deck_dt, deck_stage, deck_xfrac, run_steps

    var = {"nw": str(nw), **extra}
    stage, xfrac = deck_stage(INPUTS / f"{state}.lmp"), deck_xfrac(INPUTS / f"{state}.lmp")
    if nw > 40:    # the step alone (the deck's timestep line), not a run of the fine cell
        data = INPUTS / "data" / f"cell_nw{nw}.data"
        if not data.is_file():
            from cellsph.model.builder import CellSpec, build_cell, write_data

            data = write_data(build_cell(CellSpec(n_w=nw, jitter=0.01)), tmp_path / "cell.data")
        run_lmp(INPUTS / f"{state}.lmp", {**var, "datafile": data, "maxsteps": 0, "outdir": tmp_path / "o"})
        log = (tmp_path / "o" / "log.lammps").read_text().splitlines()
        printed = [l for l in log if l.startswith("timestep") and "$" not in l][0]
        assert float(printed.split()[1]) == dt == deck_dt(var, stage, xfrac)
        assert run_steps("maxsteps", {**var, "maxtime": "6e-6"}, stage, xfrac) == steps
        return
    f = run_state(tmp_path, state, nprocs=1, maxtime=6e-6, restartevery=3000, **var)
    assert f["step"] == steps == run_steps("maxsteps", {**var, "maxtime": "6e-6"}, stage, xfrac)
    assert deck_dt(var, stage, xfrac) == dt and float(f["time"]) == pytest.approx(6e-6, rel=1e-12)
    checks = [int(l.split()[3]) for l in (f["outdir"] / "steady.txt").read_text().splitlines() if l.startswith("steady")]
    assert checks[1] - checks[0] == run_steps("check", var, stage, xfrac) == round(2e-6 / dt)


def test_consistency_error_over_the_window_and_virial_pressure(tmp_path) -> None:
    from cellsph.measure.io import thermo_series

    f = run_state(tmp_path, "fresh", nprocs=1, maxsteps=20000, thermoevery=2000, restartevery=20000,
                  check=2000)                                                      # window 10: the last 10 rows
    cerr = thermo_series(f["outdir"] / "log.lammps").column("v_cerr")[-10:]        # the window's samples
    assert f["cerrmean"] == pytest.approx(cerr.mean(), rel=1e-7)
    assert f["cerrstd"] == pytest.approx(cerr.std(), rel=1e-6)
    assert f["cerrstd"] > 0.0
    # the virial pressure: the order of the EOS mean, below it (boundary particles lack neighbours)
    assert 0.5 * f["Pmean"] < f["Pvir"] < f["Pmean"]


def test_wall_load_split_carries_the_wall_tension(tmp_path) -> None:
    f = run_state(tmp_path, "fresh", nprocs=2, maxsteps=20000)
    # a round cell (the decks' virtual segment): the fluid pushes through the wall elements, its pairs with
    # the wall particles only pull (their attraction beyond r0, a small share), no wall-wall
    assert f["loadvm"] > 0 and -0.01 * f["loadvm"] < f["loadfw"] < 0 and f["loadww"] == 0
    # the ring's equilibrium: the outward load over 2 pi is its hoop tension (to the ring's motion)
    assert f["loadfw"] + f["loadvm"] == pytest.approx(f["tension"], rel=0.02)
    assert f["PrZ"] == pytest.approx(f["Pmean"] * 0.5 * f["D"] * f["Z"], rel=1e-8)


@pytest.mark.parametrize("scale", ["yes", "no"])
def test_contact_strengths_scale_with_x0_squared(tmp_path, scale: str) -> None:
    """contactscale yes (the default): the fluid-wall f0_rf and f0_a are Table 1's times
    (sin(pi/n_w)/sin(pi/100))^2, i.e. x0^2 against n_w = 100 (6.24 at n_w = 40); no: Table 1's."""
    run_lmp(INPUTS / "fresh.lmp", {"nw": 40, "maxsteps": 0, "contactscale": scale, "outdir": tmp_path / "o"})
    log = (tmp_path / "o" / "log.lammps").read_text().splitlines()
    line = [l for l in log if l.startswith("pair_coeff") and "1 2 cellwall/lj" in l and "$" not in l][-1]
    f0rf, f0a = (float(t) for t in line.split()[4:6])
    ratio = (math.sin(math.pi / 40) / math.sin(math.pi / 100)) ** 2 if scale == "yes" else 1.0
    assert f0rf == pytest.approx(1e-12 * ratio, rel=1e-12) and f0a == pytest.approx(2e-12 * ratio, rel=1e-12)
    assert scale == "no" or ratio == pytest.approx(6.24, abs=0.01)


def _dump_rows(path: Path) -> dict[str, np.ndarray]:
    lines = path.read_text().split("ITEM: ATOMS")[1].splitlines()
    cols = lines[0].split()
    rows = np.array([l.split() for l in lines[1:]], float)
    return {c: rows[:, k] for k, c in enumerate(cols)}


@pytest.mark.parametrize("pt", [200e3, 50e3])
def test_stretched_start_puts_the_wall_at_its_young_laplace_tension(tmp_path, pt: float) -> None:
    """start stretched (default): at step 0 the wall and fluid are the built cell scaled about its centre by
    the Young-Laplace stretch of P_T (solved independently in Python), the fluid masses by lam^2 (area)
    times alpha lam (the height Z the wall gives) at rho0, so the fluid is at P_T and the wall's element
    tension already equals the hoop tension P_T (lam R0) Z0 of Eq. 2-3."""
    from cellsph.model.wall import alpha, young_laplace_stretch

    lam = young_laplace_stretch(pt)
    cold = run_state(tmp_path / "cold", "fresh", nprocs=1, maxsteps=0, start="cold", PT=pt)
    hot = run_state(tmp_path / "hot", "fresh", nprocs=1, maxsteps=0, PT=pt)
    assert cold["stretch"] == pytest.approx(1.0, abs=1e-12)
    assert hot["stretch"] == pytest.approx(lam, rel=1e-11)         # final.txt: 12 digits
    assert hot["tension"] == pytest.approx(pt * lam * 75e-6 * 100e-6, rel=1e-9)
    a, b = _dump_rows(cold["outdir"] / "final.lammpstrj"), _dump_rows(hot["outdir"] / "final.lammpstrj")
    wall = a["type"] == 2
    cx, cy = a["x"][wall].mean(), a["y"][wall].mean()
    np.testing.assert_allclose(b["x"] - cx, lam * (a["x"] - cx), rtol=0, atol=1e-11 * 75e-6)   # dump: 12 digits
    np.testing.assert_allclose(b["y"] - cy, lam * (a["y"] - cy), rtol=0, atol=1e-11 * 75e-6)   # dump: 12 digits
    fl = a["type"] == 1
    hs = alpha(lam) * lam                                      # Z / Z0 of the stretched wall
    np.testing.assert_allclose(b["mass"][fl], lam**2 * hs * a["mass"][fl], rtol=1e-11)
    assert hot["Z"] == pytest.approx(100e-6 * hs, rel=1e-11) and hot["h"] == pytest.approx(lam * cold["h"], rel=1e-11)
    np.testing.assert_array_equal(b["mass"][wall], a["mass"][wall])
    np.testing.assert_array_equal(b["d_rho"], a["d_rho"])
    assert hot["Pmean"] == pytest.approx(pt, rel=1e-9)        # the fluid at rho0: its pressure is P_T


def test_start_stretched_leaves_an_unpressurised_cell_as_built(tmp_path) -> None:
    cold = run_state(tmp_path / "cold", "turgor_000", nprocs=1, maxsteps=0, start="cold")
    hot = run_state(tmp_path / "hot", "turgor_000", nprocs=1, maxsteps=0)
    assert (hot["outdir"] / "final.lammpstrj").read_text() == (cold["outdir"] / "final.lammpstrj").read_text()


def _logged(outdir: Path, command: str) -> str:
    """The last echoed (fully substituted) ``command`` line of a deck's log."""
    lines = [l for l in (outdir / "log.lammps").read_text().splitlines() if l.startswith(command) and "$" not in l]
    return lines[-1]


def test_stage2_starts_from_the_flaccid_cell(tmp_path) -> None:
    """start stretched (default) of a stage-2 deck: the fluid alone drawn in about the wall's centre by
    s = (R0 - r0fw) / (R0 - eps0), so the builder's outermost ring (at R0 - eps0) stands r0fw = x0 from
    the wall line where the contact exerts no force; its masses x s^2 at the same density; the wall as
    built.  Its step is min(dtstage2max, dtcfl h0 sqrt(X/X0) / c) (the Python mirror
    cellsph.model.params.deck_dt), the ramp lasts ramptime = 0.4 ms in that step, and Eq. 17 acts beside it
    (s2transfer auto = yes).  start cold: the built cell at Table 1's 1e-9 s, no transfer, 400 000 ramp steps."""
    from cellsph.model.params import deck_dt

    cold = run_state(tmp_path / "cold", "moisture_060", nprocs=1, maxsteps=0, start="cold")
    hot = run_state(tmp_path / "hot", "moisture_060", nprocs=1, maxsteps=0)
    a, b = _dump_rows(cold["outdir"] / "final.lammpstrj"), _dump_rows(hot["outdir"] / "final.lammpstrj")
    wall, fl = a["type"] == 2, a["type"] == 1
    x0 = 150e-6 * math.sin(math.pi / 40)
    s = (75e-6 - 1.0 * x0) / (75e-6 - 0.5 * x0)
    cx, cy = a["x"][wall].mean(), a["y"][wall].mean()
    np.testing.assert_array_equal(b["x"][wall], a["x"][wall])
    np.testing.assert_array_equal(b["y"][wall], a["y"][wall])
    np.testing.assert_allclose(b["x"][fl] - cx, s * (a["x"][fl] - cx), rtol=0, atol=1e-11 * 75e-6)   # dump: 12 digits
    np.testing.assert_allclose(b["y"][fl] - cy, s * (a["y"][fl] - cy), rtol=0, atol=1e-11 * 75e-6)
    np.testing.assert_allclose(b["mass"][fl], s**2 * a["mass"][fl], rtol=1e-11)
    np.testing.assert_array_equal(b["d_rho"], a["d_rho"])
    r = np.hypot(b["x"][fl] - cx, b["y"][fl] - cy)
    assert r.max() == pytest.approx(75e-6 - 1.0 * x0, abs=0.02 * x0)    # the outermost ring (jitter 0.01 x0)
    assert hot["mass"] == pytest.approx(s**2 * cold["mass"], rel=1e-11)
    c = math.sqrt(7 * 20e6 / 1000.0)
    dt = min(4e-9, 0.24 * 1.3 * x0 * math.sqrt(0.6) / c)
    assert float(_logged(hot["outdir"], "timestep").split()[1]) == pytest.approx(dt, rel=1e-11)
    assert float(_logged(hot["outdir"], "timestep").split()[1]) == deck_dt({"nw": "40"}, 2, 0.6)
    assert float(_logged(cold["outdir"], "timestep").split()[1]) == 1e-9 == deck_dt({"nw": "40", "start": "cold"}, 2, 0.6)
    fix_hot, fix_cold = _logged(hot["outdir"], "fix             fl"), _logged(cold["outdir"], "fix             fl")
    assert "transfer 2.5e-6 0 " in fix_hot and "transfer no " in fix_cold
    assert f"ramp 0.6 {round(4e-4 / deck_dt({'nw': '40'}, 2, 0.6))} " in fix_hot and "ramp 0.6 400000 " in fix_cold


def test_flaccid_start_needs_the_contact_beyond_the_built_gap(tmp_path) -> None:
    proc = run_lmp(INPUTS / "moisture_060.lmp", {"nw": 40, "maxsteps": 0, "outdir": tmp_path / "o", "r0fwratio": 0.4},
                   check=False)
    assert proc.returncode != 0
    assert any(l.startswith("ERROR") and "r0fwratio = 0.4 must exceed eps0ratio = 0.5" in l for l in proc.stdout.splitlines())


@pytest.mark.parametrize("var, text", [({"start": "warm"}, "start = warm must be stretched or cold"),
                                       ({"PT": "2e7"}, "P_T = 2e7 Pa is beyond what the wall can hold")])
def test_bad_start_is_an_error(tmp_path, var: dict, text: str) -> None:
    proc = run_lmp(INPUTS / "fresh.lmp", {"nw": 40, "maxsteps": 0, "outdir": tmp_path / "o", **var}, check=False)
    assert proc.returncode != 0
    assert any(l.startswith("ERROR") and text in l for l in proc.stdout.splitlines())


def _pair_hmax(outdir: Path) -> tuple[float, float]:
    """(h, hmax) of pair sph/cellfluid as the deck set them (the echoed pair_style line of the log)."""
    import re
    lines = [l for l in (outdir / "log.lammps").read_text().splitlines() if l.startswith("pair_style")
             and "sph/cellfluid" in l and "${" not in l]
    m = re.search(r"sph/cellfluid (\S+) \S+ hmax (\S+)", lines[-1])
    return float(m.group(1)), float(m.group(2))


@pytest.mark.parametrize("deck,var,expect", [
    ("fresh", {}, "lam"),                          # stage 1: h starts stretched and stays there
    ("fresh", {"start": "cold"}, "lam"),           # cold: h grows to the same bound
    ("moisture_020", {}, "h0"),                    # stage 2: P_T = 0, lam = 1
    ("fresh", {"hmaxratio": 1.2}, "ratio")])       # a number > 0 is the bound / h0, as before
def test_neighbour_bound_follows_the_state(tmp_path, deck: str, var: dict, expect: str) -> None:
    """hmaxratio 0 (auto, the default): hmax = hmaxmargin x the largest h the state can reach, h0 x its Young-Laplace
    stretch (Eq. 12: h = h0 D/D0) or its start, whichever is larger; a number keeps hmax = number x h0."""
    from cellsph.model.wall import young_laplace_stretch

    out = run_state(tmp_path, deck, nprocs=1, maxsteps=0, **var)["outdir"]
    h, hmax = _pair_hmax(out)
    h0 = 1.3 * 150e-6 * math.sin(math.pi / 40)
    want = {"lam": 1.05 * young_laplace_stretch(200e3) * h0, "h0": 1.05 * h0, "ratio": 1.2 * h0}[expect]
    assert hmax == pytest.approx(want, rel=1e-12)
    assert hmax >= h


@pytest.mark.parametrize("var,expected", [({}, "yes"), ({"start": "cold"}, "no"), ({"cells": "yes"}, "yes"),
                                          ({"cells": "yes", "s2transfer": "no"}, "no"),
                                          ({"start": "stretched", "s2transfer": "no"}, "no")])
def test_s2transfer_auto_as_the_decks_resolve_it(lmp_factory, var: dict, expected: str) -> None:
    """s2transfer auto: Eq. 17 beside the stage-2 ramp with the flaccid start and in every tissue (which
    starts cold), not from the single cell as built; params.lmp and the Python mirror agree."""
    from cellsph.model.params import s2transfer

    lmp = lmp_factory()
    for k, v in var.items():
        lmp.command(f"variable {k} index {v}")
    lmp.command(f"include {INPUTS / 'params.lmp'}")
    assert lmp.extract_variable("s2transfer") == expected == s2transfer(var)
