"""``cellsph-peel``: the static peel test of the fluid-wall contact.

    cellsph-peel [--out docs/results/peel.md] [--csv PATH] [--curves PATH] [--nw 100] [--n 24]
                 [--rows 4] [--gaps 0.2,0.49,0.6] [--offsets 0.5,0] [--variants none/segment,none/yes]
                 [--ds 0.01] [--quiet]

A straight wall strip (``n`` atoms on y = 0 spaced x0, periodic in x with box length n x0, consecutive
atoms bonded, the periodic closing bond included, so every element has its virtual midpoint) lies on a
frozen fluid slab (square lattice of spacing x0, ``rows`` rows, the top row at y = -g, shifted in x by
``offset`` x0 against the wall).  Only the fluid-wall contact ``pair_style cellwall/lj`` acts (bond and
angle styles ``zero``, no fluid-fluid pair, wall-wall pairs out of range).  A first ``run 0`` at
separation s = 0 records the ``ref`` partners; the wall is then moved rigidly up by s and one ``run 0``
per s gives the total y-force F_y on the wall atoms.  The traction

    sigma(s) = -F_y / (n x0 Z0)     (Pa; > 0: the contact pulls the wall back to the fluid)

over s in [0, 3 x0] is the contact's peel curve; its maximum is the contact's capacity: the suction
it can hold per unit wall area.  :func:`hand_traction` computes the same traction independently, as
the lattice sum of the law of docs/styles/pair_cellwall_lj.md over the pairs of one wall atom and of
one element midpoint with the infinite fluid lattice (a periodic strip: every wall atom and every
midpoint sees the same lattice).

The contact is the decks' (inputs/cell_forces.lmp): f0_rf, f0_a, cut = 2 h0 = 2.6 x0, and either the
segment contacts (``virtual segment|segment/attract``, the decks' default since 2026-12-21: r0 =
r0_virtual = ``r0fwratio`` x0 = x0) or the point contacts (``virtual yes|attract``, the decks until
then: r0 = r0_virtual = POINTS_R0 x0 = 1.15 x0, with ``ref`` none|attract|repel|both).  Limits of the test: a rigid flat wall on a frozen slab, no fluid pressure;
the cell's contact sees a curved wall and a fluid that moves (docs/results/peel.md).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from .. import REPO_ROOT
from ..model.params import param
from ..measure.format import fmt
from .common import md_table, num

#: the segment contacts (the wall elements push along their normals; ``ref`` is refused with them)
SEGMENTS = ("segment", "segment/attract")
#: (ref, virtual) of the study: the decks' default (since 2026-12-21) first, then the point contacts
VARIANTS: tuple[tuple[str, str], ...] = (("none", "segment"), ("none", "segment/attract"), ("none", "yes"),
                                         ("none", "attract"), ("attract", "yes"), ("repel", "yes"),
                                         ("both", "yes"), ("both", "attract"))
#: the decks' contact (inputs/params.lmp: virtual segment, no per-pair references)
DEFAULT_LABEL = "none/segment"
#: the point contacts' default until 2026-12-21
POINTS_LABEL = "none/yes"
REFS = ("none", "attract", "repel", "both")
VIRTUALS = ("no", "yes", "attract") + SEGMENTS
#: the builder's smallest initial fluid-wall distance at n_w = 100 (x0): 0.491 x0 to a wall atom on the
#: rings (inputs/data/cell_nw100.data; the outermost ring lies 0.481 x0 inside the wall's chords)
GAP_DEFAULT = 0.49
GAPS = (0.2, GAP_DEFAULT, 0.6)
OFFSETS = (0.5, 0.0)
#: stage 2's demand on the contact (the design notes, Section 8): a mass ramp over 0.4 ms demands
#: "a few hundred Pa" (taken as 300 Pa here); a ring buckles into mode n at 0.56 (n^2 - 1) Pa
RAMP_DEMAND = 300.0
BUCKLING_UNIT = 0.56


def wall_spacing(nw: int | None = None, d0: float | None = None) -> float:
    """x0 = 2 R0 sin(pi/n_w) (m), the decks' wall spacing = fluid grid spacing."""
    nw = int(param("nw")) if nw is None else nw
    d0 = param("D0") if d0 is None else d0
    return 2.0 * (0.5 * d0) * math.sin(math.pi / nw)


@dataclass(frozen=True)
class Contact:
    """The fluid-wall contact: ``pair_coeff 1 2 cellwall/lj f0_rep f0_att r0 cut r0_virtual`` and the
    style's ``ref`` / ``virtual`` / ``refcut`` options (SI: N m, m)."""

    f0_rep: float
    f0_att: float
    r0: float
    cut: float
    r0_virtual: float
    ref: str = "none"
    virtual: str = "yes"
    refcut: float | None = None     #: None: the style's default (cut, or r0 when f0_att = 0)
    refvirtual: bool = False        #: the style's ``refvirtual``: midpoints' own repulsion references

    def __post_init__(self) -> None:
        if self.ref not in REFS:
            raise ValueError(f"ref {self.ref!r} is not one of {', '.join(REFS)}")
        if self.virtual not in VIRTUALS:
            raise ValueError(f"virtual {self.virtual!r} is not one of {', '.join(VIRTUALS)}")
        if self.segment and self.ref != "none":
            raise ValueError(f"ref {self.ref!r} needs the direct contacts: not with virtual {self.virtual}")
        if not (self.f0_rep >= 0 and self.f0_att >= 0 and self.r0 > 0 and self.cut > 0 and self.r0_virtual > 0):
            raise ValueError(f"contact coefficients out of range: {self}")
        if self.f0_att > 0 and not self.cut > self.r0:
            raise ValueError(f"cut = {self.cut} must exceed r0 = {self.r0} when f0_att > 0")
        if self.refcut is not None and not 0 < self.refcut <= self.cut:
            raise ValueError(f"refcut = {self.refcut} must be in (0, cut = {self.cut}]")

    @property
    def record_radius(self) -> float:
        """Pairs closer than this at the first run are recorded (``refcut``; default as the style's)."""
        if self.refcut is not None:
            return self.refcut
        return self.cut if self.f0_att > 0 else self.r0

    @property
    def label(self) -> str:
        """``ref/virtual``, e.g. ``none/segment`` (the decks' default)."""
        return f"{self.ref}/{self.virtual}"

    @property
    def segment(self) -> bool:
        """True for ``virtual segment|segment/attract``: the elements carry the contact."""
        return self.virtual in SEGMENTS


#: the point contacts' r0 / x0 (``virtual yes|attract|no``, the decks' contact until 2026-12-21; the
#: decks' ``r0fwratio`` now belongs to the segment contacts)
POINTS_R0 = 1.15


def deck_contact(x0: float, ref: str = "none", virtual: str = "yes") -> Contact:
    """The decks' contact at wall spacing x0 (inputs/cell_forces.lmp with inputs/params.lmp) and
    ``-var virtual <virtual>``: the segment contacts with r0 = r0_virtual = ``r0fwratio`` x0 (the
    decks' default), the point contacts with r0 = r0_virtual = 1.15 x0 (``-var r0fwratio 1.15``, the
    decks until 2026-12-21).  f0_rf and f0_a are Table 1's (``contactscale`` is 1 at n_w = 100)."""
    ratio = float(param("r0fwratio")) if virtual in SEGMENTS else POINTS_R0
    r0 = ratio * x0
    return Contact(param("f0rf"), param("f0a"), r0, 2.0 * param("h0ratio") * x0, r0, ref, virtual)


