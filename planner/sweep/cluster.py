"""The Ray backend: every cell a Ray task running ``planner.sweep.cell.run_cell``.

Tasks are ``ray.remote`` functions (one CPU each, no retries: a cell that kills its worker is an
error row, as locally), their results collected with ``ray.wait``; what all cells share (the
cell options, the robot names) goes once into the object store. At most as many tasks are in
flight as the cluster has CPUs, so a task's clock starts about when it starts; a task past its
timeout is cancelled with ``ray.cancel(force=True)`` (its worker is killed). Each worker process
prepares itself (robots, kernels) on its first cell (docs/sweep.md, "Backends").

``ray`` is an optional dependency (``pip install crawlstance[ray]``).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

from planner.sweep.cell import CellOptions, error_row, prepare, run_cell
from planner.sweep.local import DIED, POLL, timed_out
from planner.sweep.spec import Cell
from stability.errors import InputError


def _task(cell: Cell, shared: tuple[CellOptions, tuple[str, ...]]) -> dict[str, Any]:
    options, robots = shared
    prepare(robots)
    return run_cell(cell, options)


def _warm(robots: tuple[str, ...]) -> float:
    t0 = time.perf_counter()
    prepare(robots)
    return time.perf_counter() - t0


def connect(address: str) -> bool:
    """Join the Ray cluster at ``address`` ("auto": the running one, else a new local one on
    this machine); True when this call started Ray (the caller then shuts it down). An
    already initialised Ray is used as it is."""
    try:
        import ray
    except ImportError:
        raise InputError("--ray: ray is not installed (pip install 'crawlstance[ray]')") from None
    if ray.is_initialized():
        return False
    if address == "auto":
        try:
            ray.init(address="auto", include_dashboard=False, log_to_driver=False)
        except ConnectionError:
            ray.init(include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    return True


def run_ray(
    cells: list[Cell], options: CellOptions, robots: tuple[str, ...], timeout: float
) -> Iterator[dict[str, Any]]:
    """Run ``cells`` as Ray tasks on the connected cluster; yield each row as it arrives.
    Closing the generator cancels the tasks in flight."""
    import ray
    from ray.exceptions import RayError, TaskCancelledError

    remote = ray.remote(num_cpus=1, max_retries=0)(_task)
    shared = ray.put((options, robots))
    limit = max(1, int(ray.cluster_resources().get("CPU", 1)))
    # Warm every worker first (robots, kernels), so that no cell's clock counts a start-up; a
    # worker replacing one that died starts up during its first cell: that cell gets `grace`.
    warm = ray.remote(num_cpus=1, max_retries=0)(_warm)
    grace = 2.0 * max(ray.get([warm.remote(robots) for _ in range(limit)]), default=0.0)
    fresh = 0
    todo = list(reversed(cells))
    running: dict[Any, tuple[Cell, float]] = {}
    cancelled: set[Any] = set()

    def hand_out() -> None:
        nonlocal fresh
        while todo and len(running) < limit:
            cell = todo.pop()
            extra = grace if fresh else 0.0
            fresh = max(0, fresh - 1)
            running[remote.remote(cell, shared)] = (cell, time.monotonic() + extra)

    try:
        while todo or running:
            hand_out()
            refs = list(running)
            ready, _ = ray.wait(refs, num_returns=1, timeout=POLL)
            if ready:  # everything ready now, in one call
                ready, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
            now = time.monotonic()
            rows = []
            for ref in ready:
                cell, started = running.pop(ref)
                try:
                    row = ray.get(ref)
                except TaskCancelledError:
                    fresh += 1
                    row = error_row(cell, timed_out(timeout), now - started)
                except RayError:
                    fresh += 1
                    row = error_row(cell, DIED, max(0.0, now - started))
                rows.append(row)
            for ref, (_cell, started) in list(running.items()):
                if ref not in cancelled and now - started > timeout:
                    cancelled.add(ref)
                    ray.cancel(ref, force=True)
            hand_out()  # the freed CPUs take their next cells before these rows are written
            yield from rows
    finally:
        for ref in running:
            ray.cancel(ref, force=True)
