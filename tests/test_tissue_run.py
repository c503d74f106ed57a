"""Tissue runs (the state decks with -var cells yes): the one-cell tissue is the single cell, 1 and 2
ranks agree, a resumed run repeats the whole one, every cell keeps its fluid and its mass target, the
lamella spring's force is its energy's derivative."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cellsph.measure.geometry import points_inside
from cellsph.model import tissue as T
from cellsph.model.builder import CellSpec
from helpers import INPUTS, run_lmp, run_state

NW = 40


@pytest.fixture(scope="module")
def tissue7(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("tissue") / "t7.data"
    return T.write_data(T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=NW, jitter=0.01), rings=1)), path)


def _state_commands(datafile: Path, cells: str) -> list[str]:
    """params + setup + the forces and fixes of the fresh state (cold start), in-process."""
    return [f"variable cells index {cells}", f"variable nw index {NW}", f"variable datafile string {datafile}",
            "variable PT index 200e3", "variable Pi index -200e3", "variable transfer index yes",
            "variable start index cold", f"include {INPUTS / 'params.lmp'}", f"include {INPUTS / 'cell_setup.lmp'}",
            f"include {INPUTS / 'cell_forces.lmp'}"]


def _forces(lmp) -> np.ndarray:
    ids = np.asarray(lmp.numpy.extract_atom("id")).ravel()
    f = np.asarray(lmp.numpy.extract_atom("f"))[:, :2]
    return f[np.argsort(ids)].copy()


def test_one_cell_tissue_equals_the_single_cell(tmp_path: Path, lmp_factory) -> None:
    """The same cell as a one-cell tissue (every style per molecule, hybrid bonds with the lamella type)
    and as the single cell: the same forces at the start and after 200 steps of the coupled model."""
    one = T.write_data(T.build_tissue(T.TissueSpec(cell=CellSpec(n_w=NW, jitter=0.01), rings=0)),
                       tmp_path / "one.data")
    res = {}
    for cells, data in (("no", INPUTS / "data" / f"cell_nw{NW}.data"), ("yes", one)):
        lmp = lmp_factory()
        for c in _state_commands(data, cells):
            lmp.command(c)
        lmp.command("run 0")
        f0 = _forces(lmp)
        lmp.command("run 200")
        res[cells] = (f0, _forces(lmp), lmp.extract_fix("fl", 0, 1, 3))
    scale0 = np.abs(res["no"][0]).max()
    assert np.abs(res["yes"][0] - res["no"][0]).max() <= 1e-12 * scale0
    scale = np.abs(res["no"][1]).max()
    assert np.abs(res["yes"][1] - res["no"][1]).max() <= 1e-10 * scale
    assert res["yes"][2] == pytest.approx(res["no"][2], rel=1e-12)     # h


def _within_of_another_cell(lmp, itype: int, jtype: int) -> bool:
    """Whether an atom of type itype lies within 2 h0 of an atom of type jtype of another cell."""
    x = np.asarray(lmp.numpy.extract_atom("x"))[:, :2]
    mol = np.asarray(lmp.numpy.extract_atom("molecule")).ravel()
    typ = np.asarray(lmp.numpy.extract_atom("type")).ravel()
    a, b = typ == itype, typ == jtype
    d = np.linalg.norm(x[a][:, None, :] - x[b][None, :, :], axis=2)
    return bool((d[mol[a][:, None] != mol[b][None, :]] < 2.0 * lmp.extract_variable("h0")).any())


def _forces_with(lmp_factory, data: Path, commands: list[str], check=None) -> tuple[np.ndarray, np.ndarray]:
    """The fresh state's forces at the start and after 100 steps of a tissue, with extra commands
    after its set-up (``check(lmp)`` asserted there, before the run)."""
    lmp = lmp_factory()
    for c in _state_commands(data, "yes") + commands:
        lmp.command(c)
    if check is not None:
        assert check(lmp)
    lmp.command("run 0")
    f0 = _forces(lmp)
    lmp.command("run 100")
    return f0, _forces(lmp)


def test_fluid_pairs_of_two_cells_never_interact(tissue7: Path, lmp_factory) -> None:
    """The decks leave the fluid pairs of two cells out of the neighbour list (and sph/cellfluid then
    skips its per-pair molecule test); without that exclusion the list holds such pairs within the
    kernel's support, and the pair style must skip them itself: the same forces, bit for bit."""
    excluded = _forces_with(lmp_factory, tissue7, [])
    # the test can fail: fluid atoms of two cells lie within 2 h of each other
    listed = _forces_with(lmp_factory, tissue7, ["neigh_modify exclude none"],
                          lambda lmp: _within_of_another_cell(lmp, 1, 1))
    assert np.array_equal(excluded[0], listed[0])
    assert np.array_equal(excluded[1], listed[1])