def contact_scale(nw: int) -> float:
    """The decks' factor on f0_rf and f0_a (``contactscale yes``: (x0 / x0 at n_w = 100)^2, else 1)."""
    if str(param("contactscale")) != "yes":
        return 1.0
    return (math.sin(math.pi / nw) / math.sin(math.pi / 100)) ** 2


@dataclass(frozen=True)
class StartupPush:
    """The decks' contact on the built cell, before the first step."""

    force: float          #: the largest net contact force on one fluid particle (N)
    nearest: float        #: that particle's distance to its nearest wall atom, midpoint or element line (x0)
    load_ratio: float     #: force / (P_T x0 Z0), the turgor load one wall particle carries


def startup_push(data: Path, nw: int, contact: Contact | None = None) -> StartupPush:
    """The net fluid-wall force on each fluid particle of the built cell in ``data``, the largest of
    them, and its size against a wall particle's turgor load.  The contact is the decks' (``virtual``
    of inputs/params.lmp, strengths times :func:`contact_scale`) unless given: the segment contacts
    (each bond element pushes along its normal below r0_virtual with the weight s(t), its derivative
    along the element included; wall atoms attract from r0 to cut; ``segment/attract``: the elements do
    both) or the point contacts (wall atoms and element midpoints repel within r0, wall atoms attract
    from r0 to cut).  ``nearest``: to the nearest wall atom, element midpoint or element line."""
    from ..measure.io import read_data
    from ..model.builder import FLUID_TYPE, WALL_TYPE
    top = read_data(str(data))
    x0 = wall_spacing(nw)
    c = deck_contact(x0, "none", str(param("virtual"))) if contact is None else contact
    k = contact_scale(nw)
    f0r, f0a = k * c.f0_rep, k * c.f0_att
    fl, wl = top.types == FLUID_TYPE, top.types == WALL_TYPE
    f_xy = top.xy[fl]
    pos = {int(i): top.xy[n] for n, i in enumerate(top.ids)}
    walls = top.xy[wl]
    net = np.zeros_like(f_xy)
    nearest = np.full(len(f_xy), np.inf)
    # the wall atoms: attraction beyond r0 (and, for the point contacts, repulsion within it)
    if c.virtual != "segment/attract":
        d = f_xy[:, None, :] - walls[None, :, :]
        r = np.hypot(d[..., 0], d[..., 1])
        nearest = np.minimum(nearest, r.min(axis=1))
        a = np.full_like(r, c.r0)
        mag = _law(r, 0.0 if c.segment else f0r, f0a, a, a, c.cut, np.ones(r.shape, bool))
        net += np.sum((mag / r)[..., None] * d, axis=1)
    if c.segment:
        w = np.array([pos[int(i)] for i, _ in top.bonds])
        e = np.array([pos[int(j)] for _, j in top.bonds]) - w
        esq = np.sum(e * e, axis=1)
        q = f_xy[:, None, :] - w[None, :, :]
        t = np.sum(q * e[None, :, :], axis=2) / esq[None, :]
        dv = q - t[..., None] * e[None, :, :]                # from the element's line to the atom
        dl = np.hypot(dv[..., 0], dv[..., 1])
        inside = (t > -0.5) & (t < 1.5)
        nearest = np.minimum(nearest, np.where(inside, dl, np.inf).min(axis=1))
        att = c.virtual == "segment/attract" and f0a > 0
        reach = c.cut if att else c.r0_virtual
        hit = inside & (dl < reach)
        a = c.r0_virtual
        dsafe = np.where(hit, dl, a)                         # the pairs out of reach get no force below
        q4 = (a / dsafe) ** 4
        ph = 0.25 * q4 - 0.125 * q4 * q4                     # phi(a, d)
        wellcut = (0.25 * (a / c.cut) ** 4 - 0.125 * (a / c.cut) ** 8) if att else 0.125
        rep = dl <= a
        fmag = np.where(rep, f0r, f0a) * (q4 * q4 - q4) / dsafe
        u = np.where(rep, f0r * (0.125 - ph) + (f0a * (wellcut - 0.125) if att else 0.0), f0a * (wellcut - ph))
        xx = np.where(t < 0.5, t + 0.5, 1.5 - t)
        sw = xx * xx * (3.0 - 2.0 * xx)
        dsw = np.where(t < 0.5, 6.0, -6.0) * xx * (1.0 - xx)
        fn = np.where(hit, sw * fmag / dsafe, 0.0)
        g = np.where(hit, u * dsw / esq[None, :], 0.0)
        net += np.sum(fn[..., None] * dv - g[..., None] * e[None, :, :], axis=1)
    elif c.virtual != "no":
        mids = np.array([0.5 * (pos[int(i)] + pos[int(j)]) for i, j in top.bonds])
        d = f_xy[:, None, :] - mids[None, :, :]
        r = np.hypot(d[..., 0], d[..., 1])
        nearest = np.minimum(nearest, r.min(axis=1))
        a = np.full_like(r, c.r0_virtual)
        mag = _law(r, f0r, f0a if c.virtual == "attract" else 0.0, a, a, c.cut,
                   np.full(r.shape, c.virtual == "attract"))
        net += np.sum((mag / r)[..., None] * d, axis=1)
    f = np.hypot(net[:, 0], net[:, 1])
    i = int(np.argmax(f))
    load = param("PT") * x0 * param("Z0")
    return StartupPush(float(f[i]), float(nearest[i] / x0), float(f[i] / load))


@dataclass(frozen=True)
class Strip:
    """The peel test's geometry: a periodic straight wall strip on a fluid slab."""

    x0: float                       #: wall spacing = fluid lattice spacing (m)
    gap: float = GAP_DEFAULT        #: initial gap g between the wall and the top fluid row (x0)
    offset: float = 0.5             #: lateral shift of the fluid lattice against the wall atoms (x0)
    n: int = 24                     #: wall atoms (= fluid columns) in the periodic box of length n x0
    rows: int = 4                   #: fluid rows, at y = -(g + k) x0, k = 0 .. rows-1
    z0: float = field(default_factory=lambda: param("Z0"))       #: cell height Z0 (m): traction area n x0 Z0
    f0_rw: float = field(default_factory=lambda: param("f0rw"))  #: wall-wall repulsion (pair 2 2, r0 = x0)

    def __post_init__(self) -> None:
        if self.n < 8:
            raise ValueError(f"n = {self.n} wall atoms: need >= 8 (one periodic image of a pair within the cut-off)")
        if self.rows < 1:
            raise ValueError(f"rows = {self.rows} must be >= 1")
        if not (self.gap > 0 and self.x0 > 0 and self.z0 > 0):
            raise ValueError(f"gap, x0 and Z0 must be > 0: {self}")

    @property
    def length(self) -> float:
        """The periodic box length n x0 (m)."""
        return self.n * self.x0

    def wall_xy(self, s: float = 0.0) -> np.ndarray:
        """Wall atoms (n x 2, m) at separation s: (i x0, s)."""
        x = np.arange(self.n) * self.x0
        return np.column_stack([x, np.full(self.n, float(s))])

    def fluid_xy(self) -> np.ndarray:
        """Fluid atoms (n rows x 2, m): ((j + offset) x0, -(g + k) x0), row by row from the top."""
        j = np.tile(np.arange(self.n), self.rows)
        k = np.repeat(np.arange(self.rows), self.n)
        return np.column_stack([(j + self.offset) * self.x0, -(self.gap + k) * self.x0])

    def traction(self, fy: float) -> float:
        """sigma = -F_y / (n x0 Z0) (Pa) of the total y-force F_y (N) on the wall."""
        return -fy / (self.length * self.z0)


