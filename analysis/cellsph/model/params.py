"""The model parameters of ``inputs/params.lmp``, read from that file (the one place they are named).

Every parameter of the decks is a LAMMPS ``index`` variable of ``inputs/params.lmp`` with its unit
in the comment.  Python code that needs a model number (Table 1 of the paper, a run-control
default) takes it from here instead of restating it::

    >>> from cellsph.model.params import param
    >>> param("h0ratio")
    1.3
    >>> param("implicit")
    'no'

A value that reads as a number is returned as a ``float``, any other (a keyword such as ``no`` or
``grid``) as its text.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Mapping

from .. import REPO_ROOT

#: the shared parameter file of every deck
PARAMS_FILE = REPO_ROOT / "inputs" / "params.lmp"

_LINE = re.compile(r"^variable\s+(\w+)\s+index\s+(\S+)\s*(?:#\s*(.*))?$")


@dataclass(frozen=True)
class Parameter:
    """One ``index`` variable of the parameter file."""

    name: str
    text: str          #: the value as written in the file
    comment: str       #: the first comment line (meaning and unit)

    @property
    def value(self) -> float:
        """The value as a number (``ValueError`` for a parameter that is not one)."""
        return float(self.text)


@lru_cache(maxsize=None)
def parameters(path: Path = PARAMS_FILE) -> dict[str, Parameter]:
    """Every ``variable NAME index VALUE  # comment`` line of ``path``, by name."""
    out: dict[str, Parameter] = {}
    for line in Path(path).read_text().splitlines():
        m = _LINE.match(line.strip())
        if m:
            out[m.group(1)] = Parameter(m.group(1), m.group(2), (m.group(3) or "").strip())
    return out


def param(name: str, path: Path = PARAMS_FILE) -> float | str:
    """The value of parameter ``name``: a ``float`` if it reads as a number, else its text (a keyword
    such as ``no``); ``KeyError`` naming the file if it has none."""
    try:
        p = parameters(path)[name]
    except KeyError:
        raise KeyError(f"{path} defines no parameter {name!r}") from None
    try:
        return p.value
    except ValueError:
        return p.text


#: the decks' run-control step counts and the model time (s) each is derived from (inputs/params.lmp)
STEP_TIMES = {"maxsteps": "maxtime", "minsteps": "mintime", "check": "checktime", "rampsteps": "ramptime"}

_STAGE = re.compile(r"^variable\s+stage\s+index\s+(\d+)", re.MULTILINE)
_XFRAC = re.compile(r"^variable\s+xfrac\s+index\s+(\S+)", re.MULTILINE)


def deck_path(deck: Path | str) -> Path:
    """A deck's file: ``deck`` itself if it names a ``.lmp`` file, else ``inputs/<deck>.lmp``."""
    return Path(deck) if str(deck).endswith(".lmp") else REPO_ROOT / "inputs" / f"{deck}.lmp"


def deck_stage(deck: Path | str) -> int:
    """The ``stage`` a deck (a file, or a name in inputs/) sets before it includes params.lmp (1: a
    stage-1 state deck, 2: a stage-2 state deck), else 0."""
    m = _STAGE.search(deck_path(deck).read_text())
    return int(m.group(1)) if m else 0


def deck_xfrac(deck: Path | str) -> float | None:
    """The ``xfrac`` (X/X0) a stage-2 deck sets, else None."""
    m = _XFRAC.search(deck_path(deck).read_text())
    return float(m.group(1)) if m else None


def _value(name: str, variables: Mapping[str, str]) -> float:
    """A numeric parameter as a deck run with ``-var`` ``variables`` sees it."""
    return float(variables[name]) if name in variables else float(param(name))


def stage1_dt(variables: Mapping[str, str]) -> float:
    """The stage-1 decks' step (s) for ``-var`` ``variables``: ``dtstage1``, or for 0 (auto) the rule of
    params.lmp, min(dtstage1max, dtcfl h0 / c) with h0 = h0ratio D0 sin(pi / n_w) and c = sqrt(7 K / rho0),
    rounded as the deck prints it (12 significant digits)."""
    dt = _value("dtstage1", variables)
    if dt != 0.0:
        return dt
    return float(f"{min(_acoustic(variables), _value('dtstage1max', variables)):.12g}")


