"""The study runs on the workflow engine (signac-flow): the same results as the deck run
directly, nothing recomputed, resume, the batch job's command, and the cluster dry run."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

from cellsph.runs import engine
from cellsph.runs.cache import Cache, data_file, make_run
from cellsph.runs.launch import newest_restart, restart_step, run_deck
from cellsph.studies import cases as S
from cellsph.studies.report import plan

BIN = Path(sys.executable).parent
IO = {"dumpevery": "200", "restartevery": "200"}


def test_engine_runs_equal_the_deck_run_directly(tmp_path) -> None:
    # two 1-rank runs side by side in signac-flow's pool and one 2-rank run after them; the
    # reference is the deck run by hand with the -var the scheduler before the engine gave it
    runs = [make_run("fresh", 40, 1, io=IO, maxsteps=600), make_run("fresh", 40, 1, io=IO, maxsteps=600, kb="2e-13"),
            make_run("fresh", 40, 2, io=IO, maxsteps=400)]
    cache = Cache(tmp_path / "cache")
    engine.run_all(cache, runs, jobs=2)
    for run in runs[:2]:
        ref = tmp_path / "ref" / run.key
        var = {"nw": str(run.nw), "datafile": str(data_file(run, tmp_path)), **dict(run.io), **run.vars}
        assert run_deck(run.deck, ref, var, run.nprocs).error is None
        assert (cache.dir(run) / "final.txt").read_bytes() == (ref / "final.txt").read_bytes()
    assert cache.result(runs[2]).ok
    # the records: one job per run, its state point the run's settings, readable by key
    assert len(cache.project) == 3
    for run in runs:
        job = cache.job(run)
        assert cache.run_of(job) == run and job.doc["key"] == run.key
        assert (cache.root / "keys" / run.key / "meta.json").is_file()
        meta = cache.meta(run)
        assert meta["model"] == cache.model and meta["commit"] == cache.commit and meta["machine"]
        assert meta["end_epoch"] >= meta["start_epoch"] and meta["calls"] == 1
    assert {r.key for r, _ in cache.records()} == {r.key for r in runs}


def test_interrupted_run_resumes_from_its_restart_file(tmp_path) -> None:
    run = make_run("fresh", 40, 1, io=IO, maxsteps=800, minsteps=10 ** 6)
    cache = Cache(tmp_path)
    engine.run_all(cache, [run], jobs=1)
    whole = cache.result(run).final
    # a call interrupted at step 600: no outcome, the record of the earlier call, the restart file of step 600
    d = cache.dir(run)
    (d / "final.txt").unlink()
    newest_restart(d).unlink()
    assert restart_step(newest_restart(d)) == 600 and not cache.done(run)
    engine.run_all(cache, [run], jobs=1)
    assert cache.done(run) and cache.result(run).final["step"] == 800 and cache.meta(run)["calls"] == 2
    for k in ("A", "D", "mass"):
        assert abs(cache.result(run).final[k] - whole[k]) <= 1e-6 * abs(whole[k])


def test_batch_job_command_makes_the_run(tmp_path) -> None:
    run = make_run("fresh", 40, 1, io=IO, maxsteps=200)
    cache = Cache(tmp_path)
    job = cache.register(run)
    # the command of the job script, in the cache directory as the script does
    proc = subprocess.run([sys.executable, "-m", "cellsph.runs.engine", "exec", "compute", job.id], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert cache.done(run) and cache.result(run).ok


def test_cluster_dry_run_writes_one_job_script_per_missing_run(tmp_path, capsys) -> None:
    # the full part 1 (1- and 2-rank runs) and a run long enough for more than the minimum wall time
    runs = list(dict.fromkeys(plan([1]).runs)) + [make_run("fresh", 160, 2, maxsteps=10 ** 7)]
    cache = Cache(tmp_path)
    n = engine.submit(cache, runs, "slurm", pretend=True)
    out = capsys.readouterr().out
    scripts = out.split("#!/bin/bash")[1:]
    assert n == len(runs) == len(scripts)
    by_id = {cache.job(r).id: r for r in runs}
    for script in scripts:
        jid = re.search(r"-m cellsph.runs.engine run -o compute -j ([0-9a-f]{32})", script).group(1)
        run = by_id[jid]
        assert f"#SBATCH --ntasks={run.nprocs}\n" in script and f"cd {tmp_path}" in script
        hours = S.walltime_hours(run)
        h, m, sec = map(int, re.search(r"#SBATCH -t (\d+):(\d\d):(\d\d)\n", script).groups())
        assert abs(3600 * h + 60 * m + sec - 3600 * hours) <= 1
    assert {r.nprocs for r in runs} == {1, 2} and any("#SBATCH -t 00:15:00" not in s for s in scripts)
    assert "Submit command: sbatch" in out
    # a run that is done gets no job; PBS scripts ask for the run's ranks too
    done = make_run("fresh", 40, 1, io=IO, maxsteps=200)
    engine.run_all(cache, [done], jobs=1)
    assert engine.submit(cache, [done], "slurm", pretend=True) == 0
    capsys.readouterr()
    assert engine.submit(cache, [make_run("fresh", 40, 2, maxsteps=100)], "pbs", pretend=True) == 1
    assert "#PBS" in capsys.readouterr().out


def test_report_submit_pretend_with_the_example_template(tmp_path) -> None:
    template = Path(__file__).resolve().parents[1] / "docs" / "cluster" / "slurm.sh"
    cmd = [str(BIN / "cellsph-report"), "--tiny", "--out", str(tmp_path), "--submit", "slurm", "--pretend",
           "--template", str(template)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    n = len(dict.fromkeys(plan([1, 2, 3], tiny=True).runs))
    assert proc.stdout.count("#!/bin/bash") == n and f"would submit {n} slurm jobs" in proc.stdout
    assert proc.stdout.count("#SBATCH --account=my_account") == n and "--ntasks=2" in proc.stdout
    # nothing was run
    assert not any((tmp_path / "workspace").glob("*/meta.json"))


def test_runs_of_a_cache_by_key_directory_are_adopted(tmp_path) -> None:
    run = make_run("fresh", 40, 1, io=IO, maxsteps=200)
    cache = Cache(tmp_path / "new")
    engine.run_all(cache, [run], jobs=1)
    # the layout before the engine: <cache>/<run.key>/ with the deck's output and meta.json
    old = tmp_path / "old"
    old.mkdir()
    shutil.copytree(cache.dir(run), old / run.key, ignore=shutil.ignore_patterns("signac_*"))
    adopted = Cache(old)
    assert not (old / run.key).exists() and adopted.done(run)
    assert (adopted.dir(run) / "final.txt").read_bytes() == (cache.dir(run) / "final.txt").read_bytes()
    assert adopted.job(run).doc["key"] == run.key and engine.submit(adopted, [run], pretend=True) == 0

