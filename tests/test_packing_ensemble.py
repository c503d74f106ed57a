"""scripts/packing_ensemble.py's account of the held runs: the consistency error's window means and the
two starts' settled states side by side."""

from __future__ import annotations

import csv
import importlib.util
import math

import pytest

from helpers import REPO


def _script():
    spec = importlib.util.spec_from_file_location("packing_ensemble", REPO / "scripts" / "packing_ensemble.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _log(path, cerr) -> None:
    """A LAMMPS log with one thermo block: Time every 0.1 ms to 2 ms, v_cerr = cerr(t)."""
    rows = [f"{k * 1000} {k * 1e-4!r} {cerr(k * 1e-4)!r}" for k in range(21)]
    path.write_text("LAMMPS\nPer MPI rank memory allocation (min/avg/max) = 1 | 1 | 1 Mbytes\n"
                    "   Step Time v_cerr\n" + "\n".join(rows) + "\nLoop time of 1.0 on 1 procs for 20000 steps\n")


def test_window_means_of_the_consistency_error(tmp_path) -> None:
    m = _script()
    _log(tmp_path / "log.lammps", lambda t: 100.0 * t)        # 0.1 points per ms
    # (0.75, 1] ms holds 0.8, 0.9, 1.0 ms: mean 0.09 points; (1.75, 2] ms 1.8 ... 2.0: 0.19; none beyond
    assert m.cerr_at(tmp_path / "log.lammps", [1e-3, 2e-3]) == pytest.approx([0.09, 0.19])
    assert math.isnan(m.cerr_at(tmp_path / "log.lammps", [3e-3])[0])      # no row in (2.75, 3] ms


def test_held_section_sets_the_starts_side_by_side(tmp_path) -> None:
    m = _script()
    cols = ["state", "stage", "X/X0", "A/A0", "fluid_mass_kg", "consistency_error_mean_pct"]
    vals = {"fast": {"fresh": (1.0, 1.0, 2.0e-9, 0.10), "turgor_150": (0.978, 0.98, 1.9e-9, -0.11)},
            "cold": {"fresh": (1.0, 1.0, 1.998e-9, 0.03), "turgor_150": (0.979, 0.98, 1.9e-9, -0.07)}}
    for start, by in vals.items():
        d = tmp_path / "s7" / f"{start}_held"
        d.mkdir(parents=True)
        with open(d / "states.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for st, (x, a, mass, c) in by.items():
                w.writerow([st, 1, x, a, mass, c])
                (d / st).mkdir()
                _log(d / st / "log.lammps", lambda t, c=c: c)
    text = "\n".join(m.held_lines(tmp_path, [7], 2e-3))
    assert "| 7 | fresh | fast | +0.100 | +0.100 |" in text
    assert "| 7 | turgor_150 | cold | -0.070 | -0.070 |" in text
    assert "| 7 | fresh | +0.070 | +0.000 % | +0.100 % | +0.0000 % |" in text
    assert "| 7 | turgor_150 | -0.040 | -0.102 % | +0.000 % | +0.0000 % |" in text
