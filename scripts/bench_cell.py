#!/usr/bin/env python3
"""Benchmark: the whole cell model against LAMMPS' own SPH fluid on the same particles, with a profile.

Five runs of the same fluid particles (the fluid of the shipped n_w = 100 cell,
``inputs/data/cell_nw100.data``: 794 particles on rings), the same time step and support 2h (h = 1.3 x0):

* ``taitwater``: atom_style sph, ``pair_style sph/taitwater`` (artificial viscosity), ``fix sph``;
* ``taitwater/morris``: the same with ``sph/taitwater/morris`` (laminar viscosity);
* ``taitwater tiled``: ``taitwater`` with ``comm_style tiled``, the cell decks' communication pattern
  (LAMMPS' default, which the other fluid runs keep, is ``brick``), so that the cell's ratio can also be
  read against the SPH package run with the same pattern;
* ``cellfluid``: ``pair_style sph/cellfluid`` alone (moment on), ``fix nve`` + ``fix cellfluid/drying``
  (Z and h fixed, no transfer): the cell fluid's own cost;
* ``cell``: the fresh-state deck itself (``inputs/fresh.lmp``, the decks' defaults: wall bonds and
  bending, wall-fluid contacts with virtual midpoints, Eq. 17, adaptive h and Z, the steady-state
  sampling and output), started from its steady state (``runs`` of ``cellsph-run-states``, or the
  first run of this script), so that what is timed is the steady cell.

The runs are interleaved and repeated; the figures are medians of LAMMPS' loop times.  The cost per
particle-step divides by every atom of the run (794 fluid; the cell also has its 100 wall atoms), and
the ratios to ``taitwater`` are of runs paired within one repeat.  The profile is LAMMPS' own timing
breakdown of the ``cell`` runs (Pair = both pair styles, Bond = bonds and angles, Modify = the fixes
and the computes they call, Comm, Neigh, Output, Other), median per section, as % of the loop and in
microseconds per step.

``--variant geomevery=10`` (repeatable; several settings joined by commas) adds a ``cell`` run with those
deck variables beside the default one, interleaved with the rest.

``--perf`` adds a profile per style (pair, bond, angle, fix, compute, neighbour lists, communication and
MPI waiting) from ``perf record`` of one more ``cell`` run per rank count (skipped without ``perf``).

``--csv FILE`` also writes the figures as a table (part 6 of ``cellsph-report`` reads
``docs/results/bench_cell.csv`` and ``bench_cell_openmpi.csv``): one row per run and rank count (``kind``
cost: us per step, ns per particle-step, the paired ratio to ``taitwater`` with its quartiles and range), per
LAMMPS timing section of a ``cell`` run (``kind`` section: us per step and % of the loop), with ``--perf``
per style (``kind`` style: % of the CPU samples), and the stack's message costs (``kind`` latency, 2 ranks:
``us_per_step`` holds the microseconds of one call, ``name`` ``p2p one-way`` or ``Allreduce``).  Every row
carries the MPI stack (``mpi``: ``mpich`` or ``openmpi``).

The MPI stack is the environment's: ``.venv/bin/python scripts/bench_cell.py`` times the PyPI wheel with
MPICH, ``.venv-openmpi/bin/python scripts/bench_cell.py`` the site build with Open MPI (as root, with
``OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1``).  The message costs come from
``scripts/mpi_latency.c``, built with the stack's ``mpicc`` (a ping-pong of 1600 bytes, the size of a halo
exchange here, and an Allreduce of one int); a step of the cell on 2 ranks has four point-to-point
exchanges and two Allreduces, a step of ``taitwater`` two and one.

Usage: .venv/bin/python scripts/bench_cell.py [--steps 20000] [--repeats 3] [--nprocs 1 2]
[--variant NAME=VALUE[,NAME=VALUE]] [--perf] [-o docs/results/bench_cell.md] [--csv docs/results/bench_cell.csv].  Never run it beside another job: timings here drift by 20-70 %.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import math
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.model.params import param  # noqa: E402
from cellsph.mpistack import NAMES, run_problem, venv_stack  # noqa: E402
from cellsph.studies.part6 import EXCHANGES  # noqa: E402

BIN = Path(sys.executable).parent
DATA = REPO / "inputs" / "data" / "cell_nw100.data"
SECTIONS = ("Pair", "Bond", "Neigh", "Comm", "Output", "Modify", "Other")


def _section(text: list[str], name: str, ncols: int) -> dict[int, list[str]]:
    """Rows of data-file section ``name`` by atom ID (the rows of at least ``ncols`` fields after its header)."""
    start = next(i for i, l in enumerate(text) if l.startswith(name)) + 2
    rows = {}
    for line in text[start:]:
        tok = line.split()
        if len(tok) < ncols:
            break
        rows[int(tok[0])] = tok
    return rows


def shipped_cell() -> tuple[list[tuple[float, float, float]], float]:
    """The fluid atoms (x, y, mass) of the shipped n_w = 100 cell, and its x0."""
    text = DATA.read_text().split("\n")
    atoms = _section(text, "Atoms", 6)            # id mol type x y z
    props = _section(text, "CellProperties", 3)   # id mass rho
    fluid = [(float(a[3]), float(a[4]), float(props[i][1])) for i, a in sorted(atoms.items()) if a[2] == "1"]
    x0 = param("D0") * math.sin(math.pi / 100)
    return fluid, x0


def fluid_decks(tmp: Path, steps: int) -> dict[str, Path]:
    """The fluid-only decks on the shipped cell's fluid particles (by run name)."""
    fluid, x0 = shipped_cell()
    rho0, k, mu, z0 = param("rho0"), param("K"), param("mu"), param("Z0")
    c0 = (7.0 * k / rho0) ** 0.5
    h = param("h0ratio") * x0
    half = param("D0")
    head = "units si\ndimension 2\nboundary f f p\nnewton on\natom_modify map array\ncomm_modify vel yes\n"
    box = [f"{len(fluid)} atoms", "1 atom types", "", f"{-half!r} {half!r} xlo xhi", f"{-half!r} {half!r} ylo yhi",
           f"{-0.5 * z0!r} {0.5 * z0!r} zlo zhi", ""]
    # small seeded velocities, the same in every deck, so the fluid moves as a steady cell's does
    vel = 1e-2 * np.random.default_rng(1).standard_normal((len(fluid), 2))
    vset = "\n".join(f"set atom {i + 1} vx {vx!r} vy {vy!r}" for i, (vx, vy) in enumerate(vel.tolist()))
    tail = (f"neighbor {0.3 * x0!r} bin\nneigh_modify every 1 delay 0 check yes\n{vset}\n"
            f"timestep {param('dt')!r}\nthermo {steps}\nrun 100\nrun {steps}\n")
    sph = tmp / "sph.data"
    lines = ["sph fluid of the shipped n_w = 100 cell", ""] + box + ["Atoms # sph", ""]
    lines += [f"{i + 1} 1 {rho0!r} 0.0 0.0 {x!r} {y!r} 0.0" for i, (x, y, m) in enumerate(fluid)]
    # atom_style sph has a per-type mass only: the mean of the cell's masses (the runs differ by < 1e-2 in them)
    mean_mass = sum(m for _, _, m in fluid) / len(fluid)
    sph.write_text("\n".join(lines + ["", "Masses", "", f"1 {mean_mass!r}", ""]) + "\n")
    out = {}
    for name, style in (("taitwater", "sph/taitwater"), ("taitwater/morris", "sph/taitwater/morris")):
        coeff = f"{rho0!r} {c0!r} {mu!r} {2 * h!r}" if "morris" in style else f"{rho0!r} {c0!r} 1.0 {2 * h!r}"
        d = tmp / (name.replace("/", "_") + ".lmp")
        d.write_text(head + f"atom_style sph\nread_data {sph}\npair_style {style}\npair_coeff 1 1 {coeff}\n"
                     "fix integ all sph\nfix 2d all enforce2d\n" + tail)
        out[name] = d
        if name == "taitwater":
            out["taitwater tiled"] = tmp / "taitwater_tiled.lmp"
            out["taitwater tiled"].write_text(d.read_text().replace("newton on\n", "newton on\ncomm_style tiled\n", 1))
    cf = tmp / "cf.data"
    lines = ["cellfluid fluid of the shipped n_w = 100 cell", ""] + box + ["Atoms # atomic", ""]
    lines += [f"{i + 1} 1 {x!r} {y!r} 0.0" for i, (x, y, m) in enumerate(fluid)]
    lines += ["", "Props", ""] + [f"{i + 1} {m!r} {rho0!r}" for i, (x, y, m) in enumerate(fluid)]
    cf.write_text("\n".join(lines) + "\n")
    d = tmp / "cellfluid.lmp"
    d.write_text(head + f"atom_style atomic\nfix cp all property/atom rmass d_rho ghost yes\n"
                 f"read_data {cf} fix cp NULL Props\n"
                 f"pair_style sph/cellfluid {h!r} {z0!r} hmax {param('hmaxmargin') * h!r} moment yes\n"
                 f"pair_coeff 1 1 {rho0!r} {k!r} {param('PT')!r} {mu!r}\n"
                 "fix nve all nve\nfix fl all cellfluid/drying\nfix 2d all enforce2d\n" + tail)
    out["cellfluid"] = d
    return out


