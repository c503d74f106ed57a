"""The study campaign (cache, keys, scheduling) and the report command.

The tiny report runs a miniature of every study (n_w = 40, a few thousand steps) so that the
commands cannot rot; the report's helpers are checked on numbers that could be wrong.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cellsph.studies import cases as S
from cellsph.runs.cache import Cache, Run, make_run, model_hash
from cellsph.runs.engine import run_all
from cellsph.measure.io import Frame
from cellsph.measure.cell import detached_fraction
from cellsph.studies.part1 import grid_neighbours, timing_breakdown
from cellsph.studies.part3 import trend

BIN = Path(sys.executable).parent


def test_run_keys_are_one_to_one_with_result_settings() -> None:
    a = make_run("fresh", 40, 1, io={"dumpevery": "10"}, maxsteps=100, kb="1e-13")
    b = make_run("fresh", 40, 1, io={"dumpevery": "99"}, kb="1e-13", maxsteps=100)
    assert a == b and a.key == b.key                       # output cadence is not part of a result
    others = [make_run("fresh", 40, 2, maxsteps=100, kb="1e-13"), make_run("fresh", 60, 1, maxsteps=100, kb="1e-13"),
              make_run("fresh", 40, 1, 0.2, maxsteps=100, kb="1e-13"), make_run("fresh", 40, 1, maxsteps=100),
              make_run("fresh", 40, 1, alone=True, maxsteps=100, kb="1e-13"),
              make_run("turgor_100", 40, 1, maxsteps=100, kb="1e-13")]
    keys = {r.key for r in others} | {a.key}
    assert len(keys) == len(others) + 1
    assert make_run("moisture_040").xfrac == 0.4 and make_run("moisture_020", xfrac=0.1).xfrac == 0.1
    assert make_run("fresh").xfrac is None


def test_every_study_run_is_distinct_and_the_base_is_shared() -> None:
    runs = [r for st in S.STUDIES for v in st.variants for _, _, r in st.runs(v)]
    # five studies share one Table-1 variant: 6 states x (3 + 4 + 4 + 4 + 6 + 1) variants
    assert len(set(runs)) == len(S.SENS_STATES) * (3 + 4 + 4 + 4 + 6 + 1)
    f0a = {v.label: v.var for v in S.STUDIES[1].variants}
    assert f0a["10 f0_a"] == {"f0a": "2e-11"} and f0a["0.01 f0_a"] == {"f0a": "2e-14"}
    assert {v.var.get("G") for v in S.STUDIES[3].variants} == {None, "3.6e+07", "7.2e+07", "1.08e+08", "1.44e+08"}


def test_grid_neighbour_count() -> None:
    # square grid nodes closer than 2h to a node: h = x0 -> radius 2: 4 at 1, 4 at sqrt 2 (2 itself excluded)
    assert grid_neighbours(1.0) == 8
    # the paper's h0/x0 = 1.3 (radius 2.6): + 8 at sqrt 5 + 4 at 2 = 20, as for 1.2 and 1.4 (sqrt 8 > 2.8)
    assert grid_neighbours(1.3) == grid_neighbours(1.2) == grid_neighbours(1.4) == 20
    brute = sum(1 for i in range(-5, 6) for j in range(-5, 6) if 0 < math.hypot(i, j) < 2.9)
    assert grid_neighbours(1.45) == brute == 24
    assert grid_neighbours(1.1) == 12


def test_timing_breakdown_parses_lammps_table(tmp_path) -> None:
    log = tmp_path / "log.lammps"
    log.write_text("""Loop time of 1.5 on 2 procs for 100 steps with 900 atoms

