"""cellsph-analyse: the states table on 1 and 2 MPI ranks, figures, and one-line errors."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis_synth import write_dump
from cellsph.model.builder import CellSpec, build_cell, write_data
from helpers import MPIEXEC, REPO

PY = Path(sys.executable)
# (label, X/X0 in the manifest, semi-axes scale of the wall a, b relative to R0, fluid mass fraction)
STATES = [("fresh", "1.0", 1.00, 1.00, 1.0), ("100kPa", "-", 0.99, 0.99, 0.95), ("X0.6", "0.6", 0.95, 0.70, 0.6),
          ("X0.2", "0.2", 0.85, 0.45, 0.2)]


def cli(*args: str, nprocs: int = 1, check: bool = True) -> subprocess.CompletedProcess:
    cmd = [str(PY), "-m", "cellsph.measure.cli", *map(str, args)]
    if nprocs > 1:
        cmd = [str(MPIEXEC), "-n", str(nprocs)] + cmd
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc


def make_states(root: Path, nw: int = 40, variants=("model",)) -> Path:
    """Synthetic results dir: per state a data file and a 3-frame dump of an elliptic cell; manifest.csv."""
    lines = ["label,x_over_x0,dump,data,variant,reference"]
    for iv, var in enumerate(variants):
        for label, x, sa, sb, frac in STATES:
            d = root / f"{var}_{label}"
            d.mkdir(parents=True)
            spec = CellSpec(n_w=nw, fraction=frac)
            cell = build_cell(spec)
            write_data(cell, d / "cell.data")
            frames = []
            for f in range(3):
                k = 1.0 + 0.01 * iv + 0.002 * (f - 1)       # steady window: mean over the frames = k
                xy = cell.xy * np.array([sa * k, sb * k])
                frames.append((1000 * f, xy))
            write_dump(d / "dump.lammpstrj", frames, cell)
            lines.append(f"{label},{x},{d.name}/dump.lammpstrj,{d.name}/cell.data,{var},{1 if label == 'fresh' else ''}")
    (root / "manifest.csv").write_text("\n".join(lines) + "\n")
    return root


def read(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_table_one_and_two_ranks_identical(tmp_path) -> None:
    res = make_states(tmp_path / "results")
    cli("table", "--manifest", res, "-o", tmp_path / "t1.csv", "--window", 3, "--figure", tmp_path / "f1.png",
        "--snapshots", tmp_path / "s1.png", "--quiet")
    cli("table", "--manifest", res, "-o", tmp_path / "t2.csv", "--window", 3, "--quiet", nprocs=2)
    assert (tmp_path / "t1.csv").read_bytes() == (tmp_path / "t2.csv").read_bytes()
    rows = read(tmp_path / "t1.csv")
    assert [r["label"] for r in rows] == ["fresh", "100kPa", "X0.6", "X0.2"]
    by = {r["label"]: r for r in rows}
    # X/X0 from the fluid mass for the state given as '-'
    assert by["100kPa"]["x_source"] == "mass" and float(by["100kPa"]["x_over_x0"]) == pytest.approx(0.95, rel=1e-12)
    # the wall is the regular n-gon stretched by (sa, sb) times k: A/A0 = sa sb, EL/EL0 -> sa/sb
    for label, _, sa, sb, _ in STATES:
        r = by[label]
        k2 = np.array([(1 + 0.002 * (f - 1)) ** 2 for f in range(3)])
        assert float(r["A_A0"]) == pytest.approx(sa * sb, rel=1e-12)
        assert float(r["A_A0_std"]) == pytest.approx(sa * sb * k2.std() / k2.mean(), rel=1e-9)
        # a stretched regular polygon keeps its moment ellipse exact: EL = sa/sb, C = sqrt(sb/sa)
        assert float(r["EL_EL0"]) == pytest.approx(max(sa, sb) / min(sa, sb), rel=1e-10)
        assert float(r["C_C0"]) == pytest.approx(math.sqrt(min(sa, sb) / max(sa, sb)), rel=1e-10)
    for f in ("f1.png", "s1.png"):
        assert (tmp_path / f).stat().st_size > 10_000


def test_frames_one_and_two_ranks_identical(tmp_path) -> None:
    res = make_states(tmp_path / "results")
    d = res / "model_X0.6"
    cli("frames", d / "dump.lammpstrj", "--data", d / "cell.data", "-o", tmp_path / "f1.csv", "--reference-frame", -1)
    cli("frames", d / "dump.lammpstrj", "--data", d / "cell.data", "-o", tmp_path / "f2.csv", "--reference-frame", -1,
        nprocs=2)
    assert (tmp_path / "f1.csv").read_bytes() == (tmp_path / "f2.csv").read_bytes()
    rows = read(tmp_path / "f1.csv")
    assert [int(r["step"]) for r in rows] == [0, 1000, 2000]
    assert float(rows[-1]["A_A0"]) == 1.0
    assert float(rows[0]["A_A0"]) == pytest.approx((0.998 / 1.002) ** 2, rel=1e-12)


def test_frame_times_take_the_runs_time_step(tmp_path) -> None:
    """time = step x dt: dt from the last 'timestep' command of the log.lammps beside the dump (a stage-1 deck's
    2e-9 s), Table 1's 1e-9 s without a log, and --dt over both."""
    d = make_states(tmp_path / "results") / "model_X0.6"
    args = ("frames", d / "dump.lammpstrj", "--data", d / "cell.data", "-o")

    def times(*extra: str) -> list[float]:
        cli(*args, tmp_path / "f.csv", *extra)
        return [float(r["time_s"]) for r in read(tmp_path / "f.csv")]

    assert times() == pytest.approx([0.0, 1e-6, 2e-6], rel=1e-12)
    (d / "log.lammps").write_text("timestep        ${dt}\ntimestep        1e-9\nrun 0\ntimestep        2e-9\n")
    assert times() == pytest.approx([0.0, 2e-6, 4e-6], rel=1e-12)
    assert times("--dt", "5e-10") == pytest.approx([0.0, 5e-7, 1e-6], rel=1e-12)


