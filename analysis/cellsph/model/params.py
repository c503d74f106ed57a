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

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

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