MPI task timing breakdown:
Section |  min time  |  avg time  |  max time  |%varavg| %total
---------------------------------------------------------------
Pair    | 0.3        | 0.31       | 0.32       |   1.0 | 21.00
Bond    | 0.4        | 0.44       | 0.45       |   1.0 | 29.50
Neigh   | 0.01       | 0.01       | 0.01       |   0.0 |  0.70
Comm    | 0.1        | 0.1        | 0.1        |   0.0 |  7.00
Output  | 0.001      | 0.001      | 0.001      |   0.0 |  0.10
Modify  | 0.5        | 0.5        | 0.5        |   0.0 | 34.00
Other   |            | 0.1        |            |       |  7.70
""")
    tb = timing_breakdown(log)
    assert tb["Pair"] == 21.0 and tb["Bond"] == 29.5 and tb["Modify"] == 34.0 and tb["Other"] == 7.7
    assert timing_breakdown(tmp_path / "missing.lammps") == {}


def test_trend_sign() -> None:
    st = S.STUDIES[2]   # k_b: values 0.01 .. 100
    up = {v.label: {"moisture_020": {"A": v.value}} for v in st.variants}
    down = {v.label: {"moisture_020": {"A": -v.value}} for v in st.variants}
    assert trend(up, st, "moisture_020", "A") == pytest.approx(1.0)
    assert trend(down, st, "moisture_020", "A") == pytest.approx(-1.0)
    assert math.isnan(trend({}, st, "moisture_020", "A"))


def test_detached_fraction() -> None:
    wall = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    fluid = np.array([[0.8, 0.0], [0.0, 0.75]])
    xy = np.vstack([fluid, wall])
    fr = Frame(step=0, ids=np.arange(1, 7), types=np.array([1, 1, 2, 2, 2, 2]), xy=xy, vxy=None, mass=None, rho=None,
               pressure=None, box=np.array([10.0, 10.0]), periodic=(False, False))
    # wall 1 is 0.2 from fluid, wall 2 is 0.25; the others >= 1.06
    assert detached_fraction(fr, 0.22) == 0.75
    assert detached_fraction(fr, 0.3) == 0.5
    assert detached_fraction(fr, 2.0) == 0.0


def test_cache_reuses_runs_and_reruns_stale_ones(tmp_path) -> None:
    run = make_run("fresh", 40, 1, io={"dumpevery": "200", "restartevery": "1000"}, maxsteps=200)
    cache = Cache(tmp_path)
    assert cache.model == model_hash()
    run_all(cache, [run], jobs=1)
    meta = json.loads((cache.dir(run) / "meta.json").read_text())
    assert meta["model"] == cache.model and meta["loop_s"] > 0 and meta["n_f"] == 127
    first = (cache.dir(run) / "final.txt").read_text()
    assert cache.done(run)
    mtime = (cache.dir(run) / "meta.json").stat().st_mtime_ns
    run_all(cache, [run], jobs=1)                           # cached: not run again
    assert (cache.dir(run) / "meta.json").stat().st_mtime_ns == mtime
    other = Cache(tmp_path, model="0" * 16)                 # other model files: the run is stale
    assert not other.done(run)
    run_all(other, [run], jobs=1)
    assert json.loads((cache.dir(run) / "meta.json").read_text())["model"] == "0" * 16
    assert (cache.dir(run) / "final.txt").read_text() == first   # deterministic rerun


def test_quiet_cache_shows_no_progress(tmp_path, monkeypatch) -> None:
    """Cache(progress=False) (cellsph-report --quiet) starts no live progress; with progress, the run's key labels it."""
    import cellsph.runs.launch as launch

    labels = []
    real = launch.SteadyProgress

    class Spy(real):
        def __init__(self, outdir, label, *args, **kw):
            labels.append(label)
            super().__init__(outdir, label, *args, **kw)

    monkeypatch.setattr(launch, "SteadyProgress", Spy)
    run = make_run("fresh", 40, 1, io={"dumpevery": "2000", "restartevery": "2000"}, maxsteps=2000, check=1000)
    run_all(Cache(tmp_path / "q"), [run], jobs=1)
    assert labels == []
    run_all(Cache(tmp_path / "p", progress=True), [run], jobs=1)
    assert labels == [run.key]


def test_failed_run_is_recorded_with_its_error(tmp_path) -> None:
    run = make_run("fresh", 40, 1, maxsteps=100, kb="-1")
    cache = Cache(tmp_path)
    run_all(cache, [run], jobs=1)
    res = cache.result(run)
    assert not res.ok and "kb = -1 must be >= 0" in res.error and cache.done(run)


