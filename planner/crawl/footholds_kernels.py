"""Compiled (numba) foothold scores: the roughness of every candidate spot in one pass.

``roughness`` is the arithmetic of ``planner.crawl.footholds.roughness_numpy`` (the reference and
the fallback), operation by operation in the same order, so that both give the same numbers;
one loop over spots and lattice offsets instead of (spots, offsets) temporary arrays. Compiled on
first use and cached on disk by numba (``cache=True``). Metres, world frame.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

FloatArray = Any


@njit(cache=True)
def roughness(
    heights: FloatArray,
    ii: FloatArray,
    jj: FloatArray,
    ci: FloatArray,
    cj: FloatArray,
    dx0: FloatArray,
    dy0: FloatArray,
    step: float,
    h: FloatArray,
    n: FloatArray,
    edge_r: float,
    rough: FloatArray,
    far: FloatArray,
    unknown: FloatArray,
) -> None:
    """Per spot ``s`` (lattice node ``(ii[s], jj[s])`` of ``heights``, offset ``(dx0[s],
    dy0[s])`` from it, height ``h[s]``, unit normal ``n[s]``) and lattice offsets ``(ci, cj)``
    (``step`` m): the largest departure of ``heights`` from the spot's tangent plane within
    ``edge_r`` into ``rough[s]``, within ``(edge_r, 2 edge_r]`` into ``far[s]``, and whether a
    height within ``edge_r`` is not finite into ``unknown[s]``."""
    two_r = 2.0 * edge_r
    # the offsets in metres (``ci[k] * step`` as below) and squared radii that decide a ring
    # without ``hypot`` away from its boundary (their rounding is some 1e-16, the band 1e-9)
    m = ci.shape[0]
    ox = np.empty(m)
    oy = np.empty(m)
    for k in range(m):
        ox[k] = ci[k] * step
        oy[k] = cj[k] * step
    in_lo, in_hi = (edge_r * (1.0 - 1e-9)) ** 2, (edge_r * (1.0 + 1e-9)) ** 2
    out_lo, out_hi = (two_r * (1.0 - 1e-9)) ** 2, (two_r * (1.0 + 1e-9)) ** 2
    for s in range(ii.shape[0]):
        nx, ny, nz = n[s, 0], n[s, 1], n[s, 2]
        hs = h[s]
        r_in = 0.0
        r_out = 0.0
        unk = False
        for k in range(m):
            dx = dx0[s] + ox[k]
            dy = dy0[s] + oy[k]
            d2 = dx * dx + dy * dy
            if d2 > out_hi:
                continue  # beyond both rings: counts for neither
            if d2 < in_lo:
                inner, outer = True, False
            elif d2 > in_hi:
                inner = False
                outer = d2 < out_lo or math.hypot(dx, dy) <= two_r
            else:
                r = math.hypot(dx, dy)
                inner = r <= edge_r
                outer = (r > edge_r) and (r <= two_r)
                if not (inner or outer):
                    continue
            hr = heights[ii[s] + ci[k], jj[s] + cj[k]]
            plane = hs - (nx * dx + ny * dy) / nz
            dev = abs(hr - plane)
            if not math.isfinite(dev):
                if inner:
                    unk = True
                continue
            if inner and dev > r_in:
                r_in = dev
            if outer and dev > r_out:
                r_out = dev
        rough[s] = r_in
        far[s] = r_out
        unknown[s] = unk


@njit(cache=True)
def grid_points(
    x: FloatArray, y: FloatArray, step: float, pad: int, gap_pad: float, coarse: float
) -> tuple[FloatArray, FloatArray, int, int, int, int]:
    """The points whose heights ``planner.crawl.footholds.grid_and_highest`` asks for, as its
    numpy path makes them (the same floats, in the same order): the lattice through spot 0
    (``step`` m) over the spots' box widened by ``pad`` steps, row by row, then the coarse
    lattice (``numpy.linspace``'s arithmetic, about ``coarse`` m apart) over the box widened
    by ``gap_pad`` m. Also the fine lattice's shape and the index of spot 0 in it."""
    ox, oy = x[0], y[0]
    kmin0, kmax0, kmin1, kmax1 = 0, 0, 0, 0
    xmin, xmax, ymin, ymax = x[0], x[0], y[0], y[0]
    for s in range(x.shape[0]):
        k0 = int(np.rint((x[s] - ox) / step))
        k1 = int(np.rint((y[s] - oy) / step))
        kmin0, kmax0 = min(kmin0, k0), max(kmax0, k0)
        kmin1, kmax1 = min(kmin1, k1), max(kmax1, k1)
        xmin, xmax = min(xmin, x[s]), max(xmax, x[s])
        ymin, ymax = min(ymin, y[s]), max(ymax, y[s])
    lo0, hi0, lo1, hi1 = kmin0 - pad, kmax0 + pad, kmin1 - pad, kmax1 + pad
    nf0, nf1 = hi0 - lo0 + 1, hi1 - lo1 + 1
    clo0, chi0, clo1, chi1 = xmin - gap_pad, xmax + gap_pad, ymin - gap_pad, ymax + gap_pad
    nc0 = max(2, int(np.ceil((chi0 - clo0) / coarse)) + 1)
    nc1 = max(2, int(np.ceil((chi1 - clo1) / coarse)) + 1)
    nf = nf0 * nf1
    px = np.empty(nf + nc0 * nc1)
    py = np.empty(nf + nc0 * nc1)
    for a in range(nf0):
        vx = ox + (lo0 + a) * step
        for b in range(nf1):
            px[a * nf1 + b] = vx
            py[a * nf1 + b] = oy + (lo1 + b) * step
    d0, d1 = (chi0 - clo0) / (nc0 - 1), (chi1 - clo1) / (nc1 - 1)
    for b in range(nc1):
        vy = chi1 if b == nc1 - 1 else b * d1 + clo1
        for a in range(nc0):
            px[nf + b * nc0 + a] = chi0 if a == nc0 - 1 else a * d0 + clo0
            py[nf + b * nc0 + a] = vy
    return px, py, nf0, nf1, -lo0, -lo1


@njit(cache=True)
def disc_spots(
    ax: float, ay: float, cx: float, cy: float, r: float, step: float, within: float, k: int
) -> FloatArray:
    """``planner.crawl.reach_lattice.disc_spots_numpy``'s nodes (the same floats in the
    same order, (m, 2)): ``(ax, ay) + step (i, j)``, ``|i|, |j| <= k``, within ``r`` of
    ``(cx, cy)`` and within ``within`` of ``(ax, ay)`` (m; the distances as
    ``numpy.linalg.norm`` adds them)."""
    kw = int(np.floor(within / step)) + 1
    c0, c1 = (cx - ax) / step, (cy - ay) / step
    lo0 = max(-k, int(np.floor(c0 - r / step)) - 1, -kw)
    hi0 = min(k, int(np.ceil(c0 + r / step)) + 1, kw)
    lo1 = max(-k, int(np.floor(c1 - r / step)) - 1, -kw)
    hi1 = min(k, int(np.ceil(c1 + r / step)) + 1, kw)
    out = np.empty((max(hi0 - lo0 + 1, 0) * max(hi1 - lo1 + 1, 0), 2))
    m = 0
    lim = within + 1e-12
    for i in range(lo0, hi0 + 1):
        x = ax + i * step
        ex, dx = x - ax, x - cx
        for j in range(lo1, hi1 + 1):
            y = ay + j * step
            ey, dy = y - ay, y - cy
            if math.sqrt(dx * dx + dy * dy) <= r and math.sqrt(ex * ex + ey * ey) <= lim:
                out[m, 0] = x
                out[m, 1] = y
                m += 1
    return out[:m]
