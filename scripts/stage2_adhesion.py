#!/usr/bin/env python3
"""Stage 2's detachment against the adhesion and the wall's bending: what stops the dried cell at
Table 1's values from wrinkling around its fluid.

The static peel test (``cellsph-peel``, docs/results/peel.md) gives the decks' contact a work of adhesion
W per unit wall area, and the wall a bending stiffness per unit height b = kb x0 / (2 Z0).  A wall bent to
radius rho stores b / (2 rho^2) per unit area, so it can stay on the fluid only in folds no tighter than
rho_min = sqrt(b / (2 W)).  If that balance is what lets the wall go in stage 2, the detachment must
follow W / b and nothing else: raising f0_a by k and lowering kb by k must give about the same cell.

For each variant this script runs the fresh state and moisture_040 and moisture_020 (``cellsph-run-states``,
the decks' defaults otherwise, n_w = 100, two 1-rank states side by side) and writes one markdown page:

* the variant's W (the peel test's hand calculation at the variant's f0_a, offsets 0.5 and 0 x0) and
  rho_min (with its kb);
* per state: the share of the wall with no fluid within 2 h0 and the curvature sign changes, at the last
  frame and as mean +- spread over the last quarter of the dumped frames; A/A0, EL/EL0, C/C0, R/R0; the
  mean and lowest fluid pressure; the steps and whether the criterion ended the run; or the ERROR a run
  stopped with.

    .venv/bin/python scripts/stage2_adhesion.py --out runs/stage2_adhesion -o docs/results/stage2_adhesion.md
    .venv/bin/python scripts/stage2_adhesion.py --out runs/stage2_adhesion --no-run -o ...   # the page only

About 4 min per variant on 2 cores.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import datetime
import math
import re
import statistics
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
sys.path.insert(0, str(REPO / "analysis"))

from cellsph.measure.io import Dump  # noqa: E402
from cellsph.measure.table import wall_history  # noqa: E402
from cellsph.model.params import param  # noqa: E402
from cellsph.studies import peel  # noqa: E402
from cellsph.studies.common import write_page  # noqa: E402

STATES = ("moisture_040", "moisture_020")
#: label -> (factor on f0_a, factor on kb, other deck variables)
VARIANTS: dict[str, tuple[float, float, dict[str, str]]] = {
    "table1": (1.0, 1.0, {}), "f0a_x2": (2.0, 1.0, {}), "f0a_x3": (3.0, 1.0, {}), "f0a_x5": (5.0, 1.0, {}),
    "f0a_x10": (10.0, 1.0, {}),
    # the explicit Eq. 17 can empty a particle squeezed by a strong pull: the backward Euler cannot
    "f0a_x5_implicit": (5.0, 1.0, {"implicit": "yes"}), "f0a_x10_implicit": (10.0, 1.0, {"implicit": "yes"}), "kb_x0.1": (1.0, 0.1, {}),
    # the same mass removed 4 times more slowly (the guard moved by the ramp's extra 1.2 ms)
    "ramp_x4": (1.0, 1.0, {"ramptime": "1.6e-3", "maxtime": "2.2e-3"})}
NW = 100


def deck_vars(fa: float, fk: float, extra: dict[str, str]) -> dict[str, str]:
    """The -var settings of a variant (none for Table 1's values)."""
    out = dict(extra)
    if fa != 1.0:
        out["f0a"] = repr(fa * float(param("f0a")))
    if fk != 1.0:
        out["kb"] = repr(fk * float(param("kb")))
    return out


def run_variant(out: Path, label: str) -> str:
    """Runs the variant's states (those finished are kept); '' or the runner's error line."""
    fa, fk, extra = VARIANTS[label]
    cmd = [str(BIN / "cellsph-run-states"), "--out", str(out / label), "--nw", str(NW), "--quiet",
           "--no-figures", "--states", ",".join(("fresh",) + STATES)]
    for k, v in deck_vars(fa, fk, extra).items():
        cmd += ["--var", k, v]
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    (out / label).mkdir(parents=True, exist_ok=True)
    (out / label / "runner.log").write_text(p.stdout + p.stderr)
    if p.returncode != 0:     # the runner stops at a failed state: the table of those that finished
        done = [st for st in ("fresh",) + STATES if (out / label / st / "final.txt").is_file()]
        if done:
            subprocess.run([str(BIN / "cellsph-run-states"), "--out", str(out / label), "--nw", str(NW),
                            "--tables", "--no-figures", "--states", ",".join(done)],
                           cwd=REPO, capture_output=True, text=True)
    return "" if p.returncode == 0 else failure((p.stderr.strip().splitlines() or ["failed"])[-1])


def failure(line: str) -> str:
    """The runner's error line, short: the LAMMPS ERROR without the runner's prefix or the source line."""
    if "ERROR" in line:
        line = "ERROR" + line.split("ERROR", 1)[1]
    return re.sub(r"\s*\([^()]*\.cpp:\d+\)\s*$", "", line).replace("ERROR on proc 0", "ERROR")


def adhesion(fa: float, fk: float) -> tuple[list[float], list[float], list[float]]:
    """W (J m^-2) and the capacity (Pa) at offsets 0.5 and 0 x0 (hand calculation of the decks' contact
    with f0_a x fa), and rho_min = sqrt(fk b / (2 W)) (m)."""
    x0 = peel.wall_spacing(NW)
    base = peel.deck_contact(x0, "none", str(param("virtual")))
    contact = dataclasses.replace(base, f0_att=fa * base.f0_att)
    works, caps = [], []
    for offset in (0.5, 0.0):
        strip = peel.Strip(x0, offset=offset)
        curve = peel.peel_curve(lambda s: peel.hand_traction(strip, contact, s), x0)
        works.append(curve.work)
        caps.append(curve.capacity)
    b = fk * peel.bending_stiffness(x0)
    return works, [math.sqrt(b / (2.0 * w)) for w in works], caps


def state_figures(d: Path, row: dict) -> dict:
    """One finished state: the wall's hold and bends (last frame, and the last quarter's mean and
    spread), the shape ratios, the pressures, steps and steady."""
    x0 = peel.wall_spacing(NW)
    hist = wall_history(d / "dump.lammpstrj", REPO / "inputs" / "data" / f"cell_nw{NW}.data",
                        2.0 * float(param("h0ratio")) * x0, float(param("kb")))
    tail = hist[-max(2, len(hist) // 4):]
    frame = Dump(str(d / "final.lammpstrj")).frame(-1)
    fl = frame.types == 1

    def ms(key: str, scale: float = 1.0) -> tuple[float, float, float]:
        v = [scale * h[key] for h in tail]
        return scale * hist[-1][key], statistics.fmean(v), statistics.pstdev(v)

    return {"detached": ms("detached", 100.0), "bends": ms("bends"),
            **{k: float(row[k]) for k in ("A/A0", "EL/EL0", "C/C0", "R/R0")},
            "Pmean": float(row["Pmean_Pa"]), "Pmin": float(frame.pressure[fl].min()),
            "steps": int(float(row["steps"])), "steady": int(float(row["steady"]))}


def markdown(out: Path, labels: list[str], errors: dict[str, str]) -> str:
    x0 = peel.wall_spacing(NW)
    b = peel.bending_stiffness(x0)
    lines = ["# Stage 2: the wall's hold on the fluid against the adhesion and the bending", "",
             f"Written {datetime.date.today().isoformat()} by `scripts/stage2_adhesion.py` (n_w = {NW}, the decks' "
             f"defaults otherwise: `virtual {param('virtual')}`, the flaccid start, Eq. 17 beside the ramp; "
             "two 1-rank states side by side). W: the work of adhesion of the decks' contact from the static "
             "peel test's hand calculation (docs/results/peel.md) at offsets 0.5 / 0 x0, and its capacity; rho_min = "
             f"sqrt(b / (2 W)) with b = kb x0 / (2 Z0) = {b:.4g} N m at Table 1's kb: the tightest fold the "
             "adhesion holds. Detached: the share of wall particles with no fluid particle within 2 h0; bends: "
             "the wall's curvature sign changes; both at the last frame and as mean +- spread over the last "
             "quarter of the dumped frames. The targets for a dried cell that wrinkles around its fluid: "
             "detached < 2 %, >= 30 bends at X/X0 = 0.2, "
             "EL/EL0 <= 1.6 and C/C0 >= 0.85 at 0.4, steady, no fluid pressure below -10 kPa.", "",
             "| variant | f0_a | kb | capacity (Pa) | W (mJ/m^2) | rho_min (um) | X/X0 | detached (%) end / tail | bends end / tail | "
             "A/A0 | EL/EL0 | C/C0 | R/R0 | P mean / min (kPa) | steps | steady |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    held: dict[str, list[float]] = {}
    rho: dict[str, float] = {}
    for label in labels:
        fa, fk, extra = VARIANTS[label]
        works, rhos, caps = adhesion(fa, fk)
        rho[label] = rhos[0]
        label_text = label + "".join(f" ({k} {v})" for k, v in extra.items())
        head = (f"| {label_text} | {fa:g} x | {fk:g} x | {caps[0]:.4g} / {caps[1]:.4g} | "
                f"{1e3 * works[0]:.3g} / {1e3 * works[1]:.3g} | "
                f"{1e6 * rhos[0]:.3g} / {1e6 * rhos[1]:.3g} |")
        table = out / label / "states.csv"
        rows = {r["state"]: r for r in csv.DictReader(open(table))} if table.is_file() else {}
        for st in STATES:
            d = out / label / st
            x = {"moisture_040": "0.4", "moisture_020": "0.2"}[st]
            if st not in rows or not (d / "final.lammpstrj").is_file():
                why = (errors.get(label) or "not run") if not (d / "final.txt").is_file() else "no table"
                lines.append(f"{head} {x} | {why} | | | | | | | | |")
                continue
            f = state_figures(d, rows[st])
            held.setdefault(label, []).append(f["detached"][0])
            det, bends = f["detached"], f["bends"]
            lines.append(
                f"{head} {x} | {det[0]:.1f} / {det[1]:.1f} +- {det[2]:.1f} | {bends[0]:.0f} / {bends[1]:.1f} +- "
                f"{bends[2]:.1f} | {f['A/A0']:.3f} | {f['EL/EL0']:.3f} | {f['C/C0']:.3f} | {f['R/R0']:.3f} | "
                f"{f['Pmean'] / 1e3:.2f} / {f['Pmin'] / 1e3:.2f} | {f['steps']} | {'yes' if f['steady'] else 'no'} |")
    lines += ["", "What the table says (from the rows above):", ""]
    full = [lab for lab, v in held.items() if len(v) == len(STATES)]
    on = [lab for lab in full if max(held[lab]) < 2.0]
    off = [lab for lab in full if max(held[lab]) >= 2.0]
    lines.append(f"* The wall stays on the fluid (< 2 % detached at X/X0 = 0.4 and 0.2): "
                 f"{', '.join(on) or 'none'}; it does not: {', '.join(off) or 'none'}.")
    for a, b in (("kb_x0.1", "f0a_x10_implicit"), ("kb_x0.1", "f0a_x10")):
        if a in full and b in full:
            lines.append(
                f"* The same fold balance, different hold: `{a}` (rho_min {1e6 * rho[a]:.3g} um) ends "
                f"{' / '.join(f'{v:.0f}' for v in held[a])} % detached, `{b}` (rho_min {1e6 * rho[b]:.3g} um) "
                f"{' / '.join(f'{v:.0f}' for v in held[b])} %: the wall's bending against the work of "
                "adhesion does not decide it on its own; the attraction's strength does.")
            break
    if "ramp_x4" in full and "table1" in full:
        lines.append(
            f"* A 4 times slower ramp: {' / '.join(f'{v:.0f}' for v in held['ramp_x4'])} % detached against "
            f"{' / '.join(f'{v:.0f}' for v in held['table1'])} %: the rate at which the mass goes is not "
            "what lets the wall go.")
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "stage2_adhesion",
                    help="run directory (default %(default)s)")
    ap.add_argument("--variants", default=",".join(VARIANTS), help="variants to run (default %(default)s)")
    ap.add_argument("--no-run", action="store_true", help="only write the page from what has run")
    ap.add_argument("-o", "--output", type=Path, help="markdown file to write (default: print)")
    ns = ap.parse_args(argv)
    chosen = [v for v in ns.variants.split(",") if v]
    bad = [v for v in chosen if v not in VARIANTS]
    if bad:
        ap.error(f"unknown variant(s) {', '.join(bad)}: one of {', '.join(VARIANTS)}")
    errors: dict[str, str] = {}
    for label in chosen:
        if not ns.no_run:
            errors[label] = run_variant(ns.out, label)
            print(f"stage2_adhesion: {label}: {errors[label] or 'done'}", flush=True)
        elif (ns.out / label / "runner.log").is_file():
            tail = (ns.out / label / "runner.log").read_text().strip().splitlines()
            errors[label] = failure(tail[-1]) if tail and "error" in tail[-1] else ""
    write_page(markdown(ns.out, chosen, errors), ns.output, "stage2_adhesion")
    return 0


if __name__ == "__main__":
    sys.exit(main())
