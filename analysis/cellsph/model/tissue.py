"""Tissue builder: a LAMMPS data file for a 2-D tissue of plant cells (docs/tissue.md).

Cells: ``rings`` hexagonal rings of cells around a centre cell (1, 7, 19, 37, ... = 1 + 3 r (r + 1)
cells), each exactly the single cell of :mod:`cellsph.model.builder` (wall ring and fluid) shifted to
its centre.  Centres lie on a triangular lattice of pitch ``D0 + g``, ``g = gap_ratio * x0`` the gap
between the wall lines of two neighbouring cells where they are closest.  Round cells on that lattice
leave a three-cornered intercellular space between every three cells, as apple parenchyma has
(about a fifth of its volume is air).  The centre cell comes first, then ring by ring, each ring
counter-clockwise from +x.

Every cell is one molecule (molecule ID = cell index + 1, wall and fluid); atom IDs run cell by cell,
each cell's in the single cell's order (its wall ring counter-clockwise, then its fluid), so the
ring bonds run head to tail (atom1 -> atom2 counter-clockwise), as ``compute cell/geometry
permolecule yes`` needs.  Cell ``c > 0`` takes the seed ``seed + c`` for its fluid jitter; the centre
cell is the single cell of the same spec, atom for atom.

Middle lamella: bond type 2 between facing wall particles of neighbouring cells, the pairs that are
each other's nearest wall particle in the other cell and lie within ``lamella_ratio * x0``.  With
``n_w`` a multiple of 6 a wall particle of each cell points at each of its six neighbours and the
closest pair is ``g`` apart; otherwise the closest pairs are offset along the wall by up to x0/2.
Ring bonds are type 1, one angle (type 1) per wall joint.

Data file: as the single cell's (``atom_style angle``, a ``CellProperties`` section with rmass and
rho), with 2 bond types.

``arrangement = 'voronoi'`` builds a disordered tissue instead (:mod:`cellsph.model.voronoi`): cells
of different sizes and shapes, each wall resting as built (a ``bendref`` section: the turning angle
at each wall atom, for ``angle_coeff 1 kb atom``) and each cell's D0 and M0 in ``<data>.cells``
(for ``fix cellfluid/drying cellref``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from .builder import FLUID_TYPE, WALL_TYPE, Cell, CellSpec, build_cell, lammps_data
from .params import param
from .voronoi import VoronoiSpec

ARRANGEMENTS = ("hex", "voronoi")   #: TissueSpec.arrangement

RING_BOND = 1       #: bond type of the wall springs
LAMELLA_BOND = 2    #: bond type of the middle lamella


@dataclass(frozen=True)
class TissueSpec:
    """A hexagonal tissue; SI units."""

    cell: CellSpec = field(default_factory=CellSpec)   #: every cell's spec (its seed: the centre cell's)
    # the defaults are inputs/params.lmp's (rings, gapratio, lamellaratio)
    rings: int = int(param("rings"))                   #: hexagonal rings of cells around the centre cell (0: one cell)
    gap_ratio: float = param("gapratio")               #: gap between neighbouring wall lines at their closest, / x0
    lamella_ratio: float = param("lamellaratio")       #: facing wall particles within this distance / x0 get a lamella bond
    arrangement: str = "hex"                           #: 'hex' (rings of round cells) or 'voronoi' (disordered)
    voronoi: VoronoiSpec = field(default_factory=VoronoiSpec)   #: the disordered tissue's cells (arrangement voronoi)

    @property
    def n_cells(self) -> int:
        """1 + 3 r (r + 1) cells (hex), or the Voronoi tissue's."""
        if self.arrangement == "voronoi":
            return int(self.voronoi.n_cells)
        return 1 + 3 * self.rings * (self.rings + 1)

    @property
    def pitch(self) -> float:
        """Centre-to-centre distance of neighbouring cells, D0 + gap (m)."""
        return self.cell.d0 + self.gap_ratio * self.cell.x0

    def validate(self) -> None:
        """Raise ValueError naming the first bad value."""
        self.cell.validate()
        if not isinstance(self.rings, (int, np.integer)) or self.rings < 0:
            raise ValueError(f"rings = {self.rings} must be an integer >= 0")
        if not math.isfinite(self.gap_ratio) or self.gap_ratio <= 0.0:
            raise ValueError(f"gap/x0 = {self.gap_ratio}: neighbouring cells overlap or touch; the gap "
                             "between their wall lines must be > 0")
        if self.arrangement not in ARRANGEMENTS:
            raise ValueError(f"arrangement = {self.arrangement!r} must be 'hex' or 'voronoi'")
        if self.arrangement == "voronoi":
            self.voronoi.validate()
        if not math.isfinite(self.lamella_ratio) or self.lamella_ratio < self.gap_ratio:
            raise ValueError(f"lamella reach/x0 = {self.lamella_ratio} is below the gap/x0 = {self.gap_ratio}: "
                             "no facing wall particles could be joined")


