"""The cell fluid on 1 and 2 MPI ranks, and across write_restart/read_restart."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cellsph.model.builder import CellSpec, build_cell, write_data
from helpers import INPUTS, run_lmp
from fluid_decks import frozen_cell, write_deck

# a moving fluid (free surface at P_T, no wall forces) with every part of the fix switched on:
# mass transfer (Pi off the turgor so mass flows), a ramped cell height, adaptive h
FIX = ("fix fl fluid cellfluid/drying geometry geo transfer 2.5e-5 -150e3 "
       "z variable v_zz h adapt ${h0} ${D0}")
ZRAMP = "variable zz equal ${Z0}*(1.0+1e-4*step)"
DUMP = "write_dump fluid custom {out} id x y vx vy fx fy d_rho mass d_pressure modify sort id format float %.17g"
THERMO = ["thermo_style custom step f_fl[1] f_fl[2] f_fl[3] f_fl[4] f_fl[5] f_fl[6] f_fl[7]",
          "thermo_modify format float %.17g", "thermo 10"]


def _read_dump(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    return np.array([[float(t) for t in l.split()] for l in lines[k:]])


@pytest.fixture(scope="module")
def cell(tmp_path_factory) -> Path:
    return write_data(build_cell(CellSpec(n_w=60)), tmp_path_factory.mktemp("cellpr") / "cell60.data")


def _dynamics() -> list[str]:
    return [ZRAMP, "fix pout all property/atom d_pressure", "fix nve fluid nve", FIX, "fix 2d all enforce2d", *THERMO]


def test_one_and_two_ranks_agree(tmp_path, cell) -> None:
    out = {}
    for n in (1, 2):
        deck = write_deck(tmp_path / f"p{n}.lmp", frozen_cell(cell, 60) + _dynamics() + [
            "run 60", DUMP.format(out=tmp_path / f"p{n}.dump")])
        run_lmp(deck, nprocs=n)
        out[n] = _read_dump(tmp_path / f"p{n}.dump")
    a, b = out[1], out[2]
    assert a.shape == b.shape and a.shape[0] == build_cell(CellSpec(n_w=60)).n_fluid
    np.testing.assert_array_equal(a[:, 0], b[:, 0])
    for col in range(1, a.shape[1]):
        scale = np.max(np.abs(a[:, col]))
        np.testing.assert_allclose(b[:, col], a[:, col], rtol=0, atol=1e-10 * scale, err_msg=f"column {col}")
    # the run did something: mass moved, the fluid moved, the pressures differ
    assert np.ptp(a[:, 8]) > 0 and np.max(np.abs(a[:, 3])) > 0 and np.ptp(a[:, 9]) > 0


def test_newton_off_on_two_ranks_agrees(tmp_path, cell) -> None:
    """newton off (no reverse communication of forces and density rates) on 2 ranks gives the
    state of newton on, 1 rank: positions, velocities, forces, densities, masses and pressures."""
    from wall_helpers import cell_setup_newton
    setup = str(cell_setup_newton(tmp_path / "setup.lmp", "off"))
    out = {}
    for newton, n in (("on", 1), ("off", 2)):
        cmds = frozen_cell(cell, 60)
        if newton == "off":
            cmds = [c.replace(str(INPUTS / "cell_setup.lmp"), setup) for c in cmds]
            assert any(setup in c for c in cmds)
        deck = write_deck(tmp_path / f"{newton}.lmp", cmds + _dynamics() + [
            "run 60", DUMP.format(out=tmp_path / f"{newton}.dump")])
        proc = run_lmp(deck, nprocs=n)
        out[newton] = (_read_dump(tmp_path / f"{newton}.dump"),
                       [l for l in proc.stdout.splitlines() if l.strip().startswith("60 ")][-1])
    a, b = out["on"][0], out["off"][0]
    np.testing.assert_array_equal(a[:, 0], b[:, 0])
    for col in range(1, a.shape[1]):
        scale = np.max(np.abs(a[:, col]))
        assert scale > 0
        np.testing.assert_allclose(b[:, col], a[:, col], rtol=0, atol=1e-10 * scale, err_msg=f"column {col}")
    # the fix's global values (mass, X/X0, Z, h, dM/dt, mean P, A_c) at the last step
    np.testing.assert_allclose(np.array(out["off"][1].split(), float), np.array(out["on"][1].split(), float),
                               rtol=1e-10)


def _restart_decks(tmp_path: Path, cell: Path) -> tuple[Path, Path]:
    first = write_deck(tmp_path / "first.lmp", frozen_cell(cell, 60) + _dynamics() + [
        "run 30", f"write_restart {tmp_path / 'state.restart'}", "run 30",
        DUMP.format(out=tmp_path / "continued.dump")])
    resumed = write_deck(tmp_path / "resumed.lmp", [
        "variable nw index 60", "include inputs/params.lmp",
        f"read_restart {tmp_path / 'state.restart'}",
        "fix cellprops all property/atom rmass d_rho ghost yes",
        "neighbor $(0.3*v_x0) bin", "neigh_modify every 1 delay 0 check yes", "comm_modify vel yes",
        "compute geo wall cell/geometry fluid",
        # pair hybrid keeps no pair_coeff map in a restart: give the pair again, with the
        # start values of h and Z; the fix puts the restart's Z and h back into it
        *[c for c in frozen_cell(cell, 60) if c.startswith("pair_")],
        *_dynamics(), "run 30", DUMP.format(out=tmp_path / "resumed.dump")])
    return first, resumed


@pytest.mark.parametrize("nprocs", [1, 2])
def test_restart_continues_bit_for_bit(tmp_path, cell, nprocs: int) -> None:
    """run 30 + write_restart + run 30  ==  read_restart + run 30, to the last bit.

    Both continuations start with LAMMPS' setup(), which re-evaluates the forces with the
    full-step velocities; an uninterrupted 'run 60' uses half-step velocities at step 30 in the
    viscous force and the continuity rate, so its positions differ by ~1e-7 x0 after 30 more steps (checked below)."""
    first, resumed = _restart_decks(tmp_path, cell)
    p1 = run_lmp(first, nprocs=nprocs)
    p2 = run_lmp(resumed, nprocs=nprocs)
    a = (tmp_path / "continued.dump").read_text().split("ITEM: ATOMS")[1]
    b = (tmp_path / "resumed.dump").read_text().split("ITEM: ATOMS")[1]
    assert a == b
    # the fix's global state (mass, X/X0, Z, h, rate, mean P, A_c) at the last step as well
    last = lambda p: [l for l in p.stdout.splitlines() if l.strip().startswith("60 ")][-1]
    assert last(p1) == last(p2)

    straight = write_deck(tmp_path / "straight.lmp", frozen_cell(cell, 60) + _dynamics() + [
        "run 60", DUMP.format(out=tmp_path / "straight.dump")])
    run_lmp(straight, nprocs=nprocs)
    s = _read_dump(tmp_path / "straight.dump")
    c = _read_dump(tmp_path / "continued.dump")
    assert not np.array_equal(s[:, 3], c[:, 3])
    x0 = CellSpec(n_w=60).x0
    np.testing.assert_allclose(s[:, 1:3], c[:, 1:3], rtol=0, atol=1e-6 * x0)