def test_fluid_wall_pairs_of_two_cells_never_interact(tissue7: Path, lmp_factory) -> None:
    """pair cellwall/lj with permolecule: a fluid atom and the wall of another cell are listed (the
    walls of two cells must repel each other, so those pairs stay in the list), sorted past the pairs
    that interact and never visited.  Leaving every pair of two cells out of the list (the 7 cells
    start apart, so no two walls touch yet) must give the same forces, bit for bit."""
    # the test can fail: fluid atoms lie within the fluid-wall cut-off 2 h0 of another cell's wall
    listed = _forces_with(lmp_factory, tissue7, [], lambda lmp: _within_of_another_cell(lmp, 1, 2))
    excluded = _forces_with(lmp_factory, tissue7, ["neigh_modify exclude none",
                                                   "neigh_modify exclude molecule/inter all"])
    assert np.array_equal(listed[0], excluded[0])
    assert np.array_equal(listed[1], excluded[1])


def _cells(out: Path) -> np.ndarray:
    return np.loadtxt(out / "final_cells.txt", comments="#")


def test_seven_cells_one_and_two_ranks_agree(tmp_path: Path, tissue7: Path) -> None:
    r1 = run_state(tmp_path, "fresh", 1, cells="yes", datafile=tissue7, maxsteps=400, restartevery=400)
    r2 = run_state(tmp_path, "fresh", 2, cells="yes", datafile=tissue7, maxsteps=400, restartevery=400)
    c1, c2 = _cells(r1["outdir"]), _cells(r2["outdir"])
    assert c1.shape == (7, 21)
    # per-cell sums over the two ranks' parts: round-off, grown by 400 steps of the coupled dynamics
    assert np.allclose(c2, c1, rtol=1e-9, atol=1e-9 * np.abs(c1).max(axis=0))
    assert r2["A"] == pytest.approx(r1["A"], rel=1e-10)


def test_seven_cells_wallseg_one_and_two_ranks_agree(tmp_path: Path, tissue7: Path) -> None:
    """wallseg yes in a tissue: each wall atom meets the elements of its own and the other cells' walls,
    without those of its lamella partners (exclusions gathered over the ranks): 1 and 2 ranks agree, and
    the run is not the point contacts' run."""
    kw = dict(cells="yes", datafile=tissue7, maxsteps=400, restartevery=400)
    r1 = run_state(tmp_path, "fresh", 1, wallseg="yes", **kw)
    r2 = run_state(tmp_path, "fresh", 2, wallseg="yes", **kw)
    point = run_state(tmp_path / "point", "fresh", 1, **kw)
    c1, c2, cp = _cells(r1["outdir"]), _cells(r2["outdir"]), _cells(point["outdir"])
    assert np.allclose(c2, c1, rtol=1e-9, atol=1e-9 * np.abs(c1).max(axis=0))
    # the walls hardly touch in 400 steps, yet the contacts differ by more than the ranks' round-off
    assert (np.abs(c1 - cp).max(axis=0) / np.abs(cp).max(axis=0)).max() > 1e-8


def test_tissue_restart_repeats_the_whole_run(tmp_path: Path, tissue7: Path) -> None:
    from helpers import whole_and_resumed
    whole, part, resumed = whole_and_resumed(tmp_path, cells="yes", datafile=tissue7)
    assert part["step"] == 2000 and resumed["step"] == whole["step"] == 4000
    for k in ("A", "mass", "Pmean", "Z", "h", "vrms", "Amin", "Amax", "Rmin"):
        assert resumed[k] == whole[k], k
    assert np.array_equal(_cells(resumed["outdir"]), _cells(whole["outdir"]))


def _final_atoms(out: Path) -> np.ndarray:
    lines = (out / "final.lammpstrj").read_text().splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    return np.array([list(map(float, l.split())) for l in lines[i + 1:]])


def test_stage2_tissue_keeps_each_cells_fluid_on_target(tmp_path: Path, tissue7: Path) -> None:
    """X/X0 = 0.6 with a short ramp: every cell's fluid mass on 0.6 M0 (the ramp per cell), every fluid
    particle inside its own cell's wall and in no other, and no wall particle inside another cell."""
    r = run_state(tmp_path, "moisture_060", 2, cells="yes", datafile=tissue7, rampsteps=3000, maxsteps=4000,
                  restartevery=4000)
    cells = _cells(r["outdir"])
    m0 = CellSpec(n_w=NW).m0
    assert np.allclose(cells[:, 14], 0.6 * m0, rtol=1e-12)         # fluid mass of every cell (fix)
    assert np.allclose(cells[:, 11], 0.6 * m0, rtol=1e-12)         # and as the compute sums it
    assert r["massdev"] < 1e-10
    atoms = _final_atoms(r["outdir"])
    atoms = atoms[np.argsort(atoms[:, 0])]
    walls = {}
    n_atoms = len(atoms) // 7
    for k in range(7):
        mine = atoms[k * n_atoms:(k + 1) * n_atoms]
        walls[k + 1] = mine[mine[:, 2] == T.WALL_TYPE][:, 3:5]     # ring order = ID order (builder)
    for k in range(1, 8):
        fluid = atoms[(atoms[:, 1] == k) & (atoms[:, 2] == T.FLUID_TYPE)][:, 3:5]
        assert np.all(points_inside(fluid, walls[k])), f"fluid left cell {k}"
        for j in range(1, 8):
            if j != k:
                assert not np.any(points_inside(fluid, walls[j])), f"fluid of cell {k} inside cell {j}"
                assert not np.any(points_inside(walls[k], walls[j])), f"wall {k} crosses into cell {j}"


