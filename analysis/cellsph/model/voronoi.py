"""A disordered tissue: Voronoi cells from seeds, relaxed and rounded (docs/tissue.md, 'A disordered tissue').

Construction, in SI units, every cell built like the single cell of :mod:`cellsph.model.builder` where
that has a meaning for a shape that is not round:

1. **Seeds**: ``n`` points drawn uniformly (``numpy`` generator of ``seed``) in a square of the area of
   ``n`` hexagonal cells of the same pitch (D0 + gap), then ``lloyd`` Lloyd iterations (each seed moves
   to the centroid of its Voronoi cell, the cells clipped to the square by mirroring the seeds across
   its sides), which make the cells rounder and more even without making them regular.
2. **Walls**: each Voronoi polygon P is shrunk by half the gap (neighbouring wall lines are ``gap``
   apart along a shared edge), its corners rounded with radius ``r`` (the outline is Q + disc(r),
   Q = P shrunk by gap/2 + r): convex, straight along the neighbours, round at the three-cell
   junctions, where intercellular spaces open as in apple parenchyma.  The wall particles are the
   corners of n_w equal chords of length exactly x0 along that outline (so every wall element rests at
   the bond's L0 = x0): n_w = round(perimeter / x0), and the corner radius of each cell is tuned
   (bisection, within a factor 0.5-1.5 of ``corner``) so that n_w chords close the ring.
3. **References**: each wall joint's bending reference is its built turning angle (per atom, the data
   file's ``bendref`` section, read by ``angle_coeff 1 kb atom``); each cell's D0 = sqrt(4 A/pi) and
   M0 = rho0 Z0 A, A the area of its smooth outline (for the round cell: pi R0^2, the single cell's),
   are written to ``<data>.cells`` for ``fix cellfluid/drying cellref``.
4. **Fluid**: the ``rings`` layout follows the wall: ring k is the outline moved inward by
   eps0 + k x0 (for a circle the single cell's rings), N_k = max(1, round(length / x0)) particles
   equally spaced along it, ring k rotated by (k + 1)/2 of its spacing; rings continue while the
   region x0/2 further in is not empty; the centre keeps the particles of what is left (a short
   row along its long axis, x0 apart).  The ``grid`` layout keeps the square grid's nodes at least
   eps0 inside the wall line.  Masses: ``cells`` gives each particle rho0 Z0 times the area of its
   Voronoi cell among the fluid particles clipped to the outline (they tile the outline's area);
   ``uniform`` shares fraction M0 equally.

Cells, atom IDs, bond and angle order, molecule IDs and the middle lamella are the hexagonal
builder's (:mod:`cellsph.model.tissue`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .builder import FLUID_TYPE, WALL_TYPE, CellSpec
from .params import param

#: resolution of the outlines' polylines: segments per x0 along arcs and lines
SEGMENTS_PER_X0 = 64


@dataclass(frozen=True)
class VoronoiSpec:
    """The disordered layout of a tissue (beside :class:`cellsph.model.tissue.TissueSpec`)."""

    n_cells: int = 19          #: cells
    seed: int = 1              #: seed of the seeds
    lloyd: int = 5             #: Lloyd iterations
    corner: float = 0.2        #: corner radius / D0 (before each cell's tuning)

    def validate(self) -> None:
        if not isinstance(self.n_cells, (int, np.integer)) or self.n_cells < 1:
            raise ValueError(f"cells = {self.n_cells} must be an integer >= 1")
        if not isinstance(self.lloyd, (int, np.integer)) or self.lloyd < 0:
            raise ValueError(f"lloyd = {self.lloyd} must be an integer >= 0")
        if not (0.0 < self.corner < 0.5) or not math.isfinite(self.corner):
            raise ValueError(f"corner radius / D0 = {self.corner} must lie in (0, 0.5)")


# ----------------------------------------------------------------- polygons (convex, counter-clockwise)

def area(poly: np.ndarray) -> float:
    """Signed area (shoelace; > 0 counter-clockwise)."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    a = 0.5 * c.sum()
    return np.array([((x + xn) * c).sum(), ((y + yn) * c).sum()]) / (6.0 * a)


def perimeter(poly: np.ndarray) -> float:
    return float(np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1).sum())