@dataclass
class Tissue:
    """Particles of a tissue; atom IDs are 1-based positions in these arrays."""

    spec: TissueSpec
    centres: np.ndarray            #: (n_cells, 2) cell centres (m)
    xy: np.ndarray                 #: (N, 2) positions (m)
    types: np.ndarray              #: (N,) atom types
    molecule: np.ndarray           #: (N,) molecule ID = cell index + 1
    mass: np.ndarray               #: (N,) per-atom mass (kg)
    rho: np.ndarray                #: (N,) per-atom density (kg/m^3)
    bonds: np.ndarray              #: (n_bonds, 2) atom IDs: the rings, then the lamellae
    bond_types: np.ndarray         #: (n_bonds,) RING_BOND or LAMELLA_BOND
    angles: np.ndarray             #: (n_angles, 3) atom IDs
    neighbours: list[tuple[int, int]]   #: pairs of neighbouring cells (indices, i < j)
    thetaref: np.ndarray | None = None   #: (N,) bending reference of each wall atom (degrees; voronoi)
    cellref: np.ndarray | None = None    #: (n_cells, 2) D0 (m) and M0 (kg) of each cell (voronoi)
    corner: np.ndarray | None = None     #: (n_cells,) tuned corner radius (m; voronoi)

    @property
    def lamellae(self) -> np.ndarray:
        """(n, 2) atom IDs of the lamella bonds."""
        return self.bonds[self.bond_types == LAMELLA_BOND]


def hex_centres(rings: int, pitch: float) -> np.ndarray:
    """Centres of 1 + 3 r (r + 1) cells on a triangular lattice: the centre, then ring by ring, each
    ring counter-clockwise from +x."""
    pts = []
    for q in range(-rings, rings + 1):
        for r in range(-rings, rings + 1):
            k = max(abs(q), abs(r), abs(q + r))
            if k <= rings:
                x, y = pitch * (q + 0.5 * r), pitch * (math.sqrt(3.0) / 2.0) * r
                ang = math.atan2(y, x) % (2.0 * math.pi)
                pts.append((k, round(ang, 9), x, y))
    pts.sort()
    return np.array([[x, y] for _, _, x, y in pts]).reshape(-1, 2)


def neighbour_pairs(centres: np.ndarray, pitch: float) -> list[tuple[int, int]]:
    """Pairs (i < j) of cells one pitch apart."""
    d = np.linalg.norm(centres[:, None, :] - centres[None, :, :], axis=-1)
    i, j = np.nonzero(np.triu(np.abs(d - pitch) < 1e-6 * pitch, 1))
    return list(zip(i.tolist(), j.tolist()))


def lamella_pairs(wall_a: np.ndarray, wall_b: np.ndarray, reach: float) -> list[tuple[int, int]]:
    """Indices (k in a, l in b) of wall particles that are each other's nearest in the other wall and
    lie within ``reach``, in the order of a."""
    d = np.linalg.norm(wall_a[:, None, :] - wall_b[None, :, :], axis=-1)
    near_b = d.argmin(axis=1)
    near_a = d.argmin(axis=0)
    return [(k, int(l)) for k, l in enumerate(near_b) if near_a[l] == k and d[k, l] <= reach]


def build_tissue(spec: TissueSpec) -> Tissue:
    """Particles, masses, bonds and angles of the tissue described by ``spec``."""
    spec.validate()
    if spec.arrangement == "voronoi":
        return build_voronoi_tissue(spec)
    centres = hex_centres(spec.rings, spec.pitch)
    cells: list[Cell] = [build_cell(spec.cell if c == 0 else dataclasses.replace(spec.cell, seed=spec.cell.seed + c))
                         for c in range(len(centres))]
    offsets = np.cumsum([0] + [len(c.types) for c in cells])
    xy = np.vstack([c.xy + centres[k] for k, c in enumerate(cells)])
    types = np.concatenate([c.types for c in cells])
    molecule = np.concatenate([np.full(len(c.types), k + 1) for k, c in enumerate(cells)])
    mass = np.concatenate([c.mass for c in cells])
    rho = np.concatenate([c.rho for c in cells])
    bonds = [c.bonds + offsets[k] for k, c in enumerate(cells)]
    angles = np.vstack([c.angles + offsets[k] for k, c in enumerate(cells)])
    n_w = spec.cell.n_w
    # the wall atoms of cell k are IDs offsets[k] + 1 ... offsets[k] + n_w (builder order: wall first)
    wall_ids = [offsets[k] + 1 + np.arange(n_w) for k in range(len(cells))]
    neighbours = neighbour_pairs(centres, spec.pitch)
    lam = []
    reach = spec.lamella_ratio * spec.cell.x0
    for a, b in neighbours:
        pairs = lamella_pairs(xy[wall_ids[a] - 1], xy[wall_ids[b] - 1], reach)
        if not pairs:
            raise ValueError(f"cells {a + 1} and {b + 1}: no facing wall particles within {spec.lamella_ratio} x0 "
                             f"(n_w = {n_w}, gap/x0 = {spec.gap_ratio}); raise the lamella reach or use n_w a "
                             "multiple of 6")
        lam += [(wall_ids[a][k], wall_ids[b][l]) for k, l in pairs]
    ring_bonds = np.vstack(bonds)
    lam_bonds = np.array(lam, dtype=int).reshape(-1, 2)
    all_bonds = np.vstack([ring_bonds, lam_bonds])
    bond_types = np.array([RING_BOND] * len(ring_bonds) + [LAMELLA_BOND] * len(lam_bonds))
    return Tissue(spec, centres, xy, types, molecule, mass, rho, all_bonds, bond_types, angles, neighbours)


