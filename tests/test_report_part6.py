"""Part 6 of the report (cellsph.studies.part6): steady states in a fraction of the steps, from the tables
of the main job, the cold-started long runs and the benchmark.  Nothing is run: synthetic tables whose
differences are known check the same-answer table, the criterion's derivation and the headline."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from cellsph.studies import part6
from cellsph.studies.sameanswer import TOL1, TOLCERR

COLS = ["state", "stage", "X/X0", "A/A0", "D/D0", "P/P0", "R/R0", "EL/EL0", "C/C0", "steps", "wall_time_s",
        "steady", "consistency_error_mean_pct"]


def _states(path: Path, scale: dict[str, float], cerr: dict[str, float], steady: dict[str, str]) -> Path:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLS)
        w.writeheader()
        for s, x in (("fresh", 1.0), ("turgor_100", 0.95), ("moisture_040", 0.4)):
            stage = "2" if s.startswith("moisture") else "1"
            a = 0.9 * x * scale.get(s, 1.0)
            w.writerow({"state": s, "stage": stage, "X/X0": x, "A/A0": a, "D/D0": math.sqrt(a), "P/P0": 0.96,
                        "R/R0": 0.9, "EL/EL0": 1.2, "C/C0": 0.8, "steps": 1000, "wall_time_s": 10.0,
                        "steady": steady.get(s, "1"),
                        # the runner leaves a stage-2 state's consistency error empty (no steady window)
                        "consistency_error_mean_pct": "" if stage == "2" else cerr.get(s, -0.1)})
    return path


def _bench(path: Path, mpi: str | None = None, cell: tuple[float, float] = (0.97, 1.05),
           latency: tuple[float, float] | None = None, extra: tuple[str, ...] = ()) -> Path:
    """A benchmark table: the cell at the given 1- and 2-rank ratios; without ``mpi`` in the format of
    before the stack's column (read as MPICH); with ``latency``, the message-cost rows (p2p, Allreduce)."""
    cols = (["date"] + (["mpi"] if mpi else []) + ["steps", "repeats", "kind", "nprocs", "run", "name", "atoms",
                                                   "us_per_step", "ns_per_particle_step", "ratio", "q1", "q3", "lo",
                                                   "hi", "pct"])
    rows = [{"kind": "cost", "nprocs": n, "run": run, "atoms": a, "us_per_step": u, "ns_per_particle_step": 1e3 * u / a,
             "ratio": r, "q1": r - 0.01, "q3": r + 0.01, "lo": r - 0.02, "hi": r + 0.02}
            for n, run, a, u, r in ((1, "taitwater", 794, 74.0, 1.0), (1, "cell", 894, 81.0, cell[0]),
                                    (2, "taitwater", 794, 47.0, 1.0), (2, "cell", 894, 58.0, cell[1]))
            + tuple((2, x, 894, 60.0, 1.02) for x in extra)]
    if latency:
        rows += [{"kind": "latency", "nprocs": 2, "run": "mpi_latency", "name": k, "us_per_step": v}
                 for k, v in zip(("p2p one-way", "Allreduce"), latency)]
    rows += [{"kind": "section", "nprocs": 1, "run": "cell", "name": "Pair", "us_per_step": 67.0, "pct": 84.0},
             {"kind": "style", "nprocs": 2, "run": "cell", "name": "pair sph/cellfluid", "pct": 45.5}]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({"date": "2026-12-24", "steps": 5000, "repeats": 9, **({"mpi": mpi} if mpi else {}), **r})
    return path


def test_left_over_drift_of_an_exponential() -> None:
    """What is left after a baseline over its least-squares drift: the figures docs/decks.md derives
    (0.02 at tau = T/4, 0.17 at T/2, 0.59 at T, 1.5 at 2T), growing with tau/T."""
    f = [part6.left_over_drift(r, 100) for r in (0.25, 0.5, 1.0, 2.0)]
    assert f[0] == pytest.approx(0.023, abs=0.001)
    assert f[1] == pytest.approx(0.166, abs=0.002)
    assert f[2] == pytest.approx(0.591, abs=0.002)
    assert f[3] == pytest.approx(1.548, abs=0.005)
    assert all(a < b for a, b in zip(f, f[1:]))


