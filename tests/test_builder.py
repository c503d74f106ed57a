"""Cell builder: the paper's resolutions, masses, placement, errors, and LAMMPS reading."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from cellsph.model.builder import (FLUID_TYPE, WALL_TYPE, CellSpec, build_cell, fluid_grid, fluid_rings, ring_counts,
                                   ring_radii, write_data)
from helpers import BIN, cell_setup_commands

PAPER_PAIRS = [(40, 120), (60, 276), (80, 492), (100, 788), (120, 1124), (140, 1528), (160, 1992)]
#: the paper's layout: the square grid with equal masses, 0.2 x0 inside the wall (the decks' cells are
#: rings with cell volumes since 2026-12-14; the grid stays available and tested)
GRID = dict(layout="grid", volumes="uniform", eps_ratio=0.2)
#: the rings' fluid counts at eps0/x0 = 0.5 (the decks' cells), n_w = 40 ... 160
RINGS_NF = [(40, 127), (60, 287), (80, 509), (100, 794), (120, 1146), (140, 1559), (160, 2036)]


@pytest.mark.parametrize("n_w,n_f", PAPER_PAIRS)
def test_paper_resolutions(n_w: int, n_f: int) -> None:
    cell = build_cell(CellSpec(n_w=n_w, **GRID))
    assert (cell.n_wall, cell.n_fluid) == (n_w, n_f)


@pytest.mark.parametrize("n_w,n_f", RINGS_NF)
def test_default_cells_are_rings_near_the_papers_counts(n_w: int, n_f: int) -> None:
    """The builder's defaults (inputs/params.lmp): rings 0.5 x0 inside the wall, n_f within 6 % of the
    paper's grid counts (+5.8 % at n_w = 40, +0.8 % at 100, +2.2 % at 160)."""
    cell = build_cell(CellSpec(n_w=n_w))
    assert (cell.spec.layout, cell.spec.volumes, cell.spec.eps_ratio) == ("rings", "cells", 0.5)
    assert (cell.n_wall, cell.n_fluid) == (n_w, n_f)
    paper = dict(PAPER_PAIRS)[n_w]
    assert 1.0 <= n_f / paper < 1.06


@pytest.mark.parametrize("fraction", [1.0, 0.4])
def test_masses_sum_to_targets(fraction: float) -> None:
    spec = CellSpec(n_w=100, fraction=fraction, **GRID)
    cell = build_cell(spec)
    m0 = 1000.0 * math.pi * (75e-6) ** 2 * 100e-6
    assert spec.m0 == pytest.approx(m0, rel=1e-15)
    assert spec.m0 == pytest.approx(1.767e-9, rel=1e-3)  # Table 1: 1.77e-9 kg
    fl = cell.types == FLUID_TYPE
    assert cell.mass[fl].sum() == pytest.approx(fraction * m0, rel=1e-13)
    assert cell.mass[~fl].sum() == pytest.approx(0.1 * m0, rel=1e-13)
    assert np.ptp(cell.mass[fl]) == 0.0  # shared equally
    # stage-2 default: density scaled with the removed mass (Eq. 14 at fixed volume)
    assert np.allclose(cell.rho[fl], 1000.0 * fraction, rtol=1e-15)


def test_fluid_inside_wall_by_eps0() -> None:
    spec = CellSpec(n_w=60, **GRID)
    cell = build_cell(spec)
    r = np.hypot(cell.xy[:, 0], cell.xy[:, 1])
    fl = cell.types == FLUID_TYPE
    assert np.all(r[fl] < spec.r0 - 0.2 * spec.x0)
    assert np.allclose(r[~fl], spec.r0, rtol=1e-14)
    # consecutive wall particles are x0 apart, and the ring closes
    w = cell.xy[~fl]
    gaps = np.hypot(*(np.roll(w, -1, axis=0) - w).T)
    assert np.allclose(gaps, spec.x0, rtol=1e-12)
    # grid spacing x0: nearest fluid neighbour distance
    f = cell.xy[fl]
    d = np.hypot(f[:, None, 0] - f[None, :, 0], f[:, None, 1] - f[None, :, 1])
    d[d == 0] = np.inf
    assert d.min() == pytest.approx(spec.x0, rel=1e-12)


def test_eps_zero_and_larger_gaps_change_count() -> None:
    n = [build_cell(CellSpec(n_w=100, eps_ratio=e, layout="grid")).n_fluid for e in (0.0, 0.2, 1.0)]
    assert n[0] >= n[1] > n[2]


def test_topology_is_ring() -> None:
    cell = build_cell(CellSpec(n_w=12))
    assert cell.bonds.tolist()[0] == [1, 2] and cell.bonds.tolist()[-1] == [12, 1]
    assert cell.angles.tolist()[0] == [12, 1, 2]
    assert all(t == WALL_TYPE for t in cell.types[:12])


