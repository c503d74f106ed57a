"""The report's part 5: the contact variants' table read from cellsph-contact's and cellsph-peel's CSVs,
each target checked on the numbers, and the sentences that say which variant meets what."""

from __future__ import annotations

import csv
from pathlib import Path

from cellsph.studies import part5
from cellsph.studies.contact import STAGE2_KEYS

FIELDS = ["dt", "kind", "nw", "variant", "cerr_mean_pct", "cerr_std_pct", "steady", "steps", "broke",
          *STAGE2_KEYS]


def _stage2(variant: str, kind: str, detached: float, bends: float, el: float, c: float, pmean: float,
            steady: int) -> dict[str, object]:
    return {"variant": variant, "kind": kind, "nw": 100, "dt": 2e-9, "detached_pct": detached,
            "sign_changes": bends, "A/A0": 0.5, "R/R0": 0.5, "EL/EL0": el, "C/C0": c, "Pmean_kPa": pmean,
            "Pmin_kPa": pmean - 1, "steady": steady}


def _write(tmp_path: Path) -> tuple[Path, Path]:
    rows: list[dict[str, object]] = []
    # 'segment' (the decks' name): misses T2 by 0.001 %, breaks nothing, its stage 2 detaches
    for n, e in zip((40, 60, 80, 100, 120, 140, 160), (-0.3, -0.2, 0.0, -0.101, 0.06, 0.11, 0.11)):
        rows.append({"variant": "segment", "kind": "fresh", "nw": n, "dt": 4e-9, "cerr_mean_pct": e,
                     "cerr_std_pct": 0.02, "steady": 1.0, "steps": 1e5})
    rows += [{"variant": "segment", "kind": "fresh-dt", "nw": 100, "dt": 2e-9, "cerr_mean_pct": -0.08,
              "cerr_std_pct": 0.01, "steady": 1.0, "steps": 1e5},
             _stage2("segment", "moisture_060", 20, 6, 1.4, 0.84, 0.03, 0),
             _stage2("segment", "moisture_040", 31, 8, 1.601, 0.79, 0.05, 0),
             _stage2("segment", "moisture_020", 41, 8, 1.77, 0.75, 0.16, 0)]
    # 'segment-attract': every target met
    for n in (60, 80, 100, 120, 140, 160):
        rows.append({"variant": "segment-attract", "kind": "fresh", "nw": n, "dt": 4e-9, "cerr_mean_pct": 0.05,
                     "cerr_std_pct": 0.001, "steady": 1.0, "steps": 1e5})
    rows += [{"variant": "segment-attract", "kind": "fresh-dt", "nw": 100, "dt": 2e-9, "cerr_mean_pct": 0.05,
              "cerr_std_pct": 0.001, "steady": 1.0, "steps": 1e5},
             _stage2("segment-attract", "moisture_060", 1, 40, 1.1, 0.95, 1.0, 1),
             _stage2("segment-attract", "moisture_040", 1.5, 40, 1.5, 0.9, 1.0, 1),
             _stage2("segment-attract", "moisture_020", 0, 44, 1.55, 0.86, -9.0, 1)]
    # 'today': one resolution, its time step breaks, no stage 2
    rows += [{"variant": "today", "kind": "fresh", "nw": 100, "dt": 1e-9, "cerr_mean_pct": 0.05,
              "cerr_std_pct": 0.001, "steady": 1.0, "steps": 1e5},
             {"variant": "today", "kind": "fresh-dt", "nw": 100, "dt": 2e-9, "broke": 1}]
    contact = tmp_path / "contact.csv"
    with open(contact, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    peel = tmp_path / "peel.csv"
    with open(peel, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["ref", "virtual", "capacity_Pa"])
        w.writeheader()
        w.writerows([{"ref": "none", "virtual": "segment", "capacity_Pa": 383.4},
                     {"ref": "none", "virtual": "segment", "capacity_Pa": 446.4},
                     {"ref": "none", "virtual": "segment/attract", "capacity_Pa": 210.6},
                     {"ref": "both", "virtual": "yes", "capacity_Pa": 999.0}])
    return contact, peel


def test_targets_on_a_synthetic_table(tmp_path) -> None:
    r = part5.compute(*_write(tmp_path))
    by = {f.name: f for f in r.figures}
    assert r.decks is by["segment"]
    assert part5.score(by["segment"]) == (["T1", "T3", "T8"], [])           # -0.101 % is not <= 0.1 %
    assert part5.score(by["segment-attract"]) == ([f"T{k}" for k in range(1, 9)], [])
    # one resolution: T1 not measured; the broken time step fails T3; no stage 2: T4-T8 not measured
    assert part5.score(by["today"]) == (["T2"], ["T1", "T4", "T5", "T6", "T7", "T8"])
    assert by["segment"].capacity == (383.4, 446.4) and by["segment-attract"].capacity == (210.6, 210.6)
    assert by["today"].capacity is None                                     # ref none, virtual yes: not in peel.csv
    text = "\n".join(part5.write(r))
    assert "| **segment** (decks) | -0.101 +- 0.020 | 0.200 | steady | - | 383-446 | flaccid cell, Eq. 17 | " \
           "20 / 31 / 41 | 8 | 1.60 / 1.77 | 0.79 / 0.75 | 0.0 | 0 of 3 | 3: T1, T3, T8 |" in text
    assert "| today | +0.050 +- 0.001 | 0.050 (1 of 6) | breaks | - | - | - |" in text
    assert "it meets T1, T3, T8 (3 of 8)" in text
    assert "`segment-attract` meets 8 (T1, T2, T3, T4, T5, T6, T7, T8): also T2, T4, T5, T6, T7" in text
    assert "leaves 31 / 41 % of the wall detached against 2 / 0 %" in text
    # a variant meets every stage-2 target here, so the closing sentence on the force budget is not written
    assert "No variant meets every stage-2 target" not in text
    assert part5.headline(r) == "contact: the decks' `segment` meets 3 of 8 targets (the most any of 3 variants meets: 8)"


def test_the_shipped_table(tmp_path) -> None:
    """docs/results/contact.csv: the decks' row is read from it as cellsph-contact wrote it."""
    r = part5.compute()
    assert r.decks is not None and r.missing == 0
    rows = [row for row in csv.DictReader(open(part5.CONTACT_CSV)) if row["variant"] == part5.DECKS]
    e100 = next(float(row["cerr_mean_pct"]) for row in rows if row["kind"] == "fresh" and float(row["nw"]) == 100)
    assert r.decks.cerr[100][0] == e100
    assert f"| **{part5.DECKS}** (decks) | {e100:+.3f} +- " in "\n".join(part5.write(r))


def test_without_the_table(tmp_path) -> None:
    r = part5.compute(tmp_path / "none.csv", tmp_path / "none.csv")
    assert r.missing == 1 and r.decks is None
    assert "(not measured yet" in "\n".join(part5.write(r))
