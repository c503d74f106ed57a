"""cellsph-analyse: measure dumped cells, tabulate and plot them (MPI-parallel).

Subcommands (each has --help):

* ``frames``     per-frame geometry of one dump -> CSV (frames over the MPI ranks);
* ``table``      the dryness states -> normalised table (CSV), six-panel figure, snapshots
                 (runs over the MPI ranks);
* ``snapshots``  cells of several runs side by side (Fig. 5 layout);
* ``timeseries`` one run against time: thermo columns of its log and/or the dump's geometry.

In parallel: ``mpiexec -n 2 python -m cellsph.measure.cli table ...``; the files written are the same
as on one rank (rank 0 writes).  Errors in the inputs stop every rank with one line naming
the problem and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

import numpy as np

from .geometry import GeometryError, minimum_image
from .io import AnalysisError, Dump, log_timestep, read_data, thermo_series
from .cell import CellTopology, atom_rows, wall_polygon
from .parallel import rank_size
from .table import (RunSpec, TABLE_COLUMNS, parse_x, frame_table_columns, measure_dump, normalise_frames,
                    read_manifest, states_table, write_csv)

PROG = "cellsph-analyse"


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dt", type=float, default=None, help="time step in s, time = step*dt (default: the last "
                   "'timestep' of the log.lammps beside each dump, else Table 1's 1e-9)")
    p.add_argument("--pressure", metavar="COLUMN",
                   help="per-atom pressure column of the dump (default: the first whose name contains 'press')")
    p.add_argument("--cell", type=int, metavar="MOL",
                   help="molecule ID of the cell to measure when a data file holds several (default: one cell)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.add_argument("--dpi", type=int, default=100, help="resolution of the PNG figures (default %(default)s)")


def _runs_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("runs (a manifest, or --run once per state)")
    g.add_argument("--manifest", metavar="CSV|DIR",
                   help="manifest CSV, or a results directory holding manifest.csv (see cellsph.measure.table)")
    g.add_argument("--run", nargs=4, action="append", metavar=("LABEL", "X", "DUMP", "DATA"), default=[],
                   help="one state: label, X/X0 ('-' = fluid mass / reference's), dump file, data file")
    g.add_argument("--variant", default="model", help="variant name of the --run states (default %(default)s)")
    g.add_argument("--reference", metavar="LABEL", help="label of the fresh --run state (default: largest X/X0)")


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Run from a shell or under mpiexec: mpiexec -n 2 python -m cellsph.measure.cli ...")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("frames", help="per-frame geometry of one dump -> CSV",
                       description="Per-frame geometry of one dump (columns: see cellsph.measure.FRAME_COLUMNS), "
                                   "normalised by a reference frame -> CSV.")
    p.add_argument("dump", help="dump custom file (id type x y ... [vx vy mass d_rho pressure])")
    p.add_argument("--data", required=True, help="data file of the run (bonds give the wall ring order)")
    p.add_argument("-o", "--output", required=True, help="CSV to write")
    p.add_argument("--reference-frame", type=int, default=0,
                   help="frame index that A_A0 ... C_C0 are relative to (-1 = last; default %(default)s)")
    p.add_argument("--stride", type=int, default=1, help="every N-th frame (default %(default)s)")
    _common(p)

    p = sub.add_parser("table", help="dryness states -> normalised table, six-panel figure, snapshots",
                       description="Normalised geometry (A/A0, D/D0, P/P0, R/R0, EL/EL0, C/C0) of the dryness "
                                   "states against X/X0 -> CSV; optionally the six-panel figure and snapshots.")
    _runs_args(p)
    p.add_argument("-o", "--output", required=True, help="CSV table to write")
    p.add_argument("--figure", help="PNG of the six panels against X/X0 (Fig. 7 / 9-17 layout)")
    p.add_argument("--snapshots", help="PNG of the cells, last frame of each run (Fig. 5 layout)")
    p.add_argument("--window", type=int, default=1,
                   help="steady frames averaged at the end of each dump (default %(default)s)")
    p.add_argument("--ncols", type=int, help="snapshot panels per row (default: up to 4)")
    p.add_argument("--title", default="", help="figure title")
    _common(p)

    p = sub.add_parser("snapshots", help="cells of several runs side by side (Fig. 5 layout)",
                       description="Wall and fluid particles of one frame of each run, on one scale.")
    _runs_args(p)
    p.add_argument("-o", "--output", required=True, help="PNG to write")
    p.add_argument("--frame", type=int, default=-1, help="frame index of every dump (default: last)")
    p.add_argument("--ncols", type=int, help="panels per row (default: up to 4)")
    _common(p)

    p = sub.add_parser("timeseries", help="one run against time (thermo log and/or dump)",
                       description="Quantities of one run against time: the thermo columns of its log (by "
                                   "header name) and/or the dump's geometry, pressure, mass, kinetic energy.")
    p.add_argument("--log", help="LAMMPS log file")
    p.add_argument("--columns", help="comma-separated thermo columns (default: all but Step, Time, Elapsed, CPU)")
    p.add_argument("--dump", help="dump file (with --data): adds A/A0, P/P0, R, EL, pressure, mass, KE")
    p.add_argument("--data", help="data file of the dump")
    p.add_argument("-o", "--output", required=True, help="PNG to write")
    p.add_argument("--csv", help="also write the per-frame table of the dump to this CSV")
    p.add_argument("--title", default="", help="figure title")
    _common(p)

    p = sub.add_parser("tissue", help="every cell of one frame of a tissue dump -> CSV (and a picture)",
                       description="Every cell (molecule ID) of one frame of a tissue dump: its wall polygon's "
                                   "descriptors, its fluid mass, its lamella neighbours and interior/boundary, and "
                                   "the integrity checks (columns: cellsph.measure.tissue.TISSUE_COLUMNS) -> CSV.")
    p.add_argument("dump", help="dump custom file of the tissue (id type x y ... [mass])")
    p.add_argument("--data", required=True, help="the tissue's data file (each cell's bonds give its wall ring)")
    p.add_argument("-o", "--output", required=True, help="CSV to write")
    p.add_argument("--frame", type=int, default=-1, help="frame index (default: last)")
    p.add_argument("--figure", help="PNG of the cells")
    _common(p)
    return ap


# ---------------------------------------------------------------------------- commands


def _specs(ns: argparse.Namespace) -> list[RunSpec]:
    specs: list[RunSpec] = []
    if ns.manifest:
        specs += read_manifest(ns.manifest)
    for label, x, dump, data in ns.run:
        specs.append(RunSpec(label, parse_x(x, f"--run {label}"), dump, data, ns.variant,
                             reference=(label == ns.reference)))
    if not specs:
        raise AnalysisError("no runs: give --manifest or --run LABEL X DUMP DATA")
    if ns.reference and not any(s.reference for s in specs):
        raise AnalysisError(f"--reference {ns.reference} is not the label of a --run")
    return specs


def snapshots(specs: Sequence[RunSpec], frame: int, pressure: str | None,
              xs: dict[tuple[str, str], float] | None = None, mol: int | None = None):
    """One :class:`~cellsph.measure.plots.Snapshot` per run: its wall and fluid at ``frame``, titled by
    label and X/X0 (``xs`` by (variant, label) overrides a spec's own X/X0)."""
    from .plots import Snapshot

    snaps = []
    for s in specs:
        cell = CellTopology.from_topology(read_data(s.data), mol)
        dump = Dump(s.dump, pressure)
        fr = dump.frame(frame)
        dump.close()
        wall = wall_polygon(cell, fr, s.dump)
        centre = wall.mean(axis=0)
        fluid = centre + minimum_image(fr.xy[atom_rows(fr, cell.fluid_ids, s.dump)] - centre, fr.box, fr.periodic)
        x = (xs or {}).get((s.variant, s.label), s.x_over_x0)
        title = s.label if x is None else f"{s.label}  X/X$_0$={x:.3g}"
        if len({t.variant for t in specs}) > 1:
            title = f"{s.variant}: {title}"
        snaps.append(Snapshot(title, wall, fluid))
    return snaps


def cmd_frames(ns: argparse.Namespace) -> int:
    if ns.stride < 1:
        raise AnalysisError(f"--stride {ns.stride} must be at least 1")
    n = len(Dump(ns.dump, ns.pressure))
    rows = measure_dump(ns.dump, ns.data, list(range(0, n, ns.stride)), ns.dt, ns.pressure, ns.quiet, ns.cell)
    if not -len(rows) <= ns.reference_frame < len(rows):
        raise AnalysisError(f"--reference-frame {ns.reference_frame}: the table has {len(rows)} frames")
    rows = normalise_frames(rows, ns.reference_frame)
    if rank_size()[0] == 0:
        write_csv(ns.output, frame_table_columns(), rows)
        print(f"{PROG}: wrote {ns.output} ({len(rows)} frames)")
    return 0


def cmd_table(ns: argparse.Namespace) -> int:
    specs = _specs(ns)
    rows = states_table(specs, ns.window, ns.dt, ns.pressure, ns.quiet, ns.cell)
    if rank_size()[0] != 0:
        return 0
    write_csv(ns.output, TABLE_COLUMNS, rows)
    print(f"{PROG}: wrote {ns.output} ({len(rows)} runs)")
    if ns.figure:
        from .plots import states_figure

        states_figure(rows, ns.figure, ns.title, dpi=ns.dpi)
        print(f"{PROG}: wrote {ns.figure}")
    if ns.snapshots:
        from .plots import snapshot_figure

        xs = {(r["variant"], r["label"]): r["x_over_x0"] for r in rows}
        order = sorted(specs, key=lambda s: [(r["variant"], r["label"]) for r in rows].index((s.variant, s.label)))
        snapshot_figure(snapshots(order, -1, ns.pressure, xs, ns.cell), ns.snapshots, ns.ncols, dpi=ns.dpi)
        print(f"{PROG}: wrote {ns.snapshots}")
    return 0


def cmd_snapshots(ns: argparse.Namespace) -> int:
    specs = _specs(ns)
    snaps = snapshots(specs, ns.frame, ns.pressure, mol=ns.cell)
    if rank_size()[0] == 0:
        from .plots import snapshot_figure

        snapshot_figure(snaps, ns.output, ns.ncols, dpi=ns.dpi)
        print(f"{PROG}: wrote {ns.output}")
    return 0


_SKIP = {"Step", "Time", "Elapsed", "CPU", "Elaplong", "CPULeft", "TimeoutLeft", "Cpu", "S/CPU", "T/CPU"}


def cmd_timeseries(ns: argparse.Namespace) -> int:
    if not ns.log and not ns.dump:
        raise AnalysisError("nothing to plot: give --log and/or --dump with --data")
    if ns.dump and not ns.data:
        raise AnalysisError("--dump needs --data (the bonds give the wall ring)")
    series: list[tuple[str, np.ndarray, np.ndarray]] = []
    if ns.log:
        th = thermo_series(ns.log)
        if "Time" in th.columns:
            t = th.column("Time")
        else:
            dt = ns.dt if ns.dt is not None else log_timestep(ns.log)
            t = th.column("Step") * dt if "Step" in th.columns else np.arange(len(th.data)) * dt
        cols = ns.columns.split(",") if ns.columns else [c for c in th.columns if c not in _SKIP]
        for c in cols:
            if c not in th.columns:
                raise AnalysisError(f"log file {ns.log} has no thermo column '{c}' (has: {' '.join(th.columns)})")
            series.append((c, t, th.column(c)))
    rows = None
    if ns.dump:
        rows = normalise_frames(measure_dump(ns.dump, ns.data, None, ns.dt, ns.pressure, ns.quiet, ns.cell), 0)
        t = np.array([r["time_s"] for r in rows])
        get = lambda c: np.array([float(r[c]) for r in rows])  # noqa: E731
        series += [("A/A$_0$ (frame 0)", t, get("A_A0")), ("P/P$_0$ (frame 0)", t, get("P_P0")),
                   ("R, roundness", t, get("R")), ("EL, elongation", t, get("EL"))]
        for c, lab in (("p_mean_Pa", "mean fluid pressure (Pa)"), ("fluid_mass_kg", "fluid mass (kg)"),
                       ("ke_J", "kinetic energy (J)")):
            y = get(c)
            if not np.all(np.isnan(y)):
                series.append((lab, t, y))
        series.append(("curvature sign changes", t, get("curv_sign_changes")))
    if rank_size()[0] != 0:
        return 0
    if rows is not None and ns.csv:
        write_csv(ns.csv, frame_table_columns(), rows)
        print(f"{PROG}: wrote {ns.csv}")
    from .plots import timeseries_figure

    timeseries_figure(series, ns.output, ns.title, dpi=ns.dpi)
    print(f"{PROG}: wrote {ns.output}")
    return 0


def cmd_tissue(ns: argparse.Namespace) -> int:
    from .plots import tissue_figure
    from .tissue import TISSUE_COLUMNS, measure_tissue

    top = read_data(ns.data)
    dump = Dump(ns.dump, ns.pressure)
    if not -len(dump) <= ns.frame < len(dump):
        raise AnalysisError(f"--frame {ns.frame}: the dump has {len(dump)} frames")
    fr = dump.frame(ns.frame)
    dump.close()
    cells = measure_tissue(top, fr)
    if rank_size()[0] == 0:
        write_csv(ns.output, TISSUE_COLUMNS, [c.row() for c in cells])
        if ns.figure:
            tissue_figure([(f"step {fr.step}", [c.polygon for c in cells])], ns.figure, dpi=ns.dpi)
        bad = sum(c.fluid_outside + c.fluid_in_other + c.wall_in_other for c in cells)
        print(f"{PROG}: wrote {ns.output} ({len(cells)} cells, step {fr.step}; "
              f"{bad} particle(s) outside their cell or inside another)")
    return 0


COMMANDS = {"frames": cmd_frames, "table": cmd_table, "snapshots": cmd_snapshots, "timeseries": cmd_timeseries,
            "tissue": cmd_tissue}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cellsph-analyse`` and ``python -m cellsph.measure.cli``."""
    ns = parser().parse_args(argv)
    try:
        return COMMANDS[ns.command](ns)
    except (AnalysisError, GeometryError, OSError) as exc:
        if rank_size()[0] == 0:
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            print(f"{PROG} {ns.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
