"""scripts/turgor0_hold.py: the held 0 kPa run's values at given times and its last window, from a thermo log."""

from __future__ import annotations

import importlib.util

import pytest

from helpers import REPO

COLS = ["Step", "Time", "c_geo[1]", "c_geo[4]", "c_geo[5]", "f_fl[1]", "v_Pm", "v_vrms", "v_Pvir", "c_wt[4]"]
FRESH = {"mass": 2.0e-9, "A": 2.0e-8, "R": 0.999, "EL": 1.001}


def _script():
    spec = importlib.util.spec_from_file_location("turgor0_hold", REPO / "scripts" / "turgor0_hold.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _log(path) -> None:
    """Thermo rows every 0.5 ms to 10 ms: the mass falls by 1e-3 of M_fresh per ms from 1.7e-9 kg, the
    pressure is 10 Pa before 6 ms and 4 Pa from 6 ms on."""
    rows = []
    for k in range(21):
        t = 5e-4 * k
        rows.append([k * 125000, t, 1.8e-8, 0.99, 1.01, 1.7e-9 - 2.0e-12 * (t * 1e3), 10.0 if t < 6e-3 else 4.0,
                     1e-3, 2.0, -1.5e-7])
    path.write_text("LAMMPS\nPer MPI rank memory allocation (min/avg/max) = 1 | 1 | 1 Mbytes\n   " + " ".join(COLS)
                    + "\n" + "\n".join(" ".join(repr(v) for v in r) for r in rows)
                    + "\nLoop time of 1.0 on 1 procs for 2500000 steps\n")


def test_resolutions_take_a_guard_of_their_own() -> None:
    m = _script()
    assert m.resolutions("40,60,160:8e-3", 2e-2) == [(40, 2e-2), (60, 2e-2), (160, 8e-3)]


def test_summary_of_a_draining_cell(tmp_path) -> None:
    m = _script()
    _log(tmp_path / "log.lammps")
    s = m.summary(tmp_path / "log.lammps", FRESH, [1e-3, 5e-3, 2e-2], 4e-3)
    assert s["end"] == pytest.approx(1e-2) and s["steps"] == 2500000
    a1, a5, a20 = s["at"]
    assert a1["X/X0"] == pytest.approx((1.7e-9 - 2e-12) / 2e-9)
    assert a5["A/A0"] == pytest.approx(0.9) and a5["R/R0"] == pytest.approx(0.99 / 0.999)
    assert a5["P (Pa)"] == 10.0
    assert a20 is None                                   # 20 ms lies beyond the run's end
    # last 4 ms: rows at 6.0 ... 10.0 ms, all at 4 Pa; X/X0 falls by 1e-3 per ms
    assert s["P"] == pytest.approx(4.0) and s["Pvir"] == pytest.approx(2.0) and s["Fe"] == pytest.approx(-1.5e-7)
    xmean = (1.7e-9 - 2e-12 * 8.0) / 2e-9
    assert s["slope"] == pytest.approx(-100 * 1e-3 / xmean, rel=1e-9)


def test_page_lists_each_resolution(tmp_path) -> None:
    m = _script()
    _log(tmp_path / "log.lammps")
    s = m.summary(tmp_path / "log.lammps", FRESH, [1e-3, 2e-2], 4e-3)
    text = "\n".join(m.page([(40, s)], [1e-3, 2e-2], 4e-3))
    assert "| 40 | 1 | 0.8490 | 0.9000 |" in text
    assert "| 40 | 20 |" not in text
    assert "| 40 | 10.0 | 2500000 | 6-10 | +4.0 | +2.0 | -1.50e-07 | -0.119 |" in text
    assert "Over one window for every resolution" not in text


def test_a_common_window_ends_where_it_is_told(tmp_path) -> None:
    m = _script()
    _log(tmp_path / "log.lammps")
    # 2-6 ms: nine rows, eight at 10 Pa and the one at 6 ms at 4 Pa
    s = m.summary(tmp_path / "log.lammps", FRESH, [1e-3], 4e-3, until=6e-3)
    assert s["until"] == pytest.approx(6e-3) and s["P"] == pytest.approx((8 * 10.0 + 4.0) / 9)
    text = "\n".join(m.page([(40, s)], [1e-3], 4e-3, common=[(40, s)]))
    assert "Over one window for every resolution" in text and "| 40 | 10.0 | 2500000 | 2-6 | +9.3 |" in text
