"""Python cell geometry (cellsph.measure.geometry, cellsph.measure.cell) against analytic shapes and planted defects."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis_synth import ellipse_cell, write_dump
from cellsph.model.builder import CellSpec, build_cell, write_data
from cellsph.measure.geometry import (GeometryError, curvature, points_inside, polygon_shape, ring_order,
                              self_intersections, unwrap_ring)
from cellsph.measure.io import Dump, read_data
from cellsph.measure.cell import CellTopology, measure_frame


def regular(n: int, r: float, centre=(0.0, 0.0), phase: float = 0.3) -> np.ndarray:
    phi = phase + 2 * math.pi * np.arange(n) / n
    return np.column_stack([centre[0] + r * np.cos(phi), centre[1] + r * np.sin(phi)])


@pytest.mark.parametrize("n", [3, 5, 8, 40, 100, 160])
def test_regular_polygon(n: int) -> None:
    r = 75e-6
    s = polygon_shape(regular(n, r, centre=(2e-3, -1e-3)))   # far from the origin: the vertex-mean shift matters
    area = 0.5 * n * r * r * math.sin(2 * math.pi / n)
    per = 2 * n * r * math.sin(math.pi / n)
    assert s.area == pytest.approx(area, rel=1e-12)
    assert s.perimeter == pytest.approx(per, rel=1e-12)
    assert s.diameter == pytest.approx(math.sqrt(4 * area / math.pi), rel=1e-12)
    assert s.roundness == pytest.approx(4 * math.pi * area / per**2, rel=1e-12)
    assert s.elongation == pytest.approx(1.0, rel=1e-9)       # isotropic moment tensor for n >= 3
    assert s.compactness == pytest.approx(1.0, rel=1e-9)
    assert s.xc == pytest.approx(2e-3, rel=1e-12) and s.yc == pytest.approx(-1e-3, rel=1e-12)
    # orientation-free: the clockwise ring gives the same numbers
    assert polygon_shape(regular(n, r)[::-1]).area == pytest.approx(area, rel=1e-12)


def test_square_and_rectangle() -> None:
    s = 10e-6
    sq = polygon_shape(np.array([[0, 0], [s, 0], [s, s], [0, s]]))
    assert sq.area == pytest.approx(s * s, rel=1e-14)
    assert sq.perimeter == pytest.approx(4 * s, rel=1e-14)
    assert sq.roundness == pytest.approx(math.pi / 4, rel=1e-13)
    assert sq.elongation == pytest.approx(1.0, rel=1e-12)
    assert sq.compactness == pytest.approx(1.0, rel=1e-12)   # equal-moment ellipse of a square is a circle
    # a 3:1 rectangle turned by 30 degrees: moments w^3 h/12 and w h^3/12, EL = w/h
    w, h, t = 30e-6, 10e-6, math.radians(30)
    rect = np.array([[0, 0], [w, 0], [w, h], [0, h]]) @ np.array([[math.cos(t), math.sin(t)], [-math.sin(t), math.cos(t)]])
    rs = polygon_shape(rect)
    assert rs.elongation == pytest.approx(3.0, rel=1e-12)
    major = 2 * math.sqrt(w * h / math.pi * 3.0)
    assert rs.compactness == pytest.approx(math.sqrt(4 * w * h / math.pi) / major, rel=1e-12)


def test_ellipse_limit() -> None:
    a, b, n = 90e-6, 45e-6, 4000
    phi = 2 * math.pi * np.arange(n) / n
    s = polygon_shape(np.column_stack([a * np.cos(phi), b * np.sin(phi)]))
    assert s.elongation == pytest.approx(a / b, rel=1e-5)
    assert s.compactness == pytest.approx(math.sqrt(a * b) / a, rel=1e-5)
    assert s.major == pytest.approx(2 * a, rel=1e-5) and s.minor == pytest.approx(2 * b, rel=1e-5)
    assert s.area == pytest.approx(math.pi * a * b, rel=1e-5)


@pytest.mark.parametrize("lobes", [3, 6, 11])
def test_star_wrinkles_counted(lobes: int) -> None:
    # r = R (1 + eps cos(m phi)) is concave at each valley once eps > 1/(2 + m^2): 2 m sign changes
    n, r0, eps = 240, 70e-6, 0.12
    phi = 2 * math.pi * np.arange(n) / n
    r = r0 * (1 + eps * np.cos(lobes * phi))
    star = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    c = curvature(star)
    assert c.sign_changes == 2 * lobes
    assert curvature(star[::-1]).sign_changes == 2 * lobes
    assert c.turning_excess > 0.1
    # a convex ring: no sign change, turning angles sum to 2 pi
    convex = curvature(regular(100, r0))
    assert convex.sign_changes == 0 and convex.concave == 0
    assert abs(convex.turning_excess) < 1e-12
    assert convex.kappa_max == pytest.approx(2 * math.sin(math.pi / 100) / (2 * r0 * math.sin(math.pi / 100)) , rel=0.01)
    # weak wrinkle below the threshold: still convex
    r = r0 * (1 + 0.5 / (2 + lobes**2) * np.cos(lobes * phi))
    assert curvature(np.column_stack([r * np.cos(phi), r * np.sin(phi)])).sign_changes == 0


def test_self_intersections_planted() -> None:
    ring = regular(40, 50e-6)
    assert self_intersections(ring) == 0
    folded = ring.copy()
    folded[[10, 11]] = folded[[11, 10]]            # edges (9,10) and (11,12) now cross
    assert self_intersections(folded) == 1
    bowtie = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], dtype=float)
    assert self_intersections(bowtie) == 1
    two = ring.copy()
    two[[10, 11]] = two[[11, 10]]
    two[[25, 26]] = two[[26, 25]]
    assert self_intersections(two) == 2
    # a wall that touches itself (vertex on a non-adjacent edge) counts too
    pinch = np.array([[0, 0], [4, 0], [4, 2], [2, 0], [0, 2]], dtype=float)
    assert self_intersections(pinch) == 2


def test_points_inside_and_outside() -> None:
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    pts = np.array([[0.5, 0.5], [1.5, 0.5], [-0.1, 0.2], [0.9, 0.99], [0.5, 2.0]])
    assert points_inside(pts, sq).tolist() == [True, False, False, True, False]


def test_ring_order_survives_shuffled_ids(tmp_path) -> None:
    n = 60
    _, ref_path = ellipse_cell(tmp_path / "ref.data", n)
    _, shf_path = ellipse_cell(tmp_path / "shf.data", n, shuffle=True)
    ref, shf = read_data(ref_path), read_data(shf_path)
    assert not np.array_equal(ref.xy[:n], shf.xy[:n])    # atoms 1..n are no longer in ring order
    cr, cs = CellTopology.from_topology(ref), CellTopology.from_topology(shf)
    g_ref = polygon_shape(ref.xy[cr.ring_ids - 1])
    g_shf = polygon_shape(shf.xy[cs.ring_ids - 1])
    for k in ("area", "perimeter", "elongation", "compactness", "xc", "yc"):
        assert getattr(g_shf, k) == pytest.approx(getattr(g_ref, k), rel=1e-12, abs=1e-20), k
    assert self_intersections(shf.xy[cs.ring_ids - 1]) == 0
    # the ID order is not a ring order: it self-intersects
    assert self_intersections(shf.xy[:n]) > 0


def test_open_or_branched_wall_is_an_error() -> None:
    ids = np.arange(1, 11)
    ring = np.column_stack([ids, np.roll(ids, -1)])
    assert ring_order(ids, ring[::-1]).tolist() == list(range(1, 11))
    with pytest.raises(GeometryError, match="wall atom 1 has 1 bonded wall neighbours"):
        ring_order(ids, ring[:-1])
    two = np.vstack([np.column_stack([[1, 2, 3], [2, 3, 1]]), np.column_stack([[4, 5, 6, 7, 8, 9, 10],
                                                                                [5, 6, 7, 8, 9, 10, 4]])])
    with pytest.raises(GeometryError, match="closes after 3 of 10"):
        ring_order(ids, two)


def test_periodic_unwrap_matches_unwrapped() -> None:
    box = np.array([120e-6, 120e-6])
    ring = regular(50, 40e-6, centre=(55e-6, 10e-6))             # sticks out of [-60, 60] um in x
    wrapped = ring.copy()
    wrapped[:, 0] = (wrapped[:, 0] + 60e-6) % box[0] - 60e-6
    assert np.abs(wrapped - ring).max() > 50e-6
    un = unwrap_ring(wrapped, box, (True, True))
    assert polygon_shape(un).area == pytest.approx(polygon_shape(ring).area, rel=1e-12)
    assert polygon_shape(un).perimeter == pytest.approx(polygon_shape(ring).perimeter, rel=1e-12)
    # without periodicity the wrapped ring is a different (self-intersecting) polygon
    assert self_intersections(unwrap_ring(wrapped, box, (False, False))) > 0


def test_measure_frame_counts_escaped_fluid(tmp_path) -> None:
    cell = build_cell(CellSpec(n_w=40))
    data = write_data(cell, tmp_path / "c.data")
    xy = cell.xy.copy()
    moved = xy.copy()
    nw = cell.n_wall
    moved[nw + np.array([0, 5, 17])] *= 3.0           # three fluid particles pushed through the wall
    dump = write_dump(tmp_path / "d.lammpstrj", [(0, xy), (100, moved)], cell)
    top = CellTopology.from_topology(read_data(data))
    d = Dump(dump)
    r0, r1 = measure_frame(top, d.frame(0)), measure_frame(top, d.frame(1), dt=1e-9)
    assert r0["n_outside"] == 0 and r1["n_outside"] == 3
    assert r1["time_s"] == pytest.approx(1e-7)
    assert r0["fluid_mass_kg"] == pytest.approx(CellSpec(n_w=40).m0, rel=1e-12)
    spec = CellSpec(n_w=40)
    assert r0["A_m2"] == pytest.approx(0.5 * 40 * spec.r0**2 * math.sin(2 * math.pi / 40), rel=1e-12)
    # kinetic energy of the dump's velocities vx = 1e-3 ID, vy = -2e-3 (frame + 1)
    ids = np.arange(1, len(cell.types) + 1)
    ke = 0.5 * np.sum(cell.mass * ((1e-3 * ids) ** 2 + (2e-3) ** 2))
    assert r0["ke_J"] == pytest.approx(ke, rel=1e-12)
    assert math.isnan(r0["p_mean_Pa"])


def test_two_cells_by_molecule(tmp_path) -> None:
    """A data file holding two cells (molecule IDs 1, 2): each measured alone with cell=MOL."""
    from cellsph.measure.io import AnalysisError
    from cellsph.measure.table import measure_dump

    a, b = build_cell(CellSpec(n_w=40)), build_cell(CellSpec(n_w=60, d0=100e-6))
    na, nb = len(a.types), len(b.types)
    xy = np.vstack([a.xy, b.xy + np.array([200e-6, 0.0])])
    types = np.concatenate([a.types, b.types])
    mol = [1] * na + [2] * nb
    bonds = np.vstack([a.bonds, b.bonds + na])
    lines = ["two cells", "", f"{na + nb} atoms", "2 atom types", f"{len(bonds)} bonds", "1 bond types", "",
             "-3e-4 3e-4 xlo xhi", "-3e-4 3e-4 ylo yhi", "-5e-5 5e-5 zlo zhi", "", "Atoms # angle", ""]
    lines += [f"{i + 1} {mol[i]} {types[i]} {float(xy[i, 0])!r} {float(xy[i, 1])!r} 0.0" for i in range(na + nb)]
    lines += ["", "Bonds", ""] + [f"{k + 1} 1 {p} {q}" for k, (p, q) in enumerate(bonds)]
    data = tmp_path / "two.data"
    data.write_text("\n".join(lines) + "\n")

    class Both:  # what write_dump needs of a cell
        pass
    both = Both()
    both.types, both.mass, both.rho = types, np.full(na + nb, 1e-12), np.full(na + nb, 1000.0)
    dump = write_dump(tmp_path / "two.lammpstrj", [(0, xy)], both, box=3e-4)
    r1 = measure_dump(dump, data, cell=1, quiet=True)[0]
    r2 = measure_dump(dump, data, cell=2, quiet=True)[0]
    assert r1["A_m2"] == pytest.approx(0.5 * 40 * 75e-6**2 * math.sin(2 * math.pi / 40), rel=1e-12)
    assert r2["A_m2"] == pytest.approx(0.5 * 60 * 50e-6**2 * math.sin(2 * math.pi / 60), rel=1e-12)
    assert r2["xc_m"] == pytest.approx(200e-6, rel=1e-12)
    assert (r1["n_fluid"], r2["n_fluid"]) == (a.n_fluid, b.n_fluid)
    assert r1["n_outside"] == 0 and r2["n_outside"] == 0
    with pytest.raises(AnalysisError, match="closes after 40 of 100 atoms.*choose one with --cell"):
        measure_dump(dump, data, quiet=True)


def test_wall_history_bends_and_detachment(tmp_path) -> None:
    """wall_history per frame: the built cell (round, every wall particle next to fluid), then a
    six-lobed wall (12 curvature sign changes) around fluid gathered into a 10 um blob, farther
    than the reach from every wall particle."""
    from cellsph.measure.table import wall_history
    cell = build_cell(CellSpec(n_w=60))
    data = write_data(cell, tmp_path / "c.data")
    nw = cell.n_wall
    xy0 = cell.xy.copy()
    xy1 = cell.xy.copy()
    phi = np.arctan2(xy0[:nw, 1], xy0[:nw, 0])
    r = np.hypot(xy0[:nw, 0], xy0[:nw, 1]) * (1 + 0.12 * np.cos(6 * phi))
    xy1[:nw] = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    xy1[nw:] *= 10e-6 / np.max(np.hypot(xy0[nw:, 0], xy0[nw:, 1]))
    dump = write_dump(tmp_path / "d.lammpstrj", [(0, xy0), (400000, xy1)], cell)
    x0 = 2 * CellSpec(n_w=60).r0 * math.sin(math.pi / 60)
    h = wall_history(dump, data, 2.6 * x0, 1e-11)
    assert [row["step"] for row in h] == [0, 400000]
    assert [row["bends"] for row in h] == [0, 12]
    assert [row["detached"] for row in h] == [0.0, 1.0]
    assert h[0]["A_m2"] == pytest.approx(0.5 * 60 * CellSpec(n_w=60).r0**2 * math.sin(2 * math.pi / 60), rel=1e-12)
    assert h[0]["bend_J"] == pytest.approx(0.0, abs=1e-24)      # the built ring is the reference
    assert h[1]["bend_J"] > 1e-11


def test_bending_energy_of_regular_rings() -> None:
    """Every joint of a regular n-gon turns by 2 pi/n: about a reference 2 pi/m each stores
    -2 kb ln cos(pi/n - pi/m), in either orientation of the ring."""
    from cellsph.measure.geometry import bending_energy
    kb = 1e-11
    for n, m in ((40, 40), (40, 60), (60, 40), (12, 100)):
        poly = regular(n, 70e-6)
        want = -2 * kb * n * math.log(math.cos(math.pi / n - math.pi / m))
        assert bending_energy(poly, kb, 2 * math.pi / m) == pytest.approx(want, rel=1e-10, abs=1e-30)
        assert bending_energy(poly[::-1], kb, 2 * math.pi / m) == pytest.approx(want, rel=1e-10, abs=1e-30)