@pytest.mark.parametrize(
    "args,needle",
    [(["--nw", "7"], "n_w = 7"), (["--eps", "-0.1"], "eps0/x0 = -0.1"), (["--d0", "0"], "D0 = 0.0"),
     (["--fraction", "0"], "fraction = 0.0"), (["--fraction", "1.5"], "fraction = 1.5")],
)
def test_bad_parameters_one_line_error_no_file(tmp_path, args, needle) -> None:
    out = tmp_path / "bad.data"
    proc = subprocess.run([str(BIN / "cellsph-build-cell"), "-o", str(out)] + args,
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert not out.exists()


def test_data_file_reads_into_lammps(tmp_path, lmp_factory) -> None:
    cell = build_cell(CellSpec(n_w=40, fraction=0.8, **GRID))
    path = write_data(cell, tmp_path / "cell.data")
    lmp = lmp_factory()
    for c in cell_setup_commands(path, nw=40):
        lmp.command(c)
    assert lmp.get_natoms() == 160
    assert lmp.extract_global("nbonds") == 40
    assert lmp.extract_global("nangles") == 40
    assert lmp.extract_global("ntypes") == 2
    assert lmp.extract_setting("nbondtypes") == 1 and lmp.extract_setting("nangletypes") == 1
    lmp.command("variable mf equal mass(fluid)")
    lmp.command("variable nf equal count(fluid)")
    assert lmp.extract_variable("nf") == 120
    assert lmp.extract_variable("mf") == pytest.approx(0.8 * cell.spec.m0, rel=1e-13)


@pytest.mark.parametrize("n_w", [40, 100])
def test_shipped_cells_are_the_builders(n_w: int) -> None:
    """inputs/data/cell_nw<N>.data is exactly what cellsph-build-cell --nw N --jitter 0.01 writes."""
    from cellsph.model.builder import data_text
    from helpers import REPO
    shipped = (REPO / "inputs" / "data" / f"cell_nw{n_w}.data").read_text()
    assert shipped == data_text(build_cell(CellSpec(n_w=n_w, jitter=0.01)))


# --- fluid layouts ('grid', 'rings') and masses ('uniform', 'cells')

def _fluid(cell):
    fl = cell.types == FLUID_TYPE
    return cell.xy[fl], cell.mass[fl], cell.rho[fl]


@pytest.mark.parametrize("layout", ["grid", "rings"])
@pytest.mark.parametrize("n_w", [40, 100, 160])
@pytest.mark.parametrize("eps", [0.1, 0.2, 0.3])
def test_cells_volumes_fill_the_disc(layout: str, n_w: int, eps: float) -> None:
    """volumes='cells': the fluid's volumes m/(rho0 Z0) add up to pi R0^2 (the raster's error is
    corrected on the grid, the rings' annuli are exact), so the total mass is still M0."""
    spec = CellSpec(n_w=n_w, eps_ratio=eps, layout=layout, volumes="cells")
    _, m, rho = _fluid(build_cell(spec))
    area = m / (spec.rho0 * spec.z0)
    assert area.sum() == pytest.approx(math.pi * spec.r0**2, rel=1e-12)
    assert m.sum() == pytest.approx(spec.m0, rel=1e-12)
    assert np.all(area > 0.5 * spec.x0**2) and np.all(rho == spec.rho0)
    # uniform masses of the same layout: the same total, shared equally
    _, mu, _ = _fluid(build_cell(CellSpec(n_w=n_w, eps_ratio=eps, layout=layout, volumes="uniform")))
    assert mu.sum() == pytest.approx(spec.m0, rel=1e-13) and np.ptp(mu) == 0.0


@pytest.mark.parametrize("density", ["mass", "rest"])
def test_cells_volumes_with_fraction(density: str) -> None:
    spec = CellSpec(n_w=60, fraction=0.6, layout="rings", volumes="cells", density=density)
    _, m, rho = _fluid(build_cell(spec))
    assert (m / (spec.rho0 * spec.z0)).sum() == pytest.approx(0.6 * math.pi * spec.r0**2, rel=1e-12)
    # density 'mass': each particle's volume m/(rho Z0) is its full cell area
    if density == "mass":
        full = build_cell(CellSpec(n_w=60, layout="rings", volumes="cells"))
        np.testing.assert_allclose(m / (rho * spec.z0), _fluid(full)[1] / (spec.rho0 * spec.z0), rtol=1e-14)


def test_grid_cells_interior_is_exactly_x0_squared() -> None:
    """A grid node with its four neighbours and its square inside the disc owns exactly x0^2; the
    boundary band absorbs the rest; the areas are those of the unjittered nodes."""
    spec = CellSpec(n_w=100, volumes="cells", layout="grid", eps_ratio=0.2)
    xy, m, _ = _fluid(build_cell(spec))
    area = m / (spec.rho0 * spec.z0)
    x0 = spec.x0
    key = {tuple(np.rint(p / x0 - 0.5).astype(int)) for p in xy}
    interior = np.array([all((i + di, j + dj) in key for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)))
                         and math.hypot(abs(i + 0.5) + 0.5, abs(j + 0.5) + 0.5) * x0 <= spec.r0
                         for i, j in np.rint(xy / x0 - 0.5).astype(int)])
    assert 600 < interior.sum() < len(xy)
    assert np.all(area[interior] == x0 * x0)
    assert not np.any(area[~interior] == x0 * x0)
    # the uniform share (1.01 x0^2 here) is what 'cells' corrects
    assert math.pi * spec.r0**2 / len(xy) == pytest.approx(1.0104 * x0 * x0, rel=1e-4)
    jit = build_cell(CellSpec(n_w=100, volumes="cells", layout="grid", eps_ratio=0.2, jitter=0.01))
    np.testing.assert_array_equal(_fluid(jit)[1], m)
    assert not np.array_equal(_fluid(jit)[0], xy)


