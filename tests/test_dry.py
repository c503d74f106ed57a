"""cellsph-dry and inputs/dry.lmp: a continuous drying path passes every state at the step its rates
give, ends on the target mass, and resumes from a restart file in either stage bit for bit."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cellsph.runs.dry import MARKS, read_marks
from cellsph.runs.states import read_final

BIN = Path(sys.executable).parent
M0 = 1000.0 * math.pi * 75e-6**2 * 100e-6
# a short path on the coarse cell: stage 1 in 5000 steps (40 Pa per step), the mass ramp in 4000,
# a hold of 1000; restart files at 3500 (stage 1) and 7000 (stage 2)
PATH_VARS = {"maxsteps": "2000", "dryprate": "40", "drysteps2": "4000", "dryhold": "1000",
             "restartevery": "3500", "dumpevery": "5000", "thermoevery": "5000"}


def _dry(out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [str(BIN / "cellsph-dry"), "--nw", "40", "--np", "1", "--out", str(out), "--no-figures"]
    for k, v in PATH_VARS.items():
        cmd += ["--var", k, v]
    return subprocess.run(cmd + list(extra), capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def path_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dry")
    proc = _dry(out)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    return out


def test_marks_at_the_steps_of_the_rates(path_run) -> None:
    marks = read_marks(path_run / "dry" / "marks.txt")
    assert [m["state"] for m in marks] == list(MARKS)
    # stage 1: P_T = 200 kPa - 40 Pa x step passes 150, 100, 50, 0 kPa at 1250, 2500, 3750, 5000
    for m, step, pt in zip(marks[:4], (1250, 2500, 3750, 5000), (150e3, 100e3, 50e3, 0.0)):
        assert int(m["step"]) == step and m["PT"] == pt and m["Pi"] == -pt
    # stage 2: the ramp from the turgor-0 mass X1 to 0.2 M0 is linear in the step; each mark is the
    # first step at or below its X/X0
    x1 = marks[3]["mass"] / M0
    for m, x in zip(marks[4:7], (0.8, 0.6, 0.4)):
        s = int(m["step"]) - 5000
        assert m["mass"] / M0 == pytest.approx(x1 + (0.2 - x1) * s / 4000, rel=1e-10)    # 12 digits printed
        assert m["mass"] / M0 <= x < x1 + (0.2 - x1) * (s - 1) / 4000
    assert int(marks[7]["step"]) == 9000 and marks[7]["mass"] == pytest.approx(0.2 * M0, rel=1e-12)
    assert int(marks[8]["step"]) == 10000 and marks[8]["mass"] == pytest.approx(0.2 * M0, rel=1e-12)
    # the last mark is the run's final.txt; the table has a row per mark, X/X0 of stage 2 by M0
    assert read_final(path_run / "dry" / "final.txt") == marks[-1]
    rows = (path_run / "dry" / "dry.csv").read_text().splitlines()
    assert len(rows) == 1 + len(MARKS) and rows[0].startswith("state,stage,X/X0")
    assert float(rows[8].split(",")[2]) == pytest.approx(0.2, rel=1e-12)
    for name in MARKS:
        assert (path_run / "dry" / f"mark_{name}.lammpstrj").is_file()


@pytest.fixture(scope="module")
def path_run_5000(tmp_path_factory) -> Path:
    """The same path with restart files every 5000 steps: restart.a falls on the end of stage 1 (step 5000)."""
    out = tmp_path_factory.mktemp("dry5000")
    proc = _dry(out, "--var", "restartevery", "5000")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    return out


@pytest.mark.parametrize("run,keep,step", [("path_run", "restart.a", 3500), ("path_run", "restart.b", 7000),
                                           ("path_run_5000", "restart.a", 5000)])
def test_resumed_path_repeats_the_whole_one(request, tmp_path, run: str, keep: str, step: int) -> None:
    """Interrupted after a restart file in stage 1 (turgor falling), at the end of stage 1 (the
    turgor_000 mark not yet written) or in stage 2 (mass ramp): the resumed path writes the same
    marks and final state, bit for bit."""
    from cellsph.runs.launch import restart_step

    path_run = request.getfixturevalue(run)
    assert restart_step(path_run / "dry" / keep) == step
    out = tmp_path / "out"
    shutil.copytree(path_run, out)
    dry = out / "dry"
    for name in ("restart.a", "restart.b"):
        if name != keep:
            (dry / name).unlink()
    for name in ("final.txt", "final.data", "final.lammpstrj", "wall_time.txt"):
        (dry / name).unlink()
    proc = _dry(out, *(("--var", "restartevery", "5000") if run == "path_run_5000" else ()))
    assert proc.returncode == 0 and "(resumed)" in proc.stdout, proc.stderr + proc.stdout
    assert (dry / "marks.txt").read_text() == (path_run / "dry" / "marks.txt").read_text()
    assert (dry / "final.lammpstrj").read_text() == (path_run / "dry" / "final.lammpstrj").read_text()


def test_other_settings_and_own_variables_are_errors(path_run, tmp_path) -> None:
    out = tmp_path / "out"
    shutil.copytree(path_run, out)
    again = _dry(out)
    assert again.returncode == 0 and "done earlier" in again.stdout
    other = _dry(out, "--var", "dryhold", "500")
    assert other.returncode == 2 and "dryhold=500" in other.stderr and "--fresh" in other.stderr
    own = _dry(out, "--var", "datafile", "x.data")
    assert own.returncode == 2 and "datafile" in own.stderr


def test_path_survives_a_violent_rate_on_two_ranks(path_run, tmp_path) -> None:
    """200 kPa in 2000 steps and the mass ramp in 3000, on 2 ranks with segments of 700 steps (many
    short runs, whose setups move atoms between the ranks): every mark, and the target mass."""
    from helpers import INPUTS, run_lmp

    fin = read_final(path_run / "fresh" / "final.txt")
    out = tmp_path / "violent"
    run_lmp(INPUTS / "dry.lmp", {"nw": 40, "datafile": path_run / "fresh" / "final.data", "start": "cold",
                                 "Zstart": repr(fin["Z"]), "hstart": repr(fin["h"]), "dryprate": 100,
                                 "drysteps2": 3000, "dryhold": 1000, "restartevery": 700, "outdir": out},
            nprocs=2)
    assert [m["state"] for m in read_marks(out / "marks.txt")] == list(MARKS)
    assert read_final(out / "final.txt")["mass"] == pytest.approx(0.2 * M0, rel=1e-12)


def test_path_goes_on_past_the_h_bound_of_a_segment(path_run, tmp_path) -> None:
    """hfollow's bound just above the hguard (hmaxmargin 1.0201 against 1.02): a segment whose h grows by
    0.01 % must stop at the guard and the next one re-bound, as in the state decks; a path deck without the
    guard stopped with the fix's ERROR (h exceeds the pair's hmax) where the cell grows."""
    from helpers import INPUTS, run_lmp

    fin = read_final(path_run / "fresh" / "final.txt")
    out = tmp_path / "guard"
    proc = run_lmp(INPUTS / "dry.lmp", {"nw": 40, "datafile": path_run / "fresh" / "final.data", "start": "cold",
                                        "Zstart": repr(fin["Z"]), "hstart": repr(fin["h"]), "dryprate": 100,
                                        "drysteps2": 3000, "dryhold": 1000, "restartevery": 700,
                                        "hmaxmargin": 1.0201, "outdir": out}, check=False)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert [m["state"] for m in read_marks(out / "marks.txt")] == list(MARKS)
    assert read_final(out / "final.txt")["mass"] == pytest.approx(0.2 * M0, rel=1e-12)


@pytest.mark.parametrize("var,value,expect", [("dryprate", "0", "dryprate = 0"),
                                              ("dryxend", "0.9", "dryxend = 0.9"),
                                              ("start", "stretched", "start = stretched")])
def test_bad_path_settings_are_errors(path_run, tmp_path, var: str, value: str, expect: str) -> None:
    from helpers import INPUTS, run_lmp

    fin = read_final(path_run / "fresh" / "final.txt")
    v = {"nw": 40, "datafile": path_run / "fresh" / "final.data", "start": "cold", "Zstart": repr(fin["Z"]),
         "hstart": repr(fin["h"]), "outdir": tmp_path / "bad", var: value}
    proc = run_lmp(INPUTS / "dry.lmp", v, check=False)
    assert proc.returncode != 0 and expect in proc.stdout, proc.stdout[-2000:]


def test_figures_of_a_finished_path(path_run, tmp_path) -> None:
    """Without --no-figures a finished path gets the state table's pictures and the analysis table,
    whose X/X0 column is the path's (the fresh state first, as the reference)."""
    out = tmp_path / "out"
    shutil.copytree(path_run, out)
    cmd = [str(BIN / "cellsph-dry"), "--nw", "40", "--np", "1", "--out", str(out)]
    for k, v in PATH_VARS.items():
        cmd += ["--var", k, v]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and "done earlier" in proc.stdout, proc.stderr + proc.stdout
    for name in ("states.png", "snapshots.png"):
        assert (out / "dry" / name).stat().st_size > 1000
    import csv
    with open(out / "dry" / "analysis_table.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["label"] for r in rows] == ["fresh"] + list(MARKS)
