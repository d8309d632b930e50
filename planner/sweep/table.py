"""The sweep's result table: one row per cell, each row durable on disk as it arrives.

Every finished row is appended to ``DIR/journal.jsonl`` (one JSON object a line, written with
one ``write`` and fsynced before the next row is taken), so a driver killed at any moment
(SIGKILL, a power cut after the fsync) loses no finished row. ``DIR/results.parquet`` is the
compacted table (sorted by cell index, one row per cell id): opening a ``ResultTable`` (a
resume) and closing it (the end of a run, Ctrl-C) fold the journal into it, written under a
temporary name, fsynced and renamed, before the journal is removed. A kill during a compaction
leaves either the old table and the journal, or the new table and a journal whose rows it
already holds: the record is always ``results.parquet`` plus the journal, read with the first
row of each cell id (``read_results``), so no row is lost or counted twice; a torn last journal
line (a kill inside the write) is ignored, and that cell runs again (docs/sweep.md, "Resume").
Part files of earlier versions (``DIR/parts/part-*.parquet``) are read and folded in the same
way. Columns and units: ``COLUMNS`` and docs/sweep.md.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

#: Every fixed column: name -> (type, unit or meaning). Swept terrain parameters add one float
#: column each, ``param:<kind>.<key>`` (null for the cells of other terrains).
COLUMNS: dict[str, tuple[pa.DataType, str]] = {
    "index": (pa.int64(), "the cell's position in the spec's expansion"),
    "cell_id": (pa.string(), "stable hash of the cell's inputs (resume)"),
    "robot": (pa.string(), "robot name or description path"),
    "terrain": (pa.string(), "terrain spec as run"),
    "template": (pa.string(), "terrain spec as written in the sweep spec (with its ranges)"),
    "sample": (pa.int64(), "sample or grid point of the template"),
    "seed": (pa.int64(), "the spec's sampling seed"),
    "friction": (pa.float64(), "mu appended to the terrain spec (null: the spec's own)"),
    "goal_x": (pa.float64(), "m, world"),
    "goal_y": (pa.float64(), "m, world"),
    "goal_yaw_deg": (pa.float64(), "degrees (null: facing along the walk)"),
    "start_x": (pa.float64(), "m, world"),
    "start_y": (pa.float64(), "m, world"),
    "start_yaw_deg": (pa.float64(), "degrees (null: facing the goal)"),
    "margin": (pa.float64(), "m, requested CoM margin (null: the robot's default)"),
    "region_method": (pa.string(), "the planner's region method"),
    "route": (pa.string(), "auto or straight"),
    "max_steps": (pa.int64(), "the planner's step limit (null: its default)"),
    "fault": (pa.string(), "injected fault (testing aid; none in real sweeps)"),
    "status": (pa.string(), "reached, failed (the planner's answer) or error"),
    "reason": (pa.string(), "the planner's short reason when failed"),
    "error": (pa.string(), "the error's message (status error)"),
    "steps": (pa.int64(), "steps of the plan"),
    "frames": (pa.int64(), "frames of the plan"),
    "margin_used": (pa.float64(), "m, the margin the plan promises"),
    "min_margin": (pa.float64(), "m, smallest CoM margin over the plan's frames (the planner's)"),
    "verified": (pa.bool_(), "the independent frame check found nothing wrong"),
    "verify_min_margin": (pa.float64(), "m, smallest CoM margin in the recomputed exact regions"),
    "verify_violations": (pa.int64(), "violations the frame check found"),
    "verify_first": (pa.string(), "the first of them"),
    "simulated": (pa.bool_(), "the plan was run in the whole-robot simulation"),
    "sim_fell": (pa.bool_(), "the simulated robot fell"),
    "sim_max_slip_mm": (pa.float64(), "mm, largest stance-foot slip in the simulation"),
    "plan_file": (pa.string(), "the plan JSON, relative to DIR (--plans)"),
    "ms_per_step": (pa.float64(), "ms, median planning time of a step (timing)"),
    "plan_seconds": (pa.float64(), "s, planning wall time (timing)"),
    "verify_seconds": (pa.float64(), "s, CPU time of the frame check (timing)"),
    "sim_seconds": (pa.float64(), "s, simulation wall time (timing)"),
    "seconds": (pa.float64(), "s, the cell's wall time in its worker (timing)"),
    "cpu_seconds": (pa.float64(), "s, the cell's CPU time in its worker process (timing)"),
}
#: Columns that measure time: they differ from run to run (left out when tables are compared).
TIMING = (
    "ms_per_step", "plan_seconds", "verify_seconds", "sim_seconds", "seconds", "cpu_seconds"
)  # fmt: skip
RESULTS = "results.parquet"
JOURNAL = "journal.jsonl"
#: The part files of earlier versions (read and folded into ``results.parquet``, never written).
PARTS = "parts"
PARAM = "param:"


def schema(param_columns: tuple[str, ...] = ()) -> pa.Schema:
    """The table's schema: the fixed columns, then one float column per swept parameter."""
    fields = [pa.field(name, kind) for name, (kind, _) in COLUMNS.items()]
    fields += [pa.field(f"{PARAM}{p}", pa.float64()) for p in param_columns]
    return pa.schema(fields)