def test_tiny_report_runs_every_study(tmp_path) -> None:
    out = tmp_path / "cache"
    doc = tmp_path / "doc" / "results.md"
    cmd = [str(BIN / "cellsph-report"), "--tiny", "--out", str(out), "-o", str(doc)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = doc.read_text()
    for head in ("## 1. Speed against error", "### Where the time goes", "## 2. Stability on hard cases",
                 "## 3. The paper's sensitivity studies", "(paper Fig. 10-11)", "(paper Fig. 14-15)",
                 "## 4. A tissue of cells", "### 7 cells, wall contraction", "### Against the apple-tissue measurements",
                 "### Cost and scaling", "Mayor", "### 4 disordered cells",
                 "## 5. The wall-fluid contact: the variants and the decks' defaults", "| **segment** (decks) |",
                 "## 6. Steady states in a fraction of the steps", "### Cost per particle-step against `sph/taitwater`"):
        assert head in text
    # the tissue's miniature: every state of every sweep in its tables, no particle out of its cell
    assert "| moisture_020 | 0.200 |" in text and "Integrity: 0 violations" in text
    assert "(not run yet" not in text and "(not measured yet" not in text
    assert "runs are missing" not in text
    # the explicit jump to X/X0 = 0.2 tears the n_w = 40 wall at once: its verdict must say so
    jump = next(l for l in text.splitlines() if l.startswith("| tiny_jump"))
    assert "| FAIL |" in jump and "longer than" in jump and ".cpp" not in jump
    for name in ("speed", "f0a", "f0a_x020", "kb", "E", "attraction_bending_x020", "tissue_r1", "tissue_r1_shrink", "tissue_v4"):
        assert (doc.parent / f"results_{name}.png").stat().st_size > 5000
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and ", 0 to compute" in again.stdout
    assert "Not in this call" not in text
    # a report of some parts says which it leaves out, from the same cache
    part = subprocess.run(cmd[:-1] + [str(doc.with_name("part2.md")), "--parts", "2"], capture_output=True,
                          text=True, timeout=600)
    assert part.returncode == 0, part.stderr[-3000:]
    text2 = doc.with_name("part2.md").read_text()
    assert "## 2. Stability on hard cases" in text2 and "## 1. Speed" not in text2
    assert "Not in this call: parts 1 (speed against error), 3 (the paper's sensitivity studies)" in text2
    # one part rewritten into the full report keeps the other parts' sections, in their order
    again2 = subprocess.run(cmd + ["--parts", "2", "--no-run"], capture_output=True, text=True, timeout=600)
    assert again2.returncode == 0, again2.stderr[-3000:]
    text3 = doc.read_text()
    assert "Kept from an earlier call: parts 1 (speed against error), 3 (the paper's sensitivity studies), " \
           "4 (a tissue of cells)" in text3
    order = [text3.index(h) for h in ("## 1. Speed", "## 2. Stability", "## 3. The paper", "## 4. A tissue",
                                      "## 5. The wall-fluid contact", "## 6. Steady states")]
    assert order == sorted(order) and text3.count("## 4. A tissue") == 1 and text3.count("## 5. The wall") == 1
    assert text3[text3.index("## 4. A tissue"):] == text[text.index("## 4. A tissue"):]
    # each call's account is kept with the parts it wrote, once: a second such call changes nothing
    assert text3.count("<!-- cellsph-report account of parts 1,3,4,5,6 -->") == 1
    assert text3.count("Written by `cellsph-report --parts 2`") == 1
    again3 = subprocess.run(cmd + ["--parts", "2", "--no-run"], capture_output=True, text=True, timeout=600)
    assert again3.returncode == 0 and doc.read_text() == text3
    assert "every run used here carries that hash" in text3
    # a run made with other model files is reported as it ran, and the account says so
    # (part 2's own moisture_020 run, the tiny_jump case: other parts run that deck too)
    meta = next(m for m in sorted(out.glob("keys/*/meta.json"))
                if json.loads(m.read_text())["run"]["deck"] == "moisture_020"
                and json.loads(m.read_text())["run"]["var"].get("rampsteps") == "1")
    m = json.loads(meta.read_text())
    m["model"] = "0123456789abcdef"
    meta.write_text(json.dumps(m))
    again4 = subprocess.run(cmd + ["--parts", "2", "--no-run"], capture_output=True, text=True, timeout=600)
    assert again4.returncode == 0, again4.stderr[-3000:]
    account = doc.read_text().split("<!-- cellsph-report account of parts 2 -->")[1].split("<!--")[0]
    assert "1 of the runs used here carry another hash (`0123456789abcdef`" in account
    assert "every run used here carries that hash" not in account


def test_report_rejects_bad_arguments(tmp_path) -> None:
    for args, msg in ((["--parts", "7"], "parts are 1, 2, 3, 4, 5 and 6"), (["--parts", "x"], "not a list"),
                      (["--jobs", "0"], "--jobs 0 must be >= 1")):
        proc = subprocess.run([str(BIN / "cellsph-report"), "--out", str(tmp_path)] + args, capture_output=True,
                              text=True)
        assert proc.returncode == 2 and msg in proc.stderr


def test_longer_guard_continues_the_shorter_run(tmp_path) -> None:
    io = {"dumpevery": "1000", "restartevery": "1000"}
    short = make_run("fresh", 40, 1, io=io, maxsteps=2000, minsteps=10 ** 6)
    longer = short.with_(var={"maxsteps": 4000})
    cache = Cache(tmp_path / "a")
    run_all(cache, [short, longer], jobs=1)
    meta = cache.meta(longer)
    assert meta["extended_from"] == short.key and meta["calls"] == 2
    assert cache.result(longer).final["step"] == 4000
    straight = Cache(tmp_path / "b")
    run_all(straight, [longer], jobs=1)
    assert "extended_from" not in straight.meta(longer)
    a, b = cache.result(longer).final, straight.result(longer).final
    # a resumed run = an uninterrupted one, up to the forces re-evaluated when a run starts
    for k in ("A", "D", "mass"):
        assert a[k] == pytest.approx(b[k], rel=1e-6)
    assert a["Pmean"] == pytest.approx(b["Pmean"], rel=1e-5)
    # a steady run is its own result for any longer guard: copied, not run
    steady = make_run("fresh", 40, 1, io=io, maxsteps=3000, minsteps=1000, check=500, baseline=3, tol=1, vtol=100)
    run_all(cache, [steady], jobs=1)
    assert cache.result(steady).final["steady"] == 1
    more = steady.with_(var={"maxsteps": 9000})
    run_all(cache, [more], jobs=1)
    assert cache.meta(more)["copied"] and cache.result(more).final == cache.result(steady).final
