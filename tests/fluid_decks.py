"""Deck builders for the cell-fluid tests (pair sph/cellfluid + fix cellfluid/drying).

Two kinds of systems: a periodic square lattice of fluid only, and the cell of
``cellsph.model.builder`` with its wall atoms frozen and no wall-fluid forces.
All SI; the Table 1 fluid values are the defaults.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from helpers import INPUTS


@dataclass
class Fluid:
    rho0: float = 1000.0      #: kg/m^3
    K: float = 20e6           #: Pa
    PT: float = 200e3         #: Pa
    mu: float = 0.1           #: Pa s
    Z: float = 100e-6         #: m
    dx: float = 4.71e-6       #: lattice spacing (m), about x0 of the n_w = 100 cell
    hratio: float = 1.3       #: h / dx
    hmax_ratio: float = 1.0   #: hmax / h

    @property
    def h(self) -> float:
        return self.hratio * self.dx

    @property
    def mass(self) -> float:
        """Mass of one lattice particle at rho0: rho0 dx^2 Z (kg)."""
        return self.rho0 * self.dx**2 * self.Z

    def pair_lines(self) -> list[str]:
        return [f"pair_style sph/cellfluid {self.h!r} {self.Z!r} hmax {self.h * self.hmax_ratio!r}",
                f"pair_coeff 1 1 {self.rho0!r} {self.K!r} {self.PT!r} {self.mu!r}"]


def lattice(fl: Fluid, nx: int, ny: int | None = None, rho: float | None = None,
            pair: bool = True) -> list[str]:
    """A periodic nx x ny square lattice of fluid particles (type 1), at rest."""
    ny = nx if ny is None else ny
    rho = fl.rho0 if rho is None else rho
    cmds = [
        "units si", "dimension 2", "boundary p p p", "atom_style atomic", "atom_modify map array",
        "newton on", "comm_modify vel yes",
        f"lattice sq {fl.dx!r} origin 0.5 0.5 0.0",
        f"region box block 0 {nx} 0 {ny} -0.5 0.5",
        "create_box 1 box", "create_atoms 1 box",
        "fix cp all property/atom rmass d_rho ghost yes",
        f"set type 1 mass {fl.mass!r}", f"set type 1 d_rho {rho!r}",
        f"neighbor {0.3 * fl.dx!r} bin", "neigh_modify every 1 delay 0 check yes",
        "timestep 1e-9",
    ]
    if pair:
        cmds += fl.pair_lines()
    return cmds


def frozen_cell(datafile: Path | str, nw: int, fl: Fluid | None = None) -> list[str]:
    """The builder's cell with params.lmp/cell_setup.lmp; fluid pair only, wall atoms frozen."""
    fl = fl or Fluid()
    return [
        f"variable nw index {nw}", f"variable datafile string {datafile}",
        f"include {INPUTS / 'params.lmp'}", f"include {INPUTS / 'cell_setup.lmp'}",
        f"pair_style hybrid sph/cellfluid ${{h0}} {fl.Z!r} hmax $(1.1*v_h0)",
        f"pair_coeff 1 1 sph/cellfluid {fl.rho0!r} {fl.K!r} {fl.PT!r} {fl.mu!r}",
        "pair_coeff * 2 none",
        "bond_style zero", "bond_coeff 1", "angle_style zero", "angle_coeff 1",
        "timestep ${dt}",
    ]


def write_deck(path: Path, cmds: list[str]) -> Path:
    path.write_text("\n".join(cmds) + "\n")
    return path