def run(cmd: list[str], nprocs: int, cwd: Path = REPO, env: dict[str, str] | None = None) -> str:
    """The output of ``cmd`` on ``nprocs`` ranks, run in ``cwd`` (with ``env``, else this environment)."""
    if nprocs > 1:
        cmd = [str(BIN / "mpiexec"), "-n", str(nprocs)] + cmd
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stdout[-3000:]}\n{p.stderr[-1000:]}")
    return p.stdout


def loop_of(text: str) -> tuple[float, int, dict[str, float]]:
    """Time and steps of the longest loop in a LAMMPS output, and its breakdown (s per section)."""
    loops = [(float(t), int(n), m.end()) for m in re.finditer(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", text)
             for t, n in [m.groups()]]
    t, n, end = max(loops, key=lambda l: l[1])
    sec = {}
    for s in SECTIONS:
        m = re.compile(rf"^{s}\s*\|\s*[0-9.eE+-]+\s*\|\s*([0-9.eE+-]+)", re.M).search(text, end)
        sec[s] = float(m.group(1)) if m else 0.0
    return t, n, sec


#: perf symbol prefix -> the style (or part of LAMMPS) it belongs to, in the order of the profile table
STYLE_OF = (
    ("PairSPHCellfluid::", "pair sph/cellfluid"),
    ("PairCellwallLJ::", "pair cellwall/lj"),
    ("BondCellwallNeohookean::", "bond cellwall/neohookean"),
    ("AngleCellwallBending::", "angle cellwall/bending"),
    ("FixCellfluidDrying::", "fix cellfluid/drying"),
    ("ComputeCell", "compute cell/geometry, cellwall/tension"),
    ("FixCellHistory::", "fix cell/history (steady state)"),
    ("FixNVE::", "fix nve, enforce2d"),
    ("FixEnforce2D::", "fix nve, enforce2d"),
    ("NPair", "neighbour lists"),
    ("NBin", "neighbour lists"),
    ("NStencil", "neighbour lists"),
    ("Neighbor::", "neighbour lists"),
    ("CommBrick::", "communication (LAMMPS' comm)"),
    ("AtomVec", "communication (LAMMPS' comm)"),
)
WAIT = "MPI and waiting (libmpi, yields, kernel)"
PERF_STEPS = 60000    # the profiled run: long beside the 2 s it skips
OTHER = "other (LAMMPS' core, start-up, output)"


def style_of(dso: str, symbol: str) -> str:
    """The profile row of one perf sample's shared object and symbol."""
    for prefix, name in STYLE_OF:
        if prefix in symbol:
            return name
    # MPICH: libmpi (with UCX's libucp, libucs); Open MPI: libmpi, libopen-pal (its progress loop) and its
    # components (mca_btl_vader.so, mca_pml_ob1.so, ...)
    if any(k in dso for k in ("libmpi", "libucp", "libuc", "libopen-pal", "libopen-rte", "mca_", "kernel")) \
            or "sched_yield" in symbol:
        return WAIT
    return OTHER


def perf_profile(cmd: list[str], nprocs: int, data: Path) -> dict[str, float] | None:
    """Share of the CPU samples (%, all ranks) per style of one run under ``perf record`` (None without perf)."""
    perf = shutil.which("perf")
    if not perf:
        return None
    full = ([str(BIN / "mpiexec"), "-n", str(nprocs)] if nprocs > 1 else []) + cmd
    # --delay: the samples start 2 s in, after LAMMPS' start-up and the data file
    rec = subprocess.run([perf, "record", "-F", "2000", "--delay", "2000", "-o", str(data), "--"] + full,
                         capture_output=True, text=True, cwd=REPO)
    if rec.returncode != 0:
        print(f"bench_cell: perf record failed ({rec.stderr.strip()[-300:]}); no per-style profile", flush=True)
        return None
    rep = subprocess.run([perf, "report", "-i", str(data), "--no-children", "--sort", "dso,symbol", "--stdio"],
                         capture_output=True, text=True, cwd=REPO)
    shares: dict[str, float] = {}
    for line in rep.stdout.splitlines():
        m = re.match(r"\s*([0-9.]+)%\s+(\S+)\s+\[[.k]\]\s+(.*)$", line)
        if m:
            key = style_of(m.group(2), m.group(3))
            shares[key] = shares.get(key, 0.0) + float(m.group(1))
    return shares


def cell_cmd(start: Path, out: Path, steps: int) -> list[str]:
    """The fresh deck from the steady state ``start``, ``steps`` steps, output into ``out``."""
    return [str(BIN / "lmp"), "-in", "inputs/fresh.lmp", "-var", "datafile", str(start), "-var", "propsection",
            "cellprops", "-var", "start", "cold", "-var", "outdir", str(out), "-var", "maxsteps", str(steps),
            "-var", "restartevery", str(10 * steps), "-var", "dumpevery", str(10 * steps), "-log", "none", "-nocite"]


def steady_start(tmp: Path) -> Path:
    """A steady fresh cell to time from: results/fresh/final.data, else a fresh run made here."""
    for cand in (REPO / "results" / "fresh" / "final.data", tmp / "fresh" / "final.data"):
        if cand.is_file():
            return cand
    print("bench_cell: no results/fresh/final.data; running the fresh state first (about a minute)", flush=True)
    run([str(BIN / "lmp"), "-in", "inputs/fresh.lmp", "-var", "outdir", str(tmp / "fresh"), "-screen", "none"], 2)
    return tmp / "fresh" / "final.data"


def mpi_latency(stack: str, tmp: Path) -> dict[str, float] | None:
    """The stack's point-to-point one-way time and Allreduce time on 2 ranks (us), from
    scripts/mpi_latency.c built with the stack's mpicc (None, with a message, if it cannot be built)."""
    # the environment's own wrapper (the wheel ships one), else the distribution's of that stack (Debian:
    # mpicc.openmpi, mpicc.mpich)
    cands = [BIN / "mpicc", shutil.which(f"mpicc.{stack}")]
    mpicc = next((Path(c) for c in cands if c and Path(c).exists()), None)
    if mpicc is None:
        print(f"bench_cell: no mpicc of {NAMES[stack]}; the message costs are left out", flush=True)
        return None
    exe = tmp / "mpi_latency"
    b = subprocess.run([str(mpicc), "-O2", str(REPO / "scripts" / "mpi_latency.c"), "-o", str(exe)],
                       capture_output=True, text=True)
    if b.returncode != 0:
        print(f"bench_cell: {mpicc} could not build scripts/mpi_latency.c; the message costs are left out\n"
              f"{b.stderr[-500:]}", flush=True)
        return None
    m = re.search(r"p2p_us (\S+) allreduce_us (\S+)", run([str(exe)], 2))
    return {"p2p one-way": float(m.group(1)), "Allreduce": float(m.group(2))} if m else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="timed steps per run (default %(default)s)")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats (default %(default)s)")
    ap.add_argument("--nprocs", type=int, nargs="+", default=[1, 2], help="MPI rank counts (default 1 2)")
    ap.add_argument("--variant", action="append", default=[], metavar="NAME=VALUE[,...]",
                    help="also time the cell with these deck variables (repeatable)")
    ap.add_argument("--perf", action="store_true", help="also profile the cell per style with perf record "
                    "(one more run per rank count)")
    ap.add_argument("-o", "--output", help="markdown report to write (default: print only)")
    ap.add_argument("--csv", help="also write the figures as a CSV table (kind, nprocs, run, ...)")
    ns = ap.parse_args(argv)
    stack = venv_stack()
    problem = run_problem(stack, max(ns.nprocs))
    if problem:
        ap.error(problem)
    table: list[dict[str, object]] = []
    day = datetime.date.today().isoformat()
    variants = {"cell": []}
    for v in ns.variant:
        pairs = [kv.split("=", 1) for kv in v.split(",")]
        if any(len(kv) != 2 for kv in pairs):
            ap.error(f"--variant {v}: expected NAME=VALUE[,NAME=VALUE]")
        variants[f"cell {v}"] = [x for kv in pairs for x in ("-var", kv[0], kv[1])]
    lines = ["# The whole cell against LAMMPS' SPH fluid, and where a step's time goes", "",
             f"Measured {day} by `scripts/bench_cell.py --steps {ns.steps} --repeats "
             f"{ns.repeats}{' --perf' if ns.perf else ''}` (medians of LAMMPS loop times of interleaved runs; the script's docstring says what "
             "each run is). Cost per particle-step: loop time / (steps x atoms of the run); the ratios are to "
             "`taitwater`, the median of the ratios of runs paired within one repeat, with their quartiles and range. "
             f"MPI: {NAMES[stack]}.", ""]
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        decks = fluid_decks(tmp, ns.steps)
        start = steady_start(tmp)
        natoms = {k: 794 for k in decks}
        natoms.update({k: 894 for k in variants})
        shares: dict[int, dict[str, float] | None] = {}
        for n in ns.nprocs:
            cost: dict[str, list[float]] = {k: [] for k in list(decks) + list(variants)}
            prof: dict[str, dict[str, list[float]]] = {k: {s: [] for s in SECTIONS} for k in variants}
            for _ in range(ns.repeats):
                for k, deck in decks.items():
                    t, steps, _ = loop_of(run([str(BIN / "lmp"), "-in", str(deck), "-log", "none", "-nocite"], n))
                    cost[k].append(t / (steps * natoms[k]))
                for label, extra in variants.items():
                    out = tmp / f"cell{n}"
                    text = run(cell_cmd(start, out, ns.steps) + extra, n)
                    t, steps, sec = loop_of(text)
                    cost[label].append(t / (steps * natoms[label]))
                    for s in SECTIONS:
                        prof[label][s].append(sec[s] / steps)
                    (out / "log.lammps").unlink(missing_ok=True)
            base = cost["taitwater"]
            lines += [f"## {n} MPI rank{'s' if n > 1 else ''}", "",
                      "| run | atoms | us per step | ns per particle-step | / taitwater | paired ratios: quartiles (range) |",
                      "|---|---|---|---|---|---|"]
            for k, v in cost.items():
                med = statistics.median(v)
                pairs = sorted(a / b for a, b in zip(v, base))
                ratio = statistics.median(pairs)
                q = statistics.quantiles(pairs, n=4) if len(pairs) > 1 else [ratio, ratio, ratio]
                lines.append(f"| {k} | {natoms[k]} | {med * natoms[k] * 1e6:.1f} | {med * 1e9:.1f} | {ratio:.2f} | "
                             f"{q[0]:.2f}-{q[2]:.2f} ({pairs[0]:.2f}-{pairs[-1]:.2f}) |")
                table.append({"kind": "cost", "nprocs": n, "run": k, "atoms": natoms[k],
                              "us_per_step": med * natoms[k] * 1e6, "ns_per_particle_step": med * 1e9,
                              "ratio": ratio, "q1": q[0], "q3": q[2], "lo": pairs[0], "hi": pairs[-1]})
            lines.append("")
            for label, pr in prof.items():
                total = sum(statistics.median(v) for v in pr.values())
                for sname, v in pr.items():
                    table.append({"kind": "section", "nprocs": n, "run": label, "name": sname,
                                  "us_per_step": statistics.median(v) * 1e6,
                                  "pct": 100 * statistics.median(v) / total})
                lines += [f"Profile of `{label}` ({n} rank{'s' if n > 1 else ''}): "
                          + ", ".join(f"{s} {statistics.median(v) * 1e6:.1f} us ({100 * statistics.median(v) / total:.0f} %)"
                                      for s, v in pr.items()), ""]
            print("\n".join(lines[-len(cost) - 5:]), flush=True)
            if ns.perf:
                shares[n] = perf_profile(cell_cmd(start, tmp / f"perf{n}", PERF_STEPS), n, tmp / f"perf{n}.data")
        if 2 in ns.nprocs:
            lat = mpi_latency(stack, tmp)
            if lat:
                for k, v in lat.items():
                    table.append({"kind": "latency", "nprocs": 2, "run": "mpi_latency", "name": k, "us_per_step": v})
                lines += [f"Message costs of this MPI on 2 ranks (`scripts/mpi_latency.c`): a point-to-point message "
                          f"of 1600 bytes {lat['p2p one-way']:.2f} us one way, an Allreduce of one int "
                          f"{lat['Allreduce']:.2f} us. {EXCHANGES}", ""]
                print("\n".join(lines[-2:]), flush=True)
        if ns.perf and all(shares.get(n) for n in ns.nprocs):
            rows = [name for _, name in STYLE_OF] + [WAIT, OTHER]
            rows = list(dict.fromkeys(rows))
            lines += ["## Per style (`perf record`, share of the CPU samples of the `cell` run, all ranks)", "",
                      "| style | " + " | ".join(f"{n} rank{'s' if n > 1 else ''}" for n in ns.nprocs) + " |",
                      "|---|" + "---|" * len(ns.nprocs)]
            for r in rows:
                if any(shares[n].get(r, 0.0) >= 0.05 for n in ns.nprocs):
                    lines.append(f"| {r} | " + " | ".join(f"{shares[n].get(r, 0.0):.1f} %" for n in ns.nprocs) + " |")
                    for n in ns.nprocs:
                        table.append({"kind": "style", "nprocs": n, "run": "cell", "name": r, "pct": shares[n].get(r, 0.0)})
            lines += ["", f"LAMMPS' timing table above puts both pair styles under Pair, the bond and angle styles "
                      "under Bond, and the fixes with the computes they call under Modify; a rank that waits for "
                      "the other inside a style's exchange counts there. perf splits them by the function that "
                      "was running, and puts a rank's waiting (MPI's polling, its yields to the kernel) in a row of "
                      f"its own. One run of {PERF_STEPS} steps per rank count after the timed runs, sampled from 2 s in "
                      "(after the start-up).", ""]
            print("\n".join(lines[-len(rows) - 6:]), flush=True)
    if ns.output:
        Path(ns.output).write_text("\n".join(lines) + "\n")
        print(f"bench_cell: wrote {ns.output}")
    if ns.csv:
        cols = ["date", "mpi", "steps", "repeats", "kind", "nprocs", "run", "name", "atoms", "us_per_step",
                "ns_per_particle_step", "ratio", "q1", "q3", "lo", "hi", "pct"]
        with open(ns.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols)
            w.writeheader()
            for row in table:
                w.writerow({"date": day, "mpi": stack, "steps": ns.steps, "repeats": ns.repeats,
                            **{k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()}})
        print(f"bench_cell: wrote {ns.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