def _acoustic(variables: Mapping[str, str]) -> float:
    """dtcfl h0 / c of params.lmp (s): h0 = h0ratio D0 sin(pi / n_w), c = sqrt(7 K / rho0)."""
    return (_value("dtcfl", variables) * _value("h0ratio", variables) * _value("D0", variables)
            * math.sin(math.pi / _value("nw", variables))
            / math.sqrt(7.0 * _value("K", variables) / _value("rho0", variables)))


def deck_start(variables: Mapping[str, str]) -> str:
    """``start`` as the decks resolve it: a tissue (``cells yes``) always starts ``cold``."""
    if str(variables.get("cells", param("cells"))) == "yes":
        return "cold"
    return str(variables.get("start", param("start")))


def s2transfer(variables: Mapping[str, str]) -> str:
    """``s2transfer`` as the decks resolve it: ``auto`` is ``yes`` with ``start stretched`` (the flaccid
    stage-2 start) and in a tissue (``cells yes``), ``no`` otherwise (:func:`deck_start`)."""
    value = str(variables.get("s2transfer", param("s2transfer")))
    if value != "auto":
        return value
    tissue = str(variables.get("cells", param("cells"))) == "yes"
    return "yes" if deck_start(variables) == "stretched" or tissue else "no"


def stage2_dt(variables: Mapping[str, str], xfrac: float) -> float:
    """The stage-2 decks' step (s) for ``-var`` ``variables`` and X/X0 = ``xfrac``: ``dtstage2``, or for 0
    (auto) with the flaccid start (``start stretched``) and ``s2transfer yes`` the rule of params.lmp,
    min(dtstage2max, dtcfl h0 sqrt(xfrac) / c) (rounded as the deck prints it), else Table 1's ``dt``."""
    dt = _value("dtstage2", variables)
    if dt != 0.0:
        return dt
    if deck_start(variables) != "stretched" or s2transfer(variables) != "yes":
        return float(param("dt"))
    acoustic = _acoustic(variables) * math.sqrt(float(variables.get("xfrac", xfrac)))
    return float(f"{min(acoustic, _value('dtstage2max', variables)):.12g}")


def deck_dt(variables: Mapping[str, str], stage: int = 0, xfrac: float | None = None) -> float:
    """The time step (s) of a deck run with ``-var`` ``variables``: their ``dt``, else the stage-1 step
    (:func:`stage1_dt`) for a stage-1 state deck, the stage-2 step (:func:`stage2_dt`, X/X0 = ``xfrac``)
    for a stage-2 state deck, else Table 1's ``dt`` (the rule of params.lmp)."""
    if "dt" in variables:
        return float(variables["dt"])
    stage = int(float(variables.get("stage", stage)))
    if stage == 1:
        return stage1_dt(variables)
    if stage == 2:
        if xfrac is None and "xfrac" not in variables:
            raise ValueError("the step of a stage-2 deck depends on its X/X0: pass xfrac (cellsph.model.params.deck_xfrac)")
        return stage2_dt(variables, xfrac if xfrac is not None else float(variables["xfrac"]))
    return float(param("dt"))


def steady_from(variables: Mapping[str, str], stage: int = 0, xfrac: float | None = None) -> int:
    """The first step at which such a run may stop steady (``v_steadyfrom`` of inputs/steady.lmp):
    ``minsteps``, and behind a stage-2 deck's mass ramp a full baseline after the ramp's end,
    max(minsteps, rampsteps + (baseline - 1) check)."""
    first = run_steps("minsteps", variables, stage, xfrac)
    if int(float(variables.get("stage", stage))) != 2 or str(variables.get("ramp", "yes")) != "yes":
        return first
    span = (int(_value("baseline", variables)) - 1) * run_steps("check", variables, stage, xfrac)
    return max(first, run_steps("rampsteps", variables, stage, xfrac) + span)


def run_steps(name: str, variables: Mapping[str, str], stage: int = 0, xfrac: float | None = None) -> int:
    """``maxsteps``, ``minsteps``, ``check`` or ``rampsteps`` of such a run: the ``-var`` value, else its
    model time (``maxtime``, ``mintime``, ``checktime``, ``ramptime``) over the run's time step, rounded as
    the deck rounds it."""
    if name in variables:
        return int(float(variables[name]))
    t = float(variables.get(STEP_TIMES[name], param(STEP_TIMES[name])))
    return int(round(t / deck_dt(variables, stage, xfrac)))

