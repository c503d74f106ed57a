"""The package's one number formatter: table files, the state runner's CSVs and the report."""

from __future__ import annotations

import math

import numpy as np


def fmt(v: object, spec: str | None = None, missing: str = "nan") -> str:
    """Text of a value.

    A string is itself; ``None`` and NaN are ``missing``; an integer is its digits; any other
    number is ``format(v, spec)``, or without ``spec`` the shortest text that reads back as the
    same double.
    """
    if isinstance(v, str):
        return v
    if v is None:
        return missing
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    f = float(v)  # type: ignore[arg-type]
    if math.isnan(f):
        return missing
    return repr(f) if spec is None else format(f, spec)