def clip(poly: np.ndarray, normal: np.ndarray, c: float) -> np.ndarray:
    """The part of ``poly`` with normal . x <= c (Sutherland-Hodgman, one half-plane, vectorised)."""
    if len(poly) == 0:
        return poly
    d = poly @ normal - c
    if (d <= 0.0).all():
        return poly
    q, dq = np.roll(poly, -1, axis=0), np.roll(d, -1)
    keep = d <= 0.0
    cross = ((d < 0.0) & (dq > 0.0)) | ((dq < 0.0) & (d > 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(cross, d / (d - dq), 0.0)
    x = poly + (q - poly) * t[:, None]
    both = np.stack([poly, x], axis=1).reshape(-1, 2)
    mask = np.stack([keep, cross], axis=1).reshape(-1)
    return both[mask]


def inset(poly: np.ndarray, d: float) -> np.ndarray:
    """The convex polygon moved inward by ``d`` (its edges' lines shifted; empty if nothing is left)."""
    out = poly
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        e = b - a
        normal = np.array([e[1], -e[0]]) / np.linalg.norm(e)
        out = clip(out, normal, float(normal @ a) - d)
        if len(out) < 3:
            return np.zeros((0, 2))
    return out if area(out) > 0.0 else np.zeros((0, 2))


def _dedupe(poly: np.ndarray, tol: float) -> np.ndarray:
    keep = np.linalg.norm(poly - np.roll(poly, 1, axis=0), axis=1) > tol
    return poly[keep]


def rounded(q: np.ndarray, r: float, step: float) -> np.ndarray:
    """A dense counter-clockwise polyline of Q + disc(r) (straight edges of Q moved out by r, arcs of
    radius r about its corners), points about ``step`` apart."""
    q = _dedupe(q, 1e-12 * max(1.0, float(np.abs(q).max())))
    n = len(q)
    if r <= 0.0:
        return q
    pts = []
    for i in range(n):
        prev, v, nxt = q[i - 1], q[i], q[(i + 1) % n]
        e0, e1 = v - prev, nxt - v
        a0 = math.atan2(-e0[0], e0[1])            # outward normal of the edge into v
        a1 = math.atan2(-e1[0], e1[1])            # of the edge out of v
        turn = (a1 - a0) % (2.0 * math.pi)
        m = max(1, int(math.ceil(r * turn / step)))
        for k in range(m + 1):
            t = a0 + turn * k / m
            pts.append(v + r * np.array([math.cos(t), math.sin(t)]))
        # the straight edge to the next corner's arc
        p0, p1 = v + r * np.array([math.cos(a1), math.sin(a1)]), nxt + r * np.array([math.cos(a1), math.sin(a1)])
        length = float(np.linalg.norm(p1 - p0))
        m = int(length / step)
        for k in range(1, m):
            pts.append(p0 + (p1 - p0) * k / m)
    return _dedupe(np.array(pts), 1e-9 * step)


def offset_outline(p: np.ndarray, half_gap: float, r: float, d: float, step: float) -> np.ndarray:
    """The wall outline of polygon ``p`` (shrunk by half_gap, corners of radius r) moved inward by d."""
    if d <= r:
        q = inset(p, half_gap + r)
        return rounded(q, r - d, step) if len(q) else q
    return inset(p, half_gap + d)


# ----------------------------------------------------------------- curves

def _arc_positions(curve: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.roll(curve, -1, axis=0) - curve, axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def points_at(curve: np.ndarray, s: np.ndarray, pos: np.ndarray | None = None) -> np.ndarray:
    """The points at arc lengths ``s`` (mod the length) along the closed polyline (``pos``: its
    :func:`_arc_positions`, if known)."""
    pos = _arc_positions(curve) if pos is None else pos
    s = np.mod(np.asarray(s, float), pos[-1])
    i = np.minimum(np.searchsorted(pos, s, side="right") - 1, len(curve) - 1)
    a, b = curve[i], curve[(i + 1) % len(curve)]
    return a + (b - a) * ((s - pos[i]) / (pos[i + 1] - pos[i]))[:, None]


def chord_walk(curve: np.ndarray, start: float, chord: float, n: int) -> tuple[np.ndarray, float]:
    """n + 1 points along the closed polyline from arc position ``start``, each ``chord`` (straight line)
    from the one before, and the arc position of the last (unwrapped: start + about the length)."""
    pos = _arc_positions(curve)
    total = pos[-1]
    m = len(curve)
    p = points_at(curve, np.array([start]), pos)[0]
    s = start
    pts = [p]
    i = int(np.searchsorted(pos, start % total, side="right") - 1)
    laps = math.floor(start / total)
    for _ in range(n):
        # march segments until one leaves the circle of radius chord about p
        while True:
            a, b = curve[i % m], curve[(i + 1) % m]
            base = (laps + (i // m)) * total + pos[i % m]
            ab = b - a
            ap = a - p
            qa, qb, qc = ab @ ab, 2.0 * (ab @ ap), ap @ ap - chord * chord
            disc = qb * qb - 4.0 * qa * qc
            u = (-qb + math.sqrt(max(disc, 0.0))) / (2.0 * qa)
            s_here = base + u * math.sqrt(qa)
            if 0.0 <= u <= 1.0 and s_here > s:
                s = s_here
                p = a + u * ab
                break
            i += 1
        pts.append(p)
    return np.array(pts), s


# ----------------------------------------------------------------- the tissue's cells

def _bounded_voronoi(seeds: np.ndarray, side: float) -> list[np.ndarray]:
    """Each seed's Voronoi cell clipped to the square [0, side]^2 (counter-clockwise), by mirroring."""
    from scipy.spatial import Voronoi

    pts = [seeds]
    for axis in (0, 1):
        for wall in (0.0, side):
            m = seeds.copy()
            m[:, axis] = 2.0 * wall - m[:, axis]
            pts.append(m)
    vor = Voronoi(np.vstack(pts))
    cells = []
    for k in range(len(seeds)):
        reg = vor.regions[vor.point_region[k]]
        poly = vor.vertices[reg]
        c = poly.mean(axis=0)
        poly = poly[np.argsort(np.arctan2(poly[:, 1] - c[1], poly[:, 0] - c[0]))]
        cells.append(np.clip(poly, 0.0, side))
    return cells


def voronoi_cells(spec: VoronoiSpec, pitch: float) -> tuple[list[np.ndarray], np.ndarray, list[tuple[int, int]]]:
    """(Voronoi polygons, seeds, neighbouring pairs) of the relaxed seeds."""
    spec.validate()
    side = math.sqrt(spec.n_cells * 0.5 * math.sqrt(3.0) * pitch * pitch)
    rng = np.random.default_rng(spec.seed)
    seeds = rng.uniform(0.0, side, (spec.n_cells, 2))
    for _ in range(spec.lloyd):
        seeds = np.array([centroid(p) for p in _bounded_voronoi(seeds, side)])
    polys = _bounded_voronoi(seeds, side)
    pairs = []
    tol = 1e-9 * side
    for a in range(len(polys)):
        for b in range(a + 1, len(polys)):
            # neighbours share an edge: two vertices in common
            d = np.linalg.norm(polys[a][:, None, :] - polys[b][None, :, :], axis=-1)
            if np.count_nonzero(d.min(axis=1) < tol) >= 2:
                pairs.append((a, b))
    return polys, seeds, pairs


@dataclass
class VoronoiCell:
    """One built cell: wall ring (counter-clockwise), fluid, masses, references."""

    wall: np.ndarray
    thetaref: np.ndarray       #: turning angle at each wall atom (degrees)
    fluid: np.ndarray
    fluid_mass: np.ndarray
    wall_mass: float
    d0: float                  #: sqrt(4 A / pi) of the smooth outline (m)
    m0: float                  #: rho0 Z0 A (kg)
    corner: float              #: the tuned corner radius (m)


def turning_degrees(ring: np.ndarray) -> np.ndarray:
    a = ring - np.roll(ring, 1, axis=0)
    b = np.roll(ring, -1, axis=0) - ring
    return np.degrees(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1)))


def wall_ring(p: np.ndarray, half_gap: float, r0: float, x0: float, index: int) -> tuple[np.ndarray, float, np.ndarray]:
    """(wall atoms, tuned corner radius, the smooth outline) of Voronoi polygon p: n chords of exactly x0
    around the outline whose corner radius closes them."""
    step = x0 / SEGMENTS_PER_X0

    def outline(r: float) -> np.ndarray:
        q = inset(p, half_gap + r)
        if len(q) == 0:
            raise ValueError(f"cell {index + 1}: its Voronoi polygon (area {abs(area(p)):.3g} m^2) leaves nothing "
                             f"inside the half gap and a corner radius of {r:.3g} m; use fewer Lloyd-free seeds "
                             "(--lloyd), a smaller --corner or fewer cells")
        return rounded(q, r, step)

    def start_of(curve: np.ndarray) -> float:
        # the middle of the outline's longest straight stretch, as an arc position (deterministic)
        pos = _arc_positions(curve)
        e = np.roll(curve, -1, axis=0) - curve
        ang = np.arctan2(e[:, 1], e[:, 0])
        bend = np.abs(np.remainder(np.roll(ang, -1) - ang + np.pi, 2 * np.pi) - np.pi) > 1e-9
        cuts = np.flatnonzero(bend) + 1              # a stretch starts after each bend
        if len(cuts) == 0:
            return 0.0
        starts = cuts % len(curve)
        ends = np.roll(cuts, -1)
        ends = np.where(ends <= cuts, ends + len(curve), ends)
        lengths = np.array([pos[min(e_, len(curve))] - pos[s_] + (pos[e_ - len(curve)] if e_ > len(curve) else 0.0)
                            for s_, e_ in zip(starts, ends)])
        k = int(np.argmax(lengths))
        return float(pos[starts[k]] + 0.5 * lengths[k])

    def residual(r: float, n: int) -> float:
        c = outline(r)
        s0 = start_of(c)
        _, s = chord_walk(c, s0, x0, n)
        return (s - s0) - _arc_positions(c)[-1]

    from scipy.optimize import brentq

    n = max(8, int(round(perimeter(outline(r0)) / x0)))
    lo, hi = 0.5 * r0, 1.5 * r0
    for dn in (0, 1, -1, 2, -2):
        try:
            flo, fhi = residual(lo, n + dn), residual(hi, n + dn)
        except ValueError:
            continue
        if flo * fhi <= 0.0:
            n += dn
            break
    else:
        raise ValueError(f"cell {index + 1}: no corner radius between {lo:.3g} and {hi:.3g} m closes a ring of "
                         f"chords x0 = {x0:.3g} m; change --corner")
    r = brentq(lambda rr: residual(rr, n), lo, hi, xtol=1e-14 * r0, rtol=1e-15, maxiter=100)
    c = outline(r)
    pts, _ = chord_walk(c, start_of(c), x0, n)
    return pts[:n], r, c


def _rings_fluid(p: np.ndarray, half_gap: float, r: float, x0: float, eps: float) -> np.ndarray:
    step = x0 / SEGMENTS_PER_X0
    parts = []
    k = 0
    while True:
        d = eps * x0 + k * x0
        if len(offset_outline(p, half_gap, r, d + 0.5 * x0, step)) == 0:
            break
        ring = offset_outline(p, half_gap, r, d, step)
        length = perimeter(ring)
        nk = max(1, int(round(length / x0)))
        spacing = length / nk
        parts.append(points_at(ring, spacing * (np.arange(nk) + 0.5 * (k + 1))))
        k += 1
    d = eps * x0 + (k - 1) * x0 + x0 if k else eps * x0
    core = offset_outline(p, half_gap, r, d, step) if k else np.zeros((0, 2))
    if len(core):
        # what is left: a short row along its long axis
        c = centroid(core) if abs(area(core)) > 0 else core.mean(axis=0)
        w, v = np.linalg.eigh(np.cov((core - c).T))
        axis = v[:, -1]
        proj = (core - c) @ axis
        length = float(proj.max() - proj.min())
        m = max(1, int(length / x0) + 1)
        mid = 0.5 * (proj.max() + proj.min())
        parts.append(np.array([c + axis * (mid + (j - 0.5 * (m - 1)) * x0) for j in range(m)]))
    return np.vstack(parts) if parts else np.zeros((0, 2))


def _inside_by(points: np.ndarray, poly: np.ndarray, margin: float) -> np.ndarray:
    """Points inside the convex polygon at least ``margin`` from its boundary."""
    e = np.roll(poly, -1, axis=0) - poly
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1)[:, None]
    # signed distance to each edge line (negative inside); for a convex polygon the largest is the distance
    s = np.einsum("pkj,kj->pk", points[:, None, :] - poly[None, :, :], n)
    return s.max(axis=1) <= -margin


def _grid_fluid(c: np.ndarray, outline: np.ndarray, x0: float, eps: float) -> np.ndarray:
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    i = np.arange(math.floor((lo[0] - c[0]) / x0) - 1, math.ceil((hi[0] - c[0]) / x0) + 1)
    j = np.arange(math.floor((lo[1] - c[1]) / x0) - 1, math.ceil((hi[1] - c[1]) / x0) + 1)
    gi, gj = np.meshgrid(i, j, indexing="xy")
    pts = c + (np.column_stack([gi.ravel(), gj.ravel()]) + 0.5) * x0
    return pts[_inside_by(pts, outline, eps * x0)]


def clipped_voronoi_areas(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """Area of each point's Voronoi cell among ``points``, clipped to the convex ``outline``; they tile it."""
    from scipy.spatial import Voronoi

    if len(points) == 1:
        return np.array([abs(area(outline))])
    c = outline.mean(axis=0)
    big = 10.0 * float(np.abs(outline - c).max())
    far = c + big * np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 32, endpoint=False)),
                                      np.sin(np.linspace(0, 2 * np.pi, 32, endpoint=False))])
    vor = Voronoi(np.vstack([points, far]))
    out = np.empty(len(points))
    # the outline cut by the bisectors of each point and its Voronoi neighbours
    nbrs: dict[int, list[int]] = {k: [] for k in range(len(points))}
    for a_, b_ in vor.ridge_points:
        if a_ < len(points):
            nbrs[a_].append(b_)
        if b_ < len(points):
            nbrs[b_].append(a_)
    allp = vor.points
    for k in range(len(points)):
        cl = outline
        pk = allp[k]
        for j in nbrs[k]:
            n = allp[j] - pk
            cl = clip(cl, n, float(n @ (0.5 * (allp[j] + pk))))
            if len(cl) < 3:
                break
        out[k] = abs(area(cl)) if len(cl) >= 3 else 0.0
    return out


