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


# --------------------------------------------------------------------------------------------
# Certified emptiness: a Farkas vector of the CoM-free equilibrium equations
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _wedge_normals(M, c, i, out, row):
    """The wedge ``W_i = {a : a . v > 0 for every v in D_i}`` of the ellipse
    ``D_i = {c_i + M_i^(1/2) w : |w| <= 1}`` (the cone slice at ``f_z = 1``) as two half-planes
    ``a . m > 0``: unit normals into ``out[row]`` and ``out[row + 1]``. False when ``D_i``
    holds the origin (no such wedge)."""
    # min_v a . v = a . c - sqrt(a^T M a): the wedge's edges are the rays a^T (c c^T - M) a = 0
    # with a . c > 0
    r00 = c[i, 0] * c[i, 0] - M[i, 0, 0]
    r01 = c[i, 0] * c[i, 1] - M[i, 0, 1]
    r11 = c[i, 1] * c[i, 1] - M[i, 1, 1]
    disc = r01 * r01 - r00 * r11
    if not (disc > 0.0):
        return False
    sq = math.sqrt(disc)
    e = np.empty((2, 2))
    for k in range(2):
        sg = 1.0 if k == 0 else -1.0
        if abs(r00) >= abs(r11):  # a = (x, 1), r00 x^2 + 2 r01 x + r11 = 0
            if r00 == 0.0:
                return False
            t0, t1 = (-r01 + sg * sq) / r00, 1.0
        else:  # a = (1, x), r11 x^2 + 2 r01 x + r00 = 0
            t0, t1 = 1.0, (-r01 + sg * sq) / r11
        if t0 * c[i, 0] + t1 * c[i, 1] < 0.0:
            t0, t1 = -t0, -t1
        nrm = math.hypot(t0, t1)
        e[k, 0], e[k, 1] = t0 / nrm, t1 / nrm
    for k in range(2):  # the normal of edge k, turned towards the other edge
        m0, m1 = -e[k, 1], e[k, 0]
        if m0 * e[1 - k, 0] + m1 * e[1 - k, 1] < 0.0:
            m0, m1 = -m0, -m1
        out[row + k, 0], out[row + k, 1] = m0, m1
    return True


@njit(cache=True, error_model="numpy")
def _widest_point(G, b, ng):
    """max delta s.t. ``G[k, :2] . Y + G[k, 2] delta >= b[k]`` (k < ng; a 3-variable LP whose
    optimum is a vertex: every triple of constraints tried). Returns (delta, Y0, Y1)."""
    best, bx, by = -np.inf, 0.0, 0.0
    for a in range(ng):
        for b_ in range(a + 1, ng):
            for e in range(b_ + 1, ng):
                m00, m01, m02 = G[a, 0], G[a, 1], G[a, 2]
                m10, m11, m12 = G[b_, 0], G[b_, 1], G[b_, 2]
                m20, m21, m22 = G[e, 0], G[e, 1], G[e, 2]
                c0 = m11 * m22 - m12 * m21
                c1 = m12 * m20 - m10 * m22
                c2 = m10 * m21 - m11 * m20
                det = m00 * c0 + m01 * c1 + m02 * c2
                if abs(det) < 1e-12:
                    continue
                ra, rb, re = b[a], b[b_], b[e]
                # Cramer's rule
                x0 = (ra * c0 + m01 * (m12 * re - rb * m22) + m02 * (rb * m21 - m11 * re)) / det
                x1 = (m00 * (rb * m22 - m12 * re) + ra * c1 + m02 * (m10 * re - rb * m20)) / det
                x2 = (m00 * (m11 * re - rb * m21) + m01 * (rb * m20 - m10 * re) + ra * c2) / det
                if not (x2 > best):
                    continue
                ok = True
                for k in range(ng):
                    if G[k, 0] * x0 + G[k, 1] * x1 + G[k, 2] * x2 < b[k] - 1e-12 * (1 + abs(b[k])):
                        ok = False
                        break
                if ok:
                    best, bx, by = x2, x0, x1
    return best, bx, by


