"""Cached, resumable runs of the state decks.

A :class:`Run` is one deck (``inputs/<deck>.lmp``) with ``-var`` overrides, a resolution, a
number of MPI ranks and the fluid-wall gap of its built cell.  The cache directory is a signac
project (:mod:`cellsph.runs.engine`): a run's results live in its job directory
``<cache>/workspace/<id>/`` (linked as ``<cache>/keys/<run.key>``): the deck's own output (``final.txt``, ``final.lammpstrj``,
``log.lammps`` ...) plus ``meta.json`` (the run, the commit and model hash it ran with, wall
and loop time, how many runs shared the machine).  A run is *done* when it has ``final.txt``
or ``error.txt`` (LAMMPS stopped it) and its ``meta.json`` carries the current model hash;
an interrupted run continues from its newer restart file.  The model hash covers every file
a result depends on (the decks, the data files, the plugin's sources, the builder), so a
rerun only computes what changed.

:func:`cellsph.runs.engine.run_all` runs the runs that are not done through signac-flow: runs on
one rank ``jobs`` at a time side by side, runs on more ranks and timings alone (they need the
cores); :func:`cellsph.runs.engine.submit` hands them to a cluster's batch scheduler.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import multiprocessing
import os
import platform
import re
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from .. import REPO_ROOT
from ..model.builder import CellSpec
from .launch import newest_restart, run_deck

#: the Table-1 cell the decks build (D0, Z0, rho0; its fresh fluid mass M0 = TABLE1.m0)
TABLE1 = CellSpec()
M0 = TABLE1.m0
#: the builder's default fluid-wall gap eps0/x0 (the shipped cells)
EPS0_DEFAULT = TABLE1.eps_ratio
#: files whose content decides a run's result
MODEL_GLOBS = ("inputs/*.lmp", "inputs/data/*.data", "lammps-plugin/*.cpp", "lammps-plugin/*.h",
               "analysis/cellsph/model/builder.py")
#: -var names that only change what is written, not the result (kept out of the key)
IO_VARS = ("dumpevery", "restartevery", "thermoevery")


def files_hash(globs: tuple[str, ...], root: Path = REPO_ROOT) -> str:
    """SHA-256 (16 hex digits) over the names and contents of the files ``globs`` match in ``root``."""
    h = hashlib.sha256()
    for pattern in globs:
        for p in sorted(root.glob(pattern)):
            h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def model_hash(root: Path = REPO_ROOT) -> str:
    """The hash of the model files (``MODEL_GLOBS``)."""
    return files_hash(MODEL_GLOBS, root)


def git_commit(root: Path = REPO_ROOT) -> str:
    """The checked-out commit (short hash, '+dirty' when the model files have local edits)."""
    try:
        c = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                           text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "inputs", "lammps-plugin",
                                "analysis/cellsph/model/builder.py"], cwd=root, capture_output=True, text=True).stdout
        return c + ("+dirty" if dirty.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine() -> str:
    """One line naming the machine: host, cores, CPU model."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()}, {os.cpu_count()} cores, {cpu}"


