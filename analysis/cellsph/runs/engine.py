"""The study runs as a signac-flow project: local by default, a batch scheduler on a cluster.

The cache directory of :class:`cellsph.runs.cache.Cache` is a signac project: one job per
:class:`~cellsph.runs.cache.Run` (its state point = the run's result-changing settings,
its directory ``workspace/<id>/``, a readable link ``keys/<run.key>``).  The one operation,
``compute``, makes (or resumes) the run; its post-condition is the cache's *done* (``final.txt``
or ``error.txt`` and a ``meta.json`` of the current model hash), so signac-flow runs only what
is missing or stale.  Its directives are the run's resources: ``np`` = the run's MPI ranks,
``walltime`` = the estimate of :func:`cellsph.studies.cases.walltime_hours`.

* :func:`run_all`: local execution.  One-rank runs ``jobs`` side by side (signac-flow's
  process pool), then the multi-rank runs and the timings (``Run.alone``) one at a time.
* :func:`submit`: one batch job per missing run through signac-flow's SLURM or PBS
  environment (``pretend``: print the job scripts instead of submitting them).  A job runs
  ``python -m cellsph.runs.engine run -o compute -j <id>`` in the cache directory.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from pathlib import Path
from typing import Iterable

from flow import FlowProject
from flow.environment import DefaultPBSEnvironment, DefaultSlurmEnvironment

from .cache import Cache, Run


def _no_template_package_warning(record: logging.LogRecord) -> bool:
    # the dry-run environments below are defined here, and signac-flow looks for job-script
    # templates next to every environment's module; there are none here, which is fine
    return not record.getMessage().startswith("Unable to load template from package")


logging.getLogger("flow.project").addFilter(_no_template_package_warning)


class _DryRun:
    """A scheduler environment for a dry run (``pretend``): the queue is not asked which runs
    are queued, so every missing run gets its script, also where there is no queue command."""

    @classmethod
    def is_present(cls) -> bool:          # never picked by signac-flow's environment detection
        return False

    @classmethod
    def get_scheduler(cls):
        scheduler = super().get_scheduler()
        scheduler.jobs = lambda: iter(())
        return scheduler


class _DrySlurm(_DryRun, DefaultSlurmEnvironment):
    pass


class _DryPBS(_DryRun, DefaultPBSEnvironment):
    pass


#: the schedulers ``submit`` knows, by name: (environment, its dry run)
SCHEDULERS = {"slurm": (DefaultSlurmEnvironment, _DrySlurm), "pbs": (DefaultPBSEnvironment, _DryPBS)}


class StudyProject(FlowProject):
    """The cache directory as a signac-flow project; ``cache`` is the :class:`Cache` it serves."""

    cache: Cache | None = None

    def the_cache(self) -> Cache:
        if self.cache is None:              # a batch job: the current model files decide
            self.cache = Cache(Path(self.path))
        return self.cache


def _run(job) -> Run:
    return job.project.the_cache().run_of(job)


def _walltime(job) -> float:
    from ..studies.cases import walltime_hours

    return walltime_hours(_run(job))


@StudyProject.post(lambda job: job.project.the_cache().done(_run(job)))
@StudyProject.operation(directives={"np": lambda job: int(job.cached_statepoint["nprocs"]),
                                    "walltime": _walltime})
def compute(job) -> None:
    """Make or resume the run of ``job``."""
    cache = job.project.the_cache()
    run = cache.run_of(job)
    t0 = time.perf_counter()
    cache.execute(run)
    if cache.report_done:
        print(f"done {run.key} ({time.perf_counter() - t0:.0f} s)", flush=True)


def project_of(cache: Cache, environment=None) -> StudyProject:
    """The signac-flow project of ``cache`` (its jobs are the cache's runs)."""
    p = StudyProject(path=str(cache.root), environment=environment,
                     entrypoint={"executable": sys.executable, "path": "-m cellsph.runs.engine"})
    p.cache = cache
    return p


def run_all(cache: Cache, runs: Iterable[Run], jobs: int = 2) -> None:
    """Run every run of ``runs`` that is not done: one-rank runs ``jobs`` side by side in the given
    order, then the multi-rank runs and the timings (``alone``) one at a time.  A run's own lock
    keeps two report commands from making it twice; the cache's machine lock keeps a timing
    or a multi-rank run alone on the machine also against another command."""
    runs = list(dict.fromkeys(runs))
    todo = [r for r in runs if not cache.done(r)]
    project = cache.project
    serial = [r for r in todo if r.nprocs > 1 or r.alone]
    side = [r for r in todo if r not in serial]
    for group, np in ((side, jobs), (serial, 1)):
        if not group:
            continue
        sel = [cache.register(r) for r in group]
        order = {j.id: i for i, j in enumerate(sel)}
        project.run(jobs=sel, names=["compute"], np=np if np > 1 else None,
                    order=lambda op: order[op._jobs[0].id])


def submit(cache: Cache, runs: Iterable[Run], scheduler: str = "slurm", pretend: bool = False,
           template: Path | None = None, flags: list[str] | None = None) -> int:
    """Submit one batch job per run that is not done; returns the number of runs submitted.
    ``template``: a job-script template (Jinja, extending signac-flow's ``slurm.sh`` or
    ``pbs.sh``) installed as the project's ``templates/script.sh``."""
    todo = [r for r in dict.fromkeys(runs) if not cache.done(r)]
    if template is not None:
        dest = cache.root / "templates" / "script.sh"
        dest.parent.mkdir(exist_ok=True)
        dest.write_text(Path(template).read_text())
    project = project_of(cache, SCHEDULERS[scheduler][bool(pretend)])
    sel = [project.open_job(id=cache.register(r).id) for r in todo]
    if sel:
        project.submit(jobs=sel, names=["compute"], pretend=pretend, flags=list(flags or []))
    return len(sel)


def main() -> None:
    """A batch job's entry point: the signac-flow command line of the project in the current directory."""
    StudyProject.get_project(os.getcwd()).main()


if __name__ == "__main__":
    # the operations of the imported module (not of a second copy run as __main__)
    from cellsph.runs.engine import main as _main
    _main()
