"""Geometry of one cell in one frame: the wall polygon and the fluid inside it.

The definitions are those of ``compute cell/geometry`` (docs/styles/compute_cell_geometry.md),
computed the same way (ring walked from the smallest wall atom ID towards its smaller-ID
bonded neighbour, minimum-image unwrapping along the ring, shoelace sums about the vertex
mean), so the two agree to rounding.  On top of the compute's values this module counts
fluid particles outside the wall polygon, non-adjacent wall segments that cross, and
measures the wrinkling of the wall by its discrete curvature.

All lengths in the unit of the input positions (m in the SI decks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np


class GeometryError(ValueError):
    """An input that has no cell geometry (e.g. a wall that is not one closed ring)."""


# ---------------------------------------------------------------------------- ring order


def ring_order(wall_ids: Iterable[int], bonds: np.ndarray) -> np.ndarray:
    """Atom IDs of the wall in ring order, recovered from the bonds (not from the IDs).

    ``bonds`` is an (m, 2) array of atom-ID pairs (any bond type); bonds to atoms that are
    not in ``wall_ids`` are ignored.  The walk starts at the smallest wall ID and goes
    towards its smaller-ID neighbour, as ``compute cell/geometry`` does.  Raises
    :class:`GeometryError` unless every wall atom has exactly two bonded wall neighbours
    and the bonds form one closed ring.
    """
    ids = np.unique(np.asarray(list(wall_ids), dtype=np.int64))
    n = len(ids)
    if n < 3:
        raise GeometryError(f"the wall has {n} atoms, need at least 3")
    wall = set(ids.tolist())
    adj: dict[int, set[int]] = {int(i): set() for i in ids}
    for a, b in np.asarray(bonds, dtype=np.int64).reshape(-1, 2):
        a, b = int(a), int(b)
        if a in wall and b in wall and a != b:
            adj[a].add(b)
            adj[b].add(a)
    for i in ids:
        if len(adj[int(i)]) != 2:
            raise GeometryError(f"wall atom {int(i)} has {len(adj[int(i)])} bonded wall neighbours; "
                                "the wall must be one closed ring")
    nbrs = {k: sorted(v) for k, v in adj.items()}
    start = int(ids[0])
    order = [start]
    prev, cur = start, nbrs[start][0]
    while cur != start:
        if len(order) == n:
            break
        order.append(cur)
        a, b = nbrs[cur]
        prev, cur = cur, (b if a == prev else a)
    if len(order) != n or cur != start:
        raise GeometryError(f"the wall ring closes after {len(order)} of {n} atoms; "
                            "the wall must be one closed ring")
    return np.asarray(order, dtype=np.int64)


def minimum_image(d: np.ndarray, box: np.ndarray | None, periodic: Sequence[bool]) -> np.ndarray:
    """Minimum-image of displacement vectors ``d`` (..., 2) for the periodic in-plane directions."""
    d = np.array(d, dtype=float, copy=True)
    if box is None:
        return d
    for k in range(2):
        if periodic[k]:
            length = float(box[k])
            d[..., k] -= length * np.round(d[..., k] / length)
    return d


def unwrap_ring(xy: np.ndarray, box: np.ndarray | None = None,
                periodic: Sequence[bool] = (False, False)) -> np.ndarray:
    """Vertices of a ring (in ring order) made continuous: each next vertex is placed at the
    minimum image of its stored position relative to the previous one (as the compute does)."""
    xy = np.asarray(xy, dtype=float)
    if box is None or not any(periodic[:2]):
        return xy.copy()
    steps = minimum_image(np.diff(xy, axis=0), box, periodic)
    out = np.empty_like(xy)
    out[0] = xy[0]
    out[1:] = xy[0] + np.cumsum(steps, axis=0)
    return out


# ---------------------------------------------------------------------------- shape descriptors


@dataclass(frozen=True)
class Shape:
    """Shape descriptors of a polygon (the compute's entries 1-8, 12, 13)."""

    area: float          #: A (m^2)
    perimeter: float     #: P (m)
    diameter: float      #: D = sqrt(4A/pi) (m)
    roundness: float     #: R = 4 pi A / P^2 (-)
    elongation: float    #: EL = major/minor axis of the moment ellipse (-)
    compactness: float   #: C = D / major axis (-)
    xc: float            #: centroid x (m)
    yc: float            #: centroid y (m)
    major: float         #: major axis 2a (m)
    minor: float         #: minor axis 2b (m)


def polygon_shape(xy: np.ndarray) -> Shape:
    """Shape descriptors of the polygon with vertices ``xy`` (n, 2) in ring order (either sense).

    Exactly the formulas of ``compute cell/geometry``: shoelace sums for the area, first and
    second moments of area about the vertex mean; the ellipse of equal area and second moments
    (eigenvalues l1 >= l2 = pi a^3 b/4, pi a b^3/4) gives EL = sqrt(l1/l2), a b = A/pi.
    """
    xy = np.asarray(xy, dtype=float)
    n = len(xy)
    if n < 3:
        raise GeometryError(f"a polygon needs at least 3 vertices, got {n}")
    o = xy.mean(axis=0)
    p = xy - o
    xi, yi = p[:, 0], p[:, 1]
    xj, yj = np.roll(xi, -1), np.roll(yi, -1)
    c = xi * yj - xj * yi
    a2 = float(c.sum())
    sx = float(((xi + xj) * c).sum())
    sy = float(((yi + yj) * c).sum())
    sxx = float(((xi * xi + xi * xj + xj * xj) * c).sum())
    syy = float(((yi * yi + yi * yj + yj * yj) * c).sum())
    sxy = float(((xi * yj + 2.0 * xi * yi + 2.0 * xj * yj + xj * yi) * c).sum())
    per = float(np.sqrt((xj - xi) ** 2 + (yj - yi) ** 2).sum())
    if a2 == 0.0:
        raise GeometryError("the wall polygon has zero area")
    sgn = -1.0 if a2 < 0.0 else 1.0
    area = 0.5 * a2 * sgn
    cx, cy = sx * sgn / (6.0 * area), sy * sgn / (6.0 * area)
    ixx = sxx * sgn / 12.0 - area * cx * cx
    iyy = syy * sgn / 12.0 - area * cy * cy
    ixy = sxy * sgn / 24.0 - area * cx * cy
    tr = 0.5 * (ixx + iyy)
    dif = math.sqrt(0.25 * (ixx - iyy) ** 2 + ixy * ixy)
    l1, l2 = tr + dif, tr - dif
    el = major = minor = 0.0
    if l2 > 0.0:
        el = math.sqrt(l1 / l2)
        ab = area / math.pi
        a = math.sqrt(ab * math.sqrt(l1 / l2))
        major, minor = 2.0 * a, 2.0 * ab / a
    diam = math.sqrt(4.0 * area / math.pi)
    return Shape(area=area, perimeter=per, diameter=diam, roundness=4.0 * math.pi * area / per**2,
                 elongation=el, compactness=diam / major if major > 0.0 else 0.0,
                 xc=cx + float(o[0]), yc=cy + float(o[1]), major=major, minor=minor)


# ---------------------------------------------------------------------------- defects


def points_inside(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Boolean mask of ``points`` (m, 2) inside the polygon ``poly`` (n, 2) by the even-odd rule.

    A point exactly on an edge may fall either way; fluid particles sit a fraction of the
    spacing inside the wall, so this does not matter for counting escaped fluid.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    poly = np.asarray(poly, dtype=float)
    if len(pts) == 0:
        return np.zeros(0, dtype=bool)
    x, y = pts[:, 0:1], pts[:, 1:2]
    x1, y1 = poly[:, 0][None, :], poly[:, 1][None, :]
    x2, y2 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    straddle = (y1 > y) != (y2 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xcross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    crossings = np.count_nonzero(straddle & (x < xcross), axis=1)
    return (crossings % 2) == 1


def _orient(ax, ay, bx, by, cx, cy):
    """Sign of the turn a -> b -> c (+1 left, -1 right, 0 collinear)."""
    return np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))


def self_intersections(poly: np.ndarray) -> int:
    """Number of pairs of non-adjacent edges of the closed polygon ``poly`` that touch or cross.

    O(n^2) vectorised (fine for rings of a few hundred vertices).  Edges k and k+1 share a
    vertex and are not compared; nor are the last and the first edge.
    """
    p = np.asarray(poly, dtype=float)
    n = len(p)
    if n < 4:
        return 0
    q = np.roll(p, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    ax, ay, bx, by = p[i, 0], p[i, 1], q[i, 0], q[i, 1]
    cx, cy, dx, dy = p[j, 0], p[j, 1], q[j, 0], q[j, 1]
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)

    def on_seg(px, py, qx, qy, rx, ry):
        return ((np.minimum(px, qx) <= rx) & (rx <= np.maximum(px, qx))
                & (np.minimum(py, qy) <= ry) & (ry <= np.maximum(py, qy)))

    touch = (((o1 == 0) & on_seg(ax, ay, bx, by, cx, cy)) | ((o2 == 0) & on_seg(ax, ay, bx, by, dx, dy))
             | ((o3 == 0) & on_seg(cx, cy, dx, dy, ax, ay)) | ((o4 == 0) & on_seg(cx, cy, dx, dy, bx, by)))
    return int(np.count_nonzero(proper | touch))


# ---------------------------------------------------------------------------- curvature


@dataclass(frozen=True)
class Curvature:
    """Wrinkling of the wall from its discrete curvature.

    The turning angle at vertex k is the signed angle from edge (k-1, k) to edge (k, k+1),
    positive where the wall bends towards the inside (the ring is oriented counter-clockwise
    first); the curvature is that angle over the mean length of the two edges.
    """

    sign_changes: int        #: sign changes of the turning angle around the closed ring (even, >= 0)
    concave: int             #: vertices that bend outwards (turning angle < -tol)
    kappa_max: float         #: max |curvature| (1/m)
    kappa_rms: float         #: root mean square curvature (1/m)
    turning_excess: float    #: sum |turning angle| - 2 pi (rad): 0 for a convex ring


def turning_angles(poly: np.ndarray) -> np.ndarray:
    """Signed turning angles (rad) at every vertex of a ring, for counter-clockwise orientation."""
    p = np.asarray(poly, dtype=float)
    e_in = p - np.roll(p, 1, axis=0)
    e_out = np.roll(p, -1, axis=0) - p
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    dot = (e_in * e_out).sum(axis=1)
    theta = np.arctan2(cross, dot)
    x, y = p[:, 0] - p[:, 0].mean(), p[:, 1] - p[:, 1].mean()
    if (x * np.roll(y, -1) - np.roll(x, -1) * y).sum() < 0.0:
        theta = -theta         # walking the ring backwards negates every turning angle
    return theta


def bending_energy(poly: np.ndarray, kb: float, theta_ref: float) -> float:
    """The wall's bending energy (J) as ``angle_style cellwall/bending`` stores it: the sum over the
    ring's joints of -2 kb ln cos((theta - theta_ref)/2), theta the signed turning angle
    (counter-clockwise), kb in N m/rad, theta_ref in rad (2 pi / n for the built round ring)."""
    d = turning_angles(poly) - theta_ref
    d = (d + math.pi) % (2.0 * math.pi) - math.pi
    return float(np.sum(-2.0 * kb * np.log(np.cos(0.5 * d))))


def curvature(poly: np.ndarray, tol: float = 1e-9) -> Curvature:
    """Curvature statistics of a closed ring; turning angles with |angle| <= ``tol`` (rad) count as
    straight and do not break a run of equal signs."""
    p = np.asarray(poly, dtype=float)
    theta = turning_angles(p)
    e_out = np.hypot(*(np.roll(p, -1, axis=0) - p).T)
    half = 0.5 * (e_out + np.roll(e_out, 1))
    kappa = theta / half
    s = np.sign(theta)
    s[np.abs(theta) <= tol] = 0
    nz = s[s != 0]
    changes = int(np.count_nonzero(nz != np.roll(nz, -1))) if len(nz) > 1 else 0
    return Curvature(sign_changes=changes, concave=int(np.count_nonzero(theta < -tol)),
                     kappa_max=float(np.abs(kappa).max()), kappa_rms=float(np.sqrt(np.mean(kappa**2))),
                     turning_excess=float(np.abs(theta).sum() - 2.0 * math.pi))