# --------------------------------------------------------------------------------------------------
# LAMMPS


def lammps_commands(strip: Strip, contact: Contact, s_max: float) -> list[str]:
    """The commands that build the strip and its contact in an empty LAMMPS instance (units si, 2-d).

    Atom IDs 1..n are the wall (type 2), in order; the fluid (type 1) follows row by row.  The y-range
    of the (fixed) box holds the wall up to separation ``s_max``."""
    x0, n = strip.x0, strip.n
    ylo = -(strip.gap + strip.rows + 2.0) * x0
    yhi = s_max + 3.0 * x0
    c = contact
    style = f"pair_style cellwall/lj {c.cut!r} virtual {c.virtual} ref {c.ref} refvirtual {'yes' if c.refvirtual else 'no'}"
    if c.refcut is not None:
        style += f" refcut {c.refcut!r}"
    cmds = ["units si", "dimension 2", "boundary p f p", "atom_style angle", "atom_modify map array",
            "newton on",
            f"region box block 0 {strip.length!r} {ylo!r} {yhi!r} {-0.5 * x0!r} {0.5 * x0!r}",
            "create_box 2 box bond/types 1 angle/types 1 extra/bond/per/atom 2 extra/angle/per/atom 3 "
            "extra/special/per/atom 8",
            "mass * 1.0",
            # the strip's own interactions: none (bonded neighbours excluded, next ones at 2 x0 > r0 = x0)
            "bond_style zero", f"bond_coeff * {x0!r}", "angle_style zero", "angle_coeff *",
            "special_bonds lj 0 1 1",
            style,
            f"pair_coeff 1 1 0 0 {x0!r}",
            f"pair_coeff 1 2 {c.f0_rep!r} {c.f0_att!r} {c.r0!r} {c.cut!r} {c.r0_virtual!r}",
            f"pair_coeff 2 2 {strip.f0_rw!r} 0 {x0!r}",
            # SI decks need an explicit skin (inputs/cell_setup.lmp)
            f"neighbor {0.3 * x0!r} bin", "neigh_modify every 1 delay 0 check yes"]
    cmds += [f"create_atoms 2 single {float(x)!r} {float(y)!r} 0.0 units box" for x, y in strip.wall_xy()]
    cmds += [f"create_atoms 1 single {float(x)!r} {float(y)!r} 0.0 units box" for x, y in strip.fluid_xy()]
    for i in range(1, n + 1):      # the closing bond n-1 included: the strip is a periodic chain
        last = "yes" if i == n else "no"
        cmds.append(f"create_bonds single/bond 1 {i} {i % n + 1} special {last}")
    for i in range(1, n + 1):
        last = "yes" if i == n else "no"
        cmds.append(f"create_bonds single/angle 1 {(i - 2) % n + 1} {i} {i % n + 1} special {last}")
    cmds += ["thermo_style custom step pe", "thermo_modify norm no"]
    return cmds


class LammpsPeel:
    """The strip in an in-process LAMMPS (:func:`cellsph.plugin.open_lammps`, one rank).

    The constructor evaluates the forces once at s = 0 (the run that records the ``ref`` partners);
    :meth:`traction` then moves the wall rigidly to separation s and evaluates them again."""

    def __init__(self, strip: Strip, contact: Contact, s_max: float | None = None, lmp=None) -> None:
        self.strip, self.contact = strip, contact
        self.s_max = 3.0 * strip.x0 if s_max is None else s_max
        if lmp is None:
            from ..plugin import open_lammps
            lmp = open_lammps(("-log", "none", "-screen", "none", "-nocite"))
        self.lmp = lmp
        for c in lammps_commands(strip, contact, self.s_max):
            lmp.command(c)
        self.sigma0 = self.traction(0.0)

    def __enter__(self) -> "LammpsPeel":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the LAMMPS instance."""
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None

    def wall_force_y(self, s: float) -> float:
        """Total y-force (N) on the wall atoms with the wall at separation s (``run 0``)."""
        if not -self.strip.gap * self.strip.x0 < s <= self.s_max:
            raise ValueError(f"separation {s} outside (-g, s_max = {self.s_max}]")
        lmp = self.lmp
        nlocal = lmp.extract_global("nlocal")
        types = lmp.numpy.extract_atom("type")[:nlocal]
        wall = types == 2
        x = lmp.numpy.extract_atom("x")
        x[:nlocal, 1][wall] = s       # (a copy would be discarded: index the view's column)
        lmp.command("run 0 post no")
        nlocal = lmp.extract_global("nlocal")
        types = lmp.numpy.extract_atom("type")[:nlocal]
        f = lmp.numpy.extract_atom("f")[:nlocal]
        return float(np.sum(f[types == 2, 1]))

    def traction(self, s: float) -> float:
        """sigma(s) (Pa): see :meth:`Strip.traction`."""
        return self.strip.traction(self.wall_force_y(s))

    def energy(self, s: float) -> float:
        """The contact's energy per unit wall area (J m^-2) at separation s: LAMMPS' pe / (n x0 Z0).
        sigma = dE/ds, so the work of adhesion is an energy difference."""
        self.wall_force_y(s)
        return float(self.lmp.get_thermo("pe")) / (self.strip.length * self.strip.z0)


# --------------------------------------------------------------------------------------------------
# the hand calculation


def _law(r: np.ndarray, f0r: float, f0a: float, a: np.ndarray, b: np.ndarray, cut: float,
         att: np.ndarray) -> np.ndarray:
    """|F| > 0 repulsive of the law with repulsion reference a and attraction reference b
    (docs/styles/pair_cellwall_lj.md): f0r [(a/r)^8 - (a/r)^4]/r for r <= a; 0 for a < r <= b;
    f0a [(b/r)^8 - (b/r)^4]/r for b < r < cut where att; 0 beyond."""
    rep = np.where(r <= a, f0r * ((a / r) ** 8 - (a / r) ** 4) / r, 0.0)
    attr = np.where(att & (r > b) & (r < cut), f0a * ((b / r) ** 8 - (b / r) ** 4) / r, 0.0)
    return rep + attr


def references(contact: Contact, d0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, attracts) of each direct pair with distance d0 at s = 0, by the doc's table of ``ref``.

    A pair is recorded when d0 < refcut.  none: a = b = r0, all attract; repel: recorded a = min(d0, r0),
    b = r0, all attract (the global band); attract: a = r0, recorded b = max(d0, r0) and attract,
    others do not; both: recorded a = min(d0, r0), b = max(d0, a) and attract, others a = b = r0 and
    do not.  A pair attracts only if cut > b and f0_att > 0."""
    c = contact
    known = (d0 * d0 < c.record_radius ** 2) & (d0 > 0)
    r0 = np.full_like(d0, c.r0)
    if c.ref == "none":
        a, b, att = r0, r0, np.ones_like(known)
    elif c.ref == "repel":
        a = np.where(known, np.minimum(d0, r0), r0)
        b, att = r0, np.ones_like(known)
    elif c.ref == "attract":
        a = r0
        b, att = np.where(known, np.maximum(d0, r0), r0), known
    else:  # both
        a = np.where(known, np.minimum(d0, r0), r0)
        b, att = np.where(known, np.maximum(d0, a), a), known
    att = att & (c.cut > b) & (c.f0_att > 0)
    return a, b, att


