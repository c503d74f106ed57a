"""scripts/bench_exchange.py: the data file it rewrites for atom style hybrid angle sph holds the same cell,
and its scratch build of the pair loses exactly the pair's two exchanges."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest

from helpers import INPUTS, REPO


def _script():
    sys.path.insert(0, str(REPO / "scripts"))
    spec = importlib.util.spec_from_file_location("bench_exchange", REPO / "scripts" / "bench_exchange.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cell(lmp_factory, inputs, datafile) -> dict[str, np.ndarray]:
    """Per-atom arrays of the n_w = 40 cell read by ``inputs``' set-up, in atom-ID order."""
    lmp = lmp_factory()
    for c in [f"variable nw index 40", f"variable datafile string {datafile}",
              f"include {inputs / 'params.lmp'}", f"include {inputs / 'cell_setup.lmp'}"]:
        lmp.command(c)
    n = lmp.get_natoms()
    order = np.argsort(lmp.numpy.extract_atom("id")[:n])
    out = {k: np.array(lmp.numpy.extract_atom(k)[:n])[order] for k in ("x", "v", "molecule", "type", "rmass", "d_rho")}
    out["style"] = lmp.extract_global("atom_style")
    out["bonds"] = lmp.extract_global("nbonds")
    out["angles"] = lmp.extract_global("nangles")
    return out


def test_hybrid_data_reads_as_the_same_cell(lmp_factory, tmp_path) -> None:
    m = _script()
    src = INPUTS / "data" / "cell_nw40.data"
    (tmp_path / "hybrid.data").write_text(m.hybrid_data(src.read_text()))
    hyb = m.hybrid_decks(tmp_path / "decks")
    a = _cell(lmp_factory, INPUTS, src)
    b = _cell(lmp_factory, hyb / "inputs", tmp_path / "hybrid.data")
    assert a["style"] == "angle" and b["style"].startswith("hybrid")
    for k in ("x", "v", "molecule", "type", "rmass", "d_rho", "bonds", "angles"):
        assert np.array_equal(a[k], b[k]), k
    assert len(set(a["type"].tolist())) == 2 and a["bonds"] > 0


def test_hybrid_data_refuses_an_atoms_line_of_another_style() -> None:
    m = _script()
    with pytest.raises(ValueError, match="6 or 9 fields"):
        m.hybrid_data("Atoms # angle\n\n1 1 1 0.0 0.0\n")


def test_the_scratch_pair_loses_its_two_exchanges_and_nothing_else() -> None:
    m = _script()
    src = (REPO / "lammps-plugin" / "pair_sph_cellfluid.cpp").read_text()
    out = m.without_exchanges(src)
    assert "comm->forward_comm(this)" in src and "comm->reverse_comm(this)" in src
    assert "comm->forward_comm(this)" not in out and "comm->reverse_comm(this)" not in out
    assert len(out.splitlines()) == len(src.splitlines())
    changed = [(x, y) for x, y in zip(src.splitlines(), out.splitlines()) if x != y]
    assert len(changed) == 2
    with pytest.raises(ValueError, match="expected the line"):
        m.without_exchanges(out)
