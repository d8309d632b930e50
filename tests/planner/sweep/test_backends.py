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
from planner.sweep import TIMING, CellOptions, local, parse_spec, read_results, run_sweep
from planner.sweep.local import DIED
from planner.terrain import terrain_from_spec

ROOT = Path(__file__).resolve().parents[3]
TIMEOUT = 120.0  #: s per cell: a 0.1 m plan takes ~0.5 s of CPU, 28-33 s wall at load 20 (more on
#: a Ray worker whose start lands in its first cell: 62 s, measured)


def _spec(**kw):
    base = {
        "robots": ["solo12"],
        "terrains": ["flat", "rough:seed=1,amplitude=0.02"],
        "goals": [[0.1, 0.0]],
        "faults": ["none", "raise", "hang", "exit", "segfault"],
        "timeout": TIMEOUT,
    }
    base.update(kw)
    return parse_spec(base)


def _rows(out):
    return read_results(out).drop_columns(list(TIMING)).to_pylist()


def _by_id(out):
    """The rows without their index, by cell id."""
    return {r["cell_id"]: {k: v for k, v in r.items() if k != "index"} for r in _rows(out)}


@pytest.fixture(scope="module")
def local_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    result = run_sweep(_spec(), out, workers=2, progress=False, plans=True)
    return out, result


def test_faults_are_error_rows_and_the_rest_complete(local_table):
    out, result = local_table
    rows = _rows(out)
    assert result.cells == result.ran == len(rows) == 10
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
        ("segfault", DIED),
    ):
        assert [r["status"] for r in by_fault[kind]] == ["error", "error"]
        assert {r["error"] for r in by_fault[kind]} == {message}
    assert result.errors == 8
    table = pq.read_table(out / "results.parquet")
    assert table.num_rows == 10 and table.column("index").to_pylist() == list(range(10))


def test_ray_gives_the_same_table(local_table, tmp_path):
    """The same cells on Ray, the segfault aside (each dead worker costs a warm-up, and `exit`
    already kills one the same way): the same rows, keyed by cell id (the index shifts)."""
    ray = pytest.importorskip("ray")
    out, _ = local_table
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        faults = ["none", "raise", "hang", "exit"]
        run_sweep(_spec(faults=faults), tmp_path, ray="auto", progress=False, plans=True)
    finally:
        ray.shutdown()
    local, remote = _by_id(out), _by_id(tmp_path)
    assert len(remote) == 8 and remote == {k: local[k] for k in remote}


def _spawned_children() -> set[int]:
    """This process's live children that are spawned multiprocessing workers."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmd = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == os.getpid() and fields[0] != "Z" and b"spawn_main" in cmd:
            out.add(int(stat.parent.name))
    return out


def test_a_worker_timed_out_while_starting_is_killed(monkeypatch):
    """A cell whose worker is still starting when the start grace and the timeout are over is
    an error row, and that worker (its pid not known yet) is killed, not left running."""
    monkeypatch.setattr(local, "START_GRACE", 0.0)
    before = _spawned_children()
    cell = _spec(terrains=["flat"], faults=["none"]).cells()
    rows = list(local.run_local(cell, CellOptions(), ("solo12",), 0.5, workers=1))
    assert [(r["status"], r["error"]) for r in rows] == [("error", "timed out after 0.5 s")]
    deadline = time.monotonic() + 30
    while _spawned_children() - before and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _spawned_children() - before


_DRIVER = """
import sys
import time
from planner.sweep import run_sweep

def report(row):
    print(row["cell_id"], repr(row["seconds"]), flush=True)

if __name__ == "__main__":
    run_sweep(sys.argv[1], sys.argv[2], workers=2, progress=False, on_row=report)
"""


def test_a_sweep_killed_after_n_rows_keeps_them_and_resumes_without_duplicates_or_gaps(tmp_path):
    """SIGKILL the driver right after it reported its first row: that row is in the table
    (not recomputed on resume: the same wall time, to the bit), nothing is run twice, and the
    resumed table has every row once."""
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'robots = ["solo12"]\nterrains = ["rough:seed=0..3,amplitude=0.02"]\ngoals = [[0.1, 0.0]]\n'
    )
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-c", _DRIVER, str(spec), str(out)],
        env=env, start_new_session=True, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stdout is not None
    try:
        first = proc.stdout.readline()  # blocks until the driver reports a row
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    reported = dict(line.split() for line in [first, *proc.stdout.read().splitlines()] if line)
    assert reported, "the sweep ended before it reported a row"
    assert not (out / "results.parquet").exists()  # killed: nothing was compacted
    before = {r["cell_id"]: r for r in read_results(out).to_pylist()}
    assert set(reported) <= set(before) and len(before) < 4, (reported, len(before))
    result = run_sweep(spec, out, workers=2, progress=False)
    assert result.skipped == len(before) and result.ran == 4 - len(before)
    raw = pq.read_table(out / "results.parquet")
    assert sorted(raw.column("index").to_pylist()) == [0, 1, 2, 3]  # each row once
    assert not (out / "journal.jsonl").exists()
    rows = read_results(out).to_pylist()
    for r in rows:
        if r["cell_id"] in reported:
            assert repr(r["seconds"]) == reported[r["cell_id"]]  # the row reported, kept
        if r["cell_id"] in before:
            assert r == before[r["cell_id"]]
    assert [r["terrain"] for r in rows] == [f"rough:seed={s},amplitude=0.02" for s in range(4)]
    assert all(r["status"] == "reached" for r in rows)
    again = run_sweep(spec, out, workers=2, progress=False)
    assert again.ran == 0 and again.skipped == 4
    from planner.cli.main import main

    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert (out / "summary" / "rough_seed.png").stat().st_size > 1000
