"""Shared timing helper for the benchmark scripts (medians of wall times, one process)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


def median_seconds(
    fn: Callable[[], Any], budget: float = 0.4, min_reps: int = 5, max_reps: int = 300
) -> float:
    """Median wall time (s) of ``fn()`` after one warm-up call, within about ``budget`` s."""
    fn()
    times: list[float] = []
    start = time.perf_counter()
    while len(times) < max_reps and (len(times) < min_reps or time.perf_counter() - start < budget):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    times.sort()
    n = len(times)
    return times[n // 2] if n % 2 else 0.5 * (times[n // 2 - 1] + times[n // 2])


class StepClock:
    """CPU seconds (``time.process_time``, this process only) spent between a planner's progress
    callbacks: one entry per step planned (steps later undone by backtracking included).

    Use it as ``planner.options.progress = clock`` and call ``clock.start()`` right before
    ``plan()``, so that the set-up before it is not counted in the first step.
    """

    def __init__(self) -> None:
        self.steps: list[float] = []
        self._start = self._last = time.process_time()

    def start(self) -> None:
        """Restart the clock: the next step is timed from now."""
        self.steps.clear()
        self._start = self._last = time.process_time()

    def __call__(self, _steps: int, _fraction: float) -> None:
        now = time.process_time()
        self.steps.append(now - self._last)
        self._last = now

    @property
    def total(self) -> float:
        """CPU seconds since ``start()``."""
        return time.process_time() - self._start
