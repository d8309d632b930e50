"""The sweep's backends: local processes and Ray give the same table; a cell that raises, hangs
or kills its worker is an error row and the rest complete; a sweep killed mid-run resumes with
no duplicate and no missing row."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from planner.plan import load_plan
from planner.sweep import TIMING, parse_spec, read_results, run_sweep
from planner.sweep.local import DIED
from planner.terrain import terrain_from_spec

ROOT = Path(__file__).resolve().parents[3]
TIMEOUT = 20.0  #: s per cell: a 0.1 m plan takes ~0.5 s of CPU (up to 10 s wall at load 15)


def _spec(**kw):
    base = {
        "robots": ["solo12"],
        "terrains": ["flat", "rough:seed=1,amplitude=0.02"],
        "goals": [[0.1, 0.0]],
        "faults": ["none", "raise", "hang", "exit"],
        "timeout": TIMEOUT,
    }
    base.update(kw)
    return parse_spec(base)


def _rows(out):
    return read_results(out).drop_columns(list(TIMING)).to_pylist()


@pytest.fixture(scope="module")
def local_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    result = run_sweep(_spec(), out, workers=2, progress=False, plans=True)
    return out, result


def test_faults_are_error_rows_and_the_rest_complete(local_table):
    out, result = local_table
    rows = _rows(out)
    assert result.cells == result.ran == len(rows) == 8
    by_fault = {}
    for r in rows:
        by_fault.setdefault(r["fault"], []).append(r)
    for r in by_fault["none"]:
        assert r["status"] == "reached" and r["error"] is None
        assert r["verified"] is True and r["verify_violations"] == 0
        assert r["verify_min_margin"] >= r["margin_used"] - 1e-9
        assert r["steps"] > 0
        plan = load_plan(out / r["plan_file"])  # --plans: the cell's plan as it was checked
        assert plan.status == "reached" and len(plan.steps) == r["steps"]
        assert len(plan.frames) == r["frames"]
        assert plan.terrain == terrain_from_spec(r["terrain"]).spec
    for kind, message in (
        ("raise", "RuntimeError: injected fault: the cell raised"),
        ("hang", f"timed out after {TIMEOUT:g} s"),
        ("exit", DIED),
    ):
        assert [r["status"] for r in by_fault[kind]] == ["error", "error"]
        assert {r["error"] for r in by_fault[kind]} == {message}
    assert result.errors == 6
    table = pq.read_table(out / "results.parquet")
    assert table.num_rows == 8 and table.column("index").to_pylist() == list(range(8))


def test_ray_gives_the_same_table(local_table, tmp_path):
    ray = pytest.importorskip("ray")
    out, _ = local_table
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        run_sweep(_spec(), tmp_path, ray="auto", progress=False, plans=True)
    finally:
        ray.shutdown()
    assert _rows(tmp_path) == _rows(out)


def test_a_killed_sweep_resumes_without_duplicates_or_gaps(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'robots = ["solo12"]\nterrains = ["rough:seed=0..3,amplitude=0.02"]\ngoals = [[0.1, 0.0]]\n'
    )
    out = tmp_path / "out"
    code = (
        "import sys\nfrom planner.sweep import run_sweep\n"
        "if __name__ == '__main__':\n"
        f"    run_sweep({str(spec)!r}, {str(out)!r}, workers=2, batch=1, progress=False)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True)
    try:
        t0 = time.monotonic()
        while not list((out / "parts").glob("part-*.parquet")):
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() - t0 < 600
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    written = len(read_results(out))
    assert 1 <= written < 4, written
    result = run_sweep(spec, out, workers=2, progress=False)
    assert result.skipped == written and result.ran == 4 - written
    raw = [pq.read_table(f) for f in sorted((out / "parts").glob("part-*.parquet"))]
    ids = [i for t in raw for i in t.column("cell_id").to_pylist()]
    assert len(ids) == len(set(ids)) == 4
    rows = read_results(out).to_pylist()
    assert [r["index"] for r in rows] == [0, 1, 2, 3]
    assert [r["terrain"] for r in rows] == [f"rough:seed={s},amplitude=0.02" for s in range(4)]
    assert all(r["status"] == "reached" for r in rows)
    again = run_sweep(spec, out, workers=2, progress=False)
    assert again.ran == 0 and again.skipped == 4
    from planner.cli.main import main

    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert (out / "summary" / "rough_seed.png").stat().st_size > 1000
