"""Tables: per-frame geometry of one run, and the normalised geometry of the dryness states.

Manifest of a results directory (``<results>/manifest.csv``, written by the dryness-state runner
or by hand), one row per run, paths relative to the manifest's directory::

    label,x_over_x0,dump,data,variant,reference
    fresh,1.0,fresh/dump.lammpstrj,fresh/cell.data,model 1,1
    100kPa,,100kPa/dump.lammpstrj,100kPa/cell.data,model 1,
    0.8,0.8,x0.8/dump.lammpstrj,x0.8/cell.data,model 1,

* ``label``: name of the state; ``dump`` / ``data``: its trajectory and topology (required);
* ``x_over_x0``: X/X0 of the state; empty = its steady fluid mass / the reference's (stage 1);
* ``variant``: model variant (Fig. 9-17 put several on one figure); empty = ``model``;
* ``reference``: 1 marks the fresh state of its variant, by which it is normalised; without a
  mark, the run of the variant with the largest given X/X0 (else its first run).

The geometry of a state is the mean over the last ``window`` frames of its dump (the steady
frames), with the standard deviation as the error bar.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .io import AnalysisError, Dump, dump_timestep, read_data
from .cell import FRAME_NAMES, SHAPE, CellTopology, detached_fraction, measure_frame, wall_polygon
from .geometry import bending_energy, curvature, polygon_shape
from .format import fmt
from .parallel import parallel_map


def write_csv(path: str | Path, columns: Sequence[str], rows: Sequence[dict]) -> Path:
    """Write ``rows`` (dicts) under the header ``columns`` with deterministic number text."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            w.writerow([fmt(r[c]) for c in columns])
    tmp.replace(path)
    return path


def read_csv(path: str | Path) -> list[dict[str, str]]:
    p = Path(path)
    if not p.is_file():
        raise AnalysisError(f"table {p} does not exist")
    with open(p, newline="") as fh:
        return list(csv.DictReader(fh))


# ---------------------------------------------------------------------------- one run, frame by frame


class _RunCache:
    """Open files once per rank: (dump, data) -> (Dump, CellTopology)."""

    def __init__(self, pressure: str | None, cell: int | None = None):
        self.pressure = pressure
        self.cell = cell
        self.open: dict[tuple[str, str], tuple[Dump, CellTopology]] = {}

    def get(self, dump_path: str, data_path: str) -> tuple[Dump, CellTopology]:
        key = (str(dump_path), str(data_path))
        if key not in self.open:
            self.open[key] = (Dump(dump_path, self.pressure), CellTopology.from_topology(read_data(data_path), self.cell))
        return self.open[key]


def measure_dump(dump_path: str | Path, data_path: str | Path, frames: Sequence[int] | None = None,
                 dt: float | None = None, pressure: str | None = None, quiet: bool = False,
                 cell: int | None = None) -> list[dict]:
    """Rows of :data:`FRAME_COLUMNS` for ``frames`` (default: all) of one dump, over the MPI ranks;
    ``cell`` = molecule ID of the cell to measure (default: the data file holds one cell)."""
    cache = _RunCache(pressure, cell)
    dump, cell = cache.get(str(dump_path), str(data_path))
    if dump.n_atoms != len(cell.topology.ids):
        raise AnalysisError(f"dump {dump_path} has {dump.n_atoms} atoms, data file {data_path} has "
                            f"{len(cell.topology.ids)}")
    ks = list(range(len(dump))) if frames is None else [k % len(dump) for k in frames]
    step_dt = dt if dt is not None else dump_timestep(dump_path)

    def one(k: int) -> dict:
        d, c = cache.get(str(dump_path), str(data_path))
        return measure_frame(c, d.frame(k), step_dt, str(dump_path))

    return parallel_map(one, ks, quiet=quiet, desc="frames")


def wall_history(dump_path: str | Path, data_path: str | Path, reach: float, kb: float) -> list[dict]:
    """Per frame of one dump: ``step``, the wall's curvature sign changes (``bends``), the fraction of
    wall particles with no fluid within ``reach`` (m; ``detached``), the area (``A_m2``) and the
    bending energy for stiffness ``kb`` (N m/rad) about the round ring's joints (``bend_J``): how a
    stage-2 cell's bends and its hold on the fluid evolve during and after the mass removal.
    One pass over the frames, each wall polygon built once."""
    dump = Dump(str(dump_path))
    top = CellTopology.from_topology(read_data(str(data_path)))
    out = []
    for k in range(len(dump)):
        frame = dump.frame(k)
        poly = wall_polygon(top, frame, str(dump_path))
        out.append({"step": int(frame.step), "bends": curvature(poly).sign_changes,
                    "detached": detached_fraction(frame, reach), "A_m2": polygon_shape(poly).area,
                    "bend_J": bending_energy(poly, kb, 2.0 * math.pi / len(poly))})
    return out


def normalise_frames(rows: list[dict], reference: int = 0) -> list[dict]:
    """Add X_X0 = X / X(reference frame) for the six shape descriptors (A_A0, D_D0, ...)."""
    if not rows:
        return rows
    ref = rows[reference]
    for r in rows:
        for col, lab in SHAPE.items():
            r[f"{lab}_{lab}0"] = r[col] / ref[col] if ref[col] else math.nan
    return rows


def frame_table_columns() -> list[str]:
    return FRAME_NAMES + [f"{lab}_{lab}0" for lab in SHAPE.values()]


# ---------------------------------------------------------------------------- across runs


@dataclass(frozen=True)
class RunSpec:
    """One dryness state: its label, X/X0 (None = from the fluid mass), dump and data file."""

    label: str
    x_over_x0: float | None
    dump: str
    data: str
    variant: str = "model"
    reference: bool = False


