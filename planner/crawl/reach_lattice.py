"""The lattice a spatial leg's foothold search tries: the nodes ``anchor + step (i, j)`` (world
xy, metres) within the reach disc around the hip and within the search radius of the nominal
point (``planner.crawl.kinematics.StepReach.spots``), compiled (``footholds_kernels.disc_spots``)
or in numpy (the reference and the fallback; the same floats in the same order)."""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.crawl.compiled import kernel_module


def disc_spots(
    anchor: np.ndarray, centre: np.ndarray, r: float, step: float, within: float | None
) -> np.ndarray:
    """``disc_spots_numpy``'s answer (m, 2), from the compiled kernel when numba is on and
    ``within`` is given."""
    k = spot_kernels() if within is not None else None
    if k is None:
        return disc_spots_numpy(anchor, centre, r, step, within)
    reach = float(np.linalg.norm(centre - anchor))
    a0, a1, c0, c1 = float(anchor[0]), float(anchor[1]), float(centre[0]), float(centre[1])
    kk = int(np.ceil((r + reach) / step))
    return np.asarray(k.disc_spots(a0, a1, c0, c1, r, step, within, kk))


def disc_spots_numpy(
    anchor: np.ndarray, centre: np.ndarray, r: float, step: float, within: float | None
) -> np.ndarray:
    """The lattice nodes ``anchor + step (i, j)`` within ``r`` of ``centre`` (and within
    ``within`` of ``anchor``), ordered by i then j. Only the rows and columns that can hold
    such a node are made: a node one step or more outside a disc's bounding box lies
    farther than that step (>> the 1e-15 m rounding of the distances) from its centre, so
    each node kept is one the full square ``|i|, |j| <= ceil((r + |centre - anchor|) /
    step)`` keeps, with the same coordinates (``anchor + i * step``) in the same order.
    The reference of the compiled ``planner.crawl.footholds_kernels.disc_spots``."""
    k = int(np.ceil((r + float(np.linalg.norm(centre - anchor))) / step))
    lo, hi = [-k, -k], [k, k]
    for a in range(2):
        c = (float(centre[a]) - float(anchor[a])) / step
        lo[a] = max(lo[a], int(np.floor(c - r / step)) - 1)
        hi[a] = min(hi[a], int(np.ceil(c + r / step)) + 1)
        if within is not None:
            kw = int(np.floor(within / step)) + 1
            lo[a], hi[a] = max(lo[a], -kw), min(hi[a], kw)
    if hi[0] < lo[0] or hi[1] < lo[1]:
        return np.zeros((0, 2))
    gi = np.arange(lo[0], hi[0] + 1) * step
    gj = np.arange(lo[1], hi[1] + 1) * step
    off = np.empty((len(gi) * len(gj), 2))
    off[:, 0] = np.repeat(gi, len(gj))
    off[:, 1] = np.tile(gj, len(gi))
    xy = anchor + off
    keep = np.linalg.norm(xy - centre, axis=1) <= r
    if within is not None:
        keep &= np.linalg.norm(xy - anchor, axis=1) <= within + 1e-12
    return xy[keep]


def spot_kernels() -> Any:
    """:mod:`planner.crawl.footholds_kernels` (numba, compiled on first use) for the reach
    disc's lattice, or None when numba is off (``CRAWLSTANCE_NUMBA=off``) or missing:
    ``disc_spots_numpy`` then answers, the same spots."""
    return kernel_module("planner.crawl.footholds_kernels")
