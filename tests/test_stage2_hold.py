"""scripts/stage2_hold.py's block means and its account of a state that stopped with an ERROR."""

from __future__ import annotations

import importlib.util
import math

import pytest

from helpers import REPO


def _script():
    spec = importlib.util.spec_from_file_location("stage2_hold", REPO / "scripts" / "stage2_hold.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_block_means_and_spreads_of_a_drifting_series() -> None:
    """Frames every 0.25 ms to 10 ms with EL/EL0 rising by 0.01 per ms: each 2 ms block's mean is the
    series at its middle frame, its spread that of 8 evenly spaced values; the short last block (9-10 ms,
    half the length) is kept, a shorter one would not be."""
    m = _script()
    rows = [{"t": 2.5e-4 * k, "A/A0": 0.6, "EL/EL0": 1.2 + 10.0 * 2.5e-4 * k} for k in range(41)]
    blocks = m.block_stats(rows, 1e-3, 2e-3)
    assert [(round(a * 1e3, 6), round(b * 1e3, 6)) for a, b, _ in blocks] == [(1, 3), (3, 5), (5, 7), (7, 9),
                                                                              (9, 10)]
    a, b, st = blocks[0]
    assert st["A/A0"] == pytest.approx((0.6, 0.0))
    el = [1.2 + 10.0 * 2.5e-4 * k for k in range(4, 12)]        # 1.00 .. 2.75 ms
    mean = sum(el) / 8
    assert st["EL/EL0"][0] == pytest.approx(mean)
    assert st["EL/EL0"][1] == pytest.approx(math.sqrt(sum((x - mean) ** 2 for x in el) / 7))
    assert blocks[-1][2]["EL/EL0"][0] == pytest.approx(1.2 + 10.0 * (9.5e-3))   # 9, 9.25, ..., 10 ms
    assert len(m.block_stats(rows[:39], 1e-3, 2e-3)) == 4       # the last frame at 9.5 ms: 9-9.5 is too short
    lines = m.block_table(40, ["s"], {(40, "s"): blocks}, 2e-3)
    # the first block centred at 1.875 ms, the last at 9.5 ms: 0.01 per ms x 7.625 ms
    assert lines[-1] == "| s | largest block difference | 0.00 % | 0.076 |"


def test_a_state_without_final_txt_is_named_with_its_error(tmp_path) -> None:
    m = _script()
    (tmp_path / "ok").mkdir()
    (tmp_path / "ok" / "final.txt").write_text("state ok\n")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "log.lammps").write_text("Step\nERROR on proc 0: Fix cellfluid/drying: mass transfer "
                                                 "empties fluid atom 301 (/home/u/cellsph/lammps-plugin/"
                                                 "fix_cellfluid_drying.cpp:735)\nLast command: run\n")
    assert m.stopped(tmp_path, "ok") == ""
    assert m.stopped(tmp_path, "bad") == "ERROR on proc 0: Fix cellfluid/drying: mass transfer empties fluid atom 301"
    assert m.stopped(tmp_path, "none") == "no final.txt and no ERROR line in its log"
