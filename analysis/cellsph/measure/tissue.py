"""Measuring a tissue of cells from a data file and a dump frame (docs/tissue.md).

Every molecule ID is one cell; its wall ring comes from the bonds between wall atoms of that molecule
(:func:`cellsph.measure.geometry.ring_order`: bonds to other molecules, the middle lamella, are left
out), so no atom numbering is assumed.  For each cell: the shape descriptors of its wall polygon
(:func:`~cellsph.measure.geometry.polygon_shape`, the formulas of ``compute cell/geometry``), its
fluid mass, and three checks of the tissue's integrity: fluid particles outside their own cell,
fluid particles inside another cell, wall particles inside another cell.  Interior and boundary
cells are told apart by where their lamellae are in the built tissue (the data file's positions, so
that a cell keeps its kind through the states): seen from the cell's centroid, the directions of its
wall atoms bonded to other cells leave no gap wider than :data:`INTERIOR_GAP` degrees for an interior
cell.  A hexagonal tissue's interior cell has 60 degrees between its six neighbours and a boundary
cell faces the outside over 180 degrees or more; in a disordered tissue of 19 Voronoi cells the
cells that do not touch the tissue's edge have gaps of 28-49 degrees, those that do 102-207.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import GeometryError, Shape, points_inside, polygon_shape, ring_order, unwrap_ring
from .io import AnalysisError, Frame, Topology

#: widest gap (degrees) between the lamella directions of an interior cell (see the module's docstring)
INTERIOR_GAP = 90.0

FLUID_TYPE, WALL_TYPE = 1, 2


@dataclass
class TissueCell:
    """One cell of a frame."""

    mol: int                 #: molecule ID
    shape: Shape             #: its wall polygon's descriptors (SI)
    fluid_mass: float        #: its fluid mass (kg; NaN if the frame has no masses)
    neighbours: int          #: cells it is joined to by lamella bonds
    interior: bool           #: as many neighbours as any cell of the tissue
    fluid_outside: int       #: its fluid particles outside its own wall polygon
    fluid_in_other: int      #: its fluid particles inside another cell's polygon
    wall_in_other: int       #: its wall particles inside another cell's polygon
    polygon: np.ndarray      #: (n, 2) its wall in ring order (m)
    pressure: float = float("nan")    #: mean pressure of its fluid particles (Pa; NaN if the frame has none)

    def row(self) -> dict[str, float | int]:
        """The cell as a row of :data:`TISSUE_COLUMNS`."""
        s = self.shape
        return {"mol": self.mol, "interior": int(self.interior), "neighbours": self.neighbours,
                "A_m2": s.area, "P_m": s.perimeter, "D_m": s.diameter, "R": s.roundness, "EL": s.elongation,
                "C": s.compactness, "xc_m": s.xc, "yc_m": s.yc, "fluid_mass_kg": self.fluid_mass,
                "fluid_outside": self.fluid_outside, "fluid_in_other": self.fluid_in_other,
                "wall_in_other": self.wall_in_other, "Pmean_Pa": self.pressure}


#: columns of ``cellsph-analyse tissue`` (units: m, m^2, kg; counts of particles)
TISSUE_COLUMNS = ["mol", "interior", "neighbours", "A_m2", "P_m", "D_m", "R", "EL", "C", "xc_m", "yc_m",
                  "fluid_mass_kg", "fluid_outside", "fluid_in_other", "wall_in_other", "Pmean_Pa"]


def cell_rings(top: Topology) -> dict[int, np.ndarray]:
    """Molecule ID -> the atom IDs of its wall in ring order (from its own bonds)."""
    rings = {}
    for m in np.unique(top.mol[top.types == WALL_TYPE]):
        wall = top.ids[(top.mol == m) & (top.types == WALL_TYPE)]
        try:
            rings[int(m)] = ring_order(wall, top.bonds)
        except GeometryError as exc:
            raise AnalysisError(f"data file {top.path}: cell {int(m)}: {exc}") from None
    if not rings:
        raise AnalysisError(f"data file {top.path} has no wall atoms (type {WALL_TYPE})")
    return rings


def _lamella_bonds(top: Topology):
    """(molecule a, atom a, molecule b, atom b) of every bond between two molecules (the middle lamella)."""
    mol_of = dict(zip(top.ids.tolist(), top.mol.tolist()))
    for a, b in top.bonds:
        ma, mb = mol_of.get(int(a)), mol_of.get(int(b))
        if ma is not None and mb is not None and ma != mb:
            yield ma, int(a), mb, int(b)


def lamella_neighbours(top: Topology) -> dict[int, set[int]]:
    """Molecule ID -> the molecules its wall is bonded to (the middle lamella)."""
    out: dict[int, set[int]] = {int(m): set() for m in np.unique(top.mol)}
    for ma, _, mb, _ in _lamella_bonds(top):
        out[ma].add(mb)
        out[mb].add(ma)
    return out


def lamella_atoms(top: Topology) -> dict[int, list[int]]:
    """Molecule ID -> the IDs of its wall atoms bonded to another molecule."""
    out: dict[int, list[int]] = {int(m): [] for m in np.unique(top.mol)}
    for ma, a, mb, b in _lamella_bonds(top):
        out[ma].append(a)
        out[mb].append(b)
    return out


def widest_gap(directions: np.ndarray) -> float:
    """The widest angle (degrees) between consecutive directions (radians) around the circle (360 for
    fewer than two)."""
    if len(directions) < 2:
        return 360.0
    a = np.sort(np.mod(directions, 2.0 * np.pi))
    gaps = np.diff(np.concatenate([a, [a[0] + 2.0 * np.pi]]))
    return float(np.degrees(gaps.max()))


def measure_tissue(top: Topology, frame: Frame) -> list[TissueCell]:
    """Every cell of ``frame`` (atoms of ``top``), by molecule ID."""
    rings = cell_rings(top)
    nbrs = lamella_neighbours(top)
    lam = lamella_atoms(top)
    index = {int(i): k for k, i in enumerate(frame.ids)}
    missing = [int(i) for i in top.ids if int(i) not in index]
    if missing:
        raise AnalysisError(f"the frame at step {frame.step} lacks atom {missing[0]} of {top.path}")
    rows = np.array([index[int(i)] for i in top.ids])
    xy = frame.xy[rows]
    mass = frame.mass[rows] if frame.mass is not None else None
    press = frame.pressure[rows] if frame.pressure is not None else None
    polys = {}
    for m, ring in rings.items():
        k = np.searchsorted(top.ids, ring)
        polys[m] = unwrap_ring(xy[k], frame.box, frame.periodic)
    # bounding boxes: only a cell whose box overlaps this cell's particles' box can hold one of them
    boxes = {m: (poly.min(axis=0), poly.max(axis=0)) for m, poly in polys.items()}
    cells = []
    for m, poly in polys.items():
        shape = polygon_shape(poly)
        built = top.xy[np.searchsorted(top.ids, rings[m])]
        ends = top.xy[np.searchsorted(top.ids, lam[m])] if lam.get(m) else np.zeros((0, 2))
        bs = polygon_shape(unwrap_ring(built, top.box, frame.periodic))
        c = (bs.xc, bs.yc)
        interior = widest_gap(np.arctan2(ends[:, 1] - c[1], ends[:, 0] - c[0])) < INTERIOR_GAP
        fluid = (top.mol == m) & (top.types == FLUID_TYPE)
        wall = (top.mol == m) & (top.types == WALL_TYPE)
        inside = points_inside(xy[fluid], poly)
        in_other = np.zeros(int(fluid.sum()), bool)
        wall_other = np.zeros(int(wall.sum()), bool)
        mine = xy[fluid | wall]
        lo, hi = mine.min(axis=0), mine.max(axis=0)
        for j, other in polys.items():
            if j != m and np.all(boxes[j][0] <= hi) and np.all(boxes[j][1] >= lo):
                in_other |= points_inside(xy[fluid], other)
                wall_other |= points_inside(xy[wall], other)
        cells.append(TissueCell(
            mol=m, shape=shape,
            fluid_mass=float(mass[fluid].sum()) if mass is not None else float("nan"),
            neighbours=len(nbrs.get(m, ())), interior=bool(interior),
            fluid_outside=int(np.count_nonzero(~inside)), fluid_in_other=int(np.count_nonzero(in_other)),
            wall_in_other=int(np.count_nonzero(wall_other)), polygon=poly,
            pressure=float(press[fluid].mean()) if press is not None and fluid.any() else float("nan")))
    return cells


def quartiles(values: np.ndarray) -> tuple[float, float, float]:
    """(median, first quartile, third quartile) of ``values`` (NaN if empty)."""
    v = np.asarray(values, float)
    if len(v) == 0:
        return float("nan"), float("nan"), float("nan")
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return float(med), float(q1), float(q3)
