"""Interrupted runs: a deck resumed from either restart file runs to its end and repeats the
uninterrupted run bit for bit; cellsph-run-states resumes an interrupted sweep to the same table."""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cellsph.runs.launch import newest_restart, restart_step
from cellsph.runs.states import loop_time
from helpers import INPUTS, run_lmp

BIN = Path(sys.executable).parent
FINAL_FILES = ("final.txt", "final.data", "final.lammpstrj")
IO = {"nw": 40, "restartevery": 2000, "dumpevery": 1000, "thermoevery": 1000}


def _deck(out: Path, state: str, **var) -> None:
    run_lmp(INPUTS / f"{state}.lmp", {**IO, "outdir": out, **var})


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("whole") / "fresh"
    _deck(out, "fresh", maxsteps=6000)
    return out


@pytest.mark.parametrize("which", ["a", "b"])
def test_deck_resumed_from_either_restart_repeats_the_whole_run(tmp_path, whole, which) -> None:
    part = tmp_path / "fresh"
    _deck(part, "fresh", maxsteps=5000)                # restarts at 2000 (a) and 4000 (b), stopped at 5000
    assert restart_step(part / "restart.a") == 2000 and restart_step(part / "restart.b") == 4000
    for f in FINAL_FILES:
        (part / f).unlink()
    _deck(part, "fresh", maxsteps=6000, restart=which)
    for f in FINAL_FILES:                               # every final file written, and the same
        assert (part / f).read_bytes() == (whole / f).read_bytes(), f


def _segments(log: Path) -> list[int]:
    """The steps of every run of a deck's log (LAMMPS' 'Loop time ... for N steps' lines)."""
    return [int(line.split()[8]) for line in log.read_text().splitlines() if line.startswith("Loop time")]


@pytest.mark.parametrize("which", ["a", "b"])
def test_stage2_run_stopped_by_the_h_guard_resumes_bit_for_bit(tmp_path, which) -> None:
    """A violent stage-2 start (from the built cell, start cold; n_w = 40, a 3000-step ramp): h rebounds by 5 % within a segment; the hguard of
    fix cellfluid/drying (hfollow yes) stops that run short of its neighbour bound, the next run re-bounds, and a
    run resumed from either restart file before that stop (2000, 4000) repeats all of it, bit for bit.
    With the point contacts (r0 = 1.15 x0): the decks' segment contacts, whose repulsion at a given distance
    is (1/1.15)^8 = 0.33 times theirs, let this 3 us ramp tear the wall ("Bond atoms missing" at step 4174)."""
    var = {"rampsteps": 3000, "start": "cold", "virtual": "yes", "r0fwratio": 1.15}
    whole, part = tmp_path / "whole", tmp_path / "part"
    _deck(whole, "moisture_060", maxsteps=8000, **var)
    runs = _segments(whole / "log.lammps")
    assert sum(runs) == 8000 and any(n % 2000 for n in runs[:-1]), runs     # some run stopped early
    _deck(part, "moisture_060", maxsteps=4000, **var)
    for f in FINAL_FILES:
        (part / f).unlink()
    _deck(part, "moisture_060", maxsteps=8000, restart=which, **var)
    for f in FINAL_FILES:
        assert (part / f).read_bytes() == (whole / f).read_bytes(), f


def _sweep(out: Path, maxsteps: int) -> subprocess.CompletedProcess:
    cmd = [str(BIN / "cellsph-run-states"), "--nw", "40", "--np", "1", "--states", "fresh,moisture_060",
           "--var", "maxsteps", str(maxsteps), "--var", "rampsteps", "3000", "--no-figures", "--out", str(out)]
    for k, v in IO.items():
        if k != "nw":
            cmd += ["--var", k, str(v)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def _table(path: Path) -> list[dict[str, str]]:
    rows = list(csv.DictReader(path.open()))
    for r in rows:
        r.pop("wall_time_s")                            # the one column that is a timing
    return rows


def test_interrupted_sweep_resumes_to_the_same_table(tmp_path) -> None:
    ref = _sweep(tmp_path / "ref", 6000)
    assert ref.returncode == 0, ref.stderr
    # an interruption at step 5000 of each state, the stage-2 one inside its mass ramp: the last
    # restart (4000) is lost with it, so each state resumes from 2000 with dump frames and
    # steady-state checks past that step on disk
    cut = tmp_path / "cut"
    assert _sweep(cut, 5000).returncode == 0
    for state in ("fresh", "moisture_060"):
        d = cut / state
        for f in (*FINAL_FILES, "wall_time.txt"):
            (d / f).unlink()
        (d / "restart.b").unlink()
        assert restart_step(newest_restart(d)) == 2000
    (cut / "states.csv").unlink()
    before = {s: loop_time((cut / s / "log.lammps").read_text()) for s in ("fresh", "moisture_060")}
    res = _sweep(cut, 6000)
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("resumed, 6000 steps") == 2
    assert _table(cut / "states.csv") == _table(tmp_path / "ref" / "states.csv")
    for state in ("fresh", "moisture_060"):
        # the state's wall time: the resuming call's (printed to 0.1 s) and the loop times of the
        # interrupted one, which its log holds
        call = float(re.search(rf"{state}\s+resumed, \d+ steps, .*?, ([0-9.]+) s:", res.stdout).group(1))
        wall = float((cut / state / "wall_time.txt").read_text())
        assert before[state] > 0.06 and wall == pytest.approx(call + before[state], abs=0.051), (state, wall, call)
        for f in (*FINAL_FILES, "dump.lammpstrj", "steady.txt"):
            assert (cut / state / f).read_bytes() == (tmp_path / "ref" / state / f).read_bytes(), (state, f)


def test_restart_step_of_a_file_that_is_not_a_restart(tmp_path) -> None:
    p = tmp_path / "restart.a"
    p.write_bytes(b"not a restart file")
    assert restart_step(p) is None
    assert restart_step(tmp_path / "missing") is None
