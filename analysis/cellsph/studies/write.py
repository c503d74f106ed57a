"""Writes ``docs/results/report.md`` and its figures from the cached runs (see :mod:`cellsph.studies.report`).

Every number in the report is read from a run's ``final.txt``, ``final.lammpstrj``,
``log.lammps`` or ``meta.json``; every sentence that compares with the paper is made from
checks on those numbers (:data:`cellsph.studies.part3.CLAIMS`), so a rerun with other results
rewrites it.  Each part computes first (:mod:`.part1`, :mod:`.part2`, :mod:`.part3`, :mod:`.part4`,
:mod:`.part5`, :mod:`.part6`: ``compute``) and is then written (``write``); this module adds the head with the headlines.

A call of some parts into an existing report keeps the other parts' sections from it, with the
provenance paragraphs of the call that wrote them, so that one part can be brought up to date
without rerunning the others.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

from .. import REPO_ROOT
from ..runs.cache import Cache, Run, machine
from . import part1, part2, part3, part4, part5, part6
from .cases import Plan
from .common import spans

NAMES = {1: "1 (speed against error)", 2: "2 (hard cases)", 3: "3 (the paper's sensitivity studies)",
         4: "4 (a tissue of cells)", 5: "5 (the wall-fluid contact's variants and defaults)",
         6: "6 (steady states in a fraction of the steps)"}


MARK = "<!-- cellsph-report account of parts "   #: opens each call's account in the report's head


def split_report(text: str) -> tuple[list[tuple[set[int], list[str]]], dict[int, list[str]]]:
    """An earlier report as (the accounts of the calls that wrote it: (their parts, their lines), its sections
    by part number).  A report written before the accounts were marked is one account of all its parts."""
    lines = text.splitlines()
    sections: dict[int, list[str]] = {}
    head: list[str] = []
    cur = None
    for line in lines:
        if line.startswith("## ") and line[3:4].isdigit() and line[3:].split(".", 1)[0].isdigit():
            cur = int(line[3:].split(".", 1)[0])
            sections[cur] = []
        if cur is None:
            head.append(line)
        else:
            sections[cur].append(line)
    accounts: list[tuple[set[int], list[str]]] = []
    for line in head[1:]:
        if line.startswith(MARK):
            accounts.append(({int(x) for x in line[len(MARK):].split("-->")[0].split(",") if x.strip()}, []))
        elif accounts:
            accounts[-1][1].append(line)
    if not accounts:
        body = [l for l in head[1:] if not l.startswith(("Not in this call", "Kept from an earlier call"))]
        accounts = [(set(sections), body)]
    for _, body in accounts:
        while body and not body[-1].strip():
            body.pop()
    return accounts, sections


def campaign_time(cache: Cache, runs: Sequence[Run]) -> tuple[float, float, int]:
    """(sum of the runs' wall times, elapsed from the first start to the last end of the runs,
    number of runs) over the runs that have a meta.json (s)."""
    sp = spans(cache)
    total, n, ends = 0.0, 0, []
    for r in dict.fromkeys(runs):
        m = cache.meta(r)
        if not m:
            continue
        n += 1
        total += float(m.get("wall_s", 0.0))
        if r.key in sp:
            ends.append(sp[r.key])
    elapsed = (max(e for _, e in ends) - min(s for s, _ in ends)) if ends else math.nan
    return total, elapsed, n


def write_report(cache: Cache, plan: Plan, parts: Sequence[int], output: Path, t_run: float,
                 out: Path | None = None) -> int:
    """Write the report (``out``: the cache directory, for part 4's sweeps); returns the number of runs it
    lacks."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    stem = output.stem
    commits = sorted({cache.meta(r).get("commit", "?") for r in plan.runs if cache.meta(r)})
    # runs made with other model files (a call with --no-run reports them as they ran)
    metas = [m for m in (cache.meta(r) for r in dict.fromkeys(plan.runs)) if m]
    older = [m for m in metas if m.get("model") != cache.model]
    older_hashes = sorted({m.get("model", "?") for m in older})
    total, elapsed, n = campaign_time(cache, plan.runs)
    body, missing, heads = [], 0, []
    if 1 in parts:
        r1 = part1.compute(cache, plan, spans(cache))
        body += part1.write(r1, output.parent, stem)
        missing += r1.missing
        if r1.best:
            heads.append(f"best consistency error {r1.best.error:.3f} % ({r1.best.label}, {r1.best.wall:.1f} s"
                         + (f"; on {r1.best.crossing}" if r1.best.crossing else "") + ")")
    if 2 in parts:
        r2 = part2.compute(cache, plan)
        body += part2.write(r2)
        missing += r2.missing
        heads.append(f"hard cases that break: {', '.join(r2.fails) or 'none'}; stable but not steady by the "
                     f"guard: {', '.join(r2.slow) or 'none'}")
    if 3 in parts:
        r3 = part3.compute(cache, plan)
        body += part3.write(r3, output.parent, stem)
        missing += r3.missing
        heads.append("paper's findings that hold (of those checked; undecided in brackets): "
                     + ", ".join(f"{sr.study.name} {a}/{k} ({u})" for sr in r3.studies for a, u, k in [sr.counts]))
    if 4 in parts:
        r4 = part4.compute(out if out is not None else cache.root, plan.tiny)
        body += part4.write(r4, output.parent, stem)
        missing += r4.missing
        heads.append(part4.headline(r4))
    if 5 in parts:
        r5 = part5.compute()
        body += part5.write(r5)
        missing += r5.missing
        heads.append(part5.headline(r5))
    if 6 in parts:
        r6 = part6.compute()
        body += part6.write(r6)
        missing += r6.missing
        heads.append(part6.headline(r6))
    # the parts not in this call, kept from the report this call overwrites, with the accounts of the calls
    # that wrote them
    kept, kept_accounts = {}, []
    if output.is_file():
        accounts, sections = split_report(output.read_text())
        kept = {p: sec for p, sec in sections.items() if p not in parts and p in NAMES}
        kept_accounts = [(ps & set(kept), lines) for ps, lines in accounts if ps & set(kept)]
    engine_parts = [q for q in parts if q not in (4, 5, 6)]
    head = [f"# Results{' (tiny CI miniature: the numbers mean nothing)' if plan.tiny else ''}", "",
            f"{MARK}{','.join(map(str, parts))} -->"]
    if not engine_parts:
        what = []
        if 4 in parts:
            root = Path(out if out is not None else cache.root)
            shown = root.relative_to(REPO_ROOT) if root.is_relative_to(REPO_ROOT) else root
            what.append(f"part 4 from the tissue sweeps of the cache (`{shown}/tissue/`), its account at its head")
        if 5 in parts:
            what.append("part 5 from the tables of `cellsph-contact` and `cellsph-peel` (docs/results/contact.csv, "
                        "peel.csv), nothing run")
        if 6 in parts:
            what.append("part 6 from the main job's, the cold-started long runs', the packing ensemble's, the "
                        "benchmarks' and the drying paths' tables (docs/results/states.csv, cold_start.csv, "
                        "packing.csv, bench_cell.csv, bench_cell_openmpi.csv, dry.csv, dry_slow4.csv), nothing run")
        head += [f"Written by `cellsph-report --parts {','.join(map(str, parts))}` on {machine()}: "
                 + "; ".join(what) + "."
                 + (f" **{missing} sweeps or tables are missing** (`cellsph-report --parts 4` makes part 4's sweeps, "
                    "`cellsph-contact` part 5's table)." if missing else ""),
                 "",
                 "Headlines: " + "; ".join(heads) + ".", ""]
    else:
        head += [
            f"Written by `cellsph-report --parts {','.join(map(str, parts))}` from {n} cached runs "
            f"(`runs/report/`), made with commit(s) {', '.join(commits)} of this repository on {machine()}. "
            f"The model files (decks, data files, plugin sources, builder) hash to `{cache.model}`; "
            + ("every run used here carries that hash, so a rerun only computes what changed." if not older else
               f"{len(older)} of the runs used here carry another hash ({', '.join(f'`{h}`' for h in older_hashes)}: "
               f"made before a change of those files) and are reported as they ran; `cellsph-report` without "
               f"`--no-run` computes them again.")
            + (" Part 4 runs its own sweeps (its account at its head)." if 4 in parts else "")
            + (" Part 5 reads the tables of `cellsph-contact` and `cellsph-peel`." if 5 in parts else "")
            + (" Part 6 reads the main job's, the cold-started long runs' and the benchmark's tables." if 6 in parts
               else ""), "",
            f"Wall time of the whole study: {total:.0f} s ({total / 3600:.2f} h) summed over the runs; {elapsed:.0f} s "
            f"({elapsed / 3600:.2f} h) elapsed from the first start to the last end of the runs (two 1-rank "
            f"runs side by side, 2-rank runs and timings alone). This call computed for {t_run:.0f} s."
            + (f" **{missing} runs are missing**: run `cellsph-report` to make them." if missing else ""), "",
            "Headlines: " + "; ".join(heads) + ".", ""]
    if kept:
        ks = sorted(kept)
        head += [f"Kept from an earlier call: part{'s' if len(ks) > 1 else ''} " + ", ".join(NAMES[p] for p in ks)
                 + ", as the call that wrote them left them; its account follows.", ""]
        for ps, lines in kept_accounts:
            head += [f"{MARK}{','.join(map(str, sorted(ps)))} -->"] + lines + [""]
    left = [p for p in NAMES if p not in parts and p not in kept]
    if left:
        head += [f"Not in this call: part{'s' if len(left) > 1 else ''} " + ", ".join(NAMES[p] for p in left)
                 + f" (`cellsph-report --parts {','.join(map(str, left))}` runs and writes "
                 f"{'them' if len(left) > 1 else 'it'}).", ""]
    for p in sorted(set(parts) | set(kept)):
        if p in kept:
            body_p = kept[p]
            # keep the order 1..6: a kept part goes where its number puts it
            body = _insert_section(body, p, body_p)
    output.write_text("\n".join(head + body) + "\n")
    return missing


def _insert_section(body: list[str], part: int, section: list[str]) -> list[str]:
    """``body`` with ``section`` (lines starting '## <part>.') before the first section of a higher part."""
    for k, line in enumerate(body):
        if line.startswith("## ") and line[3:].split(".", 1)[0].isdigit() and int(line[3:].split(".", 1)[0]) > part:
            return body[:k] + section + body[k:]
    return body + section
