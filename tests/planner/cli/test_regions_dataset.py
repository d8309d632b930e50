"""``crawlstance regions-dataset``: the Parquet file read back, its regions recomputed one by one
from its own contact columns, and its point labels re-checked by an independent conic test."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest

from planner.cli import main
from stability import Contact, feasible_region
from stability.stance import random_uneven_stances
from tests.stability.conic_reference import conic_feasible


def row_contacts(r: dict) -> list[Contact]:
    """A row's stance, from its own columns."""
    cols = zip(r["positions"], r["normals"], r["mu"], strict=True)
    return [Contact(p, n, m) for p, n, m in cols]


def test_dataset_round_trip(tmp_path, capsys) -> None:
    out = tmp_path / "sub" / "ds.parquet"
    args = ["regions-dataset", "--count", "6", "--seed", "4", "--points-per-stance", "10"]
    code = main([*args, "--out", str(out)])
    err = capsys.readouterr()
    assert code == 0, err.err
    assert "wrote" in err.out
    table = pq.read_table(out)
    meta = {k.decode(): v.decode() for k, v in table.schema.metadata.items()}
    assert meta["crawlstance.seed"] == "4" and meta["crawlstance.method"] == "exact"
    rows = table.to_pylist()
    assert [r["stance"] for r in rows] == list(range(6))
    gen = random_uneven_stances(6, seed=4)
    checked = 0
    for r, cs in zip(rows, gen, strict=True):
        contacts = row_contacts(r)
        assert np.allclose([c.position for c in contacts], [c.position for c in cs])
        one = feasible_region(contacts)
        assert r["method"] == one.method
        assert r["status"] in ("ok", "fallback", "empty")
        v = np.array(r["vertices"]).reshape(-1, 2)
        assert np.allclose(v, one.vertices, atol=1e-9)
        assert r["area"] == pytest.approx(one.area, abs=1e-9)
        assert len(r["points"]) == len(r["feasible"]) == len(r["point_source"]) == 10
        for pt, lab in list(zip(r["points"], r["feasible"], strict=True))[:5]:
            ref = conic_feasible(contacts, np.array(pt))
            if ref is not None:  # None: the reference cannot decide (on the boundary)
                assert ref == lab, (r["stance"], pt)
                checked += 1
    assert checked >= 20


def test_dataset_pyramids_and_errors(tmp_path, capsys) -> None:
    out = tmp_path / "p.parquet"
    code = main(["regions-dataset", "--count", "3", "--method", "polyhedral", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    rows = pq.read_table(out).to_pylist()
    assert all(r["method"] == "polyhedral" for r in rows)
    assert all(set(r["point_source"]) <= {0, 1} for r in rows)
    # inscribed pyramids: a point labelled feasible is feasible for the true cones too
    r = rows[0]
    contacts = row_contacts(r)
    for pt, lab in list(zip(r["points"], r["feasible"], strict=True))[:8]:
        if lab:
            assert conic_feasible(contacts, np.array(pt)) is not False
    code = main(["regions-dataset", "--count", "3", "--contacts", "4", "--out", str(out)])
    assert code == 2
    assert "--contacts" in capsys.readouterr().err
