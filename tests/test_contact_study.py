"""cellsph-contact (the wall-fluid contact study): a miniature run writes the table from its runs."""

from __future__ import annotations

import csv

import pytest

from cellsph.runs.states import read_final
from cellsph.studies.contact import VARIANTS, main


def test_quick_study(tmp_path) -> None:
    out = tmp_path / "contact.md"
    assert main(["--quick", "--variants", "today,ref-both", "--stage2", "moisture_020", "--np", "1",
                 "--runs", str(tmp_path / "runs"), "-o", str(out)]) == 0
    text = out.read_text()
    rows = list(csv.DictReader(open(out.with_suffix(".csv"))))
    for name in ("today", "ref-both"):
        fin = read_final(tmp_path / "runs" / f"{name}_nw40" / "fresh" / "final.txt")
        fresh = [r for r in rows if r["variant"] == name and r["kind"] == "fresh"]
        assert len(fresh) == 1
        # the table's consistency error is the run's steady-window mean
        assert float(fresh[0]["cerr_mean_pct"]) == pytest.approx(fin["cerrmean"], rel=1e-12)
        assert f"| {name} | {fin['cerrmean']:+.3f} +- " in text
        s2 = [r for r in rows if r["variant"] == name and r["kind"] == "moisture_020"]
        assert len(s2) == 1 and 0.0 <= float(s2[0]["detached_pct"]) <= 100.0
    # the variants differ: per-pair references change the steady cell
    a, b = (float(r["cerr_mean_pct"]) for r in rows if r["kind"] == "fresh")
    assert a != b


def test_unknown_variant(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit):
        main(["--variants", "nonsense", "-o", str(tmp_path / "x.md")])
    assert "unknown variant 'nonsense'" in capsys.readouterr().err
    assert "today" in VARIANTS and "ref-both" in VARIANTS


def test_segment_variant_is_the_decks_defaults() -> None:
    """The 'segment' variant names the decks' model in full: each of its deck variables is
    inputs/params.lmp's default, and its cell is the builder's default layout."""
    from cellsph.model.params import param
    from cellsph.studies.part5 import DECKS
    assert DECKS == "segment"                       # the report's part 5 marks this row as the decks'
    v = VARIANTS[DECKS]
    for key, value in v.var.items():
        assert str(param(key)) == value or float(param(key)) == float(value), key
    assert VARIANTS["segment-attract"].var["virtual"] == "segment/attract"
    assert v.build == {"layout": "rings", "volumes": "cells", "eps": "0.5"}


def test_keep_carries_an_earlier_table(tmp_path) -> None:
    """--keep: the figures of variants whose runs are gone come from an earlier report's CSV (nothing
    is run for them), a time step that broke stays 'breaks', and the new CSV carries them again."""
    old = tmp_path / "old.csv"
    fields = ["dt", "kind", "nw", "variant", "cerr_mean_pct", "cerr_std_pct", "steady", "steps", "Pvir_over_P",
              "detached_pct", "sign_changes", "A/A0", "R/R0", "EL/EL0", "C/C0", "Pmean_kPa", "Pmin_kPa", "broke"]
    rows = [{"dt": "1e-09", "kind": "fresh", "nw": "40", "variant": "today", "cerr_mean_pct": "17.1",
             "cerr_std_pct": "0.01", "steady": "1", "steps": "576000", "Pvir_over_P": "0.98"},
            {"dt": "2e-09", "kind": "fresh-dt", "nw": "100", "variant": "today", "broke": "1"},
            {"dt": "1e-09", "kind": "moisture_020", "nw": "100", "variant": "today", "detached_pct": "33.0",
             "sign_changes": "6", "A/A0": "0.4", "R/R0": "0.5", "EL/EL0": "3.64", "C/C0": "0.52",
             "Pmean_kPa": "-203", "Pmin_kPa": "-250", "steady": "0", "steps": "1000000"}]
    with open(old, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    out = tmp_path / "contact.md"
    assert main(["--variants", "today", "--nw", "40", "--dt", "2e-9", "--stage2", "moisture_020",
                 "--runs", str(tmp_path / "runs"), "--keep", str(old), "-o", str(out)]) == 0
    assert not (tmp_path / "runs").exists()                 # nothing ran
    text = out.read_text()
    assert "| today | +17.100 +- 0.010 |" in text
    assert "| today | breaks |" in text
    assert "| today | moisture_020 | 33.0 | 6 | 0.400 | 0.500 | 3.640 | 0.520 | -203.0 | -250.0 | no |" in text
    again = list(csv.DictReader(open(out.with_suffix(".csv"))))
    assert {(r["kind"], r.get("broke") or "") for r in again} == {("fresh", ""), ("fresh-dt", "1"),
                                                                   ("moisture_020", "")}