def test_grid_layout_ignores_small_eps_rings_follow_it() -> None:
    """The grid keeps the same nodes at eps0/x0 = 0.1 and 0.2; the rings put the outermost fluid
    exactly eps0 inside the wall line."""
    g1, g2 = (fluid_grid(CellSpec(n_w=100, eps_ratio=e)) for e in (0.1, 0.2))
    np.testing.assert_array_equal(g1, g2)
    r1, r2 = (build_cell(CellSpec(n_w=100, eps_ratio=e, layout="rings")) for e in (0.1, 0.2))
    assert r1.n_fluid != r2.n_fluid or not np.array_equal(r1.xy, r2.xy)
    for eps in (0.1, 0.2, 0.3):
        for n_w in (40, 100, 160):
            spec = CellSpec(n_w=n_w, eps_ratio=eps, layout="rings")
            xy = _fluid(build_cell(spec))[0]
            gap = spec.r0 - np.hypot(xy[:, 0], xy[:, 1]).max()
            assert gap == pytest.approx(eps * spec.x0, rel=1e-12)


@pytest.mark.parametrize("n_w", [40, 60, 80, 100, 120, 140, 160])
@pytest.mark.parametrize("eps", [0.1, 0.2, 0.3])
def test_rings_spacing(n_w: int, eps: float) -> None:
    """No two ring particles closer than 0.78 x0 (the smallest possible is 0.788 x0, an N_k = 4 ring);
    rings x0 apart; a centre particle at least x0 from the innermost ring."""
    from scipy.spatial import cKDTree

    spec = CellSpec(n_w=n_w, eps_ratio=eps, layout="rings")
    xy = fluid_rings(spec)
    d, _ = cKDTree(xy).query(xy, k=2)
    assert d[:, 1].min() > 0.78 * spec.x0
    radii, centre = ring_radii(spec)
    assert radii[-1] >= 0.5 * spec.x0 and np.allclose(np.diff(radii), -spec.x0, rtol=1e-12)
    assert len(xy) == ring_counts(spec).sum() + centre
    if centre:
        assert np.all(xy[-1] == 0.0) and radii[-1] >= spec.x0 * (1 - 1e-12)


def test_rings_counts_and_nf_table() -> None:
    """N_k = round(2 pi r_k / x0); the n_f of the docstring (eps0/x0 = 0.2 and 0.1)."""
    spec = CellSpec(n_w=100, layout="rings", eps_ratio=0.2)
    radii, _ = ring_radii(spec)
    np.testing.assert_array_equal(ring_counts(spec), np.rint(2 * math.pi * radii / spec.x0))
    nf = {e: [len(fluid_rings(CellSpec(n_w=n, eps_ratio=e, layout="rings"))) for n in range(40, 161, 20)]
          for e in (0.2, 0.1)}
    assert nf[0.2] == [140, 304, 533, 826, 1182, 1602, 2085]
    assert nf[0.1] == [143, 309, 542, 836, 1195, 1616, 2101]


