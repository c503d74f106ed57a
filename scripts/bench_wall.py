#!/usr/bin/env python3
"""Per-step cost of the cell wall styles (bond cellwall/neohookean, angle cellwall/bending,
pair cellwall/lj) on a ring of n_w wall particles, against the same run with zero styles.

Runs the venv's ``lmp`` on one rank and reads LAMMPS' own timing breakdown
(the ``Pair`` and ``Bond`` rows; LAMMPS times bond and angle styles together as ``Bond``).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))

from cellsph.model.builder import FLUID_TYPE, CellSpec, build_cell, write_data  # noqa: E402

DECK = """
include {repo}/inputs/params.lmp
include {repo}/inputs/cell_setup.lmp
comm_modify     vel yes
special_bonds   lj 0 1 1
{styles}
velocity        all set 0.0 0.0 0.0
fix             nve all nve
fix             e2d all enforce2d
timestep        ${{dt}}
thermo          {steps}
run             {steps}
"""

WALL = """bond_style cellwall/neohookean
bond_coeff 1 ${G} ${Z0} ${T0} $(v_x0) ${beta} ${gamma}
angle_style cellwall/bending
angle_coeff 1 ${kb} $(360.0/v_nw)
pair_style cellwall/lj $(2.0*v_h0){virtual}
pair_coeff 1 1 0 0 $(v_x0)
pair_coeff 1 2 ${f0rf} ${f0a} $(0.4*v_x0) $(2.0*v_h0) $(0.2*v_x0)
pair_coeff 2 2 ${f0rw} 0 $(v_x0)"""

ZERO = """bond_style zero
bond_coeff *
angle_style zero
angle_coeff *
pair_style zero $(2.0*v_h0)
pair_coeff * *"""


def run(data: Path, nw: int, styles: str, steps: int, lmp: Path) -> dict[str, float]:
    """Loop time and the Pair/Bond rows of one run, in seconds."""
    with tempfile.TemporaryDirectory() as tmp:
        deck = Path(tmp) / "bench.lmp"
        deck.write_text(DECK.format(repo=REPO, styles=styles, steps=steps))
        out = subprocess.run([str(lmp), "-in", str(deck), "-log", "none", "-nocite", "-var", "datafile",
                              str(data), "-var", "nw", str(nw)], capture_output=True, text=True, check=True).stdout
    res = {"loop": float(re.search(r"Loop time of (\S+)", out).group(1))}
    for name in ("Pair", "Bond", "Neigh", "Comm", "Modify", "Other"):
        m = re.search(rf"^{name}\s+\|\s+\S+\s+\|\s+(\S+)", out, re.M)
        res[name.lower()] = float(m.group(1)) if m else 0.0
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nw", type=int, default=100, help="wall particles (default %(default)s)")
    ap.add_argument("--steps", type=int, default=20000, help="time steps per run (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per case; the fastest counts (default %(default)s)")
    ap.add_argument("--json", type=Path, help="also write the results to this JSON file")
    ns = ap.parse_args(argv)
    lmp = Path(sys.executable).parent / "lmp"
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        cell = build_cell(CellSpec(n_w=ns.nw))
        ring = Path(tmp) / "ring.data"
        full = Path(tmp) / "cell.data"
        write_data(cell, full)
        # the ring alone: drop the fluid (atoms after the wall)
        keep = cell.types != FLUID_TYPE
        cell.xy, cell.types, cell.mass, cell.rho = cell.xy[keep], cell.types[keep], cell.mass[keep], cell.rho[keep]
        write_data(cell, ring)
        cases = {
            "ring, wall styles": (ring, WALL.replace("{virtual}", "")),
            "ring, zero styles": (ring, ZERO),
            "cell, wall styles (fluid-wall contacts, virtual yes)": (full, WALL.replace("{virtual}", " virtual yes")),
            "cell, wall styles (virtual no)": (full, WALL.replace("{virtual}", "")),
            "cell, zero styles": (full, ZERO),
        }
        for name, (data, styles) in cases.items():
            best = min((run(data, ns.nw, styles, ns.steps, lmp) for _ in range(ns.repeat)), key=lambda r: r["loop"])
            results[name] = best
    print(f"n_w = {ns.nw}, {ns.steps} steps, 1 MPI rank, best of {ns.repeat}")
    print(f"{'case':55s} {'us/step':>9s} {'pair':>8s} {'bond+angle':>10s} {'ns/wall-particle-step':>22s}")
    for name, r in results.items():
        per = 1e6 * r["loop"] / ns.steps
        wall = 1e9 * (r["pair"] + r["bond"]) / ns.steps / ns.nw
        print(f"{name:55s} {per:9.2f} {1e6 * r['pair'] / ns.steps:8.2f} {1e6 * r['bond'] / ns.steps:10.2f} {wall:22.1f}")
    if ns.json:
        ns.json.write_text(json.dumps({"nw": ns.nw, "steps": ns.steps, "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
