"""scripts/stage2_dt.py: the stage-2 step page from finished runs (--no-run), against the stage-2 tolerances."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

from helpers import REPO

COLUMNS = ("state", "stage", "X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0", "steps")


def _run_dir(path: Path, dt: str, rows: dict[str, dict[str, float]]) -> None:
    """A finished runner output: states.csv and each state's log with its timestep line."""
    path.mkdir(parents=True)
    with open(path / "states.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for state, r in rows.items():
            w.writerow({"state": state, "stage": 2, "X/X0": 0.6, "steps": 1000, **r})
            (path / state).mkdir()
            (path / state / "log.lammps").write_text(f"timestep        ${{dt}}\ntimestep        {dt}\n")


def test_the_page_marks_a_step_outside_the_tolerances(tmp_path) -> None:
    ref = {"A/A0": 0.6449, "D/D0": 0.8031, "P/P0": 0.9638, "R/R0": 0.6943, "EL/EL0": 1.4145, "C/C0": 0.8408}
    _run_dir(tmp_path / "nw40" / "dt1e-9", "1e-9", {"moisture_060": ref})
    # 2e-9 s: A/A0 0.5 % off (within 1 %); 4e-9 s: EL/EL0 0.03 off (outside 0.02)
    _run_dir(tmp_path / "nw40" / "dt2e-9", "2e-9", {"moisture_060": {**ref, "A/A0": ref["A/A0"] * 1.005}})
    _run_dir(tmp_path / "nw40" / "dt4e-9", "4e-9", {"moisture_060": {**ref, "EL/EL0": ref["EL/EL0"] + 0.03}})
    page = tmp_path / "page.md"
    subprocess.run([sys.executable, str(REPO / "scripts" / "stage2_dt.py"), "--no-run", "--out", str(tmp_path),
                    "--nw", "40", "--steps", "2e-9,4e-9", "--states", "moisture_060", "-o", str(page)], check=True)
    rows = [l for l in page.read_text().splitlines() if l.startswith("| 2e-9 ") or l.startswith("| 4e-9 ")]
    assert len(rows) == 2
    two, four = (r.split(" | ") for r in rows)
    assert two[2] == "2e-9" and two[4] == "+0.50 %" and two[-1] == "yes |"
    assert four[2] == "4e-9" and four[8] == "+0.030" and four[-1] == "no |"