def build_cell(p: np.ndarray, index: int, cell: CellSpec, half_gap: float, corner: float, seed: int) -> VoronoiCell:
    """Voronoi polygon p as a cell of ``cell``'s spacing, layout, masses and jitter."""
    x0 = cell.x0
    wall, r, outline = wall_ring(p, half_gap, corner, x0, index)
    a = abs(area(outline))
    m0 = cell.rho0 * cell.z0 * a
    if cell.layout == "rings":
        fluid = _rings_fluid(p, half_gap, r, x0, cell.eps_ratio)
    else:
        fluid = _grid_fluid(centroid(outline), outline, x0, cell.eps_ratio)
    if len(fluid) == 0:
        raise ValueError(f"cell {index + 1}: eps0/x0 = {cell.eps_ratio} leaves no fluid particle inside its wall")
    if cell.volumes == "cells":
        fa = clipped_voronoi_areas(fluid, outline)
        fa *= a / fa.sum()                     # the clip's round-off: the areas tile the outline exactly
        fm = cell.fraction * cell.rho0 * cell.z0 * fa
    else:
        fm = np.full(len(fluid), cell.fraction * m0 / len(fluid))
    if cell.jitter > 0.0:
        rng = np.random.default_rng(seed)
        fluid = fluid + rng.uniform(-1.0, 1.0, fluid.shape) * cell.jitter * x0
    # a cell rounds up under turgor, towards D/D0 = stretch / sqrt(R): the decks' neighbour bound allows
    # for R >= 1 / builtmargin^2
    rmin = 1.0 / param("builtmargin") ** 2
    rwall = 4.0 * math.pi * abs(area(wall)) / perimeter(wall) ** 2
    if rwall < rmin:
        raise ValueError(f"cell {index + 1}: roundness {rwall:.3f} below {rmin:.3f} (1 / builtmargin^2 of "
                         "inputs/params.lmp): more --lloyd iterations or a larger --corner")
    return VoronoiCell(wall, turning_degrees(wall), fluid, fm, cell.wall_mass_ratio * m0 / len(wall),
                       math.sqrt(4.0 * a / math.pi), m0, r)


__all__ = ["VoronoiSpec", "VoronoiCell", "voronoi_cells", "build_cell", "wall_ring", "clipped_voronoi_areas",
           "FLUID_TYPE", "WALL_TYPE"]