def test_same_answer_table_marks_the_figures_beyond_the_tolerances(tmp_path) -> None:
    """turgor_100's A/A0 off by twice the stage-1 tolerance and fresh's consistency error by twice its
    bound: exactly those (and what follows from A: D/D0 moves by half, within) are marked 'no'."""
    cold = _states(tmp_path / "cold.csv", {}, {}, {})
    fast = _states(tmp_path / "fast.csv", {"turgor_100": 1 + 2 * TOL1}, {"fresh": -0.1 + 2 * TOLCERR},
                   {"moisture_040": "0"})
    r = part6.compute(fast, cold, _bench(tmp_path / "bench.csv"), dry_csvs=(), bench_ompi_csv=None,
                      packing_csv=None)
    assert r.missing == 0
    text = "\n".join(part6.write(r))
    bad = [l for l in text.splitlines() if l.endswith("| no |")]
    assert len(bad) == 2, bad
    assert bad[0].startswith("| fresh | cerr (%) |") and bad[1].startswith("| turgor_100 | A/A0 |")
    assert "| turgor_100 | D/D0 |" in text and "| moisture_040 | EL/EL0 |" in text
    assert "| moisture_040 | 2 | 1000 | 10.0 | no (guard) |" in text
    assert "| 2 | cell | 894 | 58.0 | 64.9 | 1.05 | 1.04-1.06 (1.03-1.07) |" in text
    assert "| Pair | 67.0 (84 %) |" in text and "| pair sph/cellfluid | 45.5 % |" in text
    head = part6.headline(r)
    assert head.startswith("steady states: 2 of 3 states steady before the guard (30 s of runs)")
    n = 6 + 6 + 6       # stage 1: five ratios and the consistency error; stage 2: three and three
    assert f"{n - 2} of {n} figures within the tolerances" in head
    assert head.endswith("per particle-step 0.97x / 1.05x `sph/taitwater` (1 / 2 ranks)")


def test_missing_tables_are_counted_not_fatal(tmp_path) -> None:
    r = part6.compute(tmp_path / "no.csv", tmp_path / "no2.csv", tmp_path / "no3.csv",
                      dry_csvs=(("the default rate", tmp_path / "no4.csv"),), bench_ompi_csv=tmp_path / "no5.csv",
                      packing_csv=tmp_path / "no6.csv")
    assert r.missing == 3 and not r.dry
    text = "\n".join(part6.write(r))
    assert text.count("not measured yet") == 4
    assert part6.headline(r) == "steady states: no tables (see part 6)"


def _path(path: Path, marks: dict[str, dict[str, float]]) -> Path:
    """A drying path's dry.csv: each mark with the synthetic state table's values of its state, changed by
    the given factors (ratio columns) or offsets (EL/EL0, C/C0, R/R0, the consistency error)."""
    base = part6.rows(_states(path.with_suffix(".base.csv"), {}, {}, {}))
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLS)
        w.writeheader()
        for name, change in marks.items():
            row = dict(base[name.removesuffix("_held")], state=name)
            for k, v in change.items():
                if k in ("R/R0", "EL/EL0", "C/C0", "consistency_error_mean_pct"):
                    row[k] = float(row[k]) + v
                else:
                    row[k] = float(row[k]) * v
            w.writerow(row)
    return path


