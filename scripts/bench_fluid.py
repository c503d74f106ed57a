#!/usr/bin/env python3
"""Benchmark: pair sph/cellfluid + fix cellfluid/drying against LAMMPS' own SPH fluid.

The same 788 fluid particles (the fluid grid of the n_w = 100 cell), the same support radius 2h
(h = 1.3 x0) and so the same neighbours, the same time step, at rest plus small random velocities:

* ``lammps``: atom_style sph, pair_style sph/taitwater/morris (cut-off = support 2h), fix sph;
* ``cellfluid``: pair_style sph/cellfluid h Z hmax h, fix nve + fix cellfluid/drying (z, h fixed);
* ``cellfluid+cell``: the whole n_w = 100 cell (wall atoms frozen, no wall forces) with pair hybrid,
  mass transfer (Eq. 17, A_c from compute cell/geometry every step) and adaptive h (Eq. 12):
  everything the fluid does in a production run except the wall;
* ``cellfluid+cell/10``: the same with ``geometry geo every 10``.

Runs are interleaved and repeated (the machine is shared); steps/s are medians of the LAMMPS loop
times.  Usage: .venv/bin/python scripts/bench_fluid.py [--steps N] [--repeats R] [--nprocs 1 2]
(a busy machine shows as spread between repeats; the best run is the least disturbed).
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.model.builder import CellSpec, build_cell, fluid_grid, write_data  # noqa: E402

BIN = Path(sys.executable).parent
RHO0, K, MU, Z0 = 1000.0, 20e6, 0.1, 100e-6
C0 = (7 * K / RHO0) ** 0.5


def sph_data(path: Path, xy: np.ndarray, mass: float, half: float) -> Path:
    lines = ["LAMMPS data: fluid of the n_w = 100 cell, atom_style sph", "", f"{len(xy)} atoms", "1 atom types", "",
             f"{-half!r} {half!r} xlo xhi", f"{-half!r} {half!r} ylo yhi", f"{-0.5 * Z0!r} {0.5 * Z0!r} zlo zhi", "",
             "Masses", "", f"1 {mass!r}", "", "Atoms # sph", ""]
    for i, (x, y) in enumerate(xy.tolist()):
        lines.append(f"{i + 1} 1 {RHO0!r} 0.0 0.0 {x!r} {y!r} 0.0")    # id type rho esph cv x y z
    path.write_text("\n".join(lines) + "\n")
    return path


def cellfluid_data(path: Path, xy: np.ndarray, mass: float, half: float) -> Path:
    lines = ["LAMMPS data: fluid of the n_w = 100 cell, atom_style atomic + property/atom", "", f"{len(xy)} atoms",
             "1 atom types", "", f"{-half!r} {half!r} xlo xhi", f"{-half!r} {half!r} ylo yhi",
             f"{-0.5 * Z0!r} {0.5 * Z0!r} zlo zhi", "", "Atoms # atomic", ""]
    for i, (x, y) in enumerate(xy.tolist()):
        lines.append(f"{i + 1} 1 {x!r} {y!r} 0.0")
    lines += ["", "Props", ""] + [f"{i + 1} {mass!r} {RHO0!r}" for i in range(len(xy))]
    path.write_text("\n".join(lines) + "\n")
    return path


COMMON = """units si
dimension 2
boundary f f p
newton on
atom_modify map array
comm_modify vel yes
"""

TAIL = """neighbor {skin!r} bin
neigh_modify every 1 delay 0 check yes
velocity {group} create 1e-20 4928 dist gaussian loop geom
velocity {group} scale 0.0
timestep 1e-9
thermo {steps}
run 100
run {steps}
"""


def decks(tmp: Path, steps: int) -> dict[str, Path]:
    spec = CellSpec(n_w=100, eps_ratio=0.2, layout="grid")    # the paper's grid (the decks' cells are rings)
    xy = fluid_grid(spec)
    assert len(xy) == 788
    h = 1.3 * spec.x0
    mass = spec.m0 / len(xy)
    half = spec.d0
    skin = 0.3 * spec.x0
    rng = np.random.default_rng(1)
    vel = 1e-3 * rng.standard_normal((len(xy), 2))
    mass = float(mass)
    vlines = "\n".join(f"set atom {i + 1} vx {vx!r} vy {vy!r}" for i, (vx, vy) in enumerate(vel.tolist()))
    out = {}
    d = sph_data(tmp / "sph.data", xy, mass, half)
    out["lammps"] = tmp / "lammps.lmp"
    out["lammps"].write_text(COMMON + f"""atom_style sph