def parse_x(text: str, where: str) -> float | None:
    """X/X0 as given in a manifest or on the command line: a number > 0, or None for '', '-', 'mass'."""
    text = text.strip()
    if text in ("", "-", "mass"):
        return None
    try:
        x = float(text)
    except ValueError:
        raise AnalysisError(f"{where}: X/X0 '{text}' is not a number (or '-' for the mass ratio)") from None
    if not x > 0.0 or not math.isfinite(x):
        raise AnalysisError(f"{where}: X/X0 = {text} must be > 0")
    return x


def read_manifest(path: str | Path) -> list[RunSpec]:
    """Runs of a manifest CSV (see the module docstring); a directory means ``<dir>/manifest.csv``."""
    p = Path(path)
    if p.is_dir():
        p = p / "manifest.csv"
    if not p.is_file():
        raise AnalysisError(f"manifest {p} does not exist")
    with open(p, newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in ("label", "dump", "data") if c not in (reader.fieldnames or [])]
        if missing:
            raise AnalysisError(f"manifest {p} lacks the column(s) {', '.join(missing)}")
        specs = []
        for n, row in enumerate(reader, start=2):
            where = f"manifest {p} line {n}"
            base = p.parent
            specs.append(RunSpec(label=row["label"].strip(), x_over_x0=parse_x(row.get("x_over_x0") or "", where),
                                 dump=str(base / row["dump"].strip()), data=str(base / row["data"].strip()),
                                 variant=(row.get("variant") or "").strip() or "model",
                                 reference=(row.get("reference") or "").strip().lower() in ("1", "yes", "true")))
    if not specs:
        raise AnalysisError(f"manifest {p} lists no runs")
    return specs


def summarise_run(spec: RunSpec, window: int = 1, dt: float | None = None, pressure: str | None = None,
                  cache: _RunCache | None = None) -> dict:
    """Mean and standard deviation of every frame column over the last ``window`` frames of a run."""
    cache = cache or _RunCache(pressure)
    dump, cell = cache.get(spec.dump, spec.data)
    if dump.n_atoms != len(cell.topology.ids):
        raise AnalysisError(f"dump {spec.dump} has {dump.n_atoms} atoms, data file {spec.data} has "
                            f"{len(cell.topology.ids)}")
    n = len(dump)
    ks = range(max(0, n - window), n)
    step_dt = dt if dt is not None else dump_timestep(spec.dump)
    rows = [measure_frame(cell, dump.frame(k), step_dt, spec.dump) for k in ks]
    out: dict = {"frames": len(rows), "step": rows[-1]["step"]}
    for c in FRAME_NAMES:
        if c in ("step",):
            continue
        v = np.array([r[c] for r in rows], dtype=float)
        out[c] = float(v.mean())
        out[c + "_std"] = float(v.std()) if len(v) > 1 else 0.0
    return out


TABLE_SHAPE = [f"{lab}_{lab}0" for lab in SHAPE.values()]
TABLE_COLUMNS = (["label", "variant", "x_over_x0", "x_source"]
                 + [c for lab in TABLE_SHAPE for c in (lab, lab + "_std")]
                 + ["frames", "step", "A_m2", "P_m", "D_m", "R", "EL", "C", "fluid_mass_kg", "p_mean_Pa", "ke_J",
                    "n_outside", "n_self_intersections", "curv_sign_changes", "kappa_max_per_m"])


def _reference_index(specs: list[RunSpec], members: list[int]) -> int:
    marked = [i for i in members if specs[i].reference]
    if marked:
        return marked[0]
    given = [i for i in members if specs[i].x_over_x0 is not None]
    if given:
        return max(given, key=lambda i: (specs[i].x_over_x0, -i))
    return members[0]


def states_table(specs: Sequence[RunSpec], window: int = 1, dt: float | None = None, pressure: str | None = None,
                 quiet: bool = False, cell: int | None = None) -> list[dict]:
    """The normalised table of the dryness states (rows of :data:`TABLE_COLUMNS`), over the MPI ranks.

    Rows are ordered by variant (first appearance) and then by decreasing X/X0.
    """
    specs = list(specs)
    if window < 1:
        raise AnalysisError(f"window = {window} must be at least 1 frame")
    labels = [(s.variant, s.label) for s in specs]
    if len(set(labels)) != len(labels):
        raise AnalysisError("two runs share one (variant, label)")
    cache = _RunCache(pressure, cell)
    summaries = parallel_map(lambda s: summarise_run(s, window, dt, pressure, cache), specs, quiet=quiet,
                             desc="runs")
    variants = list(dict.fromkeys(s.variant for s in specs))
    rows: list[dict] = []
    for var in variants:
        members = [i for i, s in enumerate(specs) if s.variant == var]
        iref = _reference_index(specs, members)
        ref, xref = summaries[iref], specs[iref].x_over_x0 or 1.0
        block = []
        for i in members:
            s, m = specs[i], summaries[i]
            if s.x_over_x0 is not None:
                x, src = s.x_over_x0, "given"
            else:
                x, src = xref * m["fluid_mass_kg"] / ref["fluid_mass_kg"], "mass"
            row = {"label": s.label, "variant": var, "x_over_x0": x, "x_source": src}
            for col, lab in SHAPE.items():
                row[f"{lab}_{lab}0"] = m[col] / ref[col]
                row[f"{lab}_{lab}0_std"] = m[col + "_std"] / ref[col]
            for c in TABLE_COLUMNS:
                if c not in row:
                    row[c] = m[c]
            block.append(row)
        block.sort(key=lambda r: -r["x_over_x0"])
        rows += block
    return rows
