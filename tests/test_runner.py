"""cellsph-run-states: states side by side give the same results as one after the other."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from cellsph.runs.states import read_final

BIN = Path(sys.executable).parent


def _run(out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [str(BIN / "cellsph-run-states"), "--nw", "40", "--np", "1", "--states", "fresh,moisture_020",
           "--var", "maxsteps", "1500", "--var", "rampsteps", "1000", "--no-figures", "--out", str(out), *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_side_by_side_states_equal_sequential_ones(tmp_path) -> None:
    a, b = _run(tmp_path / "seq"), _run(tmp_path / "par", "--jobs", "2")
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
    proc = _run(tmp_path, "--jobs", "0")
    assert proc.returncode == 2 and "--jobs 0" in proc.stderr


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
