#!/usr/bin/env python3
"""Largest stable wall permeability L_p of the explicit mass transfer (Eq. 17) at dt = 1e-9 s.

System: the n_w = 100 cell of the builder, wall frozen, fluid static (no fix nve), fixed Z,
P_T = 200 kPa, Pi = -200 kPa, densities 1e-4 below rho0 so that P starts 14 kPa below the target.
A run of ``--steps`` steps is *stable* if the largest |P_i - P_target| has shrunk below its start.
L_p is bisected on a log scale and compared with the linear analysis of the explicit update:
d(delta rho)/dt = -lambda delta rho with lambda = 7 K (rho/rho0)^7 A_c L_p / V (V = fluid volume),
explicit Euler stable while lambda dt < 2, i.e. L_p < 2 V / (7 K A_c dt (rho/rho0)^7).

The static fluid isolates the mass-transfer update; with the wall present, the slower wall
compliance mode (docs/model.md, 'Mass transfer': ~3e-6 s) does not lower this limit, the fluid mode sets it.
Usage: .venv/bin/python scripts/fluid_lp_stability.py [--steps N] [--nw 100]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.model.builder import CellSpec, build_cell, write_data  # noqa: E402
from cellsph.plugin import open_lammps  # noqa: E402

K, RHO0, PT = 20e6, 1000.0, 200e3


def run(data: Path, nw: int, lp: float, steps: int, drho: float = 1e-4) -> tuple[bool, float, float]:
    """(stable, A_c, V) of one run with permeability lp."""
    lmp = open_lammps(["-log", "none", "-screen", "none", "-nocite"])
    try:
        for c in [f"variable nw index {nw}", f"variable datafile string {data}",
                  f"include {REPO / 'inputs' / 'params.lmp'}", f"include {REPO / 'inputs' / 'cell_setup.lmp'}",
                  "pair_style hybrid sph/cellfluid ${h0} ${Z0} hmax $(1.1*v_h0)",
                  f"pair_coeff 1 1 sph/cellfluid {RHO0} {K} {PT} 0.1", "pair_coeff * 2 none",
                  "bond_style zero", "bond_coeff 1", "angle_style zero", "angle_coeff 1",
                  f"set type 1 d_rho {RHO0 * (1 - drho)!r}", "timestep 1e-9",
                  f"fix fl fluid cellfluid/drying geometry geo transfer {lp!r} {-PT!r}", "run 0"]:
            lmp.command(c)
        n = lmp.extract_global("nlocal")
        types = np.array(lmp.numpy.extract_atom("type")[:n])

        def dev() -> float:
            rho = np.array(lmp.numpy.extract_atom("d_rho")[:n])[types == 1]
            p = PT + K * ((rho / RHO0) ** 7 - 1)
            return float(np.max(np.abs(p - PT)))

        d0 = dev()
        mass = lmp.extract_fix("fl", 0, 1, 0)
        try:
            lmp.command(f"run {steps}")
            d1 = dev()
            stable = math.isfinite(d1) and d1 < d0
        except Exception:      # a LAMMPS ERROR (e.g. a particle emptied): unstable
            stable = False
        ac = lmp.extract_fix("fl", 0, 1, 6)
        return stable, ac, mass / (RHO0 * (1 - drho))
    finally:
        lmp.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400, help="steps per trial run (default %(default)s)")
    ap.add_argument("--nw", type=int, default=100, help="wall particles of the cell (default %(default)s)")
    ap.add_argument("--iterations", type=int, default=14, help="bisection steps (default %(default)s)")
    ns = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as td:
        data = write_data(build_cell(CellSpec(n_w=ns.nw)), Path(td) / "cell.data")
        ok, ac, vol = run(data, ns.nw, 2.5e-6, ns.steps)
        print(f"Table 1 L_p = 2.5e-6 m/(Pa s): stable = {ok}; A_c = {ac:.6g} m^2, V = {vol:.6g} m^3")
        lo, hi = 2.5e-6, 2.5e-2
        assert ok and not run(data, ns.nw, hi, ns.steps)[0]
        for _ in range(ns.iterations):
            mid = math.sqrt(lo * hi)
            if run(data, ns.nw, mid, ns.steps)[0]:
                lo = mid
            else:
                hi = mid
        theory = 2 * vol / (7 * K * ac * 1e-9 * (1 - 1e-4) ** 7)
        print(f"largest stable L_p at dt = 1e-9 s: {lo:.4g} .. {hi:.4g} m/(Pa s) "
              f"= {lo / 2.5e-6:.0f} x Table 1; linear analysis {theory:.4g} m/(Pa s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
