"""``cellsph-report``: run the studies (cached) and write ``docs/results/report.md``.

    cellsph-report [--out runs/report] [-o docs/results/report.md] [--jobs 2] [--parts 1,2,3,4,5,6]
                   [--no-run] [--tiny] [--submit slurm|pbs [--pretend] [--template FILE] [--flag F]]

Part 1 (speed against error), part 2 (hard cases) and part 3 (the paper's sensitivity
studies) are defined in :mod:`cellsph.studies.cases`; their runs are jobs of the signac-flow
project :mod:`cellsph.runs.engine` (cached in ``--out``, resumable, one-rank runs ``--jobs``
side by side).  Part 4 (a tissue of cells, :mod:`cellsph.studies.part4`) runs its sweeps with
``cellsph-run-states`` in ``--out``/tissue/ (resumable by the runner) after the other parts' runs,
then its benchmark alone.  Part 5 (:mod:`cellsph.studies.part5`) runs nothing: it reads the
contact variants' table of ``cellsph-contact`` and the peel test's of ``cellsph-peel``; part 6
(:mod:`cellsph.studies.part6`) neither: it reads the main job's, the cold-started long runs' and the
benchmark's tables.  A call of some parts into an existing report keeps the other parts'
sections.  ``--submit`` hands the missing runs to a cluster's batch scheduler instead,
one job per run with its ranks and wall time (``--pretend``: print the job scripts); a later
call without ``--submit`` finds them done and writes the report.  The report and its figures are written next to ``-o``.  ``--tiny`` runs a miniature
of every study (n_w = 40, a few thousand steps) for the CI test: the numbers then mean
nothing, the commands are exercised.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from .. import REPO_ROOT
from . import cases as S
from ..runs.cache import Cache, Run


def plan(parts: Sequence[int], tiny: bool = False) -> S.Plan:
    """The runs of the requested parts (and, for tiny, the miniature settings)."""
    if tiny:
        guard = 3000
        dt1 = S.deck_dt({"nw": "40"}, stage=1)
        p1 = S.part1_points(resolutions=(40,), h0=(S.param("h0ratio"), 1.45), eps0=(S.EPS0_DEFAULT, 0.5),
                            dts=(dt1,), nw=40, guard=guard * dt1)
        hard = (S.Case("tiny_lp_x100", "fresh", "n_w = 40, L_p x 100 (explicit)", {"Lp": S.times("Lp", 100)}, None, 40),
                S.Case("tiny_jump", "moisture_020", "n_w = 40, X/X0 = 0.2 at once", {"rampsteps": "1", "start": "cold"}, 0.2,
                       40))
        hard_guard = guard * dt1
        states = (("fresh", None), ("moisture_020", 0.2))
        stage1 = {"tol": "1e-4", "maxsteps": str(guard), "minsteps": "1000", "check": "500"}
        stage2 = {"tol": "1e-4", "maxsteps": str(guard), "rampsteps": "2000", "minsteps": "1000", "check": "500"}
        studies = tuple(S.Study(st.name, st.title, st.figures,
                                tuple(S.Variant(v.label, v.value, v.var, 40, v.base)
                                      for v in [next(u for u in st.variants if u.base),
                                                next(u for u in st.variants if not u.base)]),
                                st.paper) for st in S.STUDIES[:-1])
    else:
        p1, hard, hard_guard = tuple(S.part1_points()), S.HARD_CASES, 7e-4
        states, stage1, stage2, studies = S.SENS_STATES, S.SENS_STAGE1, S.SENS_STAGE2, S.STUDIES
    runs: list[Run] = []
    bench = tuple(S.bench(n, p, 2000 if tiny else S.BENCH_STEPS) for n in ((40,) if tiny else S.RESOLUTIONS)
                  for p in (1, 2))
    if 1 in parts:
        runs += [p.run for p in p1] + list(bench)
    if 2 in parts:
        runs += [c.run(hard_guard) for c in hard]
    if 3 in parts:
        runs += [r for st in studies for v in st.variants for _, _, r in st.runs(v, states, stage1, stage2)]
    return S.Plan(tuple(p1), bench, tuple(hard), hard_guard, studies, states, dict(stage1), dict(stage2),
                  tuple(runs), tiny)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="cellsph-report", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/report", help="cache of the runs (default %(default)s)")
    ap.add_argument("-o", "--output", default="docs/results/report.md", help="the report (default %(default)s)")
    ap.add_argument("--jobs", type=int, default=2, help="one-rank runs side by side (default %(default)s)")
    ap.add_argument("--parts", default="1,2,3,4,5,6", help="comma-separated parts to run and report (default %(default)s)")
    ap.add_argument("--no-run", action="store_true", help="report the cached runs only; list the missing ones")
    ap.add_argument("--run-only", action="store_true", help="make the runs, write no report")
    ap.add_argument("--tiny", action="store_true", help="a miniature of every study (CI)")
    ap.add_argument("--quiet", action="store_true", help="no live progress inside a run (on a terminal a bar per run; "
                    "otherwise a line per minute with the step, the steady-state distance and the time left)")
    ap.add_argument("--submit", choices=("slurm", "pbs"), help="submit the missing runs to this batch scheduler "
                    "(one job per run), write no report")
    ap.add_argument("--pretend", action="store_true", help="with --submit: print the job scripts, submit nothing")
    ap.add_argument("--template", type=Path, help="with --submit: job-script template (Jinja, extends signac-flow's "
                    "slurm.sh or pbs.sh; example docs/cluster/slurm.sh)")
    ap.add_argument("--flag", action="append", default=[], help="with --submit: an option for sbatch/qsub (repeatable)")
    ns = ap.parse_args(argv)
    try:
        parts = sorted({int(p) for p in ns.parts.split(",")})
    except ValueError:
        print(f"cellsph-report: error: --parts {ns.parts!r} is not a list of 1, 2, 3, 4, 5, 6", file=sys.stderr)
        return 2
    if not parts or any(p not in (1, 2, 3, 4, 5, 6) for p in parts):
        print(f"cellsph-report: error: --parts {ns.parts!r}: parts are 1, 2, 3, 4, 5 and 6", file=sys.stderr)
        return 2
    if ns.jobs < 1:
        print(f"cellsph-report: error: --jobs {ns.jobs} must be >= 1", file=sys.stderr)
        return 2
    out = Path(ns.out) if Path(ns.out).is_absolute() else REPO_ROOT / ns.out
    from ..runs import engine

    cache = Cache(out, progress=not ns.quiet, report_done=True)
    p = plan(parts, ns.tiny)
    t0 = time.perf_counter()
    todo = [r for r in dict.fromkeys(p.runs) if not cache.done(r)]
    print(f"cellsph-report: {len(p.runs)} runs, {len(todo)} to compute, cache {out}", flush=True)
    if ns.submit:
        n = engine.submit(cache, p.runs, ns.submit, ns.pretend, ns.template, ns.flag)
        if 4 in parts:
            print("cellsph-report: part 4's tissue sweeps are not submitted: each is one cellsph-run-states call "
                  "(run `cellsph-report --parts 4` in a job of its own)", flush=True)
        print(f"cellsph-report: {'would submit' if ns.pretend else 'submitted'} {n} {ns.submit} jobs; "
              "run cellsph-report again (without --submit) when they are done", flush=True)
        return 0
    if not ns.no_run:
        engine.run_all(cache, p.runs, ns.jobs)
        if 4 in parts:
            from . import part4
            part4.run(out, ns.tiny)
    t_run = time.perf_counter() - t0
    if ns.run_only:
        print(f"cellsph-report: runs done in {t_run:.0f} s")
        return 0
    from .write import write_report

    missing = write_report(cache, p, parts, Path(ns.output), t_run, out)
    print(f"cellsph-report: wrote {ns.output} ({t_run:.0f} s of runs this call"
          f"{f'; {missing} runs missing' if missing else ''})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