@dataclass(frozen=True)
class Run:
    """One run of a state deck."""

    deck: str                                   #: inputs/<deck>.lmp
    nw: int = 100                               #: wall particles (n_f from the builder)
    nprocs: int = 1                             #: MPI ranks
    var: tuple[tuple[str, str], ...] = ()       #: -var overrides that change the result
    eps0: float = EPS0_DEFAULT                  #: eps0/x0 of the built cell
    io: tuple[tuple[str, str], ...] = field(default=(), compare=False)  #: output-only -var
    alone: bool = False                         #: a timing: run with nothing else on the machine

    @property
    def key(self) -> str:
        """Directory name: readable, one-to-one with the run's result-changing settings."""
        parts = [self.deck, f"nw{self.nw}", f"np{self.nprocs}"]
        if self.eps0 != EPS0_DEFAULT:
            parts.append(f"eps{self.eps0:g}")
        parts += [f"{k}{v}" for k, v in sorted(self.var)]
        if self.alone:
            parts.append("alone")
        return re.sub(r"[^A-Za-z0-9.+-]", "_", "-".join(parts))

    @property
    def vars(self) -> dict[str, str]:
        return dict(self.var)

    @property
    def xfrac(self) -> float | None:
        """The stage-2 target mass fraction, None for a stage-1 deck."""
        if "xfrac" in self.vars:
            return float(self.vars["xfrac"])
        m = re.fullmatch(r"moisture_(\d\d\d)", self.deck)
        return int(m.group(1)) / 100.0 if m else None

    def with_(self, **changes) -> "Run":
        """A copy with some fields changed; ``var`` entries given as a dict are merged."""
        var = changes.pop("var", None)
        if isinstance(var, dict):
            merged = dict(self.var)
            merged.update({k: str(v) for k, v in var.items()})
            changes["var"] = tuple(sorted(merged.items()))
        elif var is not None:
            changes["var"] = var
        return Run(**{**self.__dict__, **changes})


def make_run(deck: str, nw: int = 100, nprocs: int = 1, eps0: float = EPS0_DEFAULT,
             io: dict[str, str] | None = None, alone: bool = False, **var: object) -> Run:
    """A :class:`Run` with ``var`` given as keywords (values turned into deck text)."""
    return Run(deck, nw, nprocs, tuple(sorted((k, str(v)) for k, v in var.items())), eps0,
               tuple(sorted((io or {}).items())), alone)


def data_file(run: Run, cache: Path) -> Path:
    """The cell of a run: the shipped one when it exists for the default gap, else built in ``cache``."""
    from ..model.builder import CellSpec, build_cell, cell_data_file, write_data

    if run.eps0 == EPS0_DEFAULT:
        return cell_data_file(run.nw, cache)
    path = cache / f"cell_nw{run.nw}_eps{run.eps0:g}.data"
    if not path.is_file():
        write_data(build_cell(CellSpec(n_w=run.nw, eps_ratio=run.eps0, jitter=0.01)), path)
    return path


def n_fluid(datafile: Path) -> int:
    """n_f from a built data file's title line."""
    m = re.search(r"n_f=(\d+)", datafile.read_text().splitlines()[0])
    return int(m.group(1)) if m else -1


def statepoint(run: Run) -> dict:
    """A run's signac state point: its result-changing settings (what its key spells)."""
    return {"deck": run.deck, "nw": run.nw, "nprocs": run.nprocs, "var": run.vars, "eps0": run.eps0,
            "alone": run.alone}


#: files signac keeps in a job directory (never removed with a stale run's output)
SIGNAC_FILES = ("signac_statepoint.json", "signac_job_document.json")


