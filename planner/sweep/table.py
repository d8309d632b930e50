"""The sweep's result table: one row per cell, written to Parquet as results arrive.

Rows are buffered and written as one part file per batch under ``DIR/parts/`` (each written to a
temporary name and renamed, so a part is whole or absent); ``DIR/results.parquet`` is the
consolidation of every part (sorted by cell index, one row per cell id), rewritten at the end of a
run and readable at any time. The parts are the record: a re-run reads them to skip the cells
already done (docs/sweep.md, "Resume"). Columns and units: ``COLUMNS`` and docs/sweep.md.
"""

from __future__ import annotations

import os
import time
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
}
#: Columns that measure time: they differ from run to run (left out when tables are compared).
TIMING = ("ms_per_step", "plan_seconds", "verify_seconds", "sim_seconds", "seconds")
PARTS = "parts"
RESULTS = "results.parquet"


def schema(param_columns: tuple[str, ...] = ()) -> pa.Schema:
    """The table's schema: the fixed columns, then one float column per swept parameter."""
    fields = [pa.field(name, kind) for name, (kind, _) in COLUMNS.items()]
    fields += [pa.field(f"param:{p}", pa.float64()) for p in param_columns]
    return pa.schema(fields)


class ResultTable:
    """The table of one sweep directory: ``add`` rows, ``flush`` them as a part file,
    ``consolidate`` the parts into ``results.parquet``.

    ``batch``: rows per part file; ``every``: seconds after which buffered rows are written
    anyway (so a long cell never holds finished ones back for long)."""

    def __init__(
        self, out: str | Path, params: tuple[str, ...] = (), batch: int = 64, every: float = 5.0
    ) -> None:
        self.out = Path(out)
        self.schema = schema(params)
        self.batch = batch
        self.every = every
        self._rows: list[dict[str, Any]] = []
        self._since = time.monotonic()
        self._seq = 0
        (self.out / PARTS).mkdir(parents=True, exist_ok=True)

    def done_ids(self) -> set[str]:
        """The ids of the cells already in the table (every part on disk)."""
        table = read_parts(self.out, columns=["cell_id"])
        return set() if table is None else set(table.column("cell_id").to_pylist())

    def add(self, row: dict[str, Any]) -> None:
        """Buffer a row; write the buffer when it is a batch, or old."""
        if not self._rows:
            self._since = time.monotonic()
        self._rows.append(row)
        if len(self._rows) >= self.batch or time.monotonic() - self._since >= self.every:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as one part file (atomically: a temporary name, renamed)."""
        if not self._rows:
            return
        table = pa.Table.from_pylist(self._rows, schema=self.schema)
        self._seq += 1
        name = f"part-{time.time_ns()}-{os.getpid()}-{self._seq:05d}.parquet"
        tmp = self.out / PARTS / (name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.out / PARTS / name)
        self._rows = []

    def consolidate(self) -> Path:
        """Write ``results.parquet``: every part's rows, one per cell id, sorted by index."""
        self.flush()
        table = read_parts(self.out)
        if table is None:
            table = self.schema.empty_table()
        path = self.out / RESULTS
        tmp = path.with_name(path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, path)
        return path


def read_parts(out: str | Path, columns: list[str] | None = None) -> pa.Table | None:
    """Every part of a sweep directory as one table (the first row of each cell id, sorted by
    index), or None when there is none. Temporary files of an interrupted write are ignored."""
    files = sorted((Path(out) / PARTS).glob("part-*.parquet"))
    if not files:
        return None
    want = None if columns is None else sorted(set(columns) | {"cell_id", "index"})
    tables = [pq.read_table(f, columns=want) for f in files]
    table = pa.concat_tables(tables, promote_options="default")
    ids = table.column("cell_id").to_pylist()
    seen: set[str] = set()
    keep = [i for i, c in enumerate(ids) if not (c in seen or seen.add(c))]  # type: ignore[func-returns-value]
    table = table.take(pa.array(keep, type=pa.int64()))
    table = table.sort_by("index")
    return table if columns is None else table.select(columns)


def read_results(out: str | Path) -> pa.Table:
    """The sweep's table as it stands (the parts written so far, consolidated in memory)."""
    table = read_parts(out)
    if table is None:
        raise FileNotFoundError(f"{out}: no sweep results (no {PARTS}/part-*.parquet)")
    return table
