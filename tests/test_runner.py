"""cellsph-run-states: states side by side give the same results as one after the other."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from cellsph.runs.states import STATES, expected_cost, layout, read_final

BIN = Path(sys.executable).parent


def _run(out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [str(BIN / "cellsph-run-states"), "--nw", "40", "--np", "1", "--states", "fresh,moisture_020",
           "--var", "maxsteps", "1500", "--var", "rampsteps", "1000", "--no-figures", "--out", str(out), *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_side_by_side_states_equal_sequential_ones(tmp_path) -> None:
    a, b = _run(tmp_path / "seq", "--jobs", "1"), _run(tmp_path / "par", "--jobs", "2")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    for state in ("fresh", "moisture_020"):
        fa, fb = read_final(tmp_path / "seq" / state / "final.txt"), read_final(tmp_path / "par" / state / "final.txt")
        assert fa["step"] == fb["step"] == 1500
        for k in ("A", "D", "R", "mass", "Pmean", "stretch"):
            assert fa[k] == fb[k]                      # one rank is deterministic
    rows = (tmp_path / "par" / "states.csv").read_text().splitlines()
    assert rows[0].startswith("state,stage,X/X0") and len(rows) == 3
    assert abs(float(rows[2].split(",")[2]) - 0.2) < 1e-12


def test_bad_jobs_is_an_error(tmp_path) -> None:
    proc = _run(tmp_path, "--jobs", "-1")
    assert proc.returncode == 2 and "--jobs -1" in proc.stderr


def test_auto_layout_fills_the_cores() -> None:
    """--jobs 0 / --np 0 (the defaults): states side by side up to the cores and the states left, one rank
    each; one state left gets every core; --chain runs one at a time; a given --np or --jobs is kept."""
    assert layout(0, 0, 9, cores=2) == (2, 1)
    assert layout(0, 0, 1, cores=2) == (1, 2)
    assert layout(0, 0, 9, chain=True, cores=2) == (1, 2)
    assert layout(0, 2, 9, cores=2) == (1, 2)
    assert layout(3, 0, 9, cores=8) == (3, 2)
    assert layout(0, 0, 5, cores=16) == (5, 3)


def test_longest_states_start_first() -> None:
    """Side by side, the stage-2 states (lowest X/X0 first), then turgor_000, then the other stage-1 states."""
    order = [s.name for s in sorted(STATES, key=expected_cost, reverse=True)]
    assert order == ["moisture_020", "moisture_040", "moisture_060", "moisture_080", "turgor_000",
                     "fresh", "turgor_150", "turgor_100", "turgor_050"]


def test_results_of_other_settings_are_not_reused(tmp_path) -> None:
    """A finished state is skipped only when it was run with the same settings (settings.json):
    another -var is an error that names it, the same ones skip it, --fresh runs it again."""
    def run(*extra: str) -> subprocess.CompletedProcess:
        cmd = [str(BIN / "cellsph-run-states"), "--nw", "40", "--np", "1", "--states", "fresh",
               "--var", "maxsteps", "300", "--no-figures", "--out", str(tmp_path), *extra]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300)

    first = run()
    assert first.returncode == 0, first.stderr
    f0 = read_final(tmp_path / "fresh" / "final.txt")
    again = run()
    assert again.returncode == 0 and "done earlier, skipped" in again.stdout
    other = run("--var", "kb", "1e-13")
    assert other.returncode == 2 and "kb=1e-13" in other.stderr and "--fresh" in other.stderr
    assert read_final(tmp_path / "fresh" / "final.txt") == f0        # nothing was overwritten
    redo = run("--var", "kb", "1e-13", "--fresh")
    assert redo.returncode == 0 and "done earlier" not in redo.stdout
    assert read_final(tmp_path / "fresh" / "final.txt")["R"] != f0["R"]   # k_b changed the cell
    (tmp_path / "fresh" / "settings.json").unlink()
    old = run("--var", "kb", "1e-13")
    assert old.returncode == 2 and "no settings.json" in old.stderr


def _frames(path: Path) -> list[dict[str, list[str]]]:
    """Every frame of a LAMMPS text dump: column name -> values (as text), rows sorted by id."""
    frames = []
    for block in path.read_text().split("ITEM: TIMESTEP")[1:]:
        head, body = block.split("ITEM: ATOMS")
        lines = body.strip().splitlines()
        cols = lines[0].split()
        rows = sorted((l.split() for l in lines[1:]), key=lambda r: int(r[cols.index("id")]))
        frames.append({c: [r[k] for r in rows] for k, c in enumerate(cols)})
    return frames


def test_chained_states_start_from_the_state_before(tmp_path) -> None:
    """--chain: each state reads the final.data of the one before it (start cold, propsection
    cellprops), so its first frame is that state's last, bit for bit; settings.json names that
    file's hash, a rerun skips them all, and a changed predecessor output is an error naming it."""
    import json

    def run(*extra: str) -> subprocess.CompletedProcess:
        cmd = [str(BIN / "cellsph-run-states"), "--nw", "40", "--np", "1", "--states", "fresh,turgor_100,moisture_060",
               "--chain", "--var", "maxsteps", "1000", "--var", "rampsteps", "500", "--var", "dumpevery", "1000",
               "--no-figures", "--out", str(tmp_path), *extra]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300)

    first = run()
    assert first.returncode == 0, first.stderr + first.stdout
    for before, after in (("fresh", "turgor_100"), ("turgor_100", "moisture_060")):
        last = _frames(tmp_path / before / "final.lammpstrj")[-1]
        start = _frames(tmp_path / after / "dump.lammpstrj")[0]
        for c in ("x", "y", "vx", "vy", "mass", "d_rho"):
            assert start[c] == last[c], (before, after, c)
        stamp = json.loads((tmp_path / after / "settings.json").read_text())
        assert "start=cold" in stamp["variables"] and "propsection=cellprops" in stamp["variables"]
        import hashlib
        assert stamp["data"] == hashlib.sha256((tmp_path / before / "final.data").read_bytes()).hexdigest()[:16]
    # the ramp of moisture_060 starts from turgor_100's mass and ends on 0.6 M0
    assert read_final(tmp_path / "moisture_060" / "final.txt")["mass"] == \
        __import__("pytest").approx(0.6 * 1000.0 * 3.141592653589793 * 75e-6**2 * 100e-6, rel=1e-9)
    again = run()
    assert again.returncode == 0 and again.stdout.count("done earlier, skipped") == 3, again.stdout
    with open(tmp_path / "turgor_100" / "final.data", "a") as fh:
        fh.write("\n")                                  # a predecessor's output that changed
    changed = run()
    assert changed.returncode == 1 and "moisture_060" in changed.stderr and "another data file" in changed.stderr


def test_chain_needs_one_job_and_sets_its_own_data_file(tmp_path) -> None:
    jobs = _run(tmp_path, "--chain", "--jobs", "2")
    assert jobs.returncode == 2 and "--jobs 2 must be 1" in jobs.stderr
    data = _run(tmp_path, "--chain", "--var", "start", "stretched")
    assert data.returncode == 2 and "do not pass them" in data.stderr