def build_voronoi_tissue(spec: TissueSpec) -> Tissue:
    """The disordered tissue of ``spec.voronoi`` (:mod:`cellsph.model.voronoi`), in the hexagonal tissue's
    order and numbering."""
    from . import voronoi as V

    c = spec.cell
    polys, _, pairs = V.voronoi_cells(spec.voronoi, spec.pitch)
    built = [V.build_cell(p, k, c, 0.5 * spec.gap_ratio * c.x0, spec.voronoi.corner * c.d0, c.seed + k)
             for k, p in enumerate(polys)]
    xy, types, molecule, mass, rho, thetaref, bonds, angles, wall_ids = [], [], [], [], [], [], [], [], []
    start = 0
    for k, b in enumerate(built):
        nw, nf = len(b.wall), len(b.fluid)
        xy += [b.wall, b.fluid]
        types.append(np.array([WALL_TYPE] * nw + [FLUID_TYPE] * nf))
        molecule.append(np.full(nw + nf, k + 1))
        mass.append(np.concatenate([np.full(nw, b.wall_mass), b.fluid_mass]))
        r = np.full(nw + nf, c.rho0)
        if c.density == "mass":
            r[nw:] = c.rho0 * c.fraction
        rho.append(r)
        thetaref.append(np.concatenate([b.thetaref, np.zeros(nf)]))
        ids = start + 1 + np.arange(nw)
        bonds.append(np.column_stack([ids, np.roll(ids, -1)]))
        angles.append(np.column_stack([np.roll(ids, 1), ids, np.roll(ids, -1)]))
        wall_ids.append(ids)
        start += nw + nf
    xy_all = np.vstack(xy)
    lam = []
    reach = spec.lamella_ratio * c.x0
    for a, b in pairs:
        # neighbours whose rounded corners keep them apart (a short shared edge) get no lamella
        lam += [(wall_ids[a][k], wall_ids[b][l])
                for k, l in lamella_pairs(xy_all[wall_ids[a] - 1], xy_all[wall_ids[b] - 1], reach)]
    ring_bonds = np.vstack(bonds)
    lam_bonds = np.array(lam, dtype=int).reshape(-1, 2)
    all_bonds = np.vstack([ring_bonds, lam_bonds])
    bond_types = np.array([RING_BOND] * len(ring_bonds) + [LAMELLA_BOND] * len(lam_bonds))
    centres = np.array([b.wall.mean(axis=0) for b in built])
    return Tissue(spec, centres, xy_all, np.concatenate(types), np.concatenate(molecule), np.concatenate(mass),
                  np.concatenate(rho), all_bonds, bond_types, np.vstack(angles), pairs,
                  thetaref=np.concatenate(thetaref), cellref=np.array([[b.d0, b.m0] for b in built]),
                  corner=np.array([b.corner for b in built]))


def data_text(tissue: Tissue) -> str:
    """The LAMMPS data file of ``tissue`` as text."""
    s, c = tissue.spec, tissue.spec.cell
    layout = (f"rings={s.rings}" if s.arrangement == "hex" else
              f"voronoi={s.voronoi.n_cells} tissue_seed={s.voronoi.seed} lloyd={s.voronoi.lloyd} "
              f"corner/D0={s.voronoi.corner!r}")
    title = (f"# cellsph tissue: cells={s.n_cells} {layout} gap/x0={s.gap_ratio!r} "
             f"lamella/x0={s.lamella_ratio!r} lamellae={len(tissue.lamellae)} n_w={c.n_w} D0={c.d0!r} "
             f"x0={c.x0!r} eps0/x0={c.eps_ratio!r} fraction={c.fraction!r} Z0={c.z0!r} rho0={c.rho0!r} "
             f"density={c.density} jitter={c.jitter!r} seed={c.seed} layout={c.layout} volumes={c.volumes}")
    lo = tissue.centres.min(axis=0) - c.d0
    hi = tissue.centres.max(axis=0) + c.d0
    type_masses = {t: float(tissue.mass[tissue.types == t].mean()) for t in (FLUID_TYPE, WALL_TYPE)}
    text = lammps_data(title, tissue.xy, tissue.types, tissue.molecule, tissue.mass, tissue.rho,
                       tissue.bonds, tissue.bond_types, 2, tissue.angles,
                       (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])),
                       c.z0, type_masses)
    if tissue.thetaref is not None:
        # the section of fix bendref (property/atom d_thetaref): LAMMPS' write_data names it so too
        text += "\nbendref\n\n" + "\n".join(f"{i + 1} {float(v)!r}" for i, v in enumerate(tissue.thetaref)) + "\n"
    return text


