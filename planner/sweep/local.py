"""The local backend: worker processes on this machine, one cell at a time each.

Each worker is a one-process ``concurrent.futures.ProcessPoolExecutor`` (spawned, its
initializer ``planner.sweep.cell.prepare`` loads the robots and warms the kernels once), so
that the backend always knows which cell a worker runs and since when: a cell past its timeout
gets its worker killed (SIGKILL), a cell whose worker dies (``os._exit``, a segfault) is known,
both become error rows, and only that worker is replaced (docs/sweep.md, "Faults").
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from planner.sweep.cell import CellOptions, error_row, init_worker, run_cell
from planner.sweep.spec import Cell

#: Seconds a fresh worker may take to start and warm up before its first cell's clock starts
#: anyway (a worker stuck in its initializer is then timed out like a cell).
START_GRACE = 300.0
#: Seconds between two checks of the running cells' clocks.
POLL = 0.25
#: The message of a cell whose worker died.
DIED = "the worker died (killed, crashed or exited) while running the cell"


def timed_out(seconds: float) -> str:
    """The message of a cell stopped at its time limit."""
    return f"timed out after {seconds:g} s"


@dataclass
class _Worker:
    pool: ProcessPoolExecutor
    pid_future: Future
    created: float
    pid: int | None = None
    ready: float | None = None
    cell: Cell | None = None
    future: Future | None = None
    started: float = 0.0
    killed: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def _read_pid(self) -> None:
        if self.pid is None and self.pid_future.done() and self.pid_future.exception() is None:
            self.pid = int(self.pid_future.result())
            self.ready = time.monotonic()

    def begin(self) -> float:
        """When the running cell's clock started: its submission, or the worker's start when
        the worker was still starting (at most ``START_GRACE`` after its creation)."""
        self._read_pid()
        if self.ready is None:
            return max(self.started, self.created + START_GRACE)
        return max(self.started, self.ready)

    def deadline(self, timeout: float) -> float:
        return self.begin() + timeout

    def kill(self) -> None:
        """SIGKILL the worker's process, also while it is still in its initializer (its pid
        then comes from the pool: a worker timed out while starting must not live on)."""
        self._read_pid()
        pids = set(getattr(self.pool, "_processes", None) or ())
        if self.pid is not None:
            pids.add(self.pid)
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.pool.shutdown(wait=False, cancel_futures=True)


def run_local(
    cells: list[Cell],
    options: CellOptions,
    robots: tuple[str, ...],
    timeout: float,
    workers: int | None = None,
) -> Iterator[dict[str, Any]]:
    """Run ``cells`` on ``workers`` processes (default: every core); yield each row as it
    arrives. Closing the generator (Ctrl-C, an error in the caller) kills the workers."""
    n = max(1, min(workers or os.cpu_count() or 1, len(cells)))
    ctx = multiprocessing.get_context("spawn")
    todo = list(reversed(cells))
    idle: list[_Worker] = []
    busy: list[_Worker] = []

    def new_worker() -> _Worker:
        pool = ProcessPoolExecutor(1, mp_context=ctx, initializer=init_worker, initargs=(robots,))
        return _Worker(pool, pool.submit(os.getpid), time.monotonic())

    def hand_out() -> None:
        while todo and idle:
            w = idle.pop()
            try:
                w.future = w.pool.submit(run_cell, todo[-1], options)
            except BrokenProcessPool:  # the idle worker died (killed from outside)
                w.kill()
                idle.append(new_worker())
                continue
            w.cell = todo.pop()
            w.started = time.monotonic()
            busy.append(w)

    try:
        idle = [new_worker() for _ in range(n)]
        while todo or busy:
            hand_out()
            futures = [w.future for w in busy if w.future is not None]
            done, _ = wait(futures, timeout=POLL, return_when=FIRST_COMPLETED)
            now = time.monotonic()
            rows: list[dict[str, Any]] = []
            for w in list(busy):
                assert w.future is not None and w.cell is not None
                if w.future not in done:
                    if w.killed is None and now > w.deadline(timeout):
                        w.killed = timed_out(timeout)
                        w.kill()
                        busy.remove(w)
                        idle.append(new_worker())
                        rows.append(error_row(w.cell, w.killed, now - w.begin()))
                    continue
                busy.remove(w)
                try:
                    row = w.future.result()
                except BrokenProcessPool:
                    w.kill()
                    idle.append(new_worker())
                    rows.append(error_row(w.cell, DIED, now - min(now, w.begin())))
                    continue
                except Exception as exc:  # e.g. a cell that cannot be sent to the worker
                    row = error_row(w.cell, f"{type(exc).__name__}: {exc}", now - w.started)
                w.cell, w.future = None, None
                idle.append(w)
                rows.append(row)
            # The freed workers take their next cells before the caller writes these rows
            # (a durable write is milliseconds a worker would otherwise sit idle).
            hand_out()
            yield from rows
    finally:
        for w in idle + busy:
            w.kill()
