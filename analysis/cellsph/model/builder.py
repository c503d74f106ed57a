"""Cell builder: a LAMMPS data file for one 2-D plant cell (docs/model.md, 'Initial cell').

Wall: ``n_w`` particles equally spaced on the circle of radius ``R0 = D0/2``, bonded
in ring order (bond type 1) with one angle per joint (angle type 1).  The wall
spacing ``x0`` is the chord ``2 R0 sin(pi/n_w)``.

Fluid layout (``CellSpec.layout``, ``--layout``; default ``fluidlayout`` of inputs/params.lmp):

* ``'grid'`` (default): the square grid of spacing ``x0`` with nodes at
  ``((i+1/2) x0, (j+1/2) x0)`` about the cell centre, keeping the nodes with
  ``r < R0 - eps0``.  This reproduces the paper's (n_w, n_f) pairs (40,120) ... (160,1992)
  exactly.  eps0 is then only an upper bound on the gap: eps0/x0 = 0.1 and 0.2 keep the same
  nodes (none falls between), and the real gap between the outermost nodes and the wall line
  varies along the wall (the outermost node is 0.22 x0 inside the wall line at n_w = 100,
  0.33 x0 at n_w = 40).
* ``'rings'``: boundary-conforming concentric rings.  Ring k (k = 0 outermost) has radius
  ``r_k = R0 - eps0 - k x0``, so eps0 is exactly the gap between the outermost fluid particles
  and the wall line; rings continue inward while ``r_k >= x0/2``; if the next radius lies in
  ``[0, x0/2)`` that ring is replaced by one particle at the centre (so the centre particle is
  at least x0 from the innermost ring; when that radius is < 0 there is no centre particle).
  Ring k holds ``N_k = max(1, round(2 pi r_k / x0))`` particles equally spaced, at angles
  ``2 pi (j + (k+1)/2) / N_k``: successive rings are rotated by half their own spacing, and the
  outermost one by half a spacing off the wall particle at angle 0.  n_f (eps0/x0 = 0.2 / 0.1):
  n_w = 40: 140 / 143, 60: 304 / 309, 80: 533 / 542, 100: 826 / 836, 120: 1182 / 1195,
  140: 1602 / 1616, 160: 2085 / 2101 (the grid's: the paper's 120 ... 1992 at both, except
  80: 500, 140: 1544, 160: 2016 at 0.1).  Rings are x0 apart radially, so the closest two fluid
  particles are neighbours on a ring: 0.84 to 0.98 x0 apart at n_w = 40, 60, ..., 160 and
  eps0/x0 = 0.1, 0.2, never below 0.788 x0 (a ring of N_k = 4 at radius 0.56 x0; the smallest
  over n_w = 40 ... 160 and eps0/x0 = 0.1 ... 0.3).  The outermost ring has about n_w - 1
  particles against the wall's n_w, so somewhere one of them faces a wall particle at
  distance eps0: with the decks' fluid-wall contact distance 1.15 x0 (tuned on the grid's
  start, about 0.4 x0 from the nearest wall particle) eps0/x0 = 0.2 makes a violent start
  (docs/model.md, 'Initial cell'); eps0/x0 of about 0.45 starts as gently as the grid.

Fluid masses (``CellSpec.volumes``, ``--volumes``; default ``fluidvolumes``): the fluid total is
``fraction * M0`` with ``M0 = rho0 pi R0^2 Z0``.

* ``'uniform'`` (default): shared equally, ``fraction * M0 / n_f`` each.  On the grid
  ``n_f x0^2`` is 0.990 pi R0^2, so each particle's volume ``m / (rho0 Z0)`` is 1.01 x0^2,
  not the x0^2 of the grid cell it stands for.
* ``'cells'``: particle i gets ``fraction * rho0 * Z0 * a_i``, ``a_i`` the area of the part of
  the disc of radius R0 nearest to its node (its Voronoi cell among the fluid nodes, clipped to
  the disc), so ``sum a_i = pi R0^2`` and the total is still ``fraction * M0``; each particle's
  volume ``m / (rho Z0)`` is then the area it stands for.  Grid: a node whose four edge
  neighbours are kept and whose square lies inside the disc has exactly ``a_i = x0^2``; the
  others (the boundary band) are measured on a raster of pixel x0/64 (nearest node by
  ``scipy.spatial.cKDTree``) and then scaled by one common factor so that ``sum a_i = pi R0^2``
  to round-off (the raster's own total error is 1e-5 of pi R0^2 or less; see ``_grid_areas``).
  Rings: analytic annular sectors: ring k owns ``[r_k - x0/2, r_k + x0/2]`` shared equally by
  its N_k particles, the outermost ring up to R0 (it owns the gap), the innermost ring (or the
  centre particle) down to 0; the sum is pi R0^2 exactly.

The areas are those of the nodes before ``jitter`` perturbs the positions.  Wall: total
``wall_mass_ratio * M0`` shared equally.

Data file: ``atom_style angle`` (atom-ID molecule-ID atom-type x y z), atom type 1
= fluid, 2 = wall; a ``CellProperties`` section holds per-atom ``rmass`` (kg) and
``rho`` (kg/m^3) for ``fix property/atom rmass d_rho`` (see inputs/cell_setup.lmp).
The ``Masses`` section gives each type its initial per-particle mass (the mean, where the
fluid masses differ), so that a file written back by LAMMPS' ``write_data`` reads in again;
the styles use ``rmass``.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from .params import param

FLUID_TYPE = 1
WALL_TYPE = 2

LAYOUTS = ("grid", "rings")          #: fluid layouts of CellSpec.layout
VOLUMES = ("uniform", "cells")       #: fluid mass rules of CellSpec.volumes
RASTER = 64                          #: pixels per x0 of the grid layout's boundary-cell raster


@dataclass(frozen=True)
class CellSpec:
    """Parameters of one cell; SI units."""

    # the defaults are inputs/params.lmp's (nw, D0, eps0ratio, Z0, rho0, wallmassratio,
    # fluidlayout, fluidvolumes)
    n_w: int = int(param("nw"))                            #: wall particles
    d0: float = param("D0")                                #: initial cell diameter D0 (m)
    eps_ratio: float = param("eps0ratio")                  #: eps0/x0, gap between outermost fluid and wall
    fraction: float = 1.0                                  #: fluid mass as a fraction of M0 (X/X0 of stage 2)
    z0: float = param("Z0")                                #: initial cell height Z0 (m)
    rho0: float = param("rho0")                            #: initial fluid density (kg/m^3)
    wall_mass_ratio: float = param("wallmassratio")        #: wall mass / M0
    density: str = "mass"          #: 'mass': rho = rho0*fraction (Eq. 14, mass removed at fixed volume); 'rest': rho0
    jitter: float = 0.0            #: fluid positions displaced by up to jitter*x0 in x and y (breaks the grid's symmetry), after the cells' areas
    seed: int = 12345              #: random seed of the jitter
    layout: str = str(param("fluidlayout"))    #: fluid layout: 'grid' (square grid) or 'rings' (concentric rings)
    volumes: str = str(param("fluidvolumes"))  #: fluid masses: 'uniform' (equal) or 'cells' (rho0 Z0 x own area)

    def validate(self) -> None:
        """Raise ValueError naming the first bad value."""
        if not isinstance(self.n_w, (int, np.integer)) or self.n_w < 8:
            raise ValueError(f"n_w = {self.n_w} must be an integer of at least 8")
        if not self.eps_ratio >= 0.0 or not math.isfinite(self.eps_ratio):
            raise ValueError(f"eps0/x0 = {self.eps_ratio} must be >= 0")
        if not self.d0 > 0.0 or not math.isfinite(self.d0):
            raise ValueError(f"D0 = {self.d0} must be > 0")
        if not (0.0 < self.fraction <= 1.0):
            raise ValueError(f"fraction = {self.fraction} must lie in (0, 1]")
        if not self.z0 > 0.0:
            raise ValueError(f"Z0 = {self.z0} must be > 0")
        if not self.rho0 > 0.0:
            raise ValueError(f"rho0 = {self.rho0} must be > 0")
        if not self.wall_mass_ratio > 0.0:
            raise ValueError(f"wall mass ratio = {self.wall_mass_ratio} must be > 0")
        if not (0.0 <= self.jitter < 0.5) or not math.isfinite(self.jitter):
            raise ValueError(f"jitter = {self.jitter} must lie in [0, 0.5)")
        if self.density not in ("mass", "rest"):
            raise ValueError(f"density = {self.density!r} must be 'mass' or 'rest'")
        if self.layout not in LAYOUTS:
            raise ValueError(f"layout = {self.layout!r} must be 'grid' or 'rings'")
        if self.volumes not in VOLUMES:
            raise ValueError(f"volumes = {self.volumes!r} must be 'uniform' or 'cells'")

    @property
    def r0(self) -> float:
        """Initial cell radius R0 (m)."""
        return 0.5 * self.d0

    @property
    def x0(self) -> float:
        """Wall particle spacing = fluid grid spacing (m): the chord of the n_w-gon."""
        return 2.0 * self.r0 * math.sin(math.pi / self.n_w)

    @property
    def m0(self) -> float:
        """Fresh fluid mass M0 = rho0 pi R0^2 Z0 (kg)."""
        return self.rho0 * math.pi * self.r0**2 * self.z0


@dataclass
class Cell:
    """Particles of one cell; atom IDs are 1-based positions in these arrays."""

    spec: CellSpec
    xy: np.ndarray                 #: (N, 2) positions (m), wall atoms first
    types: np.ndarray              #: (N,) atom types
    mass: np.ndarray               #: (N,) per-atom mass (kg)
    rho: np.ndarray                #: (N,) per-atom density (kg/m^3)
    bonds: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int))   #: (n_w, 2) atom IDs
    angles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), int))  #: (n_w, 3) atom IDs

    @property
    def n_wall(self) -> int:
        return int(np.count_nonzero(self.types == WALL_TYPE))

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.types == FLUID_TYPE))


def _grid_indices(spec: CellSpec) -> np.ndarray:
    """(n_f, 2) integer indices (i, j) of the kept grid nodes ((i+1/2) x0, (j+1/2) x0), row-major."""
    x0, r0 = spec.x0, spec.r0
    rmax = r0 - spec.eps_ratio * x0
    n = int(math.ceil(r0 / x0)) + 1
    k = np.arange(-n, n)
    gi, gj = np.meshgrid(k, k, indexing="xy")
    ij = np.column_stack([gi.ravel(), gj.ravel()])
    pts = (ij + 0.5) * x0
    return ij[np.hypot(pts[:, 0], pts[:, 1]) < rmax]


def fluid_grid(spec: CellSpec) -> np.ndarray:
    """Fluid nodes ((i+1/2) x0, (j+1/2) x0) with r < R0 - eps0, in row-major order."""
    return (_grid_indices(spec) + 0.5) * spec.x0


def ring_radii(spec: CellSpec) -> tuple[np.ndarray, bool]:
    """Radii r_k = R0 - eps0 - k x0 (k = 0 outermost) of the rings layout's rings, all >= x0/2,
    and whether a centre particle replaces the next ring (its radius in [0, x0/2))."""
    x0 = spec.x0
    rout = spec.r0 - spec.eps_ratio * x0
    radii = []
    k = 0
    while rout - k * x0 >= 0.5 * x0:
        radii.append(rout - k * x0)
        k += 1
    return np.array(radii), rout - k * x0 >= 0.0


def ring_counts(spec: CellSpec) -> np.ndarray:
    """Particles N_k = max(1, round(2 pi r_k / x0)) on each ring of :func:`ring_radii`."""
    radii, _ = ring_radii(spec)
    return np.maximum(1, np.rint(2.0 * math.pi * radii / spec.x0)).astype(int)


def fluid_rings(spec: CellSpec) -> np.ndarray:
    """Fluid nodes of the rings layout, outermost ring first, each ring counter-clockwise; ring k at
    angles 2 pi (j + (k+1)/2) / N_k; the centre particle (if any) last."""
    radii, centre = ring_radii(spec)
    parts = []
    for k, (r, n) in enumerate(zip(radii, ring_counts(spec))):
        phi = 2.0 * math.pi * (np.arange(n) + 0.5 * (k + 1)) / n
        parts.append(r * np.column_stack([np.cos(phi), np.sin(phi)]))
    if centre:
        parts.append(np.zeros((1, 2)))
    return np.vstack(parts) if parts else np.zeros((0, 2))


def fluid_nodes(spec: CellSpec) -> np.ndarray:
    """The unjittered fluid nodes of ``spec.layout``."""
    return fluid_rings(spec) if spec.layout == "rings" else fluid_grid(spec)


def _ring_areas(spec: CellSpec) -> np.ndarray:
    """Area a_i of each node of :func:`fluid_rings`: its equal share of its ring's annulus.
    Ring k spans [r_k - x0/2, r_k + x0/2], the outermost up to R0, the innermost (or the centre
    particle's disc) down to 0; the annuli tile the disc, so sum a_i = pi R0^2."""
    x0, r0 = spec.x0, spec.r0
    radii, centre = ring_radii(spec)
    counts = ring_counts(spec)
    # boundaries b_0 = R0 > b_1 > ... > b_m = 0 between the owners (rings, then the centre)
    inner = list(radii[1:] + 0.5 * x0) + ([radii[-1] - 0.5 * x0] if centre and len(radii) else [])
    bounds = np.array([r0] + inner + [0.0])
    annuli = math.pi * (bounds[:-1] ** 2 - bounds[1:] ** 2)
    owners = list(counts) + ([1] if centre else [])
    return np.concatenate([np.full(n, a / n) for a, n in zip(annuli, owners)])


def _grid_areas(spec: CellSpec, raster: int = RASTER) -> np.ndarray:
    """Area a_i of the part of the disc r < R0 nearest to each node of :func:`fluid_grid`.

    A node whose four edge neighbours are kept has the square of side x0 about it as its Voronoi
    cell; if that square lies inside the disc, a_i = x0^2 exactly.  The other nodes own the rest
    of the disc, measured on a raster of ``raster`` x ``raster`` pixels per grid square: each pixel
    goes to the node nearest its centre (``scipy.spatial.cKDTree``; a pixel centre equidistant from
    two nodes, as on the grid's diagonal bisectors, half to each), weighted by the fraction of it
    inside the disc (from its centre's distance to the circle, clipped to [0, 1]).  At 64 pixels
    per x0 the raster's total misses the band's exact area pi R0^2 - (exact squares) x0^2 by
    about 1e-5 of pi R0^2 or less, and a single boundary area is good to about 2e-4 x0^2 (against
    a 1024-pixel raster).  The raster areas are then scaled by the one common factor that removes
    the total's error, so sum a_i = pi R0^2 to round-off (1e-15 relative).
    """
    from scipy.spatial import cKDTree

    x0, r0 = spec.x0, spec.r0
    ij = _grid_indices(spec)
    if len(ij) == 0:
        return np.zeros(0)
    kept = {(int(i), int(j)) for i, j in ij}
    corner = np.maximum(np.abs(ij), np.abs(ij + 1))       # the square's corner farthest from the centre
    inside = np.hypot(corner[:, 0], corner[:, 1]) * x0 <= r0
    full = np.array([all(nb in kept for nb in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)))
                     for i, j in ij.tolist()])
    exact = inside & full
    area = np.zeros(len(ij))
    area[exact] = x0 * x0
    rest = np.flatnonzero(~exact)
    if len(rest) == 0:
        return area
    # the grid squares not owned exactly: every square that meets the disc, less the exact ones
    n = int(math.ceil(r0 / x0)) + 1
    owned = {(int(i), int(j)) for i, j in ij[exact]}
    sq = [(i, j) for i in range(-n, n) for j in range(-n, n)
          if (i, j) not in owned and math.hypot(max(0, i, -1 - i), max(0, j, -1 - j)) * x0 < r0]
    sq = np.array(sq, dtype=float)
    sub = (np.arange(raster) + 0.5) / raster
    px, py = np.meshgrid(sub, sub, indexing="xy")
    pix = np.column_stack([px.ravel(), py.ravel()])      # pixel centres of one square, in units of x0
    tree = cKDTree((ij[rest] + 0.5) * x0)
    pixel = x0 / raster
    counts = np.zeros(len(rest))
    chunk = max(1, 2_000_000 // len(pix))
    for s0 in range(0, len(sq), chunk):
        pts = ((sq[s0:s0 + chunk, None, :] + pix[None, :, :]) * x0).reshape(-1, 2)
        # the fraction of a pixel inside the disc, from its centre's distance to the circle (exact
        # where the circle runs along the pixel rows or columns)
        frac = np.clip((r0 - np.hypot(pts[:, 0], pts[:, 1])) / pixel + 0.5, 0.0, 1.0)
        pts, frac = pts[frac > 0.0], frac[frac > 0.0]
        d, owner = tree.query(pts, k=2)
        # a pixel centre on a bisector (the grid's diagonal ones pass through pixel centres) is
        # shared by its two nodes
        tie = d[:, 1] - d[:, 0] <= 1e-9 * x0
        w = np.where(tie, 0.5, 1.0) * frac
        counts += np.bincount(owner[:, 0], weights=w, minlength=len(rest))
        counts += np.bincount(owner[tie, 1], weights=w[tie], minlength=len(rest))
    target = math.pi * r0 * r0 - np.count_nonzero(exact) * x0 * x0
    area[rest] = counts * (target / counts.sum())
    return area


def fluid_areas(spec: CellSpec) -> np.ndarray:
    """Area a_i (m^2) of the part of the disc of radius R0 that each unjittered fluid node of
    ``spec.layout`` stands for (its Voronoi cell among the fluid nodes, clipped to the disc), in
    :func:`fluid_nodes` order; sum a_i = pi R0^2."""
    return _ring_areas(spec) if spec.layout == "rings" else _grid_areas(spec)


def wall_ring(spec: CellSpec) -> np.ndarray:
    """n_w wall positions on the circle of radius R0, counter-clockwise from +x."""
    phi = 2.0 * math.pi * np.arange(spec.n_w) / spec.n_w
    return spec.r0 * np.column_stack([np.cos(phi), np.sin(phi)])


def build_cell(spec: CellSpec) -> Cell:
    """Particles, masses, bonds and angles of the cell described by ``spec``."""
    spec.validate()
    wall = wall_ring(spec)
    fluid = fluid_nodes(spec)
    if len(fluid) == 0:
        raise ValueError(f"eps0/x0 = {spec.eps_ratio} leaves no fluid particle inside the wall")
    # the cells' areas belong to the unjittered nodes
    area = fluid_areas(spec) if spec.volumes == "cells" else None
    if spec.jitter > 0.0:
        # the square grid inside an n_w-gon (n_w a multiple of 4) has a fourfold symmetry that a
        # deterministic model keeps exactly (then EL = 1 whatever the deformation); a small
        # seeded jitter breaks it the same way on any number of MPI ranks
        rng = np.random.default_rng(spec.seed)
        fluid = fluid + rng.uniform(-1.0, 1.0, fluid.shape) * spec.jitter * spec.x0
    n_w, n_f = len(wall), len(fluid)
    xy = np.vstack([wall, fluid])
    types = np.array([WALL_TYPE] * n_w + [FLUID_TYPE] * n_f)
    mass = np.empty(n_w + n_f)
    mass[:n_w] = spec.wall_mass_ratio * spec.m0 / n_w
    if area is None:
        mass[n_w:] = spec.fraction * spec.m0 / n_f
    else:
        mass[n_w:] = spec.fraction * spec.rho0 * spec.z0 * area
    rho = np.full(n_w + n_f, spec.rho0)
    if spec.density == "mass":
        rho[n_w:] = spec.rho0 * spec.fraction
    ids = np.arange(1, n_w + 1)
    bonds = np.column_stack([ids, np.roll(ids, -1)])
    angles = np.column_stack([np.roll(ids, 1), ids, np.roll(ids, -1)])
    return Cell(spec, xy, types, mass, rho, bonds, angles)


def _f(v: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(v))


def _type_mass(cell: Cell, t: int) -> float:
    """Initial per-particle mass of type ``t`` (the mean if its atoms' masses differ, as the fluid's
    do with volumes='cells'); the builder's mean value if no atom has that type."""
    m = cell.mass[cell.types == t]
    if len(m):
        return float(m[0]) if np.ptp(m) == 0.0 else float(m.sum() / len(m))
    s = cell.spec
    if t == WALL_TYPE:
        return s.wall_mass_ratio * s.m0 / s.n_w
    return s.fraction * s.m0 / len(fluid_nodes(s))


def data_text(cell: Cell) -> str:
    """The LAMMPS data file of ``cell`` as text."""
    s = cell.spec
    title = (f"# cellsph cell: n_w={cell.n_wall} n_f={cell.n_fluid} D0={s.d0!r} x0={s.x0!r} "
             f"eps0/x0={s.eps_ratio!r} fraction={s.fraction!r} Z0={s.z0!r} rho0={s.rho0!r} density={s.density} "
             f"jitter={s.jitter!r} seed={s.seed}"
             # the defaults' title is that of the files written before layout and volumes existed
             + ("" if (s.layout, s.volumes) == ("grid", "uniform") else f" layout={s.layout} volumes={s.volumes}"))
    n = len(cell.types)
    return lammps_data(title, cell.xy, cell.types, np.ones(n, int), cell.mass, cell.rho,
                       cell.bonds, np.ones(len(cell.bonds), int), 1, cell.angles,
                       (-s.d0, s.d0, -s.d0, s.d0),     # room for the wall to move
                       s.z0, {t: _type_mass(cell, t) for t in (FLUID_TYPE, WALL_TYPE)})


def lammps_data(title: str, xy: np.ndarray, types: np.ndarray, molecule: np.ndarray, mass: np.ndarray,
                rho: np.ndarray, bonds: np.ndarray, bond_types: np.ndarray, n_bond_types: int,
                angles: np.ndarray, box: tuple[float, float, float, float], z0: float,
                type_masses: dict[int, float]) -> str:
    """A data file of ``atom_style angle`` (atom IDs 1..N in array order; one angle type) with the
    per-atom mass and density in a ``CellProperties`` section; ``box`` = (xlo, xhi, ylo, yhi), the
    height ``z0`` centred on z = 0; ``type_masses`` the ``Masses`` section (the styles use rmass)."""
    n = len(types)
    xlo, xhi, ylo, yhi = box
    out = [
        title,
        "",
        f"{n} atoms",
        "2 atom types",
        f"{len(bonds)} bonds",
        f"{n_bond_types} bond types",
        f"{len(angles)} angles",
        "1 angle types",
        "",
        f"{xlo!r} {xhi!r} xlo xhi",
        f"{ylo!r} {yhi!r} ylo yhi",
        f"{-0.5 * z0!r} {0.5 * z0!r} zlo zhi",
        "",
        "Masses",
        "",
        # initial per-particle masses (the mean where they differ); styles use rmass
        f"{FLUID_TYPE} {_f(type_masses[FLUID_TYPE])}",
        f"{WALL_TYPE} {_f(type_masses[WALL_TYPE])}",
        "",
        "Atoms # angle",
        "",
    ]
    for i in range(n):
        out.append(f"{i + 1} {molecule[i]} {types[i]} {_f(xy[i, 0])} {_f(xy[i, 1])} 0.0")
    out += ["", "Bonds", ""]
    for k, ((a, b), t) in enumerate(zip(bonds, bond_types)):
        out.append(f"{k + 1} {t} {a} {b}")
    out += ["", "Angles", ""]
    for k, (a, b, c) in enumerate(angles):
        out.append(f"{k + 1} 1 {a} {b} {c}")
    out += ["", "CellProperties", ""]
    for i in range(n):
        out.append(f"{i + 1} {_f(mass[i])} {_f(rho[i])}")
    return "\n".join(out) + "\n"


def write_data(cell: Cell, path: str | Path) -> Path:
    """Write ``cell`` as a LAMMPS data file; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = data_text(cell)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


def cell_data_file(n_w: int, workdir: str | Path, jitter: float = 0.01) -> Path:
    """The shipped ``inputs/data/cell_nw<n_w>.data`` if there is one, else a cell built like it
    (default spec, ``jitter``) in ``workdir``, reused when it already exists."""
    from .. import REPO_ROOT

    shipped = REPO_ROOT / "inputs" / "data" / f"cell_nw{n_w}.data"
    if shipped.is_file():
        return shipped
    path = Path(workdir) / f"cell_nw{n_w}.data"
    if not path.is_file():
        write_data(build_cell(CellSpec(n_w=n_w, jitter=jitter)), path)
    return path


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="cellsph-build-cell",
        description="Write a LAMMPS data file for one SPH-DEM plant cell (wall ring + fluid grid or rings).",
        epilog="Defaults of --nw, --d0, --eps, --z0, --rho0, --wall-mass-ratio, --layout and --volumes are "
               "inputs/params.lmp's (nw, D0, eps0ratio, Z0, rho0, wallmassratio, fluidlayout, fluidvolumes).",
    )
    d = CellSpec()
    ap.add_argument("-o", "--output", required=True, help="data file to write")
    ap.add_argument("--nw", type=int, default=d.n_w, help="wall particles n_w (>= 8; default %(default)s)")
    ap.add_argument("--d0", type=float, default=d.d0, help="cell diameter D0 in m (default %(default)s)")
    ap.add_argument("--eps", type=float, default=d.eps_ratio, help="eps0/x0, fluid-wall gap (default %(default)s)")
    ap.add_argument("--fraction", type=float, default=d.fraction,
                    help="fluid mass / M0, in (0, 1] (default %(default)s)")
    ap.add_argument("--z0", type=float, default=d.z0, help="cell height Z0 in m (default %(default)s)")
    ap.add_argument("--rho0", type=float, default=d.rho0, help="fluid density rho0 in kg/m^3 (default %(default)s)")
    ap.add_argument("--wall-mass-ratio", type=float, default=d.wall_mass_ratio,
                    help="wall mass / M0 (default %(default)s)")
    ap.add_argument("--jitter", type=float, default=d.jitter,
                    help="displace fluid particles by up to JITTER*x0 (seeded), in [0, 0.5), after their "
                         "--volumes cells areas are computed (default %(default)s)")
    ap.add_argument("--seed", type=int, default=d.seed, help="seed of the jitter (default %(default)s)")
    ap.add_argument("--density", choices=("mass", "rest"), default=d.density,
                    help="initial fluid density: 'mass' = rho0*fraction, 'rest' = rho0 (default %(default)s)")
    ap.add_argument("--layout", default=d.layout,
                    help="fluid layout: 'grid' = square grid of spacing x0, nodes kept inside R0 - eps0 (the "
                         "paper's n_f); 'rings' = concentric rings x0 apart, the outermost at R0 - eps0 exactly "
                         "(one of its particles then faces a wall particle at eps0: with the decks' contact "
                         "distance 1.15 x0 use --eps 0.45 or so for a start as gentle as the grid's) "
                         "(default %(default)s)")
    ap.add_argument("--volumes", default=d.volumes,
                    help="fluid masses: 'uniform' = fraction*M0/n_f each; 'cells' = fraction*rho0*Z0 times the "
                         "area of the part of the disc R0 nearest the particle (x0^2 inside the grid), "
                         "summing to fraction*M0 (default %(default)s)")
    return ap


def spec_from_args(ns: argparse.Namespace) -> CellSpec:
    """The CellSpec of the options of :func:`parser` (also the tissue builder's cells)."""
    return CellSpec(n_w=ns.nw, d0=ns.d0, eps_ratio=ns.eps, fraction=ns.fraction, z0=ns.z0,
                    rho0=ns.rho0, wall_mass_ratio=ns.wall_mass_ratio, density=ns.density,
                    jitter=ns.jitter, seed=ns.seed, layout=ns.layout, volumes=ns.volumes)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point ``cellsph-build-cell``."""
    ns = parser().parse_args(argv)
    spec = spec_from_args(ns)
    try:
        cell = build_cell(spec)
    except ValueError as exc:
        print(f"cellsph-build-cell: error: {exc}", file=sys.stderr)
        return 2
    path = write_data(cell, ns.output)
    print(f"cellsph-build-cell: wrote {path}: n_w={cell.n_wall} n_f={cell.n_fluid} x0={spec.x0:.6g} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