def cellref_text(tissue: Tissue) -> str:
    """The per-cell references of ``fix cellfluid/drying cellref``: molecule ID, D0 (m), M0 (kg)."""
    lines = ["# cellsph tissue cells: molecule-ID D0(m) M0(kg); fix cellfluid/drying cellref"]
    lines += [f"{k + 1} {float(d)!r} {float(m)!r}" for k, (d, m) in enumerate(tissue.cellref)]
    return "\n".join(lines) + "\n"


def write_data(tissue: Tissue, path: str | Path) -> Path:
    """Write ``tissue`` as a LAMMPS data file; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if tissue.cellref is not None:
        cells = path.with_name(path.name + ".cells")
        tmp = cells.with_name(cells.name + ".tmp")
        tmp.write_text(cellref_text(tissue))
        tmp.replace(cells)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(data_text(tissue))
    tmp.replace(path)
    return path


def parser() -> argparse.ArgumentParser:
    from .builder import parser as cell_parser
    ap = argparse.ArgumentParser(
        prog="cellsph-build-tissue", parents=[cell_parser()], add_help=False, conflict_handler="resolve",
        description="Write a LAMMPS data file for a hexagonal tissue of SPH-DEM plant cells, each the cell of "
                    "cellsph-build-cell, neighbours joined by middle-lamella bonds (bond type 2).")
    ap.add_argument("-h", "--help", action="help", help="show this help message and exit")
    d = TissueSpec()
    ap.add_argument("--rings", type=int, default=d.rings,
                    help="hexagonal rings of cells around the centre cell: 0, 1, 2, 3 = 1, 7, 19, 37 cells "
                         "(default: rings of inputs/params.lmp, %(default)s)")
    ap.add_argument("--gap", type=float, default=d.gap_ratio,
                    help="gap between neighbouring wall lines at their closest, / x0, > 0 (default: gapratio of "
                         "inputs/params.lmp, %(default)s)")
    ap.add_argument("--arrangement", choices=ARRANGEMENTS, default=d.arrangement,
                    help="hex: rings of round cells (--rings); voronoi: a disordered tissue of --cells Voronoi cells "
                         "from seeds, relaxed and rounded, each wall resting as built (default %(default)s)")
    v = VoronoiSpec()
    ap.add_argument("--cells", type=int, default=v.n_cells, help="voronoi: cells (default %(default)s)")
    ap.add_argument("--tissue-seed", type=int, default=v.seed, help="voronoi: seed of the seeds (default %(default)s)")
    ap.add_argument("--lloyd", type=int, default=v.lloyd, help="voronoi: Lloyd iterations (default %(default)s)")
    ap.add_argument("--corner", type=float, default=v.corner,
                    help="voronoi: corner radius / D0, in (0, 0.5), before each cell's tuning (default %(default)s)")
    ap.add_argument("--lamella", type=float, default=d.lamella_ratio,
                    help="facing wall particles within this distance / x0 are joined (default: lamellaratio of "
                         "inputs/params.lmp, %(default)s)")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point ``cellsph-build-tissue``."""
    from .builder import spec_from_args
    ns = parser().parse_args(argv)
    cell = spec_from_args(ns)
    spec = TissueSpec(cell=cell, rings=ns.rings, gap_ratio=ns.gap, lamella_ratio=ns.lamella, arrangement=ns.arrangement,
                      voronoi=VoronoiSpec(n_cells=ns.cells, seed=ns.tissue_seed, lloyd=ns.lloyd, corner=ns.corner))
    try:
        tissue = build_tissue(spec)
    except ValueError as exc:
        print(f"cellsph-build-tissue: error: {exc}", file=sys.stderr)
        return 2
    path = write_data(tissue, ns.output)
    print(f"cellsph-build-tissue: wrote {path}: {spec.n_cells} cells, {len(tissue.types)} atoms, "
          f"{len(tissue.lamellae)} lamella bonds, x0={cell.x0:.6g} m"
          + (f"; per-cell references {path}.cells" if tissue.cellref is not None else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
