"""Figures (matplotlib, Agg backend): the paper's layouts.

* :func:`states_figure`: six panels A/A0, D/D0, P/P0, R/R0, EL/EL0, C/C0 against X/X0 (Fig. 7),
  one curve per model variant (Fig. 9, 11, 13, 15, 17), error bars = std over the steady frames;
* :func:`snapshot_figure`: a row of cells, fluid and wall particles (Fig. 5, 8, 10, 12, 14, 16);
* :func:`timeseries_figure`: quantities of one run against time;
* :func:`tissue_figure`: a tissue's cells (filled wall polygons) at each state, on one scale.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PANELS = [("A_A0", "A/A$_0$"), ("D_D0", "D/D$_0$"), ("P_P0", "P/P$_0$"),
          ("R_R0", "R/R$_0$"), ("EL_EL0", "EL/EL$_0$"), ("C_C0", "C/C$_0$")]
MARKERS = "osD^vP*Xh<>"


def _save(fig, path: str | Path, dpi: int) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return path


def _square_panel(ax, half: float, title: str) -> None:
    """A panel of +-half micrometres, equal axes, titled."""
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def _finish_grid(fig, axes, n: int, path: str | Path, dpi: int) -> Path:
    """Blank the unused panels of a grid, label the first column's lowest axes in micrometres, save."""
    for ax in axes.flat[n:]:
        ax.axis("off")
    axes[-1, 0].set_xlabel("x (µm)", fontsize=8)
    axes[-1, 0].set_ylabel("y (µm)", fontsize=8)
    fig.tight_layout()
    return _save(fig, path, dpi)


def states_figure(rows: Sequence[dict], path: str | Path, title: str = "", dpi: int = 100) -> Path:
    """Six-panel figure of the normalised descriptors against X/X0, one series per variant."""
    fig, axes = plt.subplots(2, 3, figsize=(10.5, 6.2), sharex=True)
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    for ax, (col, lab), letter in zip(axes.flat, PANELS, "abcdef"):
        for k, var in enumerate(variants):
            sel = sorted((r for r in rows if r["variant"] == var), key=lambda r: r["x_over_x0"])
            x = np.array([float(r["x_over_x0"]) for r in sel])
            y = np.array([float(r[col]) for r in sel])
            e = np.array([float(r[col + "_std"]) for r in sel])
            ax.errorbar(x, y, yerr=e if np.any(e > 0) else None, marker=MARKERS[k % len(MARKERS)], ms=4,
                        capsize=2, lw=1.2, label=var)
        ax.set_ylabel(lab)
        ax.set_title(f"({letter}) {lab}", fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        ax.set_xlim(0.0, 1.05)
    for ax in axes[1]:
        ax.set_xlabel("X/X$_0$")
    if len(variants) > 1 or variants != ["model"]:
        axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return _save(fig, path, dpi)


@dataclass
class Snapshot:
    """What one snapshot panel shows: the wall ring (in ring order) and the fluid positions (m)."""

    title: str
    wall: np.ndarray     #: (n, 2)
    fluid: np.ndarray    #: (m, 2)


def snapshot_figure(snaps: Sequence[Snapshot], path: str | Path, ncols: int | None = None,
                    dpi: int = 100) -> Path:
    """A grid of cells on one common scale, each centred on its wall's vertex mean, in micrometres."""
    n = len(snaps)
    ncols = ncols or min(n, 4)
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.6 * ncols, 2.75 * nrows), squeeze=False)
    half = 0.0
    for s in snaps:
        c = s.wall.mean(axis=0)
        half = max(half, float(np.abs(np.vstack([s.wall, s.fluid]) - c).max()))
    half *= 1.08e6
    for ax, s in zip(axes.flat, snaps):
        c = s.wall.mean(axis=0)
        w, f = (s.wall - c) * 1e6, (s.fluid - c) * 1e6
        ring = np.vstack([w, w[:1]])
        ax.plot(ring[:, 0], ring[:, 1], "-", color="0.35", lw=0.6)
        ax.scatter(f[:, 0], f[:, 1], s=3, color="tab:blue", lw=0, label="fluid")
        ax.scatter(w[:, 0], w[:, 1], s=6, color="tab:red", lw=0, label="wall")
        _square_panel(ax, half, s.title)
    return _finish_grid(fig, axes, n, path, dpi)


def timeseries_figure(series: Sequence[tuple[str, np.ndarray, np.ndarray]], path: str | Path,
                      title: str = "", time_label: str = "time (s)", dpi: int = 100) -> Path:
    """One panel per (label, time, values); panels in a grid of up to 3 columns."""
    n = len(series)
    ncols = min(n, 3)
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.6 * ncols, 2.5 * nrows), squeeze=False)
    for ax, (lab, t, y) in zip(axes.flat, series):
        ax.plot(t, y, lw=1.0, marker="." if len(t) < 30 else None)
        ax.set_title(lab, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax in axes.flat[max(0, n - ncols):n]:
        ax.set_xlabel(time_label, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path, dpi)


def tissue_figure(panels: Sequence[tuple[str, Sequence[np.ndarray]]], path: str | Path, ncols: int | None = None,
                  dpi: int = 100) -> Path:
    """One panel per (title, the cells' wall polygons in m), each cell filled; a common scale about
    the first panel's centre, in micrometres."""
    n = len(panels)
    ncols = ncols or min(n, 3)
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.4 * ncols, 3.5 * nrows), squeeze=False)
    allpts = np.vstack([np.vstack(polys) for _, polys in panels])
    c = np.vstack(panels[0][1]).mean(axis=0)
    half = 1.04e6 * float(np.abs(allpts - c).max())
    for ax, (title, polys) in zip(axes.flat, panels):
        for poly in polys:
            p = (np.vstack([poly, poly[:1]]) - c) * 1e6
            ax.fill(p[:, 0], p[:, 1], color="tab:blue", alpha=0.35, lw=0)
            ax.plot(p[:, 0], p[:, 1], "-", color="tab:red", lw=0.7)
        _square_panel(ax, half, title)
    return _finish_grid(fig, axes, n, path, dpi)
