"""Compiled (numba) certificate of the exact method's pipeline: the support points of a set of
directions, the proven Hausdorff bound per interval and of the whole outer polygon, and the new
directions of a refinement round. One direction set at a time; the numpy reference is
``stability.critical.certify`` and ``stability.critical.refine.new_directions`` (docs/math.md §9,
§11). Units: metres, radians.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stability._numba.critical_kernels import argmax_dot, argsort1, hull, take1
from stability.critical.constants import CHORD_MARGIN

_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def support_points(P, npts, convex, th, nd, out):
    """``out[k]`` = the point of ``P[:npts]`` farthest along direction ``th[k]`` (th sorted).
    With ``convex`` (P a CCW strictly convex polygon) a rotating sweep, else brute force."""
    j = 0
    for k in range(nd):
        d0, d1 = math.cos(th[k]), math.sin(th[k])
        if not convex or k == 0 or th[k] - th[k - 1] > 1.0:
            j = argmax_dot(P, npts, d0, d1)
        else:
            for _ in range(npts):
                jn = j + 1 if j + 1 < npts else 0
                if d0 * P[jn, 0] + d1 * P[jn, 1] > d0 * P[j, 0] + d1 * P[j, 1]:
                    j = jn
                else:
                    break
        out[k, 0], out[k, 1] = P[j, 0], P[j, 1]


@njit(cache=True, error_model="numpy")
def _seg_dist(ox, oy, a, b):
    abx, aby = b[0] - a[0], b[1] - a[1]
    den = abx * abx + aby * aby
    t = ((ox - a[0]) * abx + (oy - a[1]) * aby) / (den if den > 0 else 1.0)
    t = min(1.0, max(0.0, t))
    return math.hypot(ox - a[0] - t * abx, oy - a[1] - t * aby)


@njit(cache=True, error_model="numpy")
def _kept_lines(th, up, nd, cx, cy):
    """Indices (sorted) of the non-redundant support half-planes: the hull of ``d_k / b_k``
    with ``b_k = upper_k - d_k . centre``; empty when some ``b_k`` is not positive."""
    Q = np.empty((nd, 2))
    for k in range(nd):
        d0, d1 = math.cos(th[k]), math.sin(th[k])
        b = up[k] - (d0 * cx + d1 * cy)
        if not (b > 0.0) or not math.isfinite(b):
            return np.zeros(0, dtype=np.int64)
        Q[k, 0], Q[k, 1] = d0 / b, d1 / b
    keep = hull(Q)
    if keep.shape[0] < 3:
        return np.zeros(0, dtype=np.int64)
    return take1(keep, argsort1(keep))


@njit(cache=True, error_model="numpy")
def _pair_errors(th, up, pt, nd, keep, cx, cy, outer):
    """Per kept pair (a, next a): the meeting point of the two support lines (in ``outer``) and a
    bound on its distance to the inner polygon (``critical.certify.vertex_errors``): the smallest
    distance to the support-point segments of every direction from a to the next a (inf when not
    finite or the pair's gap is >= pi)."""
    nk = keep.shape[0]
    e = np.full(nk, np.inf)
    wide = np.zeros(nk, dtype=np.bool_)
    for t in range(nk):
        a, b = keep[t], keep[(t + 1) % nk]
        da0, da1 = math.cos(th[a]), math.sin(th[a])
        db0, db1 = math.cos(th[b]), math.sin(th[b])
        ba = up[a] - (da0 * cx + da1 * cy)
        bb = up[b] - (db0 * cx + db1 * cy)
        det = da0 * db1 - da1 * db0
        outer[t, 0] = (ba * db1 - bb * da1) / det + cx
        outer[t, 1] = (da0 * bb - db0 * ba) / det + cy
        wide[t] = not ((th[b] - th[a]) % _TWO_PI < math.pi)
    t = -1  # the last kept line <= k; before the first one: the wrap-around pair
    for k in range(nd):
        while t + 1 < nk and keep[t + 1] <= k:
            t += 1
        tt = t if t >= 0 else nk - 1
        v = _seg_dist(outer[tt, 0], outer[tt, 1], pt[k], pt[(k + 1) % nd])
        if math.isfinite(v) and v < e[tt]:
            e[tt] = v
    for t in range(nk):
        if wide[t]:
            e[t] = np.inf
    return e


@njit(cache=True, error_model="numpy")
def interval_errors(th, up, pt, nd, cx, cy, err):
    """``critical.certify.interval_errors_robust``: the bound of the outer vertex each interval
    ``(k, k+1)`` belongs to, redundant half-planes removed (naive pairs when that fails)."""
    keep = _kept_lines(th, up, nd, cx, cy) if nd >= 3 else np.zeros(0, dtype=np.int64)
    if keep.shape[0] == 0:
        for k in range(nd):
            k2 = (k + 1) % nd
            d0, d1 = math.cos(th[k]), math.sin(th[k])
            e0, e1 = math.cos(th[k2]), math.sin(th[k2])
            det = d0 * e1 - d1 * e0
            ox = (up[k] * e1 - up[k2] * d1) / det
            oy = (d0 * up[k2] - e0 * up[k]) / det
            v = _seg_dist(ox, oy, pt[k], pt[k2])
            err[k] = v if math.isfinite(v) else np.inf
        return
    outer = np.empty((keep.shape[0], 2))
    e = _pair_errors(th, up, pt, nd, keep, cx, cy, outer)
    nk = keep.shape[0]
    t = -1  # index of the last kept line <= k; before the first one: the wrap-around pair
    for k in range(nd):
        while t + 1 < nk and keep[t + 1] <= k:
            t += 1
        err[k] = e[t] if t >= 0 else e[nk - 1]


@njit(cache=True, error_model="numpy")
def outer_bound(th, up, pt, nd, cx, cy):
    """``critical.certify.outer_bound``: outer polygon (K, 2) and its proven Hausdorff bound
    (inf when not certified)."""
    if nd < 3:
        return np.zeros((0, 2)), np.inf
    keep = _kept_lines(th, up, nd, cx, cy)
    if keep.shape[0] < 3:
        return np.zeros((0, 2)), np.inf
    outer = np.empty((keep.shape[0], 2))
    e = _pair_errors(th, up, pt, nd, keep, cx, cy, outer)
    worst = 0.0
    for t in range(keep.shape[0]):
        if not (e[t] < np.inf):
            return np.zeros((0, 2)), np.inf
        worst = max(worst, e[t])
    return outer, worst


@njit(cache=True, error_model="numpy")
def new_directions(th, pt, nd, bad, nbad, ratio):
    """``critical.refine.new_directions``: per bad interval the chord normal, then uniform
    splits not within ``0.5 / m`` of it. Returns (theta, ia, ib, w)."""
    cap = 12 * nbad
    nt = np.empty(cap)
    ia = np.empty(cap, dtype=np.int64)
    ib = np.empty(cap, dtype=np.int64)
    w = np.empty(cap)
    cnt = 0
    for t in range(nbad):
        k = bad[t]
        k2 = (k + 1) % nd
        th0 = th[k]
        th1 = th[k + 1] if k + 1 < nd else th[0] + _TWO_PI
        gap = th1 - th0
        chx, chy = pt[k2, 0] - pt[k, 0], pt[k2, 1] - pt[k, 1]
        tc = (math.atan2(-chx, chy) - th0) % _TWO_PI
        has = (
            math.hypot(chx, chy) > 0 and tc > CHORD_MARGIN * gap and tc < (1.0 - CHORD_MARGIN) * gap
        )
        fc = tc / (gap if gap > 0 else 1.0) if has else 0.5
        r = ratio[t] if math.isfinite(ratio[t]) else 64.0
        m = math.ceil(r if r <= 4.0 else 1.3 * math.sqrt(r))
        m = int(min(12, max(1, m)))
        nt[cnt], ia[cnt], ib[cnt], w[cnt] = (th0 + fc * gap) % _TWO_PI, k, k2, fc
        cnt += 1
        for j in range(1, m):
            frac = j / m
            if abs(frac - fc) > 0.5 / m:
                nt[cnt], ia[cnt], ib[cnt], w[cnt] = (th0 + frac * gap) % _TWO_PI, k, k2, frac
                cnt += 1
    return nt[:cnt], ia[:cnt], ib[:cnt], w[:cnt]
