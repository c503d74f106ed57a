"""scripts/mpi_census.py: the per-step MPI exchanges of the fresh deck on 2 ranks, counted by its PMPI shim.

The wall bond style's stretch sums ride in fix cellfluid/drying's momentum reduction (docs/styles/
bond_cellwall_neohookean.md): a step has exactly two MPI_Allreduce call sites (LAMMPS' neighbour check and
the fix's sums), and none in the bond style.  A change that brings a reduction
back into every step fails here.  The mean lattice moment is taken every 10th step (the decks'
``sphmomentevery``), so its reduction is made on a tenth of the steps: every step has two.
"""

from __future__ import annotations

import subprocess
import sys

from helpers import REPO


def test_fresh_deck_has_two_reductions_a_step_and_the_moment_one_in_ten(tmp_path) -> None:
    out = tmp_path / "census.md"
    p = subprocess.run([sys.executable, str(REPO / "scripts" / "mpi_census.py"), "--np", "2", "--steps", "400",
                        "--var", "nw=40", "-o", str(out)], capture_output=True, text=True, cwd=REPO, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    rows = [l for l in out.read_text().splitlines() if l.startswith("| `")]
    per_step, rate = {}, {}
    for row in rows:
        site, fn, calls = (c.strip() for c in row.strip("|").split("|")[:3])
        rate[(site.strip("`"), fn)] = float(calls)
        if float(calls) >= 0.99:
            per_step.setdefault(fn, set()).add(site.strip("`"))
    # (substrings: the names are demangled where c++filt exists, and carry the same words where not)
    reductions = sorted(per_step["Allreduce"])
    assert len(reductions) == 2, reductions
    for name in ("check_distance", "final_integrate"):
        assert sum(name in r for r in reductions) == 1, (name, reductions)
    # the moment's: 40 of the 400 steps and the run's set-ups (a few more calls than a tenth)
    moment = [c for (site, fn), c in rate.items() if "apply_moment" in site and fn == "Allreduce"]
    assert len(moment) == 1 and 0.1 <= moment[0] < 0.12, moment
    assert not any("BondCellwallNeohookean" in r for r in reductions)
    # the point-to-point exchanges: LAMMPS' forward and reverse communication and the fluid's own pair,
    # one message each way a step (comm_style tiled waits with Waitany, brick with Wait)
    assert len(per_step["Send"]) == 4 and len(per_step["Irecv"]) == 4
    waits = per_step.get("Wait", set()) | per_step.get("Waitany", set())
    assert len(waits) == 4 and all("Comm" in w for w in waits), waits
    assert all(rate[(s, "Send")] < 1.01 for s in per_step["Send"])
