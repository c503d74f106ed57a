"""cellsph.runs.launch: live progress from steady.txt, and the cut-back of a resumed run's files."""

from __future__ import annotations

import io
import math
import time
from pathlib import Path

import pytest

from cellsph.runs.launch import SteadyProgress, trim_to_step


def _line(step: int, dm: float, da: float, v: float) -> str:
    return f"steady-state check: step {step} dM/M {dm:.3e} dA/A {da:.3e} vrms {v:.3e} m/s\n"


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _feed(tmp_path: Path, p: SteadyProgress, steps: range, decay: float) -> None:
    """Write one check per step of ``steps`` (dM/M = 100 tol exp(-step/decay)) and let p read it."""
    f = tmp_path / "steady.txt"
    f.write_text("# Fix print output for fix steadylog\n")
    for k, s in enumerate(steps):
        with f.open("a") as fh:
            fh.write(_line(s, 100 * 1e-5 * math.exp(-s / decay), 1e-7, 1e-3))
        p._read()
        p._samples[-1] = (float(k), p._samples[-1][1], p._samples[-1][2])    # one check per second


def test_estimate_extrapolates_the_decay_to_the_threshold(tmp_path) -> None:
    p = SteadyProgress(tmp_path, "fresh", {"maxsteps": "1000000", "minsteps": "0", "tol": "1e-5", "vtol": "2e-2"})
    _feed(tmp_path, p, range(0, 22000, 2000), decay=1e4)
    to_steady, to_guard = p.estimate()
    # ratio 100 exp(-s/1e4) reaches 1 at s = 1e4 ln 100 = 46 052; 2000 steps per second
    assert to_steady == pytest.approx((1e4 * math.log(100) - 20000) / 2000, rel=1e-3)
    assert to_guard == pytest.approx((1e6 - 20000) / 2000)
    text = p.text()
    assert "step 20000/1000000" in text and "(tol 1e-05)" in text and "to steady" in text


def test_a_rising_criterion_has_no_steady_estimate(tmp_path) -> None:
    p = SteadyProgress(tmp_path, "x", {"maxsteps": "100000"})
    _feed(tmp_path, p, range(0, 12000, 2000), decay=-1e4)
    assert p.estimate()[0] is None and "steady time unknown" in p.text()


def test_plain_lines_at_most_once_per_interval_off_a_terminal(tmp_path) -> None:
    (tmp_path / "steady.txt").write_text(_line(2000, 1e-3, 1e-4, 1e-2) + _line(4000, 5e-4, 5e-5, 1e-2))
    out = io.StringIO()
    with SteadyProgress(tmp_path, "fresh", {}, stream=out, interval=0.2, poll=0.01):
        time.sleep(0.5)
    lines = out.getvalue().splitlines()
    assert 1 <= len(lines) <= 3 and all(l.startswith("fresh: step 4000/") for l in lines)
    quiet = io.StringIO()
    with SteadyProgress(tmp_path, "fresh", {}, stream=quiet, interval=60, poll=0.01):
        time.sleep(0.1)
    assert quiet.getvalue() == ""                  # a short run prints nothing extra into a log


def test_a_bar_on_a_terminal(tmp_path) -> None:
    (tmp_path / "steady.txt").write_text(_line(2000, 1e-3, 1e-4, 1e-2))
    out = _Tty()
    with SteadyProgress(tmp_path, "fresh", {"maxsteps": "10000"}, stream=out, poll=0.01):
        time.sleep(0.1)
    assert "fresh" in out.getvalue() and "2.00k/10.0k" in out.getvalue() and "dM/M 1.0e-03" in out.getvalue()


def test_the_elongation_counts_where_the_deck_samples_it(tmp_path) -> None:
    """A check line with the elongation's bound: the ratio is the largest of the four, and the line shows it;
    stage 2 waits for a full baseline after the ramp (rampsteps + (baseline - 1) check)."""
    line = _line(2000, 1e-5, 2e-5, 1e-3).rstrip("\n") + (" n 100 M 1.0e-09 A 1.0e-08 driftM 0 seM 0 driftA 0 seA 0 "
                                                         "E 1.2e+00 dE/E 3.000e-03 driftE 0 seE 0\n")
    (tmp_path / "steady.txt").write_text(line)
    p = SteadyProgress(tmp_path, "moisture_060", {"tol": "1e-3", "vtol": "2e-2", "dt": "2e-9"}, stage=2)
    p._read()
    assert p._samples[-1][2] == pytest.approx(3.0)            # dE/E / tol, above dM/M / tol and vrms / vtol
    assert "dE/E 3.0e-03" in p.text()
    assert p.steadyfrom == 200000 + 99 * 1000                   # 0.4 ms ramp and 100 samples at 2e-9 s
    (tmp_path / "steady.txt").write_text(_line(2000, 1e-5, 2e-5, 1e-3))
    q = SteadyProgress(tmp_path, "fresh", {"tol": "1e-3", "vtol": "2e-2"})
    q._read()
    assert q._samples[-1][2] == pytest.approx(0.05) and "dE/E" not in q.text()    # an older deck's line


def test_trim_keeps_what_precedes_the_restart(tmp_path) -> None:
    frame = "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id x\n1 0.0\n"
    (tmp_path / "dump.lammpstrj").write_text("".join(frame.format(s) for s in (0, 1000, 2000, 3000)))
    (tmp_path / "steady.txt").write_text("# header\n" + "".join(_line(s, 1, 1, 1) for s in (0, 2000, 2000, 4000)))
    trim_to_step(tmp_path, 2000)
    assert (tmp_path / "dump.lammpstrj").read_text() == "".join(frame.format(s) for s in (0, 1000, 2000))
    assert (tmp_path / "steady.txt").read_text() == "# header\n" + _line(0, 1, 1, 1) + _line(2000, 1, 1, 1)


def test_error_line_is_the_error_not_an_echoed_command(tmp_path) -> None:
    """The log echoes the decks' commands, some of which hold the word ERROR in a print: the runner
    reports the line that is the error."""
    from cellsph.runs.launch import error_line

    (tmp_path / "log.lammps").write_text(
        "if \"${datafound} == 0\" then \"print 'ERROR: data file ${datafile} does not exist'\" \"quit 1\"\n"
        "run 1000\nERROR: Lost atoms: original 167 current 166\n"
        "if \"${start} != cold\" then \"print 'ERROR: start must be cold'\" \"quit 1\"\n")
    assert error_line(tmp_path, "", 1) == "ERROR: Lost atoms: original 167 current 166"
    (tmp_path / "log.lammps").write_text("if \"x\" then \"print 'ERROR: never'\"\n")
    assert error_line(tmp_path, "ERROR on proc 0: Bond atoms 47 48 missing\n", 1) == \
        "ERROR on proc 0: Bond atoms 47 48 missing"