def test_rings_cells_are_annular_sectors() -> None:
    spec = CellSpec(n_w=40, layout="rings", volumes="cells", eps_ratio=0.2)
    a = _fluid(build_cell(spec))[1] / (spec.rho0 * spec.z0)
    radii, centre = ring_radii(spec)
    counts = ring_counts(spec)
    x0 = spec.x0
    # the outermost ring owns [r_0 - x0/2, R0], the next ones [r_k - x0/2, r_k + x0/2]
    np.testing.assert_allclose(a[:counts[0]], math.pi * (spec.r0**2 - (radii[0] - x0 / 2) ** 2) / counts[0], rtol=1e-13)
    k1 = slice(counts[0], counts[0] + counts[1])
    np.testing.assert_allclose(a[k1], 2 * math.pi * radii[1] * x0 / counts[1], rtol=1e-12)
    assert centre  # n_w = 40, eps0/x0 = 0.2: the centre particle owns the disc inside the last ring
    assert a[-1] == pytest.approx(math.pi * (radii[-1] - x0 / 2) ** 2, rel=1e-12)


@pytest.mark.parametrize("field,value", [("layout", "hex"), ("volumes", "voronoi")])
def test_bad_layout_or_volumes(field: str, value: str) -> None:
    with pytest.raises(ValueError, match=f"{field} = '{value}'"):
        build_cell(CellSpec(n_w=40, **{field: value}))


def test_cli_layout_and_volumes(tmp_path) -> None:
    from cellsph.model.builder import data_text, main, parser

    d = parser().parse_args(["-o", "x"])
    assert (d.layout, d.volumes, d.eps) == ("rings", "cells", 0.5)  # inputs/params.lmp's defaults
    out = tmp_path / "rc.data"
    assert main(["-o", str(out), "--nw", "40", "--layout", "rings", "--volumes", "cells", "--eps", "0.1"]) == 0
    assert out.read_text() == data_text(build_cell(CellSpec(n_w=40, eps_ratio=0.1, layout="rings", volumes="cells")))
    assert "layout=rings volumes=cells" in out.read_text().splitlines()[0]
    bad = tmp_path / "bad.data"
    proc = subprocess.run([str(BIN / "cellsph-build-cell"), "-o", str(bad), "--layout", "hex"],
                          capture_output=True, text=True)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "layout = 'hex'" in lines[0] and not bad.exists()


def test_masses_section_is_the_mean_for_unequal_masses() -> None:
    from cellsph.model.builder import data_text

    cell = build_cell(CellSpec(n_w=40, layout="rings", volumes="cells"))
    text = data_text(cell)
    lines = text.splitlines()
    i = lines.index("Masses")
    m_fluid = float(lines[i + 2].split()[1])
    assert m_fluid == pytest.approx(cell.spec.m0 / cell.n_fluid, rel=1e-14)


def test_rings_cells_cell_runs_in_lammps(tmp_path) -> None:
    """LAMMPS reads a rings/cells cell: 100 steps of the fresh deck (transfer off) keep the builder's
    per-particle masses and total.  eps0/x0 = 0.5 (the defaults): the contact (the wall elements, r0 = x0,
    strength scaled with x0^2) holds the outermost ring about 0.51 x0 from the wall line at 200 kPa, so
    the cell starts near its balance."""
    from helpers import run_state

    spec = CellSpec(n_w=40, eps_ratio=0.5, layout="rings", volumes="cells")
    cell = build_cell(spec)
    path = write_data(cell, tmp_path / "rc40.data")
    # at Table 1's step (the fresh deck's own is 4e-9 s at n_w = 40): the bounds below are for these 0.1 us
    f = run_state(tmp_path, "fresh", nprocs=1, maxsteps=100, dt="1e-9", transfer="no", datafile=path, start="cold")
    fl = cell.types == FLUID_TYPE
    assert f["step"] == 100 and f["mass"] == pytest.approx(cell.mass[fl].sum(), rel=1e-11)
    # no blow-up: the wall, 0.1 M0 in all, first moves out to the contact's balance (3.6 m/s r.m.s. at
    # step 100; the steady cell keeps 5e-3 m/s)
    assert f["vrms"] < 5.0 and abs(f["D"] / spec.d0 - 1) < 0.01
    # the final dump's per-atom masses are the builder's (id order)
    rows = (f["outdir"] / "final.lammpstrj").read_text().split("ITEM: ATOMS")[1].splitlines()
    cols = rows[0].split()
    ids = np.array([int(r.split()[cols.index("id")]) for r in rows[1:]])
    mass = np.array([float(r.split()[cols.index("mass")]) for r in rows[1:]])
    np.testing.assert_allclose(mass[np.argsort(ids)], cell.mass, rtol=1e-11)
    assert np.ptp(cell.mass[fl]) > 0.05 * cell.mass[fl].mean()  # the masses do differ


def test_param_reads_keywords() -> None:
    """param() returns a keyword value (fluidlayout, implicit) as its text, a number as a float."""
    from cellsph.model.params import param

    assert param("fluidlayout") == "rings" and param("fluidvolumes") == "cells"
    assert param("implicit") == "no" and param("eps0ratio") == 0.5
