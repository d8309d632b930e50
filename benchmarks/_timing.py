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