def test_variants_normalised_separately(tmp_path) -> None:
    res = make_states(tmp_path / "results", variants=("model 1", "model 2"))
    cli("table", "--manifest", res / "manifest.csv", "-o", tmp_path / "t.csv", "--figure", tmp_path / "f.png", "-q")
    rows = read(tmp_path / "t.csv")
    assert [r["variant"] for r in rows] == ["model 1"] * 4 + ["model 2"] * 4
    a1 = [float(r["A_A0"]) for r in rows[:4]]
    a2 = [float(r["A_A0"]) for r in rows[4:]]
    assert a1 == pytest.approx(a2, rel=1e-12)          # model 2 is model 1 scaled by 1.01: same ratios
    assert float(rows[4]["A_m2"]) == pytest.approx(float(rows[0]["A_m2"]) * 1.01**2, rel=1e-12)


def test_run_arguments_and_snapshots_timeseries(tmp_path) -> None:
    res = make_states(tmp_path / "results")
    runs = []
    for label, x, *_ in STATES[::2]:
        runs += ["--run", label, x, res / f"model_{label}" / "dump.lammpstrj", res / f"model_{label}" / "cell.data"]
    cli("table", *runs, "-o", tmp_path / "t.csv", "-q")
    assert [r["label"] for r in read(tmp_path / "t.csv")] == ["fresh", "X0.6"]
    cli("snapshots", *runs, "-o", tmp_path / "s.png")
    d = res / "model_X0.2"
    cli("timeseries", "--dump", d / "dump.lammpstrj", "--data", d / "cell.data", "-o", tmp_path / "ts.png",
        "--csv", tmp_path / "ts.csv")
    assert len(read(tmp_path / "ts.csv")) == 3
    assert (tmp_path / "s.png").stat().st_size > 5_000 and (tmp_path / "ts.png").stat().st_size > 5_000


@pytest.mark.parametrize("command", ["frames", "table", "snapshots", "timeseries"])
def test_help(command: str) -> None:
    out = cli(command, "--help").stdout
    assert "usage:" in out and "--output" in out


def _one_line_error(proc: subprocess.CompletedProcess, *words: str) -> None:
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for w in words:
        assert w in lines[0], lines[0]


def test_malformed_inputs_one_line_errors(tmp_path) -> None:
    res = make_states(tmp_path / "results")
    d = res / "model_fresh"
    dump, data = d / "dump.lammpstrj", d / "cell.data"
    # missing file
    _one_line_error(cli("frames", tmp_path / "nope.lammpstrj", "--data", data, "-o", tmp_path / "x.csv", check=False),
                    "nope.lammpstrj", "does not exist")
    _one_line_error(cli("frames", dump, "--data", tmp_path / "no.data", "-o", tmp_path / "x.csv", check=False),
                    "no.data", "does not exist")
    # a dump without positions
    text = dump.read_text().replace("ITEM: ATOMS id mol type x y z", "ITEM: ATOMS id mol type q r z")
    (tmp_path / "nopos.lammpstrj").write_text(text)
    _one_line_error(cli("frames", tmp_path / "nopos.lammpstrj", "--data", data, "-o", tmp_path / "x.csv",
                        check=False), "nopos.lammpstrj", "no positions")
    # a wall that is not a closed ring: one bond removed
    cell = build_cell(CellSpec(n_w=40))
    cell.bonds = cell.bonds[:-1]
    text = write_data(cell, tmp_path / "open.data").read_text().replace("40 bonds", "39 bonds")
    (tmp_path / "open.data").write_text(text)
    _one_line_error(cli("frames", dump, "--data", tmp_path / "open.data", "-o", tmp_path / "x.csv", check=False),
                    "open.data", "closed ring")
    # the same through the states table on 2 ranks: one line, every rank stops
    (res / "bad.csv").write_text("label,x_over_x0,dump,data\nfresh,1,model_fresh/dump.lammpstrj,"
                                 f"{tmp_path / 'open.data'}\n")
    _one_line_error(cli("table", "--manifest", res / "bad.csv", "-o", tmp_path / "x.csv", nprocs=2, check=False),
                    "closed ring")
    # not a dump at all
    (tmp_path / "junk.txt").write_text("hello\n")
    _one_line_error(cli("frames", tmp_path / "junk.txt", "--data", data, "-o", tmp_path / "x.csv", check=False),
                    "junk.txt", "not a LAMMPS text dump")
    assert not (tmp_path / "x.csv").exists()