@njit(cache=True, error_model="numpy")
def farkas_empty(p, n, mu, y):
    """Whether ``y`` (4,) proves that no three forces in their cones hold the unit weight
    (``f_1 + f_2 + f_3 = e_z`` with zero yaw moment about the origin; the CoM-free equations,
    docs/math.md §2): ``y . (0, 0, 1, 0) < 0`` while ``H_i^T y`` lies in the dual cone of every
    contact (``v . n_i >= mu_i |v_t|``, with a rounding margin), so that ``y . H f >= 0`` for
    every force set in the cones and ``H f = (0, 0, 1, 0)`` has no solution (Farkas' lemma)."""
    if not (y[2] < 0.0):
        return False
    for i in range(3):
        v0 = y[0] - y[3] * p[i, 1]
        v1 = y[1] + y[3] * p[i, 0]
        v2 = y[2]
        vn = v0 * n[i, 0] + v1 * n[i, 1] + v2 * n[i, 2]
        t0, t1, t2 = v0 - vn * n[i, 0], v1 - vn * n[i, 1], v2 - vn * n[i, 2]
        vt = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        size = abs(y[0]) + abs(y[1]) + abs(y[2]) + abs(y[3]) * (abs(p[i, 0]) + abs(p[i, 1]))
        if not (vn - mu[i] * vt > 1e-12 * (1.0 + mu[i]) * size):
            return False
    return True


@njit(cache=True, error_model="numpy")
def empty_certificate(p, n, mu, M, c, Jp, y):
    """A Farkas vector ``y`` (4,) for an empty region (``farkas_empty``), when one is found:
    with ``y_z = -1`` it needs ``a_i = (y_0, y_1) + y_3 J x~_i`` with ``a_i . v >= 1`` on every
    ellipse ``D_i`` (the cone slice at ``f_z = 1``), i.e. ``a_i`` strictly inside the wedge of
    the two tangent rays of each ``D_i``, for ``y_3 = +1`` or ``-1`` (then scaled). The wedge
    conditions are six half-planes in ``(y_0, y_1)``: their deepest point by a small LP."""
    rays = np.empty((6, 2))
    for i in range(3):
        if not _wedge_normals(M, c, i, rays, 2 * i):
            return False
    G = np.empty((10, 3))
    b = np.empty(10)
    big = 1e3 * (1.0 + np.max(np.abs(Jp)))
    for k in range(4):  # a box keeps the LP bounded
        G[6 + k, 0] = (1.0 if k == 0 else -1.0) if k < 2 else 0.0
        G[6 + k, 1] = 0.0 if k < 2 else (1.0 if k == 2 else -1.0)
        G[6 + k, 2] = 0.0
        b[6 + k] = -big
    for s in range(2):
        sg = 1.0 if s == 0 else -1.0
        for k in range(6):
            i = k // 2
            G[k, 0], G[k, 1], G[k, 2] = rays[k, 0], rays[k, 1], -1.0
            b[k] = -sg * (Jp[i, 0] * rays[k, 0] + Jp[i, 1] * rays[k, 1])
        delta, Y0, Y1 = _widest_point(G, b, 10)
        if not (delta > 0.0):
            continue
        gmin = np.inf  # min over D_i of a_i . v, the scale that makes it >= 1 (twice over)
        for i in range(3):
            a0, a1 = Y0 + sg * Jp[i, 0], Y1 + sg * Jp[i, 1]
            q = a0 * (M[i, 0, 0] * a0 + M[i, 0, 1] * a1) + a1 * (M[i, 1, 0] * a0 + M[i, 1, 1] * a1)
            gmin = min(gmin, a0 * c[i, 0] + a1 * c[i, 1] - math.sqrt(max(q, 0.0)))
        if not (gmin > 0.0):
            continue
        f = 2.0 / gmin
        y[0], y[1], y[2], y[3] = f * Y0, f * Y1, -1.0, f * sg
        if farkas_empty(p, n, mu, y):
            return True
    return False
