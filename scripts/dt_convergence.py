#!/usr/bin/env python3
"""The stage-1 states at Table 1's dt = 1e-9 s against the stage-1 decks' dtstage1 (or a coarser step).

For each n_w, runs fresh, turgor_100 and turgor_000 with ``cellsph-run-states`` twice: with
``--var dt 1e-9`` and with the decks' own step, or with ``--coarse DT`` at that step (the criterion's
sampling, minimum time and guard are model times, so both runs test the same relaxation), then writes a
markdown table of the normalised geometry, the consistency error, the steps and the wall times, and the
largest differences.

    .venv/bin/python scripts/dt_convergence.py --out runs/dtconv -o docs/results/dt_convergence.md
    .venv/bin/python scripts/dt_convergence.py --out runs/dtconv --no-run -o ...   # table only
    .venv/bin/python scripts/dt_convergence.py --out runs/dtconv --coarse 4e-9     # 1e-9 s against 4e-9 s

n_w other than 40 and 100 need a data file: ``cellsph-build-cell -o <out>/cell_nw<N>.data --nw N
--jitter 0.01`` (made here when missing).  Runs use the runner's defaults (states side by side, one
rank each), so the wall times are comparable within a row, not with 2-rank runs.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
STATES = ("fresh", "turgor_100", "turgor_000")


def final(out: Path, state: str) -> dict[str, float | str] | None:
    from cellsph.runs.states import read_final

    p = out / state / "final.txt"
    return read_final(p) if p.is_file() else None


def run(out: Path, nw: int, extra: list[str]) -> None:
    data = REPO / "inputs" / "data" / f"cell_nw{nw}.data"
    cmd = [str(BIN / "cellsph-run-states"), "--nw", str(nw), "--states", ",".join(STATES), "--no-figures",
           "--quiet", "--out", str(out), *extra]
    if not data.is_file():
        data = out.parent / f"cell_nw{nw}.data"
        if not data.is_file():
            subprocess.run([str(BIN / "cellsph-build-cell"), "-o", str(data), "--nw", str(nw), "--jitter", "0.01"],
                           check=True)
        cmd += ["--var", "datafile", str(data)]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO)


def coarse_dir(coarse: float | None) -> str:
    """The runs' directory suffix of the coarse step (the decks' own: dt2)."""
    return "dt2" if coarse is None else f"dt{coarse / 1e-9:g}"


def table(root: Path, nws: list[int], coarse: float | None = None) -> list[str]:
    label = "2e-9" if coarse is None else f"{coarse:g}"
    lines = [f"| n_w | state | steps 1e-9 / {label} s | X/X0 | A/A0 | D/D0 | P/P0 | R/R0 | consistency error (%) | "
             "wall time (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    worst: dict[str, float] = {}
    for nw in nws:
        d1, d2 = root / f"nw{nw}_dt1", root / f"nw{nw}_{coarse_dir(coarse)}"
        f1, f2 = final(d1, "fresh"), final(d2, "fresh")
        if not (f1 and f2):
            continue
        for st in STATES:
            a, b = final(d1, st), final(d2, st)
            if not (a and b):
                continue
            cells = []
            for key, name in (("mass", "X/X0"), ("A", "A/A0"), ("D", "D/D0"), ("P", "P/P0"), ("R", "R/R0")):
                x1, x2 = float(a[key]) / float(f1[key]), float(b[key]) / float(f2[key])
                dev = 100.0 * (x2 / x1 - 1.0)
                worst[name] = max(worst.get(name, 0.0), abs(dev))
                cells.append(f"{x1:.5f} / {x2:.5f} ({dev:+.3f} %)")
            if st == "turgor_000":          # P = 0: the error is relative to nothing
                cerr = "-"
            else:
                cerr = f"{float(a['cerrmean']):+.3f} / {float(b['cerrmean']):+.3f}"
                worst["consistency error (points)"] = max(worst.get("consistency error (points)", 0.0),
                                                          abs(float(a["cerrmean"]) - float(b["cerrmean"])))
            walls = [float((d / st / "wall_time.txt").read_text()) for d in (d1, d2)]
            steps = " / ".join(f"{int(float(f['step']))}{'' if float(f['steady']) else ' (guard)'}" for f in (a, b))
            lines.append(f"| {nw} | {st} | {steps} | " + " | ".join(cells) + f" | {cerr} | "
                         f"{walls[0]:.1f} / {walls[1]:.1f} |")
    lines += ["", "Largest differences: " + ", ".join(f"{k} {v:.4f}" + ("" if "points" in k else " %")
                                                   for k, v in worst.items()) + "."]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/dtconv", help="directory of the runs (default %(default)s)")
    ap.add_argument("--nw", default="40,100,160", help="resolutions (default %(default)s)")
    ap.add_argument("--no-run", action="store_true", help="write the table from the runs there")
    ap.add_argument("--coarse", type=float, default=None, metavar="DT",
                    help="compare with this step (s) instead of the decks' dtstage1")
    ap.add_argument("-o", "--output", help="markdown file of the table (default: print it)")
    ns = ap.parse_args(argv)
    root = Path(ns.out).resolve()
    nws = [int(n) for n in ns.nw.split(",")]
    if not ns.no_run:
        for nw in nws:
            if not (root / f"nw{nw}_dt1" / "states.csv").is_file():
                run(root / f"nw{nw}_dt1", nw, ["--var", "dt", "1e-9"])
            run(root / f"nw{nw}_{coarse_dir(ns.coarse)}", nw, [] if ns.coarse is None else ["--var", "dt", f"{ns.coarse:g}"])
    text = "\n".join(table(root, nws, ns.coarse)) + "\n"
    if ns.output:
        Path(ns.output).write_text(text)
        print(f"wrote {ns.output}")
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
