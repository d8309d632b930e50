"""Compiled (numba) constraint rows of the body-pose QP: what ``body_pose._constraints`` builds
with numpy from the samples' evaluations (its reference, and the path without numba), in one
call into preallocated arrays, with what ``body_pose._holds`` reads of the same quantities.

Inputs are the arrays of ``CrawlKinematics.held_kernel`` (leg rows in ``robots.LEGS`` order)
and of ``robots.ik_kernels.held_samples``; world frame, metres, radians. Compiled on first use
and cached on disk by numba (``cache=True``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

FloatArray = Any


@njit(cache=True)
def pose_rows(com: FloatArray, amat: FloatArray, qs: FloatArray, maps: FloatArray,
              legs: FloatArray, feet: FloatArray, normals: FloatArray, offsets: FloatArray,
              hstart: FloatArray, p: FloatArray, rot: FloatArray, qidx: FloatArray,
              upper: FloatArray, lower: FloatArray, hips: FloatArray, hip_maps: FloatArray,
              rmin: FloatArray, rmax: FloatArray,
              back_off: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray,
                                        FloatArray]:  # fmt: skip
    """The rows ``rows . dv <= hi`` (R, 6), their bounds (R,) and slack groups (R,) of every
    sample ``s``: its CoM half-planes ``normals[hstart[s]:hstart[s + 1]]`` (group ``s``), then
    per held leg ``legs[s, k]`` (-1 ends) its joint limits (3 rows ``M``, 3 rows ``-M``, group
    S) and its reach (hip-to-foot distance within ``[rmin, rmax]``: 2 rows, group S + 1), at
    the base pose ``p``, ``rot``; the joint-limit and CoM rows keep ``back_off`` from their
    bounds. Also per sample the least CoM margin ``min(offsets - normals . com_xy)`` (m, inf
    without half-planes) and whether every held hip is within its reach."""
    n_s, k_max = legs.shape
    n_rows = hstart[n_s]
    for s in range(n_s):
        for k in range(k_max):
            if legs[s, k] >= 0:
                n_rows += 8
    rows = np.empty((n_rows, 6))
    hi = np.empty(n_rows)
    grp = np.empty(n_rows, dtype=np.int64)
    margin = np.full(n_s, np.inf)
    reach_ok = np.ones(n_s, dtype=np.bool_)
    d = np.empty(3)
    u = np.empty(3)
    r = 0
    for s in range(n_s):
        for h in range(hstart[s], hstart[s + 1]):
            n0, n1 = normals[h, 0], normals[h, 1]
            for c in range(6):
                rows[r, c] = n0 * amat[s, 0, c] + n1 * amat[s, 1, c]
            m = offsets[h] - (n0 * com[s, 0] + n1 * com[s, 1])
            margin[s] = min(margin[s], m)
            hi[r] = m - back_off
            grp[r] = s
            r += 1
        for k in range(k_max):
            lg = legs[s, k]
            if lg < 0:
                break
            for i in range(3):
                ql = qs[s, qidx[lg, i]]
                for c in range(6):
                    rows[r + i, c] = maps[s, k, i, c]
                    rows[r + 3 + i, c] = -maps[s, k, i, c]
                hi[r + i] = upper[lg, i] - ql - back_off
                hi[r + 3 + i] = ql - lower[lg, i] - back_off
                grp[r + i] = n_s
                grp[r + 3 + i] = n_s
            dd = 0.0
            for i in range(3):
                hw = rot[i, 0] * hips[lg, 0] + rot[i, 1] * hips[lg, 1] + rot[i, 2] * hips[lg, 2]
                d[i] = feet[s, k, i] - (p[i] + hw)
                dd += d[i] * d[i]
            dist = math.sqrt(dd)
            if dist < rmin[lg] or dist > rmax[lg]:
                reach_ok[s] = False
            scale = max(dist, 1e-9)
            for j in range(3):
                u[j] = (d[0] / scale) * rot[0, j] + (d[1] / scale) * rot[1, j] + (
                    d[2] / scale) * rot[2, j]  # fmt: skip
            for c in range(6):
                row = -(u[0] * hip_maps[lg, 0, c] + u[1] * hip_maps[lg, 1, c]
                        + u[2] * hip_maps[lg, 2, c])  # fmt: skip
                rows[r + 6, c] = row
                rows[r + 7, c] = -row
            hi[r + 6] = rmax[lg] - dist
            hi[r + 7] = dist - rmin[lg]
            grp[r + 6] = n_s + 1
            grp[r + 7] = n_s + 1
            r += 8
    return rows, hi, grp, margin, reach_ok
