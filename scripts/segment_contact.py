#!/usr/bin/env python3
"""The wall-fluid contact by segments against the point contacts: the consistency error against n_w.

For each n_w, runs the fresh state (``inputs/fresh.lmp``, the decks' defaults otherwise) with two
contacts, side by side on one rank each:

* ``points``: the point contacts the decks used until 2026-12-21 (``-var virtual yes -var r0fwratio
  1.15``): every fluid-wall pair and every element midpoint within r0 = 1.15 x0 pushes along the line
  that joins the two;
* ``segment``: ``-var virtual segment -var r0fwratio 1.0`` (pair cellwall/lj ``virtual segment``): each
  wall element pushes the fluid along its own normal, with r0 = x0; the attraction stays with the
  fluid-wall pairs (Eq. 5, beyond r0);
* ``segment/attract``: the same with the attraction through the elements too (``virtual
  segment/attract``), no direct fluid-wall pairs at all.

and writes a markdown table: the steady-window mean and spread of the consistency error, its two
virial parts as layers on the wall line (d = |part| n_w / (200 pi), in wall spacings: the contact's
layer is the gap at which it holds the fluid when the contact is normal to the wall), the steps and
the wall time; then, at ``--dt-nw``, the fresh state at larger steps (``-var dtstage1 DT``): steady,
its steps and its error.

    .venv/bin/python scripts/segment_contact.py --out runs/segment -o docs/results/segment.md
    .venv/bin/python scripts/segment_contact.py --out runs/segment --no-run -o ...   # table only

n_w other than 40 and 100 need a data file (made in ``--out`` when missing).  Timings are those of two
runs side by side; compare them within a row.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import math
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
sys.path.insert(0, str(REPO / "analysis"))
from cellsph.runs.states import read_final  # noqa: E402
from cellsph.studies.common import write_page  # noqa: E402

CONTACTS = {"points": {"virtual": "yes", "r0fwratio": "1.15"},
            "segment": {"virtual": "segment", "r0fwratio": "1.0"},
            "segment/attract": {"virtual": "segment/attract", "r0fwratio": "1.0"}}


def datafile(out: Path, nw: int) -> Path:
    shipped = REPO / "inputs" / "data" / f"cell_nw{nw}.data"
    if shipped.is_file():
        return shipped
    path = out / f"cell_nw{nw}.data"
    if not path.is_file():
        out.mkdir(parents=True, exist_ok=True)
        subprocess.run([str(BIN / "cellsph-build-cell"), "-o", str(path), "--nw", str(nw), "--jitter", "0.01"],
                       check=True, stdout=subprocess.DEVNULL)
    return path


def run_dir(out: Path, contact: str, nw: int, dt: str | None = None) -> Path:
    return out / (f"{contact.replace('/', '-')}_nw{nw}" + (f"_dt{dt}" if dt else ""))


def run(out: Path, contact: str, nw: int, dt: str | None = None) -> float:
    """One fresh run (skipped when finished); its wall time (s, 0 when skipped)."""
    d = run_dir(out, contact, nw, dt)
    if (d / "final.txt").is_file():
        return 0.0
    var = {"nw": str(nw), "datafile": str(datafile(out, nw)), "outdir": str(d), **CONTACTS[contact]}
    if dt:
        var["dtstage1"] = dt
    cmd = [str(BIN / "lmp"), "-in", "inputs/fresh.lmp", "-log", "none", "-nocite"]
    for k, v in var.items():
        cmd += ["-var", k, v]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    (d / "wall.txt").parent.mkdir(parents=True, exist_ok=True)
    (d / "wall.txt").write_text(f"{wall:.1f}\n")
    if p.returncode != 0:
        (d / "error.txt").write_text(p.stdout[-3000:] + p.stderr[-2000:])
    return wall


def row(out: Path, contact: str, nw: int, dt: str | None = None) -> dict | None:
    d = run_dir(out, contact, nw, dt)
    if not (d / "final.txt").is_file():
        return {"broke": (d / "error.txt").read_text().strip().splitlines()[-1] if (d / "error.txt").is_file()
                else "not run"}
    f = read_final(d / "final.txt")
    layer = lambda part: abs(float(part)) * nw / (200 * math.pi)  # noqa: E731
    return {"cerrmean": float(f["cerrmean"]), "cerrstd": float(f["cerrstd"]), "fluid": float(f["cerrfluid"]),
            "contact": float(f["cerrcontact"]), "dfluid": layer(f["cerrfluid"]), "dcontact": layer(f["cerrcontact"]),
            "steps": int(float(f["step"])), "steady": int(float(f["steady"])),
            "wall": float((d / "wall.txt").read_text()) if (d / "wall.txt").is_file() else float("nan")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "segment", help="run directory (default %(default)s)")
    ap.add_argument("--nw", default="40,60,80,100,120,140,160", help="n_w list (default %(default)s)")
    ap.add_argument("--dt", default="6e-9,8e-9", help="larger stage-1 steps tried at --dt-nw (default %(default)s)")
    ap.add_argument("--dt-nw", type=int, default=100, help="n_w of the time-step ladder (default %(default)s)")
    ap.add_argument("--jobs", type=int, default=2, help="runs side by side (default %(default)s)")
    ap.add_argument("--no-run", action="store_true", help="only write the table of what has run")
    ap.add_argument("-o", "--output", type=Path, help="markdown file to write")
    ns = ap.parse_args(argv)
    nws = [int(x) for x in ns.nw.split(",")]
    dts = [x for x in ns.dt.split(",") if x]
    jobs = [(c, nw, None) for nw in nws for c in CONTACTS] + [(c, ns.dt_nw, dt) for dt in dts for c in CONTACTS]
    if not ns.no_run:
        with concurrent.futures.ThreadPoolExecutor(ns.jobs) as ex:
            for (c, nw, dt), w in zip(jobs, ex.map(lambda j: run(ns.out, *j), jobs)):
                print(f"segment_contact: {c} n_w = {nw}{f' dt {dt}' if dt else ''}: {w:.0f} s", flush=True)
    lines = ["# The wall-fluid contact by segments against the point contacts", "",
             f"Written {datetime.date.today().isoformat()} by `scripts/segment_contact.py --nw {ns.nw} --dt {ns.dt}` "
             "(the fresh state, Table 1, the decks' defaults otherwise; two 1-rank runs side by side). "
             "`points`: `-var virtual yes -var r0fwratio 1.15` (every fluid-wall pair and element midpoint "
             "within 1.15 x0 pushes along the line joining them; the decks until 2026-12-21); `segment`: `-var "
             "virtual segment -var r0fwratio 1.0` (each wall element pushes along its normal, r0 = x0, the "
             "fluid-wall pairs attract beyond r0; the decks since 2026-12-21); `segment/attract`: the elements "
             "also attract, no fluid-wall pairs. Consistency error: mean "
             "+- spread over the steady window (%); d_fluid, d_contact: its two virial parts as layers on the "
             "wall line, in wall spacings (docs/decks.md, 'The consistency error's two parts').", "",
             "| n_w | contact | consistency error (%) | cerrfluid / cerrcontact (%) | d_fluid / d_contact (x0) | "
             "steps | steady | wall time (s) |", "|---|---|---|---|---|---|---|---|"]
    for nw in nws:
        for c in CONTACTS:
            r = row(ns.out, c, nw)
            if r is None or "broke" in r:
                lines.append(f"| {nw} | {c} | {r['broke'] if r else '-'} | | | | | |")
                continue
            lines.append(f"| {nw} | {c} | {r['cerrmean']:+.3f} +- {r['cerrstd']:.3f} | {r['fluid']:+.3f} / "
                         f"{r['contact']:+.3f} | {r['dfluid']:.3f} / {r['dcontact']:.3f} | {r['steps']} | "
                         f"{'yes' if r['steady'] else 'no'} | {r['wall']:.0f} |")
    if dts:
        lines += ["", f"Larger stage-1 steps at n_w = {ns.dt_nw} (`-var dtstage1 DT`; the decks' own step is "
                  "dtcfl h0 / c):", "", "| dt (s) | contact | consistency error (%) | steps | steady |",
                  "|---|---|---|---|---|"]
        for dt in dts:
            for c in CONTACTS:
                r = row(ns.out, c, ns.dt_nw, dt)
                if r is None or "broke" in r:
                    lines.append(f"| {dt} | {c} | breaks: {r['broke'] if r else '-'} | | |")
                    continue
                lines.append(f"| {dt} | {c} | {r['cerrmean']:+.3f} +- {r['cerrstd']:.3f} | {r['steps']} | "
                             f"{'yes' if r['steady'] else 'no'} |")
    write_page("\n".join(lines) + "\n", ns.output, "segment_contact")
    return 0


if __name__ == "__main__":
    sys.exit(main())
