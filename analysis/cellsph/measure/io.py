"""Reading the simulation output: data files (topology), dump files (frames), log files (thermo).

* Data files: the cell builder's (``cellsph-build-cell``) or LAMMPS ``write_data`` output,
  ``atom_style angle`` (``id mol type x y z [ix iy iz]``), its Bonds, and the per-atom
  ``rmass rho`` section (``CellProperties`` from the builder, or the section LAMMPS'
  ``write_data`` names after the property/atom fix, e.g. ``cellprops``).
* Dump files: ``dump custom`` text, read through MDAnalysis' ``DumpReader`` (``format='LAMMPSDUMP'``).
  The reader stores positions and velocities as float32 (7 digits), not enough to agree with
  ``compute cell/geometry`` to 1e-10, so every needed column (x, y, vx, vy, mass, d_rho, a
  pressure column, ...) is taken in float64 through ``additional_columns``; the frame headers
  (box bounds and their periodicity flags) are read here at the reader's frame offsets.
  Positions are used as written (not shifted to the box origin); geometry is translation invariant.
* Log files: every ``thermo`` block of a LAMMPS log, columns by header name.

Problems are reported as :class:`AnalysisError` with a one-line message naming the file.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class AnalysisError(Exception):
    """A problem with an input file; the message is one line that names it."""


class TruncatedDumpWarning(UserWarning):
    """A dump file ends inside a frame; the complete frames before it are read."""


def _require_file(path: str | Path, what: str) -> Path:
    p = Path(path)
    if not p.is_file():
        raise AnalysisError(f"{what} {p} does not exist")
    return p


# ---------------------------------------------------------------------------- data files


@dataclass
class Topology:
    """Atoms and bonds of a data file; arrays sorted by atom ID."""

    path: Path
    ids: np.ndarray          #: (N,) atom IDs
    mol: np.ndarray          #: (N,) molecule IDs
    types: np.ndarray        #: (N,) atom types
    xy: np.ndarray           #: (N, 2) positions in the data file (m)
    bonds: np.ndarray        #: (M, 2) bonded atom-ID pairs
    mass: np.ndarray | None  #: (N,) per-atom mass rmass (kg), if the file has it
    rho: np.ndarray | None   #: (N,) per-atom density (kg/m^3), if the file has it
    box: np.ndarray          #: (3, 2) lo, hi per direction (m)


_ATOM_COLUMNS = {  # atom style -> (index of id, mol, type, x); mol = None if absent
    "angle": (0, 1, 2, 3), "bond": (0, 1, 2, 3), "molecular": (0, 1, 2, 3),
    "full": (0, 1, 2, 4), "atomic": (0, None, 1, 2),
}
_PROPERTY_SECTIONS = ("CellProperties", "cellprops")


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def read_data(path: str | Path) -> Topology:
    """Read a LAMMPS data file of one or more cells (see the module docstring)."""
    p = _require_file(path, "data file")
    box = np.zeros((3, 2))
    sections: dict[str, list[list[str]]] = {}
    comments: dict[str, str] = {}
    current: str | None = None
    with open(p) as fh:
        fh.readline()  # title line
        for raw in fh:
            line, _, comment = raw.partition("#")
            tok = line.split()
            if not tok:
                continue
            if current is None and _is_number(tok[0]):
                if len(tok) >= 4 and tok[2] in ("xlo", "ylo", "zlo") and tok[3] in ("xhi", "yhi", "zhi"):
                    box["xyz".index(tok[2][0])] = [float(tok[0]), float(tok[1])]
                continue
            if not _is_number(tok[0]):
                current = " ".join(tok)
                sections[current] = []
                comments[current] = comment.strip()
                continue
            if current is not None:
                sections[current].append(tok)
    if "Atoms" not in sections or not sections["Atoms"]:
        raise AnalysisError(f"data file {p} has no Atoms section")
    style = (comments.get("Atoms") or "angle").split()[0]
    if style not in _ATOM_COLUMNS:
        raise AnalysisError(f"data file {p}: atom style '{style}' is not supported "
                            f"(one of {', '.join(_ATOM_COLUMNS)})")
    ci, cm, ct, cx = _ATOM_COLUMNS[style]
    try:
        rows = sections["Atoms"]
        ids = np.array([int(r[ci]) for r in rows], dtype=np.int64)
        mol = np.array([int(r[cm]) if cm is not None else 1 for r in rows], dtype=np.int64)
        types = np.array([int(r[ct]) for r in rows], dtype=np.int64)
        xy = np.array([[float(r[cx]), float(r[cx + 1])] for r in rows])
        bonds = np.array([[int(r[2]), int(r[3])] for r in sections.get("Bonds", [])], dtype=np.int64).reshape(-1, 2)
    except (ValueError, IndexError) as exc:
        raise AnalysisError(f"data file {p}: malformed Atoms or Bonds line ({exc})") from None
    order = np.argsort(ids)
    ids, mol, types, xy = ids[order], mol[order], types[order], xy[order]
    mass = rho = None
    for name in _PROPERTY_SECTIONS:
        if name in sections and sections[name]:
            tab = {int(r[0]): (float(r[1]), float(r[2])) for r in sections[name]}
            try:
                vals = np.array([tab[int(i)] for i in ids])
            except KeyError as exc:
                raise AnalysisError(f"data file {p}: section {name} misses atom {exc}") from None
            mass, rho = vals[:, 0], vals[:, 1]
            break
    return Topology(p, ids, mol, types, xy, bonds, mass, rho, box)


# ---------------------------------------------------------------------------- dump files

#: position column sets in order of preference, and whether they are scaled by the box
_POSITIONS = [(("x", "y"), False), (("xu", "yu"), False), (("xs", "ys"), True), (("xsu", "ysu"), True)]


@dataclass
class Frame:
    """One dump frame; per-atom arrays sorted by atom ID, all float64."""

    step: int
    ids: np.ndarray
    types: np.ndarray | None
    xy: np.ndarray                  #: (N, 2) positions (m)
    vxy: np.ndarray | None          #: (N, 2) velocities (m/s)
    mass: np.ndarray | None         #: (N,) per-atom mass (kg)
    rho: np.ndarray | None          #: (N,) per-atom density (kg/m^3)
    pressure: np.ndarray | None     #: (N,) per-atom pressure (Pa)
    box: np.ndarray                 #: (2,) box lengths in x, y (m)
    periodic: tuple[bool, bool]     #: periodicity in x, y


def _frame_header(fh) -> tuple[int, np.ndarray, tuple[bool, bool], list[str]]:
    """Parse the header lines of a frame at the current position: step, (3,2) bounds, periodic, columns."""
    step = None
    while True:
        line = fh.readline()
        if not line:
            raise EOFError
        if line.startswith("ITEM: TIMESTEP"):
            step = int(fh.readline())
        elif line.startswith("ITEM: NUMBER OF ATOMS"):
            fh.readline()
        elif line.startswith("ITEM: BOX BOUNDS"):
            words = line.split()[3:]
            if words and words[0] == "xy":
                raise AnalysisError("triclinic boxes are not supported")
            flags = words if len(words) >= 2 else ["ff", "ff", "ff"]
            bounds = np.array([[float(v) for v in fh.readline().split()[:2]] for _ in range(3)])
            periodic = (flags[0] == "pp", flags[1] == "pp")
        elif line.startswith("ITEM: ATOMS"):
            if step is None:
                raise AnalysisError("frame without ITEM: TIMESTEP")
            return step, bounds, periodic, line.split()[2:]
        elif line.startswith("ITEM:"):
            fh.readline()   # ITEM: TIME / UNITS and the like: one value line


class Dump:
    """A ``dump custom`` text file, frame by frame, through MDAnalysis' DumpReader.

    ``pressure`` names the per-atom pressure column; by default the first column whose name
    contains 'press' (e.g. ``c_press``, ``d_pressure``), if any.
    """

    def __init__(self, path: str | Path, pressure: str | None = None):
        self.path = _require_file(path, "dump")
        try:
            with open(self.path) as fh:
                step, bounds, periodic, cols = _frame_header(fh)
        except (EOFError, ValueError, IndexError, UnicodeDecodeError):
            raise AnalysisError(f"dump {self.path} is not a LAMMPS text dump (no complete ITEM header)") from None
        except AnalysisError as exc:
            raise AnalysisError(f"dump {self.path}: {exc}") from None
        self.columns = cols
        if "id" not in cols:
            raise AnalysisError(f"dump {self.path} has no 'id' column")
        pos = next(((names, scaled) for names, scaled in _POSITIONS if all(n in cols for n in names)), None)
        if pos is None:
            raise AnalysisError(f"dump {self.path} has no positions (needs columns x y, xu yu, xs ys or xsu ysu)")
        self._pos, self._scaled = pos
        if pressure is None:
            pressure = next((c for c in cols if "press" in c.lower()), None)
        elif pressure not in cols:
            raise AnalysisError(f"dump {self.path} has no column '{pressure}' (columns: {' '.join(cols)})")
        self.pressure_column = pressure
        want = ["id"] + [c for c in ("type",) if c in cols] + list(self._pos)
        want += [c for c in ("vx", "vy", "mass", "d_rho") if c in cols]
        if pressure:
            want.append(pressure)
        self._want = list(dict.fromkeys(want))
        from MDAnalysis.coordinates.LAMMPS import DumpReader

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                self._reader = DumpReader(str(self.path), additional_columns=self._want, dt=1.0)
                self.n_frames = self._reader.n_frames
            except (ValueError, IndexError, EOFError) as exc:
                raise AnalysisError(f"dump {self.path} cannot be read ({exc})") from None
        self.n_atoms = self._reader.n_atoms
        self._check_complete()

    def _check_complete(self) -> None:
        """Warn about a last frame that is cut short (a run still writing, or killed): MDAnalysis
        leaves it out without a word."""
        with open(self.path, "rb") as fh:
            headers = [k for k, line in enumerate(fh) if line.startswith(b"ITEM: TIMESTEP")]
        if len(headers) > self.n_frames:
            with open(self.path) as fh:
                for k, line in enumerate(fh):
                    if k == headers[-1] + 1:
                        step = line.strip()
                        break
                else:
                    step = "?"
            warnings.warn(f"dump {self.path}: the last frame (step {step}) is incomplete and is left out; "
                          f"{self.n_frames} complete frames", TruncatedDumpWarning, stacklevel=3)

    def __len__(self) -> int:
        return self.n_frames

    def frame(self, k: int) -> Frame:
        """Frame ``k`` (negative counts from the end)."""
        n = self.n_frames
        if not -n <= k < n:
            raise AnalysisError(f"dump {self.path} has {n} frames, no frame {k}")
        k %= n
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ts = self._reader[k]
            with open(self.path) as fh:
                fh.seek(self._reader._offsets[k])
                step, bounds, periodic, cols = _frame_header(fh)
        except (ValueError, IndexError, EOFError) as exc:
            raise AnalysisError(f"dump {self.path}: frame {k} is malformed ({exc})") from None
        if cols != self.columns:
            raise AnalysisError(f"dump {self.path}: frame {k} has other columns than frame 0")
        d = ts.data
        xy = np.column_stack([d[self._pos[0]], d[self._pos[1]]]).astype(float)
        if self._scaled:
            xy = bounds[:2, 0] + xy * (bounds[:2, 1] - bounds[:2, 0])
        get = lambda c: np.asarray(d[c], dtype=float) if c in d else None  # noqa: E731
        v = np.column_stack([d["vx"], d["vy"]]) if "vx" in d and "vy" in d else None
        types = np.asarray(d["type"]).astype(np.int64) if "type" in d else None
        return Frame(step=int(step), ids=np.asarray(d["id"]).astype(np.int64), types=types, xy=xy, vxy=v,
                     mass=get("mass"), rho=get("d_rho"),
                     pressure=get(self.pressure_column) if self.pressure_column else None,
                     box=bounds[:2, 1] - bounds[:2, 0], periodic=periodic)

    def close(self) -> None:
        self._reader.close()


# ---------------------------------------------------------------------------- log files


@dataclass
class ThermoBlock:
    """One thermo block of a LAMMPS log: column names and an (rows, columns) array."""

    columns: list[str]
    data: np.ndarray

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]


_NUM = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^[-+]?(nan|inf)$", re.IGNORECASE)


def read_log(path: str | Path) -> list[ThermoBlock]:
    """Every thermo block of a LAMMPS log file (the header line after 'Per MPI rank memory ...'
    and the numeric rows up to 'Loop time'); warnings inside a block are skipped."""
    p = _require_file(path, "log file")
    blocks: list[ThermoBlock] = []
    header: list[str] | None = None
    rows: list[list[float]] = []
    expect_header = False

    def flush():
        if header is not None and rows:
            blocks.append(ThermoBlock(header, np.array(rows, dtype=float)))

    with open(p, errors="replace") as fh:
        for line in fh:
            tok = line.split()
            if line.startswith("Per MPI rank memory"):
                expect_header = True
                continue
            if expect_header:
                if tok:
                    header, rows, expect_header = tok, [], False
                continue
            if header is None:
                continue
            if len(tok) == len(header) and all(_NUM.match(t) for t in tok):
                rows.append([float(t) for t in tok])
            elif line.startswith("WARNING") or not tok:
                continue
            else:
                flush()
                header, rows = None, []
    flush()
    if not blocks:
        raise AnalysisError(f"log file {p} has no thermo output")
    return blocks


def thermo_series(path: str | Path) -> ThermoBlock:
    """The thermo blocks of a log concatenated: columns common to every block, rows in file order
    (a repeated first row of a continued run is kept once)."""
    blocks = read_log(path)
    cols = [c for c in blocks[0].columns if all(c in b.columns for b in blocks)]
    parts = []
    for b in blocks:
        d = np.column_stack([b.column(c) for c in cols])
        if parts and "Step" in cols and len(d) and d[0, cols.index("Step")] == parts[-1][-1, cols.index("Step")]:
            d = d[1:]
        parts.append(d)
    return ThermoBlock(cols, np.vstack(parts))


#: Table 1's time step (s): the time step of a dump whose run left no log beside it
TABLE1_DT = 1e-9
_TIMESTEP = re.compile(r"^timestep\s+([-+0-9.eE]+)\s*$")


def log_timestep(log: str | Path, default: float = TABLE1_DT) -> float:
    """The last ``timestep`` command echoed in LAMMPS log file ``log`` (s), else ``default``."""
    found = None
    if Path(log).is_file():
        with Path(log).open(errors="replace") as fh:
            for line in fh:
                if line.startswith("timestep"):
                    m = _TIMESTEP.match(line.strip())
                    if m:
                        found = float(m.group(1))
    return default if found is None else found


def dump_timestep(dump: str | Path, default: float = TABLE1_DT) -> float:
    """The time step (s) of the run that wrote ``dump``: the last ``timestep`` of the ``log.lammps``
    beside it (the stage-1 state decks run at their own step, 3.93e-9 s at n_w = 100, the others at 1e-9 s), else ``default``."""
    return log_timestep(Path(dump).parent / "log.lammps", default)
