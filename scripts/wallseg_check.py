#!/usr/bin/env python3
"""Wall-wall contacts through the elements (``-var wallseg yes``) against the point contacts, on the cases
where the wall crossed itself.

At 10 f0_a the attraction folds the dried cell's wall onto itself, and with the point wall-wall contacts
(the decks' default) a fold passes between two bonded wall atoms of another part of the wall: the report's
part 3 (its 10 f0_a cell at X/X0 = 0.2) and part 2 (``fa_10_long``, X/X0 = 0.4 over 1.5 ms).  This script
runs those two cases and Table 1's X/X0 = 0.2, each with and without ``wallseg``, with the protocol of the
report (part 3: tolerance 1e-2, ramp 0.2 ms, guard 0.35 ms; part 2: guard 1.5 ms), n_w = 100, 1 rank, two
runs side by side, and writes one markdown page: the wall's self-crossings in every dumped frame and the
last one, and the last frame's area (/ pi D0^2 / 4), R, EL, C, mean fluid pressure, steps and whether the
state was steady.  A run whose ``final.txt`` exists in ``--out`` is not run again.

    .venv/bin/python scripts/wallseg_check.py --out runs/wallseg -o docs/results/wallseg.md

About 10 min on 2 cores.
"""

from __future__ import annotations

import argparse
import datetime
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "analysis"))

from cellsph.measure.geometry import self_intersections  # noqa: E402
from cellsph.measure.io import Dump  # noqa: E402
from cellsph.model.params import param  # noqa: E402
from cellsph.runs.launch import run_deck  # noqa: E402
from cellsph.studies.common import md_table, num, write_page  # noqa: E402

NW = 100
F0A10 = f"{10 * param('f0a'):.6g}"
PART3 = {"nw": str(NW), "tol": "1e-2", "maxtime": "3.5e-4", "ramptime": "2e-4"}
#: name -> (deck, deck variables without wallseg, what)
CASES = {
    "f0a_x10_x020": ("moisture_020", {**PART3, "f0a": F0A10}, "X/X0 = 0.2, 10 f0_a (part 3's protocol)"),
    "table1_x020": ("moisture_020", dict(PART3), "X/X0 = 0.2, Table 1 (part 3's protocol)"),
    "fa_10_long": ("moisture_040", {"nw": str(NW), "maxtime": "1.5e-3", "f0a": F0A10},
                   "X/X0 = 0.4, 10 f0_a, 1.5 ms guard (part 2's fa_10_long)"),
}


def runs() -> list[tuple[str, str, dict[str, str]]]:
    """(directory name, deck, variables) of every run: each case without and with wallseg."""
    out = []
    for name, (deck, var, _) in CASES.items():
        out.append((f"{name}-point", deck, dict(var)))
        out.append((f"{name}-wallseg", deck, {**var, "wallseg": "yes"}))
    return out


def final_values(path: Path) -> dict[str, str]:
    """The key-value line of a deck's final.txt."""
    words = next(line for line in path.read_text().splitlines() if line.startswith("state")).split()
    return dict(zip(words[0::2], words[1::2]))


def crossings(outdir: Path) -> tuple[int, int, int]:
    """(frames with a self-crossing wall, most crossings in one frame, crossings in the last frame) over
    dump.lammpstrj and final.lammpstrj."""
    counts = []
    for name in ("dump.lammpstrj", "final.lammpstrj"):
        path = outdir / name
        if not path.is_file():
            continue
        dump = Dump(path)
        for k in range(len(dump)):
            fr = dump.frame(k)
            # the single cell's wall atoms are IDs 1..n_w in ring order (the builder); frames are by ID
            counts.append(self_intersections(fr.xy[fr.types == 2]))
        dump.close()
    return sum(1 for c in counts if c), max(counts, default=0), counts[-1] if counts else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "wallseg", help="run directories (default %(default)s)")
    ap.add_argument("--jobs", type=int, default=2, help="runs side by side (default %(default)s)")
    ap.add_argument("-o", "--output", type=Path, help="the markdown page (default: print it)")
    ns = ap.parse_args(argv)

    todo = [(n, d, v) for n, d, v in runs() if not (ns.out / n / "final.txt").is_file()]
    print(f"wallseg_check: {len(runs())} runs, {len(todo)} to run in {ns.out}", flush=True)

    def one(item: tuple[str, str, dict[str, str]]) -> None:
        name, deck, var = item
        res = run_deck(deck, ns.out / name, var)
        print(f"wallseg_check: {name} {'done' if res.error is None else 'FAILED: ' + res.error} ({res.wall_s:.0f} s)",
              flush=True)

    with ThreadPoolExecutor(max_workers=max(1, ns.jobs)) as pool:
        list(pool.map(one, todo))

    area0 = math.pi * param("D0") ** 2 / 4
    rows = []
    for name, (deck, var, what) in CASES.items():
        for mode in ("point", "wallseg"):
            d = ns.out / f"{name}-{mode}"
            if not (d / "final.txt").is_file():
                rows.append([what, mode, "run failed or missing"] + ["-"] * 9)
                continue
            f = final_values(d / "final.txt")
            bad, most, last = crossings(d)
            rows.append([what, mode, bad, most, last, num(float(f["A"]) / area0, ".4f"), num(float(f["R"]), ".3f"),
                         num(float(f["EL"]), ".3f"), num(float(f["C"]), ".3f"), num(float(f["Pmean"]) / 1e3, ".2f"),
                         f["step"], "yes" if f.get("steady") == "1" else "no"])
    lines = ["# Wall-wall contacts through the elements (`wallseg`)", "",
             f"Written {datetime.date.today().isoformat()} by `scripts/wallseg_check.py` (its docstring says what "
             "each run is). `point`: the decks' default, non-bonded wall atoms repel each other (f0_rw, r0 = x0); "
             "`wallseg`: `-var wallseg yes`, a wall atom is repelled by the lines of the other wall elements "
             "(`pair_style cellwall/lj ... wallseg yes`, docs/styles/pair_cellwall_lj.md). Crossings: pairs of "
             "non-adjacent wall elements that intersect, in the dumped frames and the last one. A/A0: the last "
             "frame's area over pi D0^2/4; R, EL, C: the last frame's roundness, elongation and compactness.", ""]
    lines += md_table(["case", "wall-wall contact", "frames with a crossing", "most crossings in a frame",
                       "crossings at the end", "A/A0", "R", "EL", "C", "mean P (kPa)", "steps", "steady"], rows)
    write_page("\n".join(lines) + "\n", ns.output, "wallseg_check")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
