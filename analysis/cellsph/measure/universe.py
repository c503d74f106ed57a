"""A ready MDAnalysis ``Universe`` of a cell: topology (bonds, angles, per-atom mass and density)
from a data file, trajectory from a dump.

MDAnalysis' own LAMMPS DATA parser stops at the per-atom property section that the cell
builder (``CellProperties``) and LAMMPS' ``write_data`` (``cellprops``) add.  :func:`universe`
hands MDAnalysis the sections it knows (header, Masses, Atoms, Velocities, Bonds, Angles) and
sets the per-atom masses (``atoms.masses``, kg) and densities (``atoms.densities``, kg/m^3)
from the property section::

    from cellsph.measure.universe import universe
    u = universe("inputs/data/cell_nw100.data", "runs/fresh/dump.lammpstrj")
    wall = u.select_atoms("type 2")            # the wall ring; type 1 is the fluid
    for ts in u.trajectory:
        ts.data["d_rho"]                        # per-atom density of the frame (kg/m^3)

Units are those of the LAMMPS run (``units si``: lengths in m, not the Å that MDAnalysis
assumes; no conversion is made).  Dump positions are translated back by the box's lower
bounds, so trajectory positions equal LAMMPS' (MDAnalysis' dump reader otherwise puts the
box corner at the origin).  The dump's per-atom extras (``mass``, ``d_rho``, ``d_pressure``
and any other non-coordinate column) come in ``ts.data``.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np

from .io import AnalysisError, read_data

#: the data-file sections MDAnalysis' DATAParser reads
MDA_SECTIONS = ("Masses", "Atoms", "Velocities", "Bonds", "Angles")
#: atom_style angle, as the cell decks use it
ATOM_STYLE = "id resid type x y z"


def mdanalysis_text(path: str | Path) -> str:
    """The data file's text with only the header and the sections MDAnalysis reads."""
    lines = Path(path).read_text().splitlines()
    out, keep = lines[:1], True                 # the title line, whatever it says
    for raw in lines[1:]:
        words = raw.split("#")[0].split()
        if words and words[0][0].isalpha():
            keep = words[0] in MDA_SECTIONS
        if keep:
            out.append(raw)
    return "\n".join(out) + "\n"


def _dump_origin(dump: Path) -> np.ndarray:
    """The lower box bounds of a dump's first frame (m)."""
    with open(dump) as fh:
        for line in fh:
            if line.startswith("ITEM: BOX BOUNDS"):
                return np.array([float(fh.readline().split()[0]) for _ in range(3)])
    raise AnalysisError(f"dump {dump} has no ITEM: BOX BOUNDS")


def universe(data: str | Path, dump: str | Path | None = None, **kwargs):
    """An ``MDAnalysis.Universe`` of a cell data file, with the trajectory of ``dump`` if given.

    ``kwargs`` go to ``MDAnalysis.Universe`` (e.g. ``dt`` in the run's time units per frame).
    Raises :class:`cellsph.measure.io.AnalysisError` for a missing or malformed file."""
    import MDAnalysis as mda
    from MDAnalysis.core.topologyattrs import AtomAttr
    from MDAnalysis.lib.util import NamedStream

    top = read_data(data)                       # checks the file, gives rmass and rho by atom ID
    stream = NamedStream(io.StringIO(mdanalysis_text(top.path)), top.path.name)
    args = [stream]
    opts = {"topology_format": "DATA", "atom_style": ATOM_STYLE, **kwargs}
    if dump is not None:
        dump = Path(dump)
        if not dump.is_file():
            raise AnalysisError(f"dump {dump} does not exist")
        args.append(str(dump))
        opts.setdefault("format", "LAMMPSDUMP")
        opts.setdefault("dt", 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # "NamedStream from a NamedStream"
        u = mda.Universe(*args, **opts)
    if top.mass is not None:
        order = np.argsort(top.ids)
        index = order[np.searchsorted(top.ids[order], u.atoms.ids)]
        u.atoms.masses = top.mass[index]
        if "densities" not in {a.attrname for a in u._topology.attrs}:
            u.add_TopologyAttr(_densities_attr(AtomAttr)(top.rho[index]))
        else:
            u.atoms.densities = top.rho[index]
    if dump is not None:
        from MDAnalysis.transformations import translate

        u.trajectory.add_transformations(translate(_dump_origin(dump)))
    return u


_DENSITIES = None


def _densities_attr(base):
    """The per-atom density topology attribute (defined once: MDAnalysis registers attribute classes)."""
    global _DENSITIES
    if _DENSITIES is None:
        class Densities(base):
            """Per-atom fluid density from the data file (kg/m^3)."""

            attrname = "densities"
            singular = "density"
            dtype = float

        _DENSITIES = Densities
    return _DENSITIES