def test_lamella_force_is_minus_the_energy_derivative(lmp_factory) -> None:
    """Bond type 2 as the tissue decks set it (harmonic, K = Kml, r0 = gap): at three lengths the
    force on an atom is -dE/dr by central differences, and E = K (r - r0)^2 by hand."""
    lmp = lmp_factory()
    for c in [f"variable nw index {NW}", f"include {INPUTS / 'params.lmp'}", "units si", "dimension 2",
              "boundary f f p", "atom_style bond", "region box block -1e-4 1e-4 -1e-4 1e-4 -1e-5 1e-5",
              "create_box 1 box bond/types 2 extra/bond/per/atom 1", "mass 1 1e-12",
              "create_atoms 1 single 0 0 0", "create_atoms 1 single 1e-5 0 0",
              "create_bonds single/bond 2 1 2", "pair_style zero 1e-5", "pair_coeff * *",
              "bond_style harmonic", "bond_coeff 1 1 1e-5", "bond_coeff 2 $(v_Kml) $(v_gapratio*v_x0)",
              "compute eb all pe bond", "thermo_style custom step c_eb", "run 0"]:
        lmp.command(c)
    kml = lmp.extract_variable("Kml")
    x0 = 2 * 75e-6 * math.sin(math.pi / NW)
    r0 = float(lmp.extract_variable("gapratio")) * x0
    assert kml == pytest.approx(0.1 * 18e6 * 100e-6 * 6e-6 / x0, rel=1e-12)

    def energy_force(r: float) -> tuple[float, float]:
        lmp.command(f"set atom 2 x {r!r}")
        lmp.command("run 0")
        f = np.asarray(lmp.numpy.extract_atom("f"))
        ids = np.asarray(lmp.numpy.extract_atom("id")).ravel()
        return lmp.extract_compute("eb", 0, 0), float(f[ids == 2][0, 0])

    for r in (0.8 * r0, 1.1 * r0, 1.4 * r0):
        e, fx = energy_force(r)
        assert e == pytest.approx(kml * (r - r0) ** 2, rel=1e-10)
        d = 1e-6 * r0
        ep, _ = energy_force(r + d)
        em, _ = energy_force(r - d)
        assert fx == pytest.approx(-(ep - em) / (2 * d), rel=1e-6)


def test_the_drying_path_refuses_a_tissue(tmp_path: Path) -> None:
    from helpers import lmp_error, run_lmp
    proc = run_lmp(INPUTS / "dry.lmp", {"cells": "yes", "outdir": tmp_path / "d"}, check=False)
    assert proc.returncode != 0
    assert lmp_error(proc).startswith("ERROR: inputs/dry.lmp is the drying path of one cell: cells = yes")


def test_a_stretched_start_of_a_tissue_is_an_error(tmp_path: Path, tissue7: Path) -> None:
    from helpers import lmp_error, run_lmp
    proc = run_lmp(INPUTS / "fresh.lmp", {"cells": "yes", "nw": NW, "datafile": tissue7, "start": "stretched",
                                          "outdir": tmp_path / "s"}, check=False)
    assert proc.returncode != 0
    assert lmp_error(proc).startswith("ERROR: start = stretched is the start of one cell; a tissue starts cold")


def test_a_missing_tissue_names_the_builder(tmp_path: Path) -> None:
    from helpers import lmp_error, run_lmp
    proc = run_lmp(INPUTS / "fresh.lmp", {"cells": "yes", "nw": NW, "datafile": tmp_path / "none.data",
                                          "outdir": tmp_path / "m"}, check=False)
    assert proc.returncode != 0
    assert "cellsph-build-tissue -o" in lmp_error(proc) and "none.data does not exist" in lmp_error(proc)


@pytest.mark.parametrize("extra", [{}, {"virtual": "attract"}, {"virtual": "segment", "r0fwratio": "1.0"},
                                   {"virtual": "segment/attract", "r0fwratio": "1.0"}, {"cells": "yes"},
                                   {"cells": "yes", "wallseg": "yes"}])
def test_output_does_not_change_the_dynamics(tmp_path, tissue7, extra) -> None:
    """The pair styles take a lean path on steps that tally no energy or virial: with thermo every step
    (the fluid's virial pressure v_Pvir among its columns, so every step tallies) the fresh deck ends on the
    same bits as with thermo every 10 000 steps, for the single cell, with attracting midpoints, with the
    segment contacts, and for the 7-cell tissue (permolecule), with and without wallseg."""
    data = {"datafile": tissue7} if extra.get("cells") == "yes" else {}     # else the shipped n_w = 40 cell
    ends = []
    for every in (1, 10000):
        out = tmp_path / f"te{every}"
        run_lmp(INPUTS / "fresh.lmp", {"nw": NW, "start": "cold", "maxsteps": 200, "thermoevery": every,
                                       "outdir": out, **data, **extra})
        ends.append((out / "final.data").read_bytes())
    assert ends[0] == ends[1]
