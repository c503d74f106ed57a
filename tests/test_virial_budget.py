"""The virial theorem on the whole cell (inputs/cell_model.lmp, docs/decks.md 'The consistency error's
two parts').

Each style tallies its virial pair by pair (the virtual midpoints as three-body terms, the full Eq. 4
dashpot from its force vector), on the lean loops' steps as on the others.  Their sum must be the virial
of the forces themselves, sum_i x_i . f_i, which a wrong tally anywhere breaks.  That sum is what splits
the consistency error into the fluid's and the contacts' parts, so the split is checked here too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cellsph.model.builder import CellSpec, build_cell, write_data
from helpers import INPUTS, run_state

NW = 40


def _deck_commands(datafile: Path, variables: dict[str, str]) -> list[str]:
    """params + setup + the fresh state's forces and fixes, in-process."""
    head = [f"variable {k} index {v}" for k, v in variables.items()]
    return head + [f"variable nw index {NW}", f"variable datafile string {datafile}", "variable PT index 200e3",
                   "variable Pi index -200e3", "variable transfer index yes", "variable start index cold",
                   f"include {INPUTS / 'params.lmp'}", f"include {INPUTS / 'cell_setup.lmp'}",
                   f"include {INPUTS / 'cell_forces.lmp'}"]


@pytest.mark.parametrize("variables", [{}, {"virtual": "attract"}, {"walldamp": "full"}],
                         ids=["defaults", "virtual-attract", "walldamp-full"])
def test_style_virials_are_the_virial_of_the_forces(lmp_factory, tmp_path, variables) -> None:
    data = write_data(build_cell(CellSpec(n_w=NW, jitter=0.01)), tmp_path / "cell.data")
    lmp = lmp_factory()
    for c in _deck_commands(data, variables):
        lmp.command(c)
    # a moving cell: repulsion, attraction and midpoints all act, and the dashpots carry velocities
    lmp.command("run 300")
    for c in ["compute vsum all pressure NULL virial",
              "compute vsph all pressure NULL pair/hybrid sph/cellfluid",
              "compute vlj all pressure NULL pair/hybrid cellwall/lj",
              "compute vbond all pressure NULL bond", "compute vangle all pressure NULL angle",
              "thermo_style custom step c_vsum c_vsph c_vlj c_vbond c_vangle", "run 0"]:
        lmp.command(c)
    area = lmp.get_thermo("lx") * lmp.get_thermo("ly")
    # compute pressure divides the 2-d virial by 2 lx ly
    w = {k: 2.0 * area * lmp.extract_compute(k, 0, 0) for k in ("vsum", "vsph", "vlj", "vbond", "vangle")}
    x = np.asarray(lmp.numpy.extract_atom("x"))[:, :2]
    f = np.asarray(lmp.numpy.extract_atom("f"))[:, :2]
    xf = float(np.sum(x * f))
    scale = abs(w["vbond"])
    assert w["vsum"] == pytest.approx(xf, abs=1e-9 * scale)
    assert w["vsph"] + w["vlj"] + w["vbond"] + w["vangle"] == pytest.approx(w["vsum"], abs=1e-12 * scale)
    # the fluid pushes, the contacts push, the wall pulls; bending is scale-free, so its virial vanishes
    assert w["vsph"] > 0 and w["vlj"] > 0 and w["vbond"] < 0
    assert abs(w["vangle"]) < 1e-9 * scale


def test_consistency_error_splits_into_fluid_and_contact(tmp_path) -> None:
    """cerr = cerrfluid + cerrcontact + the motion's share.  Near rest (the stretched start, 20 000
    steps) the motion's share is small; the fluid's part is the truncated kernel's deficit (< 0), the
    contacts' the layer between the fluid and the wall line (> 0), each of several per cent at n_w = 40."""
    f = run_state(tmp_path, "fresh", nprocs=1, maxsteps=20000)
    assert f["cerrfluid"] < -2.0 and f["cerrcontact"] > 2.0
    assert f["cerr"] == pytest.approx(f["cerrfluid"] + f["cerrcontact"], abs=0.2)
    # the fluid's part is its virial pressure against P r Z
    ppwz = f["P"] * f["PrZ"]
    assert 1.0 + f["cerrfluid"] / 100.0 == pytest.approx(2.0 * f["Pvir"] * f["A"] * f["Z"] / ppwz, rel=1e-6)