def _sites(strip: Strip, reach: float) -> np.ndarray:
    """Fluid lattice sites ((j + offset) x0, -(g + k) x0) of the infinite slab within |x| <= reach + 2 x0."""
    jmax = int(math.ceil(reach / strip.x0)) + 2
    j = np.arange(-jmax, jmax + 1)
    k = np.arange(strip.rows)
    jj, kk = np.meshgrid(j, k)
    return np.column_stack([(jj.ravel() + strip.offset) * strip.x0, -(strip.gap + kk.ravel()) * strip.x0])


def _segment_weight(t: np.ndarray) -> np.ndarray:
    """The elements' weight s(t): S(t + 1/2) for t < 1/2, S(3/2 - t) beyond, S(x) = 3 x^2 - 2 x^3,
    zero outside -1/2 < t < 3/2 (docs/styles/pair_cellwall_lj.md, 'Segment contacts')."""
    xx = np.where(t < 0.5, t + 0.5, 1.5 - t)
    return np.where((t > -0.5) & (t < 1.5), xx * xx * (3.0 - 2.0 * xx), 0.0)


def hand_pairs(strip: Strip, contact: Contact, s: float) -> tuple[np.ndarray, np.ndarray]:
    """The y-force (N) on the wall of each pair of one wall atom and of one midpoint (or element) with
    the fluid.

    Direct: wall atom (0, s) with every fluid site, each pair with its references from its distance
    at s = 0 (:func:`references`); with ``virtual segment`` only the attraction beyond r0, with
    ``segment/attract`` none.  Midpoints (``virtual yes|attract``): the element midpoint
    (x0/2, s) with every site, repulsion f0_rep about r0_virtual below it (under ``ref repel|both``
    with ``refvirtual`` about min(d0, r0_virtual) for a site closer than r0_virtual at s = 0), and under ``attract``
    also the attraction f0_att about r0_virtual up to cut; its reaction goes to the element's two
    atoms, so one midpoint's per element = per wall atom (n elements, n atoms).  Elements
    (``virtual segment|segment/attract``): the element from (0, s) to (x0, s) with every site whose
    projection t = x / x0 lies in (-1/2, 3/2), weight s(t) times the law of the site's distance
    d = s - y to the wall line (repulsion below r0_virtual; with ``segment/attract`` also the attraction
    up to cut); the weight's derivative pushes along the wall only, so the wall's y-force is
    -s(t) F(d) (y - s)/d."""
    c = contact
    sites = _sites(strip, c.cut)
    wx, wy = 0.0, float(s)
    dx, dy = wx - sites[:, 0], wy - sites[:, 1]
    r = np.sqrt(dx * dx + dy * dy)
    dy0 = 0.0 - sites[:, 1]
    d0 = np.sqrt(dx * dx + dy0 * dy0)
    a, b, att = references(c, d0)
    if c.virtual == "segment/attract":
        direct = np.zeros_like(r)
    else:
        f0r = 0.0 if c.segment else c.f0_rep        # segment: the pairs keep their attraction only
        direct = _law(r, f0r, c.f0_att, a, b, c.cut, att) * dy / r

    virtual = np.zeros(0)
    if c.segment:
        t = sites[:, 0] / strip.x0
        ey = sites[:, 1] - float(s)                       # from the wall line to the fluid atom
        d = np.abs(ey)
        av = np.full_like(d, c.r0_virtual)
        if c.virtual == "segment":
            fe = np.where(d < c.r0_virtual, _law(d, c.f0_rep, 0.0, av, av, c.cut, np.zeros_like(d, bool)), 0.0)
        else:
            fe = _law(d, c.f0_rep, c.f0_att, av, av, c.cut,
                      np.full_like(d, c.f0_att > 0 and c.cut > c.r0_virtual, dtype=bool))
        virtual = -_segment_weight(t) * fe * ey / d
    elif c.virtual != "no":
        mx, my = 0.5 * strip.x0, float(s)
        ex, ey = sites[:, 0] - mx, sites[:, 1] - my       # from the midpoint to the fluid atom
        d = np.sqrt(ex * ex + ey * ey)
        av = np.full_like(d, c.r0_virtual)
        bv = av
        if c.ref in ("repel", "both") and c.refvirtual:
            # each (site, element) closer than r0_virtual at s = 0 repels about its own distance then
            d0v = np.sqrt(ex * ex + (sites[:, 1] - 0.0) ** 2)
            av = np.where(d0v < c.r0_virtual, np.minimum(d0v, c.r0_virtual), av)
        if c.virtual == "yes":
            fv = np.where(d < c.r0_virtual, _law(d, c.f0_rep, 0.0, av, bv, c.cut, np.zeros_like(d, bool)), 0.0)
        else:
            vatt = np.full_like(d, c.f0_att > 0 and c.cut > c.r0_virtual, dtype=bool)
            fv = _law(d, c.f0_rep, c.f0_att, av, bv, c.cut, vatt)
        # the force on the fluid atom is fv (x_o - m)/d; the wall gets minus that
        virtual = -fv * ey / d
    return direct, virtual


def hand_force_y(strip: Strip, contact: Contact, s: float) -> tuple[float, float]:
    """The y-force (N) on the wall per wall atom from the direct contacts and from the midpoints
    (the sums of :func:`hand_pairs`)."""
    direct, virtual = hand_pairs(strip, contact, s)
    return float(np.sum(direct)), float(np.sum(virtual))


def hand_scale(strip: Strip, contact: Contact, s: float) -> float:
    """The traction's gross size (Pa): the sum of |y-force| over the pairs / (x0 Z0); the scale of
    the rounding of a sum whose terms cancel (repulsion against attraction near sigma = 0)."""
    direct, virtual = hand_pairs(strip, contact, s)
    return float(np.sum(np.abs(direct)) + np.sum(np.abs(virtual))) / (strip.x0 * strip.z0)


def at_cut(strip: Strip, contact: Contact, s: float, rel: float = 1e-10) -> bool:
    """True if some attracting pair of the strip lies at the cut-off to within ``rel`` at separation s.

    There the truncated law jumps by f0_att [(b/cut)^8 - (b/cut)^4]/cut, and LAMMPS (from its atoms'
    and ghosts' coordinates) and :func:`hand_force_y` (from the lattice's) may round the distance to
    either side: such points (e.g. a pair at (1, 2.4) x0 from a wall atom, 2.6 x0 = cut) are left
    out of the comparison.  The recording radius refcut = cut is no such edge: a pair recorded at
    d0 = cut has b = cut and no attraction band, as an unrecorded one."""
    c = contact
    if c.f0_att <= 0:
        return False
    sites = _sites(strip, c.cut)
    if c.virtual == "segment/attract":      # the elements' attraction ends at d = cut from the line
        t = sites[:, 0] / strip.x0
        d = np.abs(sites[:, 1] - float(s))
        return bool(np.any((t > -0.5) & (t < 1.5) & (np.abs(d - c.cut) <= rel * c.cut)))
    centres = [(0.0, float(s))] + ([(0.5 * strip.x0, float(s))] if c.virtual == "attract" else [])
    for cx, cy in centres:
        d = np.hypot(cx - sites[:, 0], cy - sites[:, 1])
        if np.any(np.abs(d - c.cut) <= rel * c.cut):
            return True
    return False


def hand_traction(strip: Strip, contact: Contact, s: float) -> float:
    """sigma(s) (Pa) by the hand calculation: -(direct + midpoint y-force per wall atom)/(x0 Z0)."""
    direct, virtual = hand_force_y(strip, contact, s)
    return -(direct + virtual) / (strip.x0 * strip.z0)


# --------------------------------------------------------------------------------------------------
# the peel curve and its maximum