read_data {d}
pair_style sph/taitwater/morris
pair_coeff 1 1 {RHO0!r} {C0!r} {MU!r} {2 * h!r}
fix integ all sph
fix 2d all enforce2d
""" + TAIL.format(skin=skin, group="all", steps=steps).replace("velocity all scale 0.0", "velocity all scale 0.0\n" + vlines))
    d = cellfluid_data(tmp / "cf.data", xy, mass, half)
    out["cellfluid"] = tmp / "cellfluid.lmp"
    out["cellfluid"].write_text(COMMON + f"""atom_style atomic
fix cp all property/atom rmass d_rho ghost yes
read_data {d} fix cp NULL Props
pair_style sph/cellfluid {h!r} {Z0!r} hmax {h!r}
pair_coeff 1 1 {RHO0!r} {K!r} 0.0 {MU!r}
fix nve all nve
fix fl all cellfluid/drying
fix 2d all enforce2d
""" + TAIL.format(skin=skin, group="all", steps=steps).replace("velocity all scale 0.0", "velocity all scale 0.0\n" + vlines))
    cell = write_data(build_cell(spec), tmp / "cell.data")
    nw = 100
    vlines_cell = "\n".join(f"set atom {i + 1 + nw} vx {vx!r} vy {vy!r}" for i, (vx, vy) in enumerate(vel.tolist()))
    out["cellfluid+cell"] = tmp / "cellfluid_cell.lmp"
    out["cellfluid+cell"].write_text(f"""variable nw index 100
variable datafile string {cell}
include {REPO / 'inputs' / 'params.lmp'}
include {REPO / 'inputs' / 'cell_setup.lmp'}
comm_modify vel yes
pair_style hybrid sph/cellfluid {h!r} {Z0!r} hmax $(1.05*{h!r})
pair_coeff 1 1 sph/cellfluid {RHO0!r} {K!r} 0.0 {MU!r}
pair_coeff * 2 none
bond_style zero
bond_coeff 1
angle_style zero
angle_coeff 1
set type 1 d_rho {RHO0!r}
fix nve fluid nve
fix fl fluid cellfluid/drying geometry geo transfer ${{Lp}} 0.0 h adapt {h!r} ${{D0}}
fix 2d all enforce2d
{vlines_cell}
timestep 1e-9
thermo {steps}
run 100
run {steps}
""")
    out["cellfluid+cell/10"] = tmp / "cellfluid_cell10.lmp"
    out["cellfluid+cell/10"].write_text(out["cellfluid+cell"].read_text().replace("geometry geo transfer",
                                                                                  "geometry geo every 10 transfer"))
    return out


def steps_per_s(deck: Path, nprocs: int) -> float:
    cmd = [str(BIN / "lmp"), "-in", str(deck), "-log", "none", "-nocite"]
    if nprocs > 1:
        cmd = [str(BIN / "mpiexec"), "-n", str(nprocs)] + cmd
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    if p.returncode != 0:
        raise RuntimeError(f"{deck} failed:\n{p.stdout[-3000:]}\n{p.stderr[-1000:]}")
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", p.stdout)
    t, n = loops[-1]
    neigh = re.findall(r"Ave neighs/atom = ([0-9.]+)", p.stdout)
    return int(n) / float(t), neigh[-1] if neigh else "?"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000, help="timed steps per run (default %(default)s)")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved repeats (default %(default)s)")
    ap.add_argument("--nprocs", type=int, nargs="+", default=[1, 2], help="MPI rank counts (default 1 2)")
    ns = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as td:
        dk = decks(Path(td), ns.steps)
        for n in ns.nprocs:
            rates: dict[str, list[float]] = {k: [] for k in dk}
            neighs = {}
            for _ in range(ns.repeats):
                for k, deck in dk.items():
                    r, nb = steps_per_s(deck, n)
                    rates[k].append(r)
                    neighs[k] = nb
            med = {k: statistics.median(v) for k, v in rates.items()}
            best = {k: max(v) for k, v in rates.items()}
            print(f"{n} rank(s), {ns.steps} steps, {ns.repeats} interleaved repeats:")
            for k in dk:
                print(f"  {k:16s} median {med[k]:9.1f} best {best[k]:9.1f} steps/s  (neighbours/atom "
                      f"{neighs[k]}; runs " + " ".join(f"{x:.0f}" for x in rates[k]) + ")")
            for k in ("cellfluid", "cellfluid+cell", "cellfluid+cell/10"):
                paired = statistics.median(a / b for a, b in zip(rates[k], rates["lammps"]))
                print(f"  ratio {k}/lammps: of medians {med[k] / med['lammps']:.3f}, median of paired runs "
                      f"{paired:.3f}, of bests {best[k] / best['lammps']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
