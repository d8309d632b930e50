"""A bounded, deterministic sample of a large test matrix (robots x terrains or courses).

``make test`` runs every robot and every column of the matrix at least once: robot ``i`` gets
the columns ``i*k .. i*k+k-1`` (mod the column count), so no column is chosen for being easy.
``CRAWLSTANCE_FULL_SUITES=1`` runs the whole matrix (``make test-full``); the benchmarks
(``benchmarks/bench_sim_suite.py``, ``benchmarks/bench_navigation.py``) tabulate all of it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

FULL = os.environ.get("CRAWLSTANCE_FULL_SUITES", "") not in ("", "0")


def matrix_sample(rows: Sequence[str], cols: Sequence[str], per_row: int) -> list[tuple[str, str]]:
    """Every (row, col) when ``FULL``; else ``per_row`` columns per row, rotating so that
    together the rows cover every column (when ``len(rows) * per_row >= len(cols)``)."""
    if FULL:
        return [(r, c) for r in rows for c in cols]
    out = []
    for i, r in enumerate(rows):
        for j in range(per_row):
            out.append((r, cols[(i * per_row + j) % len(cols)]))
    return out
