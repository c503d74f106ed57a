"""fix cell/history: the sliding window of fix vector's nmax, kept across restart files."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import lmp_error, run_lmp

BOX = ["units si", "dimension 2", "boundary f f p", "atom_style atomic", "region b block 0 1 0 1 -0.5 0.5",
       "create_box 1 b", "mass 1 1.0", "timestep 1.0", "fix nve all nve"]
# a value that is a known function of the step: 3 step + 7 step^2 / 1000
VALUE = "variable q equal 3*step+7*step*step/1000"


def _window(out: str) -> list[list[float]]:
    return [[float(t) for t in l.split()[1:]] for l in out.splitlines() if l.startswith("W ")]


def _deck(tmp_path: Path, body: list[str], name: str = "h.lmp") -> Path:
    p = tmp_path / name
    p.write_text("\n".join(body) + "\n")
    return p


def test_same_window_as_fix_vector_and_oldest_first(tmp_path) -> None:
    body = BOX + [VALUE, "fix vec all vector 5 v_q c_thermo_temp nmax 4",
                  "fix his all cell/history 5 4 v_q c_thermo_temp",
                  "variable s1 equal slope(f_vec[1])", "variable s2 equal slope(f_his[1])",
                  "fix p all print 5 \"W $(step) $(v_s1:%.17g) $(v_s2:%.17g) $(f_his[1][1]:%.17g) $(f_his[4][1]:%.17g)\"",
                  "create_atoms 1 single 0.5 0.5 0", "run 40"]
    rows = _window(run_lmp(_deck(tmp_path, body)).stdout)
    assert len(rows) >= 8
    for step, s_vec, s_his, first, last in rows[4:]:
        assert s_his == s_vec                               # bit for bit
        q = lambda n: 3 * n + 7 * n * n / 1000              # noqa: E731
        assert first == pytest.approx(q(step - 15)) and last == pytest.approx(q(step))


def test_window_survives_a_restart(tmp_path) -> None:
    common = BOX[:-1] + [VALUE, "fix nve all nve"]
    first = common + ["create_atoms 1 single 0.5 0.5 0", "fix his all cell/history 5 4 v_q", "run 30",
                      f"write_restart {tmp_path / 'r.bin'}"]
    run_lmp(_deck(tmp_path, first, "a.lmp"))
    second = [f"read_restart {tmp_path / 'r.bin'}", VALUE, "fix nve all nve", "fix his all cell/history 5 4 v_q",
              "print \"W $(f_his[1][1]:%.17g) $(f_his[2][1]:%.17g) $(f_his[3][1]:%.17g) $(f_his[4][1]:%.17g)\""]
    rows = _window(run_lmp(_deck(tmp_path, second, "b.lmp")).stdout)
    q = lambda n: 3 * n + 7 * n * n / 1000                  # noqa: E731
    assert rows == [[pytest.approx(q(n)) for n in (15, 20, 25, 30)]]


@pytest.mark.parametrize("args, message", [
    ("0 4 v_q", "sampling interval N = 0"),
    ("5 1 v_q", "window W = 1"),
    ("5 4 q", "value q must be"),
    ("5 4 v_nope", "variable nope does not exist"),
    ("5 4 c_thermo_temp[9]", "no global vector element 9"),
])
def test_bad_arguments_are_named(tmp_path, args, message) -> None:
    body = BOX + [VALUE, f"fix his all cell/history {args}", "create_atoms 1 single 0.5 0.5 0", "run 1"]
    proc = run_lmp(_deck(tmp_path, body), check=False)
    assert proc.returncode != 0 and message in lmp_error(proc), proc.stdout[-500:]
