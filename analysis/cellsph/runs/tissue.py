"""The dryness states of a tissue (``cellsph-run-states --tissue RINGS``, docs/tissue.md).

The state decks run the tissue with ``-var cells yes``; each state writes ``final.txt`` (the tissue's
totals), ``final_cells.txt`` (one row per cell) and ``final.lammpstrj``.  From them, normalised by the
fresh state (per cell: by the same cell's fresh values), this writes to ``--out``:

* ``tissue_states.csv``: per state X/X0, the tissue's area A/A0, and for A/A0, P/P0, R/R0, EL/EL0,
  C/C0 of the cells the median and quartiles over all cells and the medians of the interior and of
  the boundary cells; the largest deviation of a cell's mass from its target; the integrity checks
  (fluid outside its cell, fluid inside another, wall inside another: particle counts); steps, wall
  time, steady;
* ``tissue_cells.csv``: every cell of every state;
* ``tissue.png``: a picture of the tissue at each state.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..measure.io import Dump, read_data
from ..measure.table import write_csv
from ..measure.tissue import measure_tissue, quartiles
from ..model.builder import CellSpec
from ..model.tissue import TissueSpec, build_tissue, write_data

#: per-cell ratios (column of final_cells.txt, counting the cell ID as column 0)
RATIOS = {"A/A0": 1, "P/P0": 2, "R/R0": 4, "EL/EL0": 5, "C/C0": 6}
MASS_COL, Z_COL, H_COL = 14, 16, 17

STATE_COLUMNS = (["state", "stage", "X/X0", "tissue_A/A0"]
                 + [f"{q}_{k}" for q in RATIOS for k in ("median", "q1", "q3", "interior", "boundary")]
                 + ["mass_deviation", "Pmean_Pa", "Pcell_median_Pa", "fluid_outside", "fluid_in_other", "wall_in_other",
                    "steps", "wall_time_s", "steady"])
CELL_COLUMNS = ["state", "cell", "interior", "X/X0"] + list(RATIOS) + ["Z_m", "h_m", "Pmean_Pa"]


def tissue_data(out: Path, rings: int, nw: int, jitter: float = 0.01) -> Path:
    """``out/tissue_r<rings>_nw<nw>.data``: the tissue the states run, built once (the builder's
    defaults, the shipped cells' jitter) and reused."""
    path = out / f"tissue_r{rings}_nw{nw}.data"
    if not path.is_file():
        write_data(build_tissue(TissueSpec(cell=CellSpec(n_w=nw, jitter=jitter), rings=rings)), path)
    return path


def voronoi_data(out: Path, cells: int, seed: int, nw: int, jitter: float = 0.01) -> Path:
    """``out/tissue_v<cells>_s<seed>_nw<nw>.data`` (and its ``.cells``): the disordered tissue the states run,
    built once (the builder's defaults, the shipped cells' jitter) and reused."""
    from ..model.voronoi import VoronoiSpec
    path = out / f"tissue_v{cells}_s{seed}_nw{nw}.data"
    if not (path.is_file() and path.with_name(path.name + ".cells").is_file()):
        write_data(build_tissue(TissueSpec(cell=CellSpec(n_w=nw, jitter=jitter), arrangement="voronoi",
                                           voronoi=VoronoiSpec(n_cells=cells, seed=seed))), path)
    return path


def _cells(path: Path) -> np.ndarray:
    return np.atleast_2d(np.loadtxt(path, comments="#"))


def tissue_rows(out: Path, states: Sequence, data: Path) -> tuple[list[dict], list[dict], list[tuple]]:
    """(rows of tissue_states.csv, rows of tissue_cells.csv, (label, polygons) of each state's picture)."""
    from .states import read_final

    done = [s for s in states if (out / s.name / "final.txt").is_file()]
    if not any(s.name == "fresh" for s in done):
        raise RuntimeError("the fresh state has no result: it is the reference of every ratio")
    top = read_data(data)
    ref_f = read_final(out / "fresh" / "final.txt")
    ref = _cells(out / "fresh" / "final_cells.txt")
    srows, crows, panels = [], [], []
    for s in done:
        f = read_final(out / s.name / "final.txt")
        cells = _cells(out / s.name / "final_cells.txt")
        dump = Dump(out / s.name / "final.lammpstrj")
        measured = measure_tissue(top, dump.frame(0))
        dump.close()
        interior = np.array([c.interior for c in measured])
        x = f["mass"] / ref_f["mass"] if s.stage == 1 else s.xfrac
        row = {"state": s.name, "stage": s.stage, "X/X0": x, "tissue_A/A0": f["A"] / ref_f["A"]}
        for q, col in RATIOS.items():
            v = cells[:, col] / ref[:, col]
            med, q1, q3 = quartiles(v)
            row.update({f"{q}_median": med, f"{q}_q1": q1, f"{q}_q3": q3,
                        f"{q}_interior": quartiles(v[interior])[0], f"{q}_boundary": quartiles(v[~interior])[0]})
        wt = out / s.name / "wall_time.txt"
        row.update({"mass_deviation": f["massdev"], "Pmean_Pa": f["Pmean"],
                    "Pcell_median_Pa": quartiles(np.array([c.pressure for c in measured]))[0],
                    "fluid_outside": sum(c.fluid_outside for c in measured),
                    "fluid_in_other": sum(c.fluid_in_other for c in measured),
                    "wall_in_other": sum(c.wall_in_other for c in measured),
                    "steps": int(f["step"]), "wall_time_s": float(wt.read_text()) if wt.is_file() else "",
                    "steady": int(f["steady"])})
        srows.append(row)
        for k, c in enumerate(cells):
            crows.append({"state": s.name, "cell": int(c[0]), "interior": int(interior[k]),
                          "X/X0": c[MASS_COL] / ref[k, MASS_COL] if s.stage == 1 else c[MASS_COL + 1],
                          **{q: c[col] / ref[k, col] for q, col in RATIOS.items()},
                          "Z_m": c[Z_COL], "h_m": c[H_COL], "Pmean_Pa": measured[k].pressure})
        panels.append((f"{s.name}  X/X0 = {x:.2f}", [c.polygon for c in measured]))
    return srows, crows, panels


def write_tissue_outputs(out: Path, srows: list[dict], crows: list[dict], panels: list[tuple],
                         figure: bool = True) -> list[Path]:
    """tissue_states.csv, tissue_cells.csv and (figure) tissue.png; returns the files written."""
    written = [write_csv(out / "tissue_states.csv", STATE_COLUMNS, srows),
               write_csv(out / "tissue_cells.csv", CELL_COLUMNS, crows)]
    if figure:
        from ..measure.plots import tissue_figure
        written.append(tissue_figure(panels, out / "tissue.png"))
    return written