def test_drying_path_marks_against_the_states(tmp_path) -> None:
    """A path whose turgor_100 mark holds 0.5 % more mass (X/X0) and is 0.3 % rounder (R/R0, relative in
    stage 1) and whose moisture_040 mark, and the one after the hold, are 0.05 more elongated: exactly
    those figures are beyond the tolerances, counted by stage in the table and the headline; marks count
    by their state's stage."""
    states = _states(tmp_path / "states.csv", {}, {}, {})
    dry = _path(tmp_path / "dry.csv", {"fresh": {}, "turgor_100": {"X/X0": 1.005, "R/R0": 0.0027},
                                       "moisture_040": {"EL/EL0": 0.05, "A/A0": 1.004},
                                       "moisture_040_held": {"EL/EL0": 0.05}})
    r = part6.compute(states, tmp_path / "no.csv", tmp_path / "no2.csv", dry_csvs=(("the default rate", dry),),
                      bench_ompi_csv=None, packing_csv=None)
    cmp_ = part6.path_against_states(r.dry["the default rate"], r.states)
    assert [m for m, _, _, _ in cmp_] == ["fresh", "turgor_100", "moisture_040", "moisture_040_held"]
    assert [(s, st) for _, s, st, _ in cmp_][-1] == ("moisture_040", 2)
    beyond = [(m, k) for m, _, _, c in cmp_ for k, _, _, ok in c if not ok]
    assert beyond == [("turgor_100", "X/X0"), ("turgor_100", "R/R0"), ("moisture_040", "EL/EL0"),
                      ("moisture_040_held", "EL/EL0")]
    text = "\n".join(part6.write(r))
    # stage 1's R/R0 is relative (0.0027 on 0.9: +0.30 %), stage 2's EL/EL0 absolute
    assert "| turgor_100 | 1000 | 4 of 6 | X/X0 +0.50 %, R/R0 +0.30 % |" in text
    assert "| moisture_040 | 1000 | 5 of 6 | EL/EL0 +0.050 |" in text
    assert "| fresh | 1000 | 6 of 6 | - |" in text
    # stage 1: fresh and turgor_100, six figures each; stage 2: two marks of six
    assert "Path at the default rate: stage 1: 10 of 12 figures within; stage 2: 10 of 12 figures within." in text
    assert part6.headline(r).endswith(
        "drying path (the default rate) against the states: stage 1 10 of 12 figures within, "
        "stage 2 10 of 12 figures within")


def test_open_mpi_benchmark_beside_the_wheels(tmp_path) -> None:
    """With bench_cell_openmpi.csv the part shows its cost table after the wheel's, names both stacks, sets
    their message costs side by side, and the headline adds its ratios; a table without the stack's column
    is the wheel's MPICH."""
    states = _states(tmp_path / "states.csv", {}, {}, {})
    r = part6.compute(states, tmp_path / "no.csv", _bench(tmp_path / "b.csv", latency=(1.14, 0.27)), dry_csvs=(),
                      bench_ompi_csv=_bench(tmp_path / "o.csv", "openmpi", (0.93, 0.96), (0.35, 0.28)),
                      packing_csv=None)
    text = "\n".join(part6.write(r))
    assert "with MPICH (the PyPI wheel) (9 interleaved repeats" in text
    assert "The same runs with Open MPI (the site build), `bench_cell_openmpi.csv`" in text
    i, j = text.index("| 2 | cell | 894 | 58.0 | 64.9 | 1.05 |"), text.index("| 2 | cell | 894 | 58.0 | 64.9 | 0.96 |")
    assert i < j
    assert "| MPICH (the PyPI wheel) | 1.14 | 0.27 |" in text and "| Open MPI (the site build) | 0.35 | 0.28 |" in text
    assert part6.headline(r).endswith("per particle-step 0.97x / 1.05x `sph/taitwater` (1 / 2 ranks; "
                                      "Open MPI 0.93x / 0.96x)")