class Cache:
    """The directory of cached runs (a signac project)."""

    def __init__(self, root: Path, model: str | None = None, progress: bool = False,
                 report_done: bool = False):
        import signac

        from .engine import project_of

        self.root = Path(root).resolve()
        self.root.mkdir(parents=True, exist_ok=True)
        signac.init_project(str(self.root))
        self.project = project_of(self)   #: the signac-flow project of the cache directory
        self._adopt_key_directories()
        self.model = model or model_hash()
        self.commit = git_commit()
        self.progress = progress          #: live progress of each run (cellsph.launch.SteadyProgress)
        self.report_done = report_done    #: print a line when a run is done

    def _adopt_key_directories(self) -> None:
        """Move runs of a cache made before it was a signac project (``<cache>/<run.key>/``) into
        their job directories, so that they count as done (or resume) instead of being made again."""
        for meta_path in self.root.glob("*/meta.json"):
            d = meta_path.parent
            if d.is_symlink() or d.name in ("workspace", "keys"):
                continue
            r = json.loads(meta_path.read_text()).get("run", {})
            try:
                run = Run(r["deck"], int(r["nw"]), int(r["nprocs"]), tuple(sorted(r["var"].items())),
                          float(r["eps0"]), alone=d.name.endswith("-alone"))
            except (KeyError, TypeError, ValueError, AttributeError):
                continue
            job = self.job(run)
            if run.key == d.name and not Path(job.path).exists():
                Path(job.path).parent.mkdir(parents=True, exist_ok=True)
                shutil.move(str(d), job.path)
                self.register(run)

    def job(self, run: Run):
        return self.project.open_job(statepoint(run))

    def dir(self, run: Run) -> Path:
        return Path(self.job(run).path)

    def register(self, run: Run):
        """The run's job, created with its output cadence (job document) and its key link."""
        job = self.job(run)
        job.init()
        if job.doc.get("io") != dict(run.io):
            job.doc["io"] = dict(run.io)
        job.doc.setdefault("key", run.key)
        link = self.root / "keys" / run.key
        if not link.is_symlink():
            link.parent.mkdir(exist_ok=True)
            link.symlink_to(Path("..") / "workspace" / job.id)
        return job

    def run_of(self, job) -> Run:
        """The run of a job of this cache."""
        sp = job.cached_statepoint
        return Run(sp["deck"], int(sp["nw"]), int(sp["nprocs"]), tuple(sorted(dict(sp["var"]).items())),
                   float(sp["eps0"]), tuple(sorted(dict(job.doc.get("io", {})).items())), bool(sp["alone"]))

    def meta(self, run: Run) -> dict:
        p = self.dir(run) / "meta.json"
        return json.loads(p.read_text()) if p.is_file() else {}

    def done(self, run: Run) -> bool:
        d = self.dir(run)
        finished = (d / "final.txt").is_file() or (d / "error.txt").is_file()
        return finished and self.meta(run).get("model") == self.model

    def _clear_stale(self, run: Run) -> None:
        """Remove a run made with other model files (its restart files would mislead a resume)."""
        d = self.dir(run)
        m = self.meta(run)
        if d.is_dir() and m and m.get("model") != self.model:
            for p in d.iterdir():
                if p.name not in SIGNAC_FILES:
                    p.unlink()

    def execute(self, run: Run, wait: bool = True) -> bool:
        """Run (or resume) one run into its directory; records meta.json.  A run another process
        is making (its lock file is held) is not run twice: waited for, or with ``wait`` False
        left alone (returns False)."""
        if self.done(run):
            return True
        self.register(run)
        with open(self.dir(run) / ".lock", "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
            except BlockingIOError:
                return False
            if not self.done(run):
                self._execute(run)
        return True

    def _execute(self, run: Run) -> None:
        self._clear_stale(run)
        d = self.dir(run)
        d.mkdir(parents=True, exist_ok=True)
        for p in (d / "final.txt", d / "error.txt"):
            p.unlink(missing_ok=True)
        inherited = {}
        if newest_restart(d) is None:
            inherited = self._extend(run)
            if inherited.get("copied"):
                return
        datafile = data_file(run, self.root)
        var = {"nw": str(run.nw), "datafile": str(datafile)}
        var.update(dict(run.io))
        var.update(run.vars)
        resuming = newest_restart(d) is not None
        # one-rank runs hold the cache's machine lock shared; timings and multi-rank runs (which
        # need every core) hold it alone, so they never share the machine with another run of
        # this or another report command.  In a batch job the scheduler gives the run its cores.
        batch = any(v in os.environ for v in ("SLURM_JOB_ID", "PBS_JOBID"))
        with open(self.root / ".machine", "w") as mlock:
            if not batch:
                fcntl.flock(mlock, fcntl.LOCK_EX if run.alone or run.nprocs > 1 else fcntl.LOCK_SH)
            worker = multiprocessing.current_process()._identity      # (k,) in a pool's k-th worker
            res = run_deck(run.deck, d, var, run.nprocs, progress=run.key if self.progress else None,
                           position=worker[0] - 1 if worker else 0)
        wall = res.wall_s
        old = self.meta(run) if resuming and not inherited else inherited
        if res.error is not None:
            (d / "error.txt").write_text(res.error + "\n")
        meta = {"run": {"deck": run.deck, "nw": run.nw, "nprocs": run.nprocs, "var": run.vars, "eps0": run.eps0},
                **({"extended_from": old["extended_from"]} if "extended_from" in old else {}),
                "model": self.model, "commit": self.commit, "machine": machine(),
                "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
                "start_epoch": time.time() - wall, "end_epoch": time.time(),
                "wall_s": wall + float(old.get("wall_s", 0.0)), "calls": int(old.get("calls", 0)) + 1,
                "loop_s": loop_time(d / "log.lammps"), "n_f": n_fluid(datafile)}
        (d / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")

    def _predecessor(self, run: Run) -> Run | None:
        """The done run with the same settings but a shorter guard (the longest such), if any."""
        steps = int(run.vars.get("maxsteps", 0))
        mine = dict(run.vars)
        mine.pop("maxsteps", None)
        best, best_steps = None, 0
        twins = {k: v for k, v in statepoint(run).items() if k != "var"}
        for job in self.project.find_jobs(twins):
            pre = self.run_of(job)
            var = dict(pre.vars)
            prev = int(var.pop("maxsteps", 0))
            if var == mine and best_steps < prev < steps and self.done(pre) and self.result(pre).ok:
                best, best_steps = pre, prev
        return best

    def _extend(self, run: Run) -> dict:
        """Start a run from its predecessor with a shorter guard: a steady predecessor is the result
        (the guard never acted), one stopped by its guard continues from its last restart file.
        Returns the predecessor's meta (with 'copied' when nothing is left to run), or {}."""
        pre = self._predecessor(run)
        if pre is None:
            return {}
        src, d = self.dir(pre), self.dir(run)
        from .states import read_final

        f = read_final(src / "final.txt")
        last = newest_restart(src)
        meta = dict(self.meta(pre))
        if f.get("steady") == 1:
            names = [p.name for p in src.iterdir() if p.name not in ("meta.json", ".lock") + SIGNAC_FILES]
        elif last is not None:
            names = [last.name, "log.lammps", "steady.txt", "dump.lammpstrj"]
        else:
            return {}
        for name in names:
            if (src / name).is_file():
                shutil.copy2(src / name, d / name)
        meta["extended_from"] = pre.key
        if f.get("steady") == 1:
            meta.update(copied=True, run={**meta["run"], "var": run.vars})
            (d / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")
        return meta

    def records(self) -> Iterator[tuple[Run, dict]]:
        """(run, meta.json) of every job of the cache that has run."""
        for job in self.project:
            p = Path(job.path) / "meta.json"
            if p.is_file():
                yield self.run_of(job), json.loads(p.read_text())

    def result(self, run: Run) -> "Result":
        return Result(run, self.dir(run), self.meta(run), self.root)


def loop_time(log: Path) -> float:
    """Sum of LAMMPS' loop times in a log (every call of a resumed run appends to it) (s)."""
    if not log.is_file():
        return math.nan
    return sum(float(t) for t in re.findall(r"Loop time of ([0-9.eE+-]+) on", log.read_text()))


@dataclass
class Result:
    """What one cached run produced."""

    run: Run
    dir: Path
    meta: dict
    root: Path          #: the cache directory (where built cells are kept)

    @property
    def ok(self) -> bool:
        return (self.dir / "final.txt").is_file()

    @property
    def error(self) -> str:
        p = self.dir / "error.txt"
        return p.read_text().strip() if p.is_file() else ""

    @property
    def final(self) -> dict[str, float | str]:
        from .states import read_final

        return read_final(self.dir / "final.txt")

    @property
    def dump(self) -> Path:
        return self.dir / "final.lammpstrj"

    @property
    def data(self) -> Path:
        return data_file(self.run, self.root)

    @property
    def loop_s(self) -> float:
        return float(self.meta.get("loop_s", math.nan))

    def last_step(self) -> int:
        """The last thermo step in the log (a failed run's progress)."""
        log = self.dir / "log.lammps"
        steps = re.findall(r"^\s*(\d+)\s+[-0-9.eE+]+\s", log.read_text(), re.M) if log.is_file() else []
        return int(steps[-1]) if steps else 0