@dataclass(frozen=True)
class Peel:
    """A peel curve and its maximum: the points evaluated (grid and refinement), sorted by s."""

    s: np.ndarray          #: separations (m)
    sigma: np.ndarray      #: traction (Pa)
    x0: float

    @property
    def capacity(self) -> float:
        """max sigma (Pa)."""
        return float(np.max(self.sigma))

    @property
    def s_peak(self) -> float:
        """The separation of the maximum (m)."""
        return float(self.s[int(np.argmax(self.sigma))])

    @property
    def sigma0(self) -> float:
        """sigma at s = 0 (Pa): the start-up pre-stress (< 0: the wall starts pushed away)."""
        return float(self.sigma[int(np.argmin(np.abs(self.s)))])

    @property
    def peak_at_jump(self) -> bool:
        """True if the curve drops by more than 1e-4 of the capacity from the maximum to the next
        point (the final refinement's step away): the maximum is the supremum just before a pair
        leaves the cut-off, where the truncated law jumps to zero, not a smooth peak."""
        k = int(np.argmax(self.sigma))
        return k + 1 < len(self.s) and bool(self.sigma[k] - self.sigma[k + 1] > 1e-4 * abs(self.sigma[k]))

    @property
    def work(self) -> float:
        """The work of adhesion W (J m^-2 = N m^-1): the trapezoid integral of max(sigma, 0) over the
        curve, the energy per unit wall area that takes the wall from its unloaded rest (sigma = 0,
        where the repulsion ends) to beyond the attraction's reach."""
        pos = np.maximum(self.sigma, 0.0)
        return float(np.sum(0.5 * (pos[1:] + pos[:-1]) * np.diff(self.s)))

    def at(self, f: Callable[[float], float]) -> "Peel":
        """The curve of another traction function at the same separations."""
        return replace(self, sigma=np.array([f(float(v)) for v in self.s]))


def peel_curve(traction: Callable[[float], float], x0: float, s_max: float | None = None,
               ds: float = 0.01, levels: int = 2, sub: int = 20) -> Peel:
    """The traction on the grid s = 0, ds x0, .. s_max (default 3 x0), then ``levels`` refinements of
    ``sub`` steps each over one step either side of the current maximum."""
    s_max = 3.0 * x0 if s_max is None else s_max
    n = int(round(s_max / (ds * x0)))
    pts: dict[float, float] = {}
    for v in np.linspace(0.0, s_max, n + 1):
        pts[float(v)] = traction(float(v))
    step = s_max / n
    for _ in range(levels):
        best = max(pts, key=lambda k: pts[k])
        lo, hi = max(0.0, best - step), min(s_max, best + step)
        for v in np.linspace(lo, hi, 2 * sub + 1):
            if float(v) not in pts:
                pts[float(v)] = traction(float(v))
        step /= sub
    s = np.array(sorted(pts))
    return Peel(s, np.array([pts[v] for v in s]), x0)


# --------------------------------------------------------------------------------------------------
# the study


@dataclass(frozen=True)
class Case:
    """One peel test of the study: its settings, the LAMMPS curve and the hand curve."""

    strip: Strip
    contact: Contact
    lammps: Peel
    hand: Peel

    @cached_property
    def sigma0_parts(self) -> tuple[float, float]:
        """sigma(0) (Pa) of the direct contacts and of the midpoints, by the hand calculation."""
        direct, virtual = hand_force_y(self.strip, self.contact, 0.0)
        area = self.strip.x0 * self.strip.z0
        return -direct / area + 0.0, -virtual / area + 0.0    # (+ 0.0: no "-0")

    @cached_property
    def edge(self) -> np.ndarray:
        """The curve's points with a pair at the cut-off (:func:`at_cut`): left out of :attr:`mismatch`."""
        return np.array([at_cut(self.strip, self.contact, float(v)) for v in self.lammps.s], bool)

    @cached_property
    def scale(self) -> np.ndarray:
        """:func:`hand_scale` at the curve's points (Pa)."""
        return np.array([hand_scale(self.strip, self.contact, float(v)) for v in self.lammps.s])

    @property
    def deviation(self) -> np.ndarray:
        """|LAMMPS - hand| / :attr:`scale` at each point; where every pair is at zero force (a start at
        the references) the scale is floored at 1e-6 of the curve's largest, so round-off counts as such."""
        diff = np.abs(self.lammps.sigma - self.hand.sigma)
        scale = np.maximum(self.scale, 1e-6 * float(np.max(self.scale)))
        return np.divide(diff, scale, out=np.where(diff > 0, np.inf, 0.0), where=scale > 0)

    @property
    def mismatch(self) -> float:
        """max :attr:`deviation` over the curve, the points at the cut-off left out."""
        return float(np.max(self.deviation[~self.edge]))


def run_case(strip: Strip, contact: Contact, ds: float = 0.01, s_max: float | None = None) -> Case:
    """The LAMMPS peel curve of one strip and contact, and the hand calculation at the same points."""
    with LammpsPeel(strip, contact, s_max) as rig:
        curve = peel_curve(rig.traction, strip.x0, rig.s_max, ds)
    return Case(strip, contact, curve, curve.at(lambda v: hand_traction(strip, contact, v)))


def bending_stiffness(x0: float) -> float:
    """The wall's bending stiffness per unit height b (N m): angle cellwall/bending's joint energy
    -2 kb ln cos(dtheta/2) = kb dtheta^2/4 + ..., with dtheta = kappa x0 on a wall of curvature kappa,
    is kb x0 kappa^2/4 per unit length = b kappa^2/2 per unit height with b = kb x0 / (2 Z0).  (The ring's
    buckling pressure (n^2 - 1) b / R0^3 is the 0.56 (n^2 - 1) Pa of BUCKLING_UNIT at n_w = 100.)"""
    return param("kb") * x0 / (2.0 * param("Z0"))


def fold_radius(work: float, x0: float) -> float:
    """The tightest fold the adhesion holds (m): a wall bent to radius rho stores b/(2 rho^2) per unit
    area, so it stays on the fluid while that is below the work of adhesion W: rho_min = sqrt(b/(2W))."""
    return math.sqrt(bending_stiffness(x0) / (2.0 * work)) if work > 0 else math.inf


def elastocapillary_length(work: float, x0: float) -> float:
    """l_ec = sqrt(b / W) (m), the length over which the wall's bending and the adhesion balance."""
    return math.sqrt(bending_stiffness(x0) / work) if work > 0 else math.inf


def wrinkles(capacity: float) -> float:
    """The highest buckling mode n the capacity holds: 0.56 (n^2 - 1) Pa = capacity (~ sqrt(capacity/0.56))."""
    return math.sqrt(max(capacity, 0.0) / BUCKLING_UNIT + 1.0)


def study(nw: int = 100, gaps: Sequence[float] = GAPS, offsets: Sequence[float] = OFFSETS,
          variants: Sequence[tuple[str, str]] = VARIANTS, n: int = 24, rows: int = 4, ds: float = 0.01,
          progress: Callable[[str], None] | None = None) -> list[Case]:
    """Every (gap, offset, variant) peel test at the decks' contact for wall spacing x0(n_w)."""
    x0 = wall_spacing(nw)
    out = []
    for g in gaps:
        for off in offsets:
            for ref, virt in variants:
                case = run_case(Strip(x0, g, off, n, rows), deck_contact(x0, ref, virt), ds)
                if progress:
                    progress(f"g {g} x0, offset {off} x0, {ref}/{virt}: capacity "
                             f"{case.lammps.capacity:.6g} Pa at {case.lammps.s_peak / x0:.4g} x0")
                out.append(case)
    return out


