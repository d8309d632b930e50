"""The result table's durability: every row added is on disk when ``add`` returns, and a writer
killed at any moment (inside a row's write, inside a compaction) leaves a record with no
duplicate, no torn row and no row lost once it was reported."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from planner.sweep.table import JOURNAL, RESULTS, ResultTable, read_results, schema

ROOT = Path(__file__).resolve().parents[3]


def _row(i: int) -> dict:
    """A row as a cell gives it: every type of column, nulls, numpy scalars, a swept param."""
    return {
        "index": i,
        "cell_id": f"{i:016x}",
        "robot": "solo12",
        "terrain": f"rough:seed={i}",
        "status": ("reached", "failed", "error")[i % 3],
        "error": None if i % 3 != 2 else f'RuntimeError: cell {i} said "no"\n',
        "steps": np.int64(i),
        "margin_used": 0.01 * i + 1e-17,
        "min_margin": np.float64(1.0 / (i + 3)),
        "verified": np.bool_(i % 2 == 0),
        "goal_yaw_deg": None,
        "param:rough.seed": float(i),
    }


def _expected(ids) -> list[dict]:
    """The rows as pyarrow builds them directly (the independent reference of the round trip)."""
    rows = [{k: (v.item() if hasattr(v, "item") else v) for k, v in _row(i).items()} for i in ids]
    return pa.Table.from_pylist(rows, schema=schema(("rough.seed",))).to_pylist()


def _line(i: int) -> str:
    return json.dumps(_row(i), default=lambda v: v.item()) + "\n"


def _plain(table: pa.Table) -> list[dict]:
    return table.select(schema(("rough.seed",)).names).to_pylist()


def test_each_row_is_on_disk_when_add_returns(tmp_path):
    table = ResultTable(tmp_path, ("rough.seed",))
    for i in range(5):
        table.add(_row(i))
        # Another reader, nothing closed or flushed: the rows so far, exactly.
        assert _plain(read_results(tmp_path)) == _expected(range(i + 1))
    assert not (tmp_path / RESULTS).exists()
    path = table.close()
    assert not (tmp_path / JOURNAL).exists()
    assert _plain(pq.read_table(path)) == _expected(range(5))


def test_crash_states_of_a_compaction_leave_one_row_per_cell(tmp_path):
    table = ResultTable(tmp_path, ("rough.seed",))
    for i in (3, 1, 2):
        table.add(_row(i))
    table.close()
    # Killed after the rename, before the journal's removal: the journal repeats the table.
    (tmp_path / JOURNAL).write_text("".join(_line(i) for i in (1, 2)))
    # ... and killed while writing a row (a torn tail) and while writing the next table.
    with open(tmp_path / JOURNAL, "a") as f:
        f.write(_line(0) + _line(4)[:40])
    (tmp_path / (RESULTS + ".tmp")).write_bytes(b"PAR1 half a file")
    assert _plain(read_results(tmp_path)) == _expected([0, 1, 2, 3])
    again = ResultTable(tmp_path, ("rough.seed",))  # a resume compacts what it finds
    assert again.done_ids() == {f"{i:016x}" for i in range(4)}
    assert not (tmp_path / JOURNAL).exists()
    again.add(_row(4))
    again.close()
    assert _plain(pq.read_table(tmp_path / RESULTS)) == _expected(range(5))


def test_old_part_files_are_folded_in(tmp_path):
    rows = _expected([0, 1])
    (tmp_path / "parts").mkdir()
    pq.write_table(
        pa.Table.from_pylist(rows, schema=schema(("rough.seed",))),
        tmp_path / "parts" / "part-1-1-00001.parquet",
    )
    table = ResultTable(tmp_path, ("rough.seed",))
    assert table.done_ids() == {rows[0]["cell_id"], rows[1]["cell_id"]}
    assert not list((tmp_path / "parts").glob("part-*"))
    table.add(_row(2))
    assert _plain(pq.read_table(table.close())) == _expected(range(3))


_WRITER = """
import sys, time
sys.path.insert(0, {root!r})
from tests.planner.sweep.test_table import _row
from planner.sweep.table import ResultTable
out, n = sys.argv[1], int(sys.argv[2])
while True:  # a sweep resumed again and again: open (compacts), add the missing rows, close
    table = ResultTable(out, ("rough.seed",))
    done = table.done_ids()
    todo = [i for i in range(n) if f"{{i:016x}}" not in done]
    for i in todo[:7]:
        print("start", i, flush=True)
        table.add(_row(i))
        print("done", i, flush=True)
    table.close()
    if len(todo) <= 7:
        break
"""


def test_a_writer_killed_at_random_moments_loses_and_repeats_nothing(tmp_path):
    """SIGKILL at 8 random moments of a writer that adds rows and compacts: every row reported
    is in the table, never written twice, and the table ends with each row once."""
    n = 60
    code = _WRITER.format(root=str(ROOT))
    rng = random.Random(16)
    events: list[tuple[str, int]] = []
    for _ in range(8):
        proc = subprocess.Popen(
            [sys.executable, "-c", code, str(tmp_path), str(n)], stdout=subprocess.PIPE, text=True
        )
        assert proc.stdout is not None
        want = rng.randint(1, 12)
        got = 0
        for line in proc.stdout:  # kill right after `want` lines (a row started or reported)
            kind, i = line.split()
            events.append((kind, int(i)))
            got += 1
            if got >= want:
                break
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        events += [(k, int(i)) for k, i in (ln.split() for ln in proc.stdout.read().splitlines())]
        reported = {i for kind, i in events if kind == "done"}
        on_disk = set(read_results(tmp_path).column("index").to_pylist())
        assert reported <= on_disk, sorted(reported - on_disk)
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path), str(n)], capture_output=True)
    assert done.returncode == 0, done.stderr
    events += [(k, int(i)) for k, i in (ln.split() for ln in done.stdout.decode().splitlines())]
    for i in {i for kind, i in events if kind == "done"}:
        first = events.index(("done", i))
        assert ("start", i) not in events[first:], f"row {i} was written again after its report"
    table = pq.read_table(tmp_path / RESULTS)
    assert _plain(table) == _expected(range(n))
    assert sorted(os.listdir(tmp_path)) == [RESULTS]


@pytest.mark.parametrize("fsync", [True, False])
def test_a_row_that_is_not_json_is_refused_before_anything_is_written(tmp_path, fsync):
    table = ResultTable(tmp_path, fsync=fsync)
    with pytest.raises(TypeError, match="not JSON"):
        table.add({"index": 0, "cell_id": "x", "robot": object()})
    assert not (tmp_path / JOURNAL).exists() or (tmp_path / JOURNAL).read_bytes() == b""
