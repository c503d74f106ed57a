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
    v = VARIANTS["segment"]
    for key, value in v.var.items():
        assert str(param(key)) == value or float(param(key)) == float(value), key
    assert VARIANTS["segment-attract"].var["virtual"] == "segment/attract"
    assert v.build == {"layout": "rings", "volumes": "cells", "eps": "0.5"}