CSV_FIELDS = ("ref", "virtual", "gap_x0", "offset_x0", "capacity_Pa", "s_peak_x0", "sigma0_Pa",
              "sigma0_direct_Pa", "sigma0_midpoints_Pa", "hand_capacity_Pa", "peak_at_jump", "mismatch", "points",
              "points_at_cut", "ramp_margin", "wrinkles", "work_J_m2", "l_ec_m", "fold_radius_m")


def rows_of(cases: Iterable[Case]) -> list[dict[str, float | str]]:
    """One dict per case with the CSV's fields."""
    out: list[dict[str, float | str]] = []
    for c in cases:
        x0 = c.strip.x0
        out.append({"ref": c.contact.ref, "virtual": c.contact.virtual, "gap_x0": c.strip.gap,
                    "offset_x0": c.strip.offset, "capacity_Pa": c.lammps.capacity,
                    "s_peak_x0": c.lammps.s_peak / x0, "sigma0_Pa": c.lammps.sigma0,
                    "sigma0_direct_Pa": c.sigma0_parts[0], "sigma0_midpoints_Pa": c.sigma0_parts[1],
                    "hand_capacity_Pa": c.hand.capacity, "peak_at_jump": int(c.lammps.peak_at_jump),
                    "mismatch": c.mismatch,
                    "points": len(c.lammps.s), "points_at_cut": int(np.sum(c.edge)),
                    "ramp_margin": c.lammps.capacity / RAMP_DEMAND, "wrinkles": wrinkles(c.lammps.capacity),
                    "work_J_m2": c.lammps.work, "l_ec_m": elastocapillary_length(c.lammps.work, x0),
                    "fold_radius_m": fold_radius(c.lammps.work, x0)})
    return out


def write_csv(cases: Sequence[Case], path: Path) -> Path:
    """The study's table as CSV (every number as the shortest text that reads back as the same double)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, CSV_FIELDS)
        w.writeheader()
        for r in rows_of(cases):
            w.writerow({k: fmt(v) for k, v in r.items()})
    return path


def write_curves(cases: Sequence[Case], path: Path) -> Path:
    """Every curve point (LAMMPS and hand) as long-format CSV."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["ref", "virtual", "gap_x0", "offset_x0", "s_x0", "sigma_Pa", "hand_sigma_Pa"])
        for c in cases:
            for s, a, b in zip(c.lammps.s, c.lammps.sigma, c.hand.sigma):
                w.writerow([c.contact.ref, c.contact.virtual, c.strip.gap, c.strip.offset,
                            fmt(s / c.strip.x0), fmt(a), fmt(b)])
    return path


def _find(cases: Sequence[Case], label: str, gap: float, offset: float) -> Case | None:
    return next((c for c in cases if c.contact.label == label and c.strip.gap == gap
                 and c.strip.offset == offset), None)


def _spread(values: Sequence[float]) -> str:
    """'X Pa' when all equal to 1e-9, else 'X-Y Pa'."""
    lo, hi = min(values), max(values)
    return f"{lo:.4g} Pa" if hi - lo <= 1e-9 * abs(hi) else f"{lo:.4g}-{hi:.4g} Pa"


def _reading(cases: Sequence[Case], geoms: list[tuple[float, float]], default: Case) -> list[str]:
    """The bullets under the capacity tables: what each family's numbers say."""
    lines: list[str] = []
    x0 = default.strip.x0
    seg = [c for c in cases if c.contact.virtual == "segment"]
    sega = [c for c in cases if c.contact.virtual == "segment/attract"]
    pts = [c for c in cases if c.contact.label == POINTS_LABEL]
    if seg or sega:
        caps = ", ".join(f"`{lab}` {_spread([c.lammps.capacity for c in grp])}"
                         for lab, grp in ((DEFAULT_LABEL, seg), ("none/segment/attract", sega),
                                          (POINTS_LABEL, pts)) if grp)
        lines.append(
            "* Every law without `ref` sees only the current distances, so the curve is one curve shifted by g "
            f"and the capacity does not depend on the gap (only s_peak moves): {caps} over the gaps and "
            "offsets.")
    if sega:
        lines.append(
            "* `segment/attract` holds about half of `segment`: a straight wall's element weights sum to 1 "
            "at every fluid particle, so each particle meets the wall's attraction once, at its distance "
            "to the wall line, where the direct pairs of `segment` (and of the point contacts) attract "
            "it through every wall atom within cut = 2.6 x0 (about five). Its curve does not depend on the "
            "offset at all: the wall line is the same wherever the particle stands along it.")
    if seg and pts:
        lines.append(
            "* `segment` keeps the point contacts' attraction (the same direct pairs, r0 = x0 in place of "
            "1.15 x0), so its capacity is close to theirs; its repulsion acts along the wall's normal only "
            "and ends at d = r0_virtual = x0 from the wall line.")
    if seg:
        bal = [_turgor_gap(c) for c in seg if c.strip.gap == default.strip.gap]
        lines.append(
            f"* The fresh cell's load: the elements carry the turgor P_T = {param('PT') / 1e3:g} kPa "
            f"(sigma = -P_T) with the top fluid row at {', '.join(f'{g / x0:.4f}' for g in bal)} x0 "
            "from the wall line (offsets " + ", ".join(f"{c.strip.offset:g}" for c in seg
                                                      if c.strip.gap == default.strip.gap) +
            "; hand calculation); the steady fresh cell holds its outermost fluid 0.504-0.509 x0 from "
            "it ([segment.md](segment.md)).")
    if pts:
        weaker = [c for c in cases if c.contact.label == "both/yes"
                  and (d := _find(cases, POINTS_LABEL, c.strip.gap, c.strip.offset)) is not None
                  and c.lammps.capacity < d.lammps.capacity]
        if any(c.contact.ref in ("attract", "both") for c in cases):
            lines.append(
                "* Under `ref attract|both` (point contacts) a pair recorded closer attracts harder and sooner "
                "(peak 0.213 f0_a/d0 at 1.158 d0), so the capacity depends on the gap; the midpoints' "
                "repulsion (r0_virtual = 1.15 x0, never under `ref`) lasts until each midpoint is 1.15 x0 "
                "from its nearest fluid particle and overlaps the recorded pairs' pull at small gaps"
                + ("" if not weaker else ", so that `both/yes` holds less than `none/yes` at "
                   + ", ".join(f"g {c.strip.gap:g}, offset {c.strip.offset:g}" for c in weaker)) + ".")
    gain = [c.lammps.capacity / d.lammps.capacity for c in cases if c.contact.virtual == "attract"
            and (d := _find(cases, f"{c.contact.ref}/yes", c.strip.gap, c.strip.offset)) is not None]
    if gain:
        lines.append(f"* `virtual attract` (midpoints that also attract) multiplies the capacity of the same "
                     f"`ref` by {min(gain):.2f}-{max(gain):.2f}.")
    jumps = [c for c in cases if c.lammps.peak_at_jump]
    if jumps:
        lines.append(
            f"* {len(jumps)} of the {len(cases)} maxima (marked \"jump\"; "
            + ", ".join(sorted({f"`{c.contact.label}`" for c in jumps})) + ") are "
            "the traction just before a pair crosses cut = 2.6 x0: those capacities are set by where "
            "the attraction is truncated as much as by its strength.")
    pre = [c.lammps.sigma0 for c in cases]
    lines.append(
        f"* sigma(0) < 0 in every case ({min(pre):.3g} to {max(pre):.3g} Pa): r0 (x0 for the segments, "
        "1.15 x0 for the points) exceeds every gap here, so the contact starts the wall pushed away, by "
        "far more than any capacity. `ref both` starts every direct pair force-free, `ref repel` leaves "
        "only the global band's attraction of the pairs beyond r0; the midpoints' or elements' part "
        "stays and dominates."
        if all(v < 0 for v in pre) else
        f"* sigma(0) from {min(pre):.3g} to {max(pre):.3g} Pa (< 0: the wall starts pushed away).")
    return lines


