"""Per-frame measurements of a cell: geometry (as ``compute cell/geometry``), fluid state, defects.

A :class:`CellTopology` holds what does not change along a trajectory (the ring order of the
wall from the data file's bonds, which atoms are fluid); :func:`measure_frame` turns one dump
frame into one row of :data:`FRAME_COLUMNS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.builder import FLUID_TYPE, WALL_TYPE
from .geometry import (GeometryError, curvature, minimum_image, points_inside, polygon_shape, ring_order,
                       self_intersections, unwrap_ring)
from .io import AnalysisError, Frame, Topology

#: per-frame columns and their units
FRAME_COLUMNS: list[tuple[str, str]] = [
    ("step", "-"), ("time_s", "s"),
    ("A_m2", "m^2"), ("P_m", "m"), ("D_m", "m"), ("R", "-"), ("EL", "-"), ("C", "-"),
    ("xc_m", "m"), ("yc_m", "m"), ("major_m", "m"), ("minor_m", "m"),
    ("n_wall", "-"), ("n_fluid", "-"), ("fluid_mass_kg", "kg"), ("p_mean_Pa", "Pa"), ("ke_J", "J"),
    ("n_outside", "-"), ("n_self_intersections", "-"),
    ("curv_sign_changes", "-"), ("n_concave", "-"), ("kappa_max_per_m", "1/m"), ("kappa_rms_per_m", "1/m"),
    ("turning_excess_rad", "rad"),
]
FRAME_NAMES = [c for c, _ in FRAME_COLUMNS]
#: the six normalised descriptors of the paper (Section 3): column -> label
SHAPE = {"A_m2": "A", "D_m": "D", "P_m": "P", "R": "R", "EL": "EL", "C": "C"}


@dataclass
class CellTopology:
    """The fixed part of a cell: atom IDs by role and the wall ring order."""

    topology: Topology
    ring_ids: np.ndarray      #: wall atom IDs in ring order
    fluid_ids: np.ndarray     #: fluid atom IDs (sorted)

    @classmethod
    def from_topology(cls, top: Topology, mol: int | None = None, wall_type: int = WALL_TYPE,
                      fluid_type: int = FLUID_TYPE) -> "CellTopology":
        """The cell of molecule ``mol`` (default: all atoms, which must then hold one cell)."""
        sel = np.ones(len(top.ids), dtype=bool) if mol is None else top.mol == mol
        if not np.any(sel):
            raise AnalysisError(f"data file {top.path} has no atoms of molecule (cell) {mol}")
        wall = top.ids[sel & (top.types == wall_type)]
        if len(wall) == 0:
            raise AnalysisError(f"data file {top.path} has no wall atoms (type {wall_type})")
        try:
            ring = ring_order(wall, top.bonds)
        except GeometryError as exc:
            cells = np.unique(top.mol[top.types == wall_type])
            hint = f" (it holds {len(cells)} cells: choose one with --cell MOL)" if mol is None and len(cells) > 1 else ""
            raise AnalysisError(f"data file {top.path}: {exc}{hint}") from None
        return cls(top, ring, top.ids[sel & (top.types == fluid_type)])


def atom_rows(frame: Frame, ids: np.ndarray, path: str = "") -> np.ndarray:
    """Rows of the atom IDs ``ids`` in ``frame`` (an error names the first one missing)."""
    pos = np.searchsorted(frame.ids, ids)
    bad = (pos >= len(frame.ids)) | (frame.ids[np.minimum(pos, len(frame.ids) - 1)] != ids)
    if np.any(bad):
        raise AnalysisError(f"dump {path}: atom {int(ids[np.argmax(bad)])} of the data file is missing "
                            f"at step {frame.step}")
    return pos


def wall_polygon(cell: CellTopology, frame: Frame, path: str = "") -> np.ndarray:
    """The wall vertices (n, 2) of ``frame`` in ring order, unwrapped along the ring."""
    return unwrap_ring(frame.xy[atom_rows(frame, cell.ring_ids, path)], frame.box, frame.periodic)


def measure_frame(cell: CellTopology, frame: Frame, dt: float = 1e-9, path: str = "") -> dict[str, float]:
    """One row of :data:`FRAME_COLUMNS` for ``frame``.

    Fluid mass and kinetic energy use the dump's ``mass`` column, else the data file's rmass;
    the mean pressure is the plain mean over fluid atoms of the pressure column (NaN without
    one); the kinetic energy is (1/2) sum m (vx^2 + vy^2) over all atoms (NaN without velocities).
    """
    poly = wall_polygon(cell, frame, path)
    try:
        shape = polygon_shape(poly)
    except GeometryError as exc:
        raise AnalysisError(f"dump {path}: step {frame.step}: {exc}") from None
    frows = atom_rows(frame, cell.fluid_ids, path)
    top = cell.topology
    if frame.mass is not None:
        mass = frame.mass
    elif top.mass is not None:
        mass = np.empty(len(frame.ids))
        mass[:] = np.nan
        mass[atom_rows(frame, top.ids, path)] = top.mass
    else:
        mass = None
    fluid_xy = frame.xy[frows]
    # fluid relative to the polygon's centroid by minimum image, so periodic images land inside
    centre = np.array([shape.xc, shape.yc])
    fluid_xy = centre + minimum_image(fluid_xy - centre, frame.box, frame.periodic)
    outside = int(np.count_nonzero(~points_inside(fluid_xy, poly)))
    curv = curvature(poly)
    ke = math.nan
    if frame.vxy is not None and mass is not None:
        ke = float(0.5 * np.sum(mass * (frame.vxy[:, 0] ** 2 + frame.vxy[:, 1] ** 2)))
    return {
        "step": frame.step, "time_s": frame.step * dt,
        "A_m2": shape.area, "P_m": shape.perimeter, "D_m": shape.diameter, "R": shape.roundness,
        "EL": shape.elongation, "C": shape.compactness, "xc_m": shape.xc, "yc_m": shape.yc,
        "major_m": shape.major, "minor_m": shape.minor,
        "n_wall": len(poly), "n_fluid": len(frows),
        "fluid_mass_kg": float(np.sum(mass[frows])) if mass is not None else math.nan,
        "p_mean_Pa": float(np.mean(frame.pressure[frows])) if frame.pressure is not None and len(frows) else math.nan,
        "ke_J": ke,
        "n_outside": outside, "n_self_intersections": self_intersections(poly),
        "curv_sign_changes": curv.sign_changes, "n_concave": curv.concave,
        "kappa_max_per_m": curv.kappa_max, "kappa_rms_per_m": curv.kappa_rms,
        "turning_excess_rad": curv.turning_excess,
    }


def detached_fraction(frame: Frame, reach: float, fluid_type: int = FLUID_TYPE, wall_type: int = WALL_TYPE) -> float:
    """Fraction of the wall particles of ``frame`` with no fluid particle within ``reach`` (m), e.g.
    the wall-fluid attraction's range 2 h0: those the fluid no longer holds."""
    fl, wl = frame.types == fluid_type, frame.types == wall_type
    if not np.any(wl):
        raise AnalysisError(f"step {frame.step}: no wall particles (type {wall_type})")
    if not np.any(fl):
        return 1.0
    fxy = frame.xy[fl]
    dmin = np.array([np.min(np.hypot(fxy[:, 0] - x, fxy[:, 1] - y)) for x, y in frame.xy[wl]])
    return float(np.mean(dmin > reach))