class ResultTable:
    """The table of one sweep directory: ``add`` a row (durable when it returns), ``close``
    to compact the journal into ``results.parquet``.

    Opening compacts what an earlier run left (its journal, old part files), so ``done_ids``
    reads one file and the new journal starts empty. ``fsync``: sync each row to the disk
    (False: to the operating system only, which survives a killed driver but not a power cut)."""

    def __init__(
        self,
        out: str | Path,
        params: tuple[str, ...] = (),
        *,
        fsync: bool = True,
    ) -> None:
        self.out = Path(out)
        self.schema = schema(params)
        self.fsync = fsync
        self.out.mkdir(parents=True, exist_ok=True)
        self._fd: int | None = None
        compact(self.out)

    def done_ids(self) -> set[str]:
        """The ids of the cells already in the table."""
        table = read_table(self.out, columns=["cell_id"])
        return set() if table is None else set(table.column("cell_id").to_pylist())

    def add(self, row: dict[str, Any]) -> None:
        """Append ``row`` to the journal: on disk (fsynced) when this returns."""
        data = (json.dumps(row, default=_plain, separators=(",", ":")) + "\n").encode()
        if self._fd is None:
            path = self.out / JOURNAL
            self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
            if self.fsync:
                _sync_dir(self.out)  # the journal's name is durable too
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view) :]
        if self.fsync:
            os.fsync(self._fd)

    def close(self) -> Path:
        """Close the journal and compact it into ``results.parquet``; the table's path."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        compact(self.out, self.schema)
        return self.out / RESULTS


def compact(out: str | Path, empty: pa.Schema | None = None) -> bool:
    """Fold the journal and any old part files of ``out`` into ``results.parquet`` (written
    under a temporary name, fsynced, renamed), then remove them. True when something was
    folded. ``empty``: the schema of the empty table written when there are no rows at all
    (None: write nothing then)."""
    out = Path(out)
    journal = out / JOURNAL
    parts = sorted((out / PARTS).glob("part-*.parquet"))
    path = out / RESULTS
    if not journal.exists() and not parts:
        if empty is not None and not path.exists():
            _write_atomic(empty.empty_table(), path)
        return False
    table = read_table(out)
    if table is None:
        table = (empty or schema()).empty_table()
    _write_atomic(table, path)
    for stale in [journal, *parts]:
        stale.unlink(missing_ok=True)
    _sync_dir(out)
    return True


def read_table(out: str | Path, columns: list[str] | None = None) -> pa.Table | None:
    """The record of a sweep directory as one table: ``results.parquet``, old part files and
    the journal, the first row of each cell id, sorted by index; None when there is no row."""
    out = Path(out)
    want = None if columns is None else sorted(set(columns) | {"cell_id", "index"})
    tables = []
    if (out / RESULTS).exists():
        tables.append(pq.read_table(out / RESULTS, columns=want))
    for part in sorted((out / PARTS).glob("part-*.parquet")):
        tables.append(pq.read_table(part, columns=want))
    journal = read_journal(out / JOURNAL)
    if journal is not None:
        tables.append(journal if want is None else journal.select(want))
    tables = [t for t in tables if t.num_rows]
    if not tables:
        return None
    table = pa.concat_tables(tables, promote_options="default")
    ids = table.column("cell_id").to_pylist()
    seen: set[str] = set()
    keep = [i for i, c in enumerate(ids) if not (c in seen or seen.add(c))]  # type: ignore[func-returns-value]
    table = table.take(pa.array(keep, type=pa.int64())).sort_by("index")
    return table if columns is None else table.select(columns)


def read_journal(path: str | Path) -> pa.Table | None:
    """The rows of a journal file (None when absent or empty). A last line without its newline
    (a write cut by a kill) is ignored unless it is a whole row."""
    try:
        text = Path(path).read_bytes().decode("utf-8", errors="replace")
    except FileNotFoundError:
        return None
    rows = []
    for line in text.split("\n"):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # the torn tail of a killed write
        if isinstance(row, dict) and "cell_id" in row and "index" in row:
            rows.append(row)
    if not rows:
        return None
    params = sorted({k[len(PARAM) :] for r in rows for k in r if k.startswith(PARAM)})
    return pa.Table.from_pylist(rows, schema=schema(tuple(params)))


def read_results(out: str | Path) -> pa.Table:
    """The sweep's table as it stands: every row written so far (during a run too)."""
    table = read_table(out)
    if table is None:
        raise FileNotFoundError(f"{out}: no sweep results (no {RESULTS} or {JOURNAL})")
    return table


def _plain(value: Any) -> Any:
    """JSON for the numpy scalars a row may hold."""
    item = getattr(value, "item", None)
    if item is not None:
        return item()
    raise TypeError(f"a sweep row value of type {type(value).__name__} is not JSON: {value!r}")


def _write_atomic(table: pa.Table, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp)
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)
    _sync_dir(path.parent)


def _sync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