def _turgor_gap(case: Case) -> float:
    """The gap (m) at which the hand traction of the case's contact is -P_T: where the fresh cell's
    turgor load and the contact balance."""
    from scipy.optimize import brentq
    strip, contact = case.strip, case.contact
    base = strip.gap * strip.x0
    target = -param("PT")
    return base + brentq(lambda v: hand_traction(strip, contact, v) - target, -0.5 * base, 1.5 * strip.x0,
                         xtol=1e-12 * strip.x0)


def _demand(cases: Sequence[Case], default: Case) -> list[str]:
    """'Stage 2's demand' and 'Adhesion against bending': the capacities and works set against the
    ramp, the ring's buckling and the wall's bending stiffness."""
    x0 = default.strip.x0
    cap = default.lammps.capacity
    b = bending_stiffness(x0)
    lines = [
        "",
        "## Stage 2's demand",
        "",
        f"The decks' contact (`{default.contact.label}`), g = {default.strip.gap:g} x0, offset "
        f"{default.strip.offset:g} x0: capacity {cap:.4g} Pa at s = {default.lammps.s_peak / x0:.3f} x0, "
        f"sigma(0) = {default.lammps.sigma0:.4g} Pa.",
        "",
        f"* A mass ramp over 0.4 ms demands a few hundred Pa: the capacity is {cap / RAMP_DEMAND:.3g} x 300 Pa.",
        f"* A ring buckles into mode n at 0.56 (n^2 - 1) Pa: the capacity holds modes up to n = "
        f"sqrt({cap:.4g}/0.56 + 1) = {wrinkles(cap):.3g}, i.e. about sqrt(capacity / 0.56 Pa) = "
        f"{math.sqrt(max(cap, 0.0) / BUCKLING_UNIT):.3g} wrinkles.",
        "",
        "## Adhesion against bending",
        "",
        "Where the dried cell's wall has more length than the fluid's outline, it must fold to stay on the "
        "fluid. A fold of radius rho stores the bending energy b/(2 rho^2) per unit wall area, with "
        f"b = kb x0 / (2 Z0) = {b:.4g} N m the wall's bending stiffness per unit height (the angle style's "
        "joint energy is kb dtheta^2/4 for small turns; the same b gives the ring's buckling 0.56 (n^2 - 1) Pa "
        "above). The contact gives back its work of adhesion W per unit area, the integral of the peel "
        "curve's positive part (from the unloaded rest, where the repulsion ends, to beyond reach; LAMMPS' "
        "energy difference over the same separations equals it, `tests/test_peel.py`). A fold tighter "
        "than rho_min = sqrt(b / (2 W)) costs more bending than the adhesion returns; "
        "l_ec = sqrt(b / W) is the wall's elastocapillary length. Whether this balance is what lets the "
        "dried cell's wall go is measured in [stage2_adhesion.md](stage2_adhesion.md) (f0_a and kb "
        "changed apart: it is not, on its own).",
        "",
    ]
    same = [c for c in cases if (c.strip.gap, c.strip.offset) == (default.strip.gap, default.strip.offset)]
    lines += md_table(["ref/virtual", "capacity (Pa)", "capacity / 300 Pa", "wrinkles sqrt(capacity/0.56)",
                       "W (mJ/m^2)", "l_ec (um)", "rho_min (um)"],
                      [[f"`{c.contact.label}`", num(c.lammps.capacity), num(c.lammps.capacity / RAMP_DEMAND, ".3g"),
                        num(math.sqrt(max(c.lammps.capacity, 0.0) / BUCKLING_UNIT), ".3g"),
                        num(1e3 * c.lammps.work, ".4g"), num(1e6 * elastocapillary_length(c.lammps.work, x0), ".3g"),
                        num(1e6 * fold_radius(c.lammps.work, x0), ".3g")] for c in same])
    w = default.lammps.work
    lines += [
        "",
        f"g = {default.strip.gap:g} x0, offset {default.strip.offset:g} x0 (W changes by a few per cent with the offset, "
        f"[`peel.csv`](peel.csv)). For the decks' contact rho_min = {1e6 * fold_radius(w, x0):.3g} um against "
        f"R0 = {1e6 * 0.5 * param('D0'):.4g} um: at Table 1's f0_a the wall can follow the fluid into folds no "
        f"tighter than {fold_radius(w, x0) / (0.5 * param('D0')):.3g} R0. W grows about in proportion to f0_a (the "
        "attraction's strength times a law of the distances; the repulsion moves only where the curve "
        "crosses zero), so k times Table 1's f0_a gives rho_min / sqrt(k): "
        f"{1e6 * fold_radius(5 * w, x0):.3g} um at 5 f0_a, {1e6 * fold_radius(10 * w, x0):.3g} um at 10 f0_a.",
        "",
    ]
    return lines


