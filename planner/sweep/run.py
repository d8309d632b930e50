"""``run_sweep``: expand a spec, skip the cells already done, run the rest, write the table.

The one entry of the CLI (``crawlstance sweep``) and of Python users (docs/sweep.md). Each row is
on disk as it arrives, before the next is taken (``planner.sweep.table``); a re-run with the same
spec and directory runs only the cells missing from the table; Ctrl-C (KeyboardInterrupt) stops
the workers, writes what is done and re-raises.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planner.sweep.cell import CellOptions
from planner.sweep.spec import SweepSpec, load_spec
from planner.sweep.table import ResultTable


@dataclass(frozen=True)
class SweepResult:
    """What a run did: the cells of the spec, those skipped (already in the table), those run
    now, how many of those ended ``error`` or ``failed``, the table's path and the wall time."""

    cells: int
    skipped: int
    ran: int
    errors: int
    failed: int
    table: Path
    seconds: float


def run_sweep(
    spec: SweepSpec | str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    ray: str | None = None,
    timeout: float | None = None,
    plans: bool = False,
    simulate: bool | None = None,
    progress: bool = True,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    fsync: bool = True,
) -> SweepResult:
    """Run the sweep ``spec`` (a ``SweepSpec`` or a TOML path) into the directory ``out``.

    ``workers``: local processes (default every core); ``ray``: "auto" or a cluster address to
    run on Ray instead (an already initialised Ray is used as it is); ``timeout``: seconds per
    cell (default the spec's); ``plans``: also write each cell's plan JSON under ``out/plans``;
    ``simulate``: run every plan in the whole-robot simulation (None: the spec's ``simulate``);
    ``on_row``: called with each row once it is on disk; ``fsync``: sync each row to the disk
    (False: to the operating system, which a killed driver does not lose but a power cut can)."""
    t0 = time.perf_counter()
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    out = Path(out)
    table = ResultTable(out, spec.param_columns, fsync=fsync)
    cells = spec.cells()
    done = table.done_ids()
    todo = [c for c in cells if c.id not in done]
    plans_dir = None
    if plans:
        (out / "plans").mkdir(parents=True, exist_ok=True)
        plans_dir = str((out / "plans").resolve())
    options = CellOptions(plans=plans_dir, simulate=simulate)
    limit = spec.timeout if timeout is None else float(timeout)
    robot_names = tuple(dict.fromkeys(c.robot for c in todo))
    counts = {"error": 0, "failed": 0, "ran": 0}
    started_ray = False
    if todo and ray is not None:
        from planner.sweep.cluster import connect, run_ray

        started_ray = connect(ray)
        rows = run_ray(todo, options, robot_names, limit)
    else:
        from planner.sweep.local import run_local

        rows = run_local(todo, options, robot_names, limit, workers) if todo else iter(())
    bar = _bar(len(todo), len(cells) - len(todo), progress)
    try:
        for row in rows:
            table.add(row)
            if on_row is not None:
                on_row(row)
            counts["ran"] += 1
            if row.get("status") in ("error", "failed"):
                counts[row["status"]] += 1
            bar.set_postfix_str(f"failed {counts['failed']}, errors {counts['error']}")
            bar.update(1)
    finally:
        close = getattr(rows, "close", None)
        if close is not None:
            close()
        bar.close()
        path = table.close()
        if started_ray:
            import ray as ray_module

            ray_module.shutdown()
    return SweepResult(
        cells=len(cells), skipped=len(cells) - len(todo), ran=counts["ran"],
        errors=counts["error"], failed=counts["failed"], table=path,
        seconds=time.perf_counter() - t0,
    )  # fmt: skip


def _bar(total: int, skipped: int, enabled: bool) -> Any:
    from tqdm import tqdm

    desc = "sweep" + (f" ({skipped} cells already done)" if skipped else "")
    return tqdm(total=total, desc=desc, unit="cell", disable=not enabled, file=sys.stderr)