def _packing(path: Path, cerr: dict[tuple[int, str], float], starts: tuple[str, ...] = ("cold", "fast")) -> Path:
    """packing_ensemble.py's CSV: three seeds, fresh and turgor_100 of the synthetic state table, the consistency
    error of each (seed, start) as given (default -0.1)."""
    base = part6.rows(_states(path.with_suffix(".base.csv"), {}, {}, {}))
    cols = ["seed", "start"] + COLS
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for seed in (12345, 1, 2):
            for start in starts:
                for s in ("fresh", "turgor_100"):
                    w.writerow({**base[s], "seed": seed, "start": start,
                                "consistency_error_mean_pct": cerr.get((seed, start), -0.1)})
    return path


def test_packing_ensemble_in_the_part(tmp_path) -> None:
    """packing.csv's seeds pair by seed: a fast start 0.06 points below the cold run of its seed, in every seed,
    is beyond the 0.05 of the consistency error (standard error 0, though the seeds spread by 0.1), every other
    figure is within; the part names the
    seeds and the headline counts the mean differences."""
    cold = {12345: -0.1, 1: -0.2, 2: -0.3}
    pk = _packing(tmp_path / "packing.csv", {**{(s, "cold"): c for s, c in cold.items()},
                                             **{(s, "fast"): c - 0.06 for s, c in cold.items()}})
    r = part6.compute(tmp_path / "no.csv", tmp_path / "no2.csv", tmp_path / "no3.csv", dry_csvs=(),
                      bench_ompi_csv=None, packing_csv=pk)
    assert r.seeds == ["12345", "1", "2"]
    cerr = [e for e in r.packing if e.quantity == "cerr (%)"]
    assert [e.state for e in cerr] == ["fresh", "turgor_100"]
    assert all(e.diff == pytest.approx(-0.06) and e.se == pytest.approx(0.0, abs=1e-12) and not e.within
               for e in cerr)
    assert sum(e.within for e in r.packing) == len(r.packing) - 2 == 10
    text = "\n".join(part6.write(r))
    assert "Over 3 built cells (the fluid jittered by up to 0.01 x0 with the seeds 12345, 1, 2" in text
    assert "| fresh | cerr (%) | -0.2 | 0.1 | -0.26 | 0.1 | -0.060 | +0.000 | no |" in text
    assert "over 3 built cells: 10 of 12 mean differences within" in part6.headline(r)


def test_packing_ensemble_without_a_start_is_an_error(tmp_path) -> None:
    pk = _packing(tmp_path / "packing.csv", {}, starts=("cold",))
    with pytest.raises(ValueError, match="no rows of 12345 fast, 1 fast, 2 fast"):
        part6.compute(tmp_path / "no.csv", tmp_path / "no2.csv", tmp_path / "no3.csv", dry_csvs=(),
                      bench_ompi_csv=None, packing_csv=pk)


def test_the_extra_benchmark_runs_are_named(tmp_path) -> None:
    """A 'taitwater tiled' or 'cell commstyle=brick' row in the benchmark's table is listed and said what it is;
    without them the part says nothing of them."""
    states = _states(tmp_path / "states.csv", {}, {}, {})
    r = part6.compute(states, tmp_path / "no.csv", _bench(tmp_path / "b.csv", extra=("taitwater tiled",
                      "cell commstyle=brick")), dry_csvs=(), packing_csv=None, bench_ompi_csv=None)
    text = "\n".join(part6.write(r))
    assert "| 2 | taitwater tiled | 894 | 60.0 |" in text and "| 2 | cell commstyle=brick | 894 | 60.0 |" in text
    assert "`taitwater tiled`: `sph/taitwater` with `comm_style tiled`" in text
    assert "`cell commstyle=brick`: the cell with `brick`" in text
    assert part6.headline(r).endswith("per particle-step 0.97x / 1.05x `sph/taitwater` (1 / 2 ranks)")
    plain = "\n".join(part6.write(part6.compute(states, tmp_path / "no.csv", _bench(tmp_path / "c.csv"), dry_csvs=(),
                                                bench_ompi_csv=None,
                                                packing_csv=None)))
    assert "comm_style tiled" not in plain