def markdown(cases: Sequence[Case], command: str, csv_name: str = "peel.csv") -> str:
    """docs/results/peel.md: what the test is, the capacity tables, stage 2's demand, the limits."""
    x0, c0, s0 = cases[0].strip.x0, cases[0].contact, cases[0].strip
    labels = list(dict.fromkeys(c.contact.label for c in cases))
    geoms = list(dict.fromkeys((c.strip.gap, c.strip.offset) for c in cases))
    default = _find(cases, DEFAULT_LABEL, GAP_DEFAULT, 0.5) or cases[0]
    worst = max(c.mismatch for c in cases)
    edge = sum(int(np.sum(c.edge)) for c in cases)
    npts = sum(len(c.lammps.s) for c in cases)
    lines = [
        "# The static peel test: each contact variant's capacity",
        "",
        f"Generated by `{command}` (`cellsph.studies.peel`). Every number below was measured "
        "with the plugin's `pair_style cellwall/lj` in LAMMPS. An independent hand calculation of the "
        "same traction (the lattice sum of the contact law in Python, `cellsph.studies.peel.hand_traction`) "
        f"agrees with every curve point to {worst:.1e} of the sum of its pair terms' sizes ({edge} of the "
        f"{npts} points, where a pair sits exactly at the cut-off and the truncated law's jump may fall to "
        "either side of the rounding, are left out of that comparison; `tests/test_peel.py` checks 1e-10).",
        "",
        "## The test",
        "",
        f"A straight wall strip of n = {s0.n} atoms spaced x0 = {x0:.6g} m (the n_w = 100 cell's "
        "spacing) lies on y = 0, periodic in x with box length n x0, each atom bonded to the next and "
        "the last to the first, so every element has its virtual midpoint (or is a segment contact). Below it lies a frozen fluid "
        f"slab: a square lattice of spacing x0, {s0.rows} rows, the top row at y = -g, shifted in x by "
        "an offset against the wall atoms (0.5 x0: a fluid particle under each midpoint; 0: under each "
        "wall atom). Only the fluid-wall contact acts (bond and angle styles `zero`, no fluid-fluid "
        "pair, wall-wall pairs out of range). A first `run 0` at separation s = 0 records the `ref` "
        "partners; then the wall is lifted rigidly by s and one `run 0` per s gives the total y-force "
        f"F_y on the wall atoms. The traction is sigma(s) = -F_y / (n x0 Z0), Z0 = {s0.z0:g} m, in Pa: "
        "> 0 when the contact pulls the wall back to the fluid, < 0 when it pushes it away. The curve "
        "runs over s in [0, 3 x0] (step 0.01 x0, the maximum refined twice by a factor 20); the "
        "**capacity** is its maximum: the suction the contact holds per unit wall area before the wall "
        "comes off.",
        "",
        f"The contact is the decks': `pair_coeff 1 2 cellwall/lj` f0_rf = {c0.f0_rep:g} N m, "
        f"f0_a = {c0.f0_att:g} N m, cut = 2 h0 = {c0.cut / x0:.4g} x0 "
        "([the style's page](../styles/pair_cellwall_lj.md)). Two families:",
        "",
        f"* the segment contacts, `virtual segment` (the decks' default since 2026-12-21: the elements repel "
        "the fluid along their normals below r0_virtual, the fluid-wall pairs attract beyond r0) and "
        "`virtual segment/attract` (the elements also attract, no fluid-wall pairs), r0 = r0_virtual = "
        f"{param('r0fwratio'):g} x0 (`r0fwratio`), without `ref` (the style refuses it with segments);",
        f"* the point contacts of the decks until 2026-12-21, r0 = r0_virtual = {POINTS_R0:g} x0: `virtual "
        "yes` (midpoints that repel) or `attract` (that also attract), with the per-pair references `ref` "
        "none | attract | repel | both (refcut = cut).",
        "",
        f"g = {GAP_DEFAULT} x0 is the builder's smallest initial fluid-wall distance at n_w = 100 (the "
        "rings' outermost particle to its nearest wall atom); 0.2 and 0.6 x0 bracket it.",
        "",
        "## Capacity (Pa)",
        "",
    ]
    head = ["ref/virtual"] + [f"g {g:g}, offset {o:g}" for g, o in geoms]
    pivot = []
    for lab in labels:
        row: list[object] = [f"`{lab}`"]
        for g, o in geoms:
            c = _find(cases, lab, g, o)
            row.append(num(c.lammps.capacity) if c else "-")
        pivot.append(row)
    lines += md_table(head, pivot)
    lines += [
        "",
        "g and offset in x0. Every case: where the maximum lies (s_peak; \"jump\": the maximum is the "
        "value just before a pair leaves the cut-off, where the truncated law drops to zero, not a smooth "
        "peak), and the traction at the start, sigma(0), split into the direct fluid-wall pairs and the "
        "virtual midpoints or the elements (hand calculation; the parts add up to the measured sigma(0)):",
        "",
    ]
    header = ["ref/virtual", "g (x0)", "offset (x0)", "capacity (Pa)", "s_peak (x0)", "sigma(0) (Pa)",
              "direct (Pa)", "midpoints or elements (Pa)"]
    lines += md_table(header, [[f"`{c.contact.label}`", f"{c.strip.gap:g}", f"{c.strip.offset:g}",
                                num(c.lammps.capacity), num(c.lammps.s_peak / c.strip.x0, ".3f")
                                + (" jump" if c.lammps.peak_at_jump else ""),
                                num(c.lammps.sigma0), num(c.sigma0_parts[0]), num(c.sigma0_parts[1])]
                               for c in cases])
    lines += ["", "Reading the tables:", ""]
    lines += _reading(cases, geoms, default)
    lines += _demand(cases, default)
    lines += [
        "",
        "## Limits",
        "",
        "* The slab is rigid, frozen and carries no pressure: the test measures the contact law's own "
        "pull summed over a perfect lattice, not the SPH fluid. In the cell the fluid moves (it follows "
        "the wall, rearranges, cavitates) and its pressure acts on the same particles, so pairs do not "
        "all separate together as here.",
        "* The wall is straight and rigid. The cell's wall is a ring (x0/R = 0.063 at n_w = 100) that "
        "bends and stretches under the load, and its particles and the fluid's sit on no common "
        f"lattice: the gaps vary along the ring from {GAP_DEFAULT} x0 up, and the fluid's columns drift "
        "along the wall against its atoms, hence the three gaps and two offsets here, which bracket that "
        "range without reproducing it.",
        "* The capacity and the work are a static balance per unit area: the rate of the ramp, damping and "
        "inertia enter only through the demand lines above; the fold radius compares energies of a "
        "wall that is already bent, not the path by which a fold forms or a lobe peels.",
        "* Under `ref` the partners are those within refcut at s = 0 of this layout; the cell records "
        "its own at its start, and any later rearrangement before the pull changes them.",
        "",
        f"Data: [`{csv_name}`]({csv_name}) beside this file (every case with shortest round-trip digits, "
        "the hand calculation's capacity and its split of sigma(0), the LAMMPS-hand mismatch and the "
        "points left out of it).",
        "",
    ]
    return "\n".join(lines)


def parser() -> argparse.ArgumentParser:
    """The command line of ``cellsph-peel``."""
    ap = argparse.ArgumentParser(prog="cellsph-peel", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO_ROOT / "docs" / "results" / "peel.md",
                    help="markdown report (default %(default)s)")
    ap.add_argument("--csv", type=Path, default=None, help="the table as CSV (default: --out with .csv)")
    ap.add_argument("--curves", type=Path, default=None, help="also every curve point as CSV")
    ap.add_argument("--nw", type=int, default=100, help="x0 of the n_w cell (default %(default)s)")
    ap.add_argument("--n", type=int, default=24, help="wall atoms of the periodic strip (default %(default)s)")
    ap.add_argument("--rows", type=int, default=4, help="fluid rows (default %(default)s)")
    ap.add_argument("--gaps", default=",".join(f"{g:g}" for g in GAPS), help="gaps g/x0 (default %(default)s)")
    ap.add_argument("--offsets", default=",".join(f"{o:g}" for o in OFFSETS),
                    help="lateral offsets of the fluid lattice /x0 (default %(default)s)")
    ap.add_argument("--variants", default=",".join(f"{r}/{v}" for r, v in VARIANTS),
                    help="ref/virtual pairs (default %(default)s)")
    ap.add_argument("--ds", type=float, default=0.01, help="grid step of s / x0 (default %(default)s)")
    ap.add_argument("--quiet", action="store_true", help="no line per case")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point ``cellsph-peel``."""
    ns = parser().parse_args(argv)
    try:
        gaps = [float(v) for v in ns.gaps.split(",")]
        offsets = [float(v) for v in ns.offsets.split(",")]
        variants: list[tuple[str, str]] = []
        for v in ns.variants.split(","):
            ref, sep, virt = v.partition("/")
            if not sep:
                raise ValueError(f"--variants {ns.variants!r}: expected ref/virtual pairs")
            variants.append((ref, virt))
        cases = study(ns.nw, gaps, offsets, variants, ns.n, ns.rows, ns.ds,
                      None if ns.quiet else lambda m: print(f"cellsph-peel: {m}", flush=True))
    except ValueError as exc:
        print(f"cellsph-peel: error: {exc}", file=sys.stderr)
        return 2
    out: Path = ns.out
    csv_path = ns.csv or out.with_suffix(".csv")
    try:
        shown = out.resolve().relative_to(REPO_ROOT)
    except ValueError:
        shown = out
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(markdown(cases, f"cellsph-peel --out {shown}", csv_path.name))
    write_csv(cases, csv_path)
    if ns.curves:
        write_curves(cases, ns.curves)
    print(f"cellsph-peel: wrote {out} and {csv_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
