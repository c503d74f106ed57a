"""Synthetic cells and dump files for the analysis tests (no LAMMPS needed)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from cellsph.model.builder import CellSpec, build_cell, write_data


def ellipse_cell(path: Path, n: int = 60, a: float = 80e-6, b: float = 50e-6, shuffle: bool = False,
                 seed: int = 7):
    """A builder cell whose wall lies on an ellipse; with ``shuffle`` the wall atom IDs are permuted
    (the bonds follow the ring, the IDs do not).  Returns (cell, data path)."""
    cell = build_cell(CellSpec(n_w=n))
    phi = 2 * math.pi * np.arange(n) / n
    cell.xy[:n] = np.column_stack([a * np.cos(phi), b * np.sin(phi)])
    if shuffle:
        perm = np.random.default_rng(seed).permutation(n)     # ring atom k gets ID perm[k] + 1
        xy = cell.xy[:n].copy()
        cell.xy[perm] = xy
        ids = perm + 1
        cell.bonds = np.column_stack([ids, np.roll(ids, -1)])
        cell.angles = np.column_stack([np.roll(ids, 1), ids, np.roll(ids, -1)])
    return cell, write_data(cell, path)


def write_dump(path: Path, frames: Sequence[tuple[int, np.ndarray]], cell, columns: str = "id mol type x y z vx vy vz mass d_rho",
               box: float = 150e-6, flags: str = "ff ff pp", order: np.ndarray | None = None,
               extra: dict[str, Sequence[np.ndarray]] | None = None) -> Path:
    """Write a ``dump custom`` text file: frames = [(step, xy (N, 2))], atom k has ID k+1,
    the type, mass and density of ``cell``; rows in ``order`` (default: reversed, to test sorting)."""
    n = len(cell.types)
    order = np.arange(n)[::-1] if order is None else order
    cols = columns.split() + list((extra or {}).keys())
    out = []
    for f, (step, xy) in enumerate(frames):
        out += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(n), f"ITEM: BOX BOUNDS {flags}",
                f"{-box!r} {box!r}", f"{-box!r} {box!r}", "-5e-05 5e-05", "ITEM: ATOMS " + " ".join(cols)]
        for i in order:
            val = {"id": i + 1, "mol": 1, "type": cell.types[i], "x": repr(float(xy[i, 0])),
                   "y": repr(float(xy[i, 1])), "z": 0, "vx": repr(float(1e-3 * (i + 1))), "vy": repr(float(-2e-3 * (f + 1))),
                   "vz": 0, "mass": repr(float(cell.mass[i])), "d_rho": repr(float(cell.rho[i]))}
            for k, v in (extra or {}).items():
                val[k] = repr(float(v[f][i]))
            out.append(" ".join(str(val[c]) for c in cols))
    path.write_text("\n".join(out) + "\n")
    return path
