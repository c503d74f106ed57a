"""What the report's parts share: markdown tables, a cached run's fresh-state figures, run spans."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from ..measure.format import fmt
from ..runs.cache import Cache, Result


def write_page(text: str, output: Path | None, prog: str) -> None:
    """A study script's page: written to ``output`` (and said so on stdout), or printed without one."""
    if output:
        output.write_text(text)
        print(f"{prog}: wrote {output}")
    else:
        print(text)


def md_table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    """A markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def num(x: object, spec: str = ".4g") -> str:
    """A number of the report: ``spec`` format, '-' when unknown (None or NaN)."""
    return fmt(x, spec, missing="-")


@dataclass(frozen=True)
class Fresh:
    """The figures of one fresh-state run (part 1)."""

    res: Result

    @property
    def ok(self) -> bool:
        return self.res.ok

    def get(self, k: str) -> float:
        return float(self.res.final[k]) if self.ok else math.nan

    @property
    def steps(self) -> int:
        return int(self.get("step")) if self.ok else self.res.last_step()

    @property
    def steady(self) -> bool:
        return self.ok and bool(self.res.final["steady"])

    @property
    def wall(self) -> float:
        return self.res.loop_s

    @property
    def us_per_step(self) -> float:
        return 1e6 * self.wall / self.steps if self.steps else math.nan


Spans = dict[str, tuple[float, float]]


def spans(cache: Cache) -> Spans:
    """(start, end) in seconds since the epoch of every run in the cache (the last call of a resumed run)."""
    out = {}
    for run, m in cache.records():
        if "end_epoch" in m:
            out[run.key] = (float(m["start_epoch"]), float(m["end_epoch"]))
    return out


def shared_fraction(key: str, sp: Spans) -> float:
    """Fraction of a run's duration during which another run of the cache was running (NaN if unknown).
    Runs of different processes count, as the 2 cores are what they share."""
    if key not in sp:
        return math.nan
    s0, e0 = sp[key]
    if e0 <= s0:
        return 0.0
    cover = sorted((max(s, s0), min(e, e0)) for k, (s, e) in sp.items() if k != key and e > s0 and s < e0)
    total, cur_s, cur_e = 0.0, None, None
    for s, e in cover:
        if cur_e is None or s > cur_e:
            total += (cur_e - cur_s) if cur_e is not None else 0.0
            cur_s, cur_e = s, e
        else:
            cur_e = max(cur_e, e)
    total += (cur_e - cur_s) if cur_e is not None else 0.0
    return total / (e0 - s0)
