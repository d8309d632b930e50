"""Compiled (numba) clearances of sphere-sampled links against a packed terrain (its height,
edges, blocks and keep-outs): the arithmetic of ``LegCollisions.check_many``'s numpy path
(``planner.crawl.collisions``, which stays the reference and the fallback), sphere by sphere in
one call, the terrain queried point by point (``planner.terrain.height_kernels``) only where
the numpy path queries it. World frame, z up, metres. Compiled on first use and cached on disk
by numba (``cache=True``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from planner.terrain import height_kernels
from planner.terrain.height_kernels import edge_distance, height, sync_cache

FloatArray = Any


@njit(cache=True, inline="always")
def _box(
    px: float, py: float, pz: float, x0: float, y0: float, x1: float, y1: float, top: float
) -> float:
    """``collisions._box_distance`` of one point (m)."""
    qx = max(x0 - px, px - x1)
    qy = max(y0 - py, py - y1)
    qz = max(-math.inf - pz, pz - top)
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    outside = math.sqrt(ox * ox + oy * oy + oz * oz)
    return outside + min(max(max(qx, qy), qz), 0.0)


@njit(cache=True, inline="always")
def _rect(px: float, py: float, x0: float, y0: float, x1: float, y1: float) -> float:
    """``collisions._rect_distance`` of one point's shadow (m)."""
    qx = max(x0 - px, px - x1)
    qy = max(y0 - py, py - y1)
    ox, oy = max(qx, 0.0), max(qy, 0.0)
    return math.sqrt(ox * ox + oy * oy) + min(max(qx, qy), 0.0)


@njit(cache=True)
def clearances(
    code: int,
    prm: FloatArray,
    tblocks: FloatArray,
    blocks: FloatArray,
    keepouts: FloatArray,
    c: FloatArray,
    r: FloatArray,
    sliver: FloatArray,
    allow: FloatArray,
    skip: FloatArray,
    coarse: FloatArray,
    disc: FloatArray,
    drop: FloatArray,
    far_abs: float,
    far_rel: float,
    best: FloatArray,
    against: FloatArray,
) -> None:
    """Every sphere's clearance (m) into ``best`` (n_q, m) and what it is against into
    ``against`` (0 the terrain, k > 0 block k - 1, k < 0 keep-out -k - 1): sphere centres ``c``
    (n_q, m, 3), radii ``r`` and slivers ``sliver`` (m,), stance allowances ``allow``
    (n_q, m); the spheres ``skip`` (m,) (stance feet) are checked against keep-outs only; the
    terrain under each sphere sampled at the unit-disc offsets ``coarse`` (k, 2), then
    ``disc`` (k, 2) with their drops ``drop`` (k,), as ``LegCollisions._height_gap`` does."""
    n_q, m = c.shape[0], c.shape[1]
    n_c, n_f = coarse.shape[0], disc.shape[0]
    for q in range(n_q):
        for i in range(m):
            px, py, pz = c[q, i, 0], c[q, i, 1], c[q, i, 2]
            ri = r[i]
            a = 0
            if skip[i]:
                b = math.inf
            else:
                # ``LegCollisions._height_gap``: the centre's height, then the coarse rim
                # unless far above and away from edges, then the fine rings unless far above
                # the coarse ones; one loop over the centre (j = 0), the rim and the rings so
                # that the terrain's height and edge distance are each compiled in once, and
                # written here rather than in an inlined helper (numba's inlined helpers with
                # array arguments cost more than the queries on smooth ground)
                h0 = gap = 0.0
                hm, fine = -math.inf, math.inf
                edge = math.nan  # the centre's, found when first needed
                done = False
                for j in range(1 + n_c + n_f):
                    k = j - 1 - n_c
                    if j == 0:
                        hx, hy = px, py
                    elif k < 0:
                        hx, hy = px + ri * coarse[j - 1, 0], py + ri * coarse[j - 1, 1]
                    else:
                        hx, hy = px + ri * disc[k, 0], py + ri * disc[k, 1]
                    h = height(code, prm, tblocks, hx, hy)
                    far = False
                    if j == 0:
                        h0 = h
                        gap = pz - ri - h0
                        far = not gap <= 2 * far_abs + 1.5 * ri
                    elif k < 0:
                        hm = max(hm, h)
                        if j == n_c:
                            gap = pz - ri - max(h0, hm)
                            far = not gap <= far_abs + far_rel * ri
                    else:
                        fine = min(fine, pz - ri * drop[k] - h)
                    if far:
                        if math.isnan(edge):
                            edge = edge_distance(code, prm, tblocks, keepouts, px, py)
                        if not edge <= ri:
                            done = True
                            break
                if not done:
                    gap = min(gap, fine)
                b = gap - sliver[i] + allow[q, i]
                for k in range(blocks.shape[0]):
                    d = _box(px, py, pz, blocks[k, 0], blocks[k, 1], blocks[k, 2], blocks[k, 3],
                             blocks[k, 4]) - ri - sliver[i] + allow[q, i]  # fmt: skip
                    if d < b:
                        b = d
                        a = k + 1
            for k in range(keepouts.shape[0]):
                d = _rect(px, py, keepouts[k, 0], keepouts[k, 1], keepouts[k, 2],
                          keepouts[k, 3]) - ri - sliver[i]  # fmt: skip
                if d < b:
                    b = d
                    a = -(k + 1)
            best[q, i] = b
            against[q, i] = a


@njit(cache=True)
def sphere_centres(
    hom: FloatArray,
    slot: FloatArray,
    a_local: FloatArray,
    b_local: FloatArray,
    local: FloatArray,
    t: FloatArray,
    out: FloatArray,
) -> None:
    """``LegCollisions._spheres_and_feet``'s sphere centres (m, world) into ``out`` (n_q, m, 3):
    each capsule's end points ``a_local``, ``b_local`` (n, 3, joint frame) placed by its joint's
    homogeneous placement ``hom[:, slot]`` (n_q, joints, 4, 4), each sphere ``local`` (m,) at
    ``t`` (m,) between its capsule's ends."""
    n_q, n = hom.shape[0], slot.shape[0]
    a = np.empty((n, 3))
    b = np.empty((n, 3))
    for q in range(n_q):
        for k in range(n):
            m = hom[q, slot[k]]
            for i in range(3):
                a[k, i] = (
                    m[i, 0] * a_local[k, 0]
                    + m[i, 1] * a_local[k, 1]
                    + m[i, 2] * a_local[k, 2]
                    + m[i, 3]
                )
                b[k, i] = (
                    m[i, 0] * b_local[k, 0]
                    + m[i, 1] * b_local[k, 1]
                    + m[i, 2] * b_local[k, 2]
                    + m[i, 3]
                )
        for s in range(local.shape[0]):
            k = local[s]
            for i in range(3):
                out[q, s, i] = a[k, i] * (1.0 - t[s]) + b[k, i] * t[s]


_TERRAIN = Path(height_kernels.__file__).parent
sync_cache(clearances, (_TERRAIN / "height_kernels.py", _TERRAIN / "kernel_codes.py"))
