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


@njit(cache=True)
def objective(p: FloatArray, rot: FloatArray, p_nom: FloatArray, rot_nom: FloatArray,
              wp: FloatArray, wr: float, w_com: float, target: FloatArray, a0: FloatArray,
              com0: FloatArray, damping: float, penalty: float,
              n_groups: int) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """``body_pose._objective``: the Hessian (nx, nx) and gradient (nx,) over ``(dv, slacks)``
    at the base pose ``p``, ``rot`` (no CoM pull when ``target`` is not finite); and the hard
    QP's Hessian ``(P + P') / 2`` of ``dv`` (6, 6) as quadprog takes it."""
    nx = 6 + n_groups
    pmat = np.zeros((nx, nx))
    g = np.zeros(nx)
    wpr = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            wpr[i, j] = wp[i] * rot[i, j]
    dp = np.empty(3)
    for i in range(3):
        dp[i] = wp[i] * (p[i] - p_nom[i])
    for i in range(3):
        for j in range(3):
            pmat[i, j] += wpr[0, i] * wpr[0, j] + wpr[1, i] * wpr[1, j] + wpr[2, i] * wpr[2, j]
        g[i] += wpr[0, i] * dp[0] + wpr[1, i] * dp[1] + wpr[2, i] * dp[2]
    rel = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            rel[i, j] = (
                rot_nom[0, i] * rot[0, j] + rot_nom[1, i] * rot[1, j] + rot_nom[2, i] * rot[2, j]
            )
    c = (rel[0, 0] + rel[1, 1] + rel[2, 2] - 1.0) / 2.0
    th = math.acos(min(max(c, -1.0), 1.0))
    v0, v1, v2 = rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]
    f = 0.5 if th < 1e-9 else th / (2 * math.sin(th))
    w2 = wr**2
    pmat[3, 3] += w2
    pmat[4, 4] += w2
    pmat[5, 5] += w2
    g[3] += w2 * (f * v0)
    g[4] += w2 * (f * v1)
    g[5] += w2 * (f * v2)
    if np.isfinite(target[0]):
        c2 = w_com**2
        r0, r1 = com0[0] - target[0], com0[1] - target[1]
        for i in range(6):
            for j in range(6):
                pmat[i, j] += (c2 * a0[0, i]) * a0[0, j] + (c2 * a0[1, i]) * a0[1, j]
            g[i] += (c2 * a0[0, i]) * r0 + (c2 * a0[1, i]) * r1
    for i in range(6):
        pmat[i, i] += damping
    for i in range(6, nx):
        pmat[i, i] += 1e-6
        g[i] = penalty
    hess = np.empty((6, 6))
    for i in range(6):
        for j in range(6):
            hess[i, j] = 0.5 * (pmat[i, j] + pmat[j, i])
    return pmat, g, hess


@njit(cache=True)
def hard_constraints(rows: FloatArray, hi: FloatArray,
                     trust: FloatArray) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """quadprog's ``C`` (6, m) and ``b`` (m,) of ``rows dv <= hi`` (rows with a finite bound)
    and ``|dv_i| <= trust_i``: ``C' dv >= b`` (``body_pose.dense_qp``'s packing)."""
    n_fin = 0
    for r in range(hi.shape[0]):
        if np.isfinite(hi[r]):
            n_fin += 1
    cmat = np.zeros((6, n_fin + 12))
    b = np.empty(n_fin + 12)
    m = 0
    for r in range(hi.shape[0]):
        if np.isfinite(hi[r]):
            for c in range(6):
                cmat[c, m] = -rows[r, c]
            b[m] = -hi[r]
            m += 1
    for i in range(6):
        cmat[i, m + i] = 1.0
        b[m + i] = -trust[i]
        cmat[i, m + 6 + i] = -1.0
        b[m + 6 + i] = -trust[i]
    return cmat, b


@njit(cache=True)
def integrate_base(q: FloatArray, dv: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``CrawlKinematics.integrate_base``: ``q`` with its base moved by ``dv = (v_lin, w)``
    (base frame; ``p + R v_lin``, ``R exp([w]x)``), the quaternion (x y z w, w >= 0) from the
    rotation the way Eigen converts one; and the new base position and rotation."""
    x, y, z, w = q[3], q[4], q[5], q[6]
    rot = np.empty((3, 3))
    rot[0, 0], rot[0, 1], rot[0, 2] = (
        1 - 2 * (y * y + z * z),
        2 * (x * y - z * w),
        2 * (x * z + y * w),
    )
    rot[1, 0], rot[1, 1], rot[1, 2] = (
        2 * (x * y + z * w),
        1 - 2 * (x * x + z * z),
        2 * (y * z - x * w),
    )
    rot[2, 0], rot[2, 1], rot[2, 2] = (
        2 * (x * z - y * w),
        2 * (y * z + x * w),
        1 - 2 * (x * x + y * y),
    )
    wx, wy, wz = dv[3], dv[4], dv[5]
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    k = np.array(((0.0, -wz, wy), (wz, 0.0, -wx), (-wy, wx, 0.0)))
    ex = np.eye(3)
    if th < 1e-9:
        ex += k
    else:
        a, b = math.sin(th) / th, (1 - math.cos(th)) / th**2
        for i in range(3):
            for j in range(3):
                ex[i, j] += a * k[i, j] + b * (
                    k[i, 0] * k[0, j] + k[i, 1] * k[1, j] + k[i, 2] * k[2, j]
                )
    out = q.copy()
    p = np.empty(3)
    for i in range(3):
        p[i] = q[i] + (rot[i, 0] * dv[0] + rot[i, 1] * dv[1] + rot[i, 2] * dv[2])
        out[i] = p[i]
    m = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            m[i, j] = rot[i, 0] * ex[0, j] + rot[i, 1] * ex[1, j] + rot[i, 2] * ex[2, j]
    t = m[0, 0] + m[1, 1] + m[2, 2]
    qt = np.empty(4)  # x y z w
    if t > 0.0:
        t = math.sqrt(t + 1.0)
        qt[3] = 0.5 * t
        t = 0.5 / t
        qt[0] = (m[2, 1] - m[1, 2]) * t
        qt[1] = (m[0, 2] - m[2, 0]) * t
        qt[2] = (m[1, 0] - m[0, 1]) * t
    else:
        i = 0
        if m[1, 1] > m[0, 0]:
            i = 1
        if m[2, 2] > m[i, i]:
            i = 2
        j = (i + 1) % 3
        kk = (j + 1) % 3
        t = math.sqrt(m[i, i] - m[j, j] - m[kk, kk] + 1.0)
        qt[i] = 0.5 * t
        t = 0.5 / t
        qt[3] = (m[kk, j] - m[j, kk]) * t
        qt[j] = (m[j, i] + m[i, j]) * t
        qt[kk] = (m[kk, i] + m[i, kk]) * t
    nrm = math.sqrt(qt[0] ** 2 + qt[1] ** 2 + qt[2] ** 2 + qt[3] ** 2)
    sign = 1.0 if qt[3] / nrm >= 0 else -1.0
    for i in range(4):
        out[3 + i] = sign * (qt[i] / nrm)
    x, y, z, w = out[3], out[4], out[5], out[6]
    r2 = np.empty((3, 3))
    r2[0, 0], r2[0, 1], r2[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r2[1, 0], r2[1, 1], r2[1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r2[2, 0], r2[2, 1], r2[2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    return out, p, r2
