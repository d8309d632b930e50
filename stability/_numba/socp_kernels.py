"""Compiled (numba) kernel of the conic exact method with force limits (``stability/socp.py``,
docs/math.md §9, §11, §15.1): the whole incremental projection in one call, each support value
from a small log-barrier Newton method on the conic dual.

Dual of the support problem in a unit direction ``d`` (normalised coordinates, weight-scaled
forces): variables ``y = (lambda (4), nu (r))``, ``w_i = KF_i y - R_i d`` (``KF_i = M_i [H_i^T,
A_i^T]``, ``R_i = M_i L_i^T``), feasible when every ``w_i`` lies in the second-order cone and
``nu >= 0``; then ``c . y = lambda_3 + nu . b >= h(d)`` (weak duality). The barrier
``t c.y - sum_i log(w_i^T J w_i) - sum_j log nu_j`` is minimised by damped Newton (backtracking
inside the domain) along an increasing ``t``; each new direction starts from the iterate of the
nearest direction already solved, at a moderate ``t``.

What the kernel returns is certified by the same rules as ``socp.py``'s numpy oracles:

* a bound enters only when its ``w_i`` are checked inside the cones (pushed along the strictly
  feasible dual direction ``a`` otherwise, as the clarabel oracle does) and ``nu >= 0``;
* the primal forces ``f_i = M_i^T (2/t) J w_i / den_i`` (strictly inside the cones) get the
  minimum-norm equilibrium correction, are mixed with the strictly interior equilibrium
  ``f_int`` where they leave a cone or a limit plane, and are dropped if still outside.

The projection (hull of the points, polar hull of the half-planes, Hausdorff gap, new
directions) mirrors ``stability/projection.py``'s ``project``. Status ``OK`` only when the gap is
at most the tolerance; the caller answers anything else with the clarabel oracle.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numba import njit

OK, STALLED, DEGENERATE = 0, 1, 2  #: ``region`` status codes
_NEWTON_MAX = 60
_LS_MAX = 60


@njit(cache=True)
def _w(KF, R, cols, ncol, y, d, i, w):
    for a in range(3):
        s = -(R[i, a, 0] * d[0] + R[i, a, 1] * d[1])
        for q in range(ncol[i]):
            j = cols[i, q]
            s += KF[i, a, j] * y[j]
        w[a] = s


@njit(cache=True)
def _barrier(KF, R, cols, ncol, c, y, d, t, w):
    """Barrier value at ``y`` (inf outside the domain)."""
    k = KF.shape[0]
    n = y.shape[0]
    val = 0.0
    for j in range(n):
        val += t * c[j] * y[j]
    for i in range(k):
        _w(KF, R, cols, ncol, y, d, i, w)
        den = w[0] * w[0] - w[1] * w[1] - w[2] * w[2]
        if not (w[0] > 0.0) or not (den > 0.0):
            return np.inf
        val -= math.log(den)
    for j in range(4, n):
        if not (y[j] > 0.0):
            return np.inf
        val -= math.log(y[j])
    return val


@njit(cache=True)
def _cholesky_solve(Hm, g, x):
    """``x = -Hm^-1 g`` by Cholesky (``Hm`` overwritten); False when not positive definite."""
    n = Hm.shape[0]
    for j in range(n):
        s = Hm[j, j]
        for p in range(j):
            s -= Hm[j, p] * Hm[j, p]
        if not (s > 0.0) or not math.isfinite(s):
            return False
        s = math.sqrt(s)
        Hm[j, j] = s
        for i in range(j + 1, n):
            v = Hm[i, j]
            for p in range(j):
                v -= Hm[i, p] * Hm[j, p]
            Hm[i, j] = v / s
    for i in range(n):
        v = -g[i]
        for p in range(i):
            v -= Hm[i, p] * x[p]
        x[i] = v / Hm[i, i]
    for i in range(n - 1, -1, -1):
        v = x[i]
        for p in range(i + 1, n):
            v -= Hm[p, i] * x[p]
        x[i] = v / Hm[i, i]
    return True


@njit(cache=True)
def _centre(KF, R, cols, ncol, c, y, d, t, tol2, work):
    """Damped Newton on the barrier at ``t`` from ``y`` (in the domain), in place, until the
    squared Newton decrement is below ``tol2``. Returns (steps, ok)."""
    k = KF.shape[0]
    n = y.shape[0]
    grad, step, ytry, w, Hm, Hc = work
    steps = 0
    f0 = _barrier(KF, R, cols, ncol, c, y, d, t, w)
    for _ in range(_NEWTON_MAX):
        for j in range(n):
            grad[j] = t * c[j]
            for q in range(n):
                Hm[j, q] = 0.0
        for i in range(k):
            _w(KF, R, cols, ncol, y, d, i, w)
            den = w[0] * w[0] - w[1] * w[1] - w[2] * w[2]
            jw0, jw1, jw2 = w[0] / den, -w[1] / den, -w[2] / den
            # gradient -2 Jw/den, Hessian -2 J/den + 4 Jw Jw^T / den^2 (in w)
            for q in range(ncol[i]):
                a = cols[i, q]
                pa0, pa1, pa2 = KF[i, 0, a], KF[i, 1, a], KF[i, 2, a]
                grad[a] -= 2.0 * (pa0 * jw0 + pa1 * jw1 + pa2 * jw2)
                ja = pa0 * jw0 + pa1 * jw1 + pa2 * jw2
                for p in range(q + 1):
                    b = cols[i, p]
                    pb0, pb1, pb2 = KF[i, 0, b], KF[i, 1, b], KF[i, 2, b]
                    jb = pb0 * jw0 + pb1 * jw1 + pb2 * jw2
                    v = -2.0 * (pa0 * pb0 - pa1 * pb1 - pa2 * pb2) / den + 4.0 * ja * jb
                    if a >= b:
                        Hm[a, b] += v
                    else:
                        Hm[b, a] += v
        for j in range(4, n):
            grad[j] -= 1.0 / y[j]
            Hm[j, j] += 1.0 / (y[j] * y[j])
        Hc[:, :] = Hm
        if not _cholesky_solve(Hm, grad, step):
            # ill-conditioned at large t: any positive definite matrix gives a descent step
            big = 0.0
            for j in range(n):
                big = max(big, Hc[j, j])
            for j in range(n):
                Hc[j, j] += 1e-12 * big
            if not _cholesky_solve(Hc, grad, step):
                return steps, False
        steps += 1
        dec2 = 0.0
        for j in range(n):
            dec2 -= grad[j] * step[j]
        if dec2 < tol2:
            return steps, True
        s = 1.0
        moved = False
        for _ls in range(_LS_MAX):
            for j in range(n):
                ytry[j] = y[j] + s * step[j]
            f1 = _barrier(KF, R, cols, ncol, c, ytry, d, t, w)
            if f1 <= f0 - 0.25 * s * dec2:
                moved = True
                f0 = f1  # the barrier at the new iterate: not evaluated again
                break
            s *= 0.5
        if not moved:
            return steps, dec2 < 1e3 * tol2
        for j in range(n):
            y[j] = ytry[j]
    return steps, False


@njit(cache=True)
def _entry(a, r):
    """Smallest ``alpha`` with ``alpha a - r`` in the closed SOC for ``a`` strictly inside
    (every larger value too); mirrors ``socp._soc_entry``."""
    A = a[0] * a[0] - a[1] * a[1] - a[2] * a[2]
    B = a[0] * r[0] - a[1] * r[1] - a[2] * r[2]
    C = r[0] * r[0] - r[1] * r[1] - r[2] * r[2]
    disc = B * B - A * C
    root = (B + math.sqrt(disc)) / A if disc >= 0.0 else -np.inf
    return max(root, r[0] / a[0])


@njit(cache=True)
def _push(KF, R, cols, ncol, adir, Ka, y, d, w, margin):
    """Move ``y`` along ``adir`` until every ``w_i`` is inside the SOC (``margin`` > 0: strictly,
    by a relative margin; 0: the clarabel oracle's certified push)."""
    k = KF.shape[0]
    alpha = 0.0
    r = np.empty(3)
    for i in range(k):
        _w(KF, R, cols, ncol, y, d, i, w)
        for a in range(3):
            r[a] = -w[a]
        alpha = max(alpha, _entry(Ka[i], r))
    if margin > 0.0:
        if alpha <= 0.0:
            return
        alpha = alpha + margin * (1.0 + abs(alpha))
    else:
        alpha = alpha * (1.0 + 1e-12) + 1e-13
    for j in range(4):
        y[j] += alpha * adir[j]


@njit(cache=True)
def _margins_ok(M, mu, limA, limb, f, out):
    """Cone margins (k) then limit slacks (r) of ``f`` into ``out``; True when all >= 0."""
    k = M.shape[0]
    ok = True
    for i in range(k):
        y0 = M[i, 0, 0] * f[3 * i] + M[i, 0, 1] * f[3 * i + 1] + M[i, 0, 2] * f[3 * i + 2]
        y1 = M[i, 1, 0] * f[3 * i] + M[i, 1, 1] * f[3 * i + 1] + M[i, 1, 2] * f[3 * i + 2]
        y2 = M[i, 2, 0] * f[3 * i] + M[i, 2, 1] * f[3 * i + 1] + M[i, 2, 2] * f[3 * i + 2]
        m = (mu[i] * y0 - math.sqrt(y1 * y1 + y2 * y2) / mu[i]) / math.sqrt(1.0 + mu[i] ** 2)
        out[i] = m
        if not (m >= 0.0):
            ok = False
    for j in range(limb.shape[0]):
        s = limb[j]
        for q in range(f.shape[0]):
            s -= limA[j, q] * f[q]
        out[k + j] = s
        if not (s >= 0.0):
            ok = False
    return ok


@njit(cache=True)
def _recover(M, mu, H, Hpinv, L, limA, limb, rhs, f_int, m_int, w_all, t, pt):
    """The certified support point ``pt`` (2,) from the barrier's centred iterate; False when
    the forces cannot be repaired (``pt`` then NaN)."""
    k = M.shape[0]
    nf = 3 * k
    f = np.zeros(nf)
    for i in range(k):
        w0, w1, w2 = w_all[i, 0], w_all[i, 1], w_all[i, 2]
        den = w0 * w0 - w1 * w1 - w2 * w2
        s0, s1, s2 = 2.0 / t * w0 / den, -2.0 / t * w1 / den, -2.0 / t * w2 / den
        for b in range(3):
            f[3 * i + b] = M[i, 0, b] * s0 + M[i, 1, b] * s1 + M[i, 2, b] * s2
    res = np.empty(4)
    for a in range(4):
        s = rhs[a]
        for q in range(nf):
            s -= H[a, q] * f[q]
        res[a] = s
    for q in range(nf):
        for a in range(4):
            f[q] += Hpinv[q, a] * res[a]
    marg = np.empty(k + limb.shape[0])
    if not _margins_ok(M, mu, limA, limb, f, marg):
        theta = 0.0
        for j in range(marg.shape[0]):
            if marg[j] < 0.0:
                gap = max(m_int[j] - marg[j], 1e-300)
                theta = max(theta, -marg[j] / gap)
        theta = min(1.0, theta * (1.0 + 1e-6) + 1e-15)
        for q in range(nf):
            f[q] = (1.0 - theta) * f[q] + theta * f_int[q]
        if not _margins_ok(M, mu, limA, limb, f, marg):
            pt[0] = np.nan
            pt[1] = np.nan
            return False
    for a in range(2):
        s = 0.0
        for q in range(nf):
            s += L[a, q] * f[q]
        pt[a] = s
    return True


@njit(cache=True)
def _path(KF, R, cols, ncol, c, d, y, t_start, t_end, factor, tol_mid, tol_end):
    """Barrier path from ``y`` (in the domain) at ``t_start`` to ``t_end``, in place; the last
    centring is tight. Returns (newton steps, t reached, whether every centring converged)."""
    n = y.shape[0]
    work = (np.empty(n), np.empty(n), np.empty(n), np.empty(3), np.empty((n, n)), np.empty((n, n)))
    t = t_start
    steps = 0
    while True:
        last = t >= t_end
        got, ok = _centre(KF, R, cols, ncol, c, y, d, t, tol_end if last else tol_mid, work)
        steps += got
        if last or not ok:
            return steps, t, ok
        t = min(t * factor, t_end)


@njit(cache=True)
def _finish(data, d, y, t, pt):
    """The certified support point (``pt``) and bound of the iterate ``y`` at ``t``."""
    KF, R, cols, ncol, c, adir, Ka, M, mu, H, Hpinv, L, limA, limb, rhs, f_int, m_int = data
    k = KF.shape[0]
    n = y.shape[0]
    w = np.empty(3)
    w_all = np.empty((k, 3))
    for i in range(k):
        _w(KF, R, cols, ncol, y, d, i, w)
        w_all[i, 0], w_all[i, 1], w_all[i, 2] = w[0], w[1], w[2]
    _recover(M, mu, H, Hpinv, L, limA, limb, rhs, f_int, m_int, w_all, t, pt)
    # certified bound: the iterate pushed (if need be) into every cone, nu clipped at 0
    yb = y.copy()
    for j in range(4, n):
        yb[j] = max(yb[j], 0.0)
    _push(KF, R, cols, ncol, adir, Ka, yb, d, w, 0.0)
    bound = 0.0
    for j in range(n):
        bound += c[j] * yb[j]
    for i in range(k):
        _w(KF, R, cols, ncol, yb, d, i, w)
        if not (w[0] >= 0.0) or not (w[0] * w[0] >= w[1] * w[1] + w[2] * w[2]):
            bound = np.inf
    if not math.isfinite(bound):
        bound = np.inf
    return bound


@njit(cache=True)
def _start(KF, R, cols, ncol, c, adir, Ka, d, y, nu0):
    """A strictly feasible dual point for ``d``: ``nu = nu0``, lambda along ``adir``."""
    n = y.shape[0]
    for j in range(4):
        y[j] = 0.0
    for j in range(4, n):
        y[j] = nu0
    w = np.empty(3)
    _push(KF, R, cols, ncol, adir, Ka, y, d, w, 1.0)
    for _ in range(60):
        if _barrier(KF, R, cols, ncol, c, y, d, 1.0, w) < np.inf:
            return
        for j in range(4):
            y[j] += adir[j]


@njit(cache=True)
def _hull(P, eps_rel):
    """CCW convex hull (monotone chain, collinear and near-duplicate points dropped: the result
    is the hull of a subset, so never larger); mirrors ``geometry.convex_hull``."""
    n = P.shape[0]
    if n == 0:
        return np.zeros((0, 2))
    o1 = np.argsort(P[:, 1], kind="mergesort")
    o2 = np.argsort(P[o1, 0], kind="mergesort")
    S = P[o1[o2]]
    scale = max(S[:, 0].max() - S[:, 0].min(), S[:, 1].max() - S[:, 1].min(), 1e-300)
    eps = eps_rel * scale
    keep = np.empty((n, 2))
    m = 0
    for i in range(n):
        if m > 0 and abs(S[i, 0] - keep[m - 1, 0]) <= eps and abs(S[i, 1] - keep[m - 1, 1]) <= eps:
            continue
        keep[m] = S[i]
        m += 1
    if m == 1:
        return keep[:1].copy()
    area_eps = eps * scale
    H = np.empty((2 * m + 1, 2))
    h = 0
    for i in range(m):
        while h >= 2:
            ox, oy = H[h - 2, 0], H[h - 2, 1]
            ax, ay = H[h - 1, 0], H[h - 1, 1]
            if (ax - ox) * (keep[i, 1] - oy) - (ay - oy) * (keep[i, 0] - ox) > area_eps:
                break
            h -= 1
        H[h] = keep[i]
        h += 1
    lower = h
    for i in range(m - 2, -1, -1):
        while h > lower:
            ox, oy = H[h - 2, 0], H[h - 2, 1]
            ax, ay = H[h - 1, 0], H[h - 1, 1]
            if (ax - ox) * (keep[i, 1] - oy) - (ay - oy) * (keep[i, 0] - ox) > area_eps:
                break
            h -= 1
        H[h] = keep[i]
        h += 1
    return H[: h - 1].copy()


@njit(cache=True)
def _outer(dirs, bounds, inner):
    """CCW polygon ``{x : dirs . x <= bounds}`` by the polar hull about the inner polygon's
    vertex mean (as ``projection.halfplane_polygon``); empty when that does not apply."""
    o0 = inner[:, 0].mean()
    o1 = inner[:, 1].mean()
    nb = 0
    big = 1.0
    for j in range(bounds.shape[0]):
        if math.isfinite(bounds[j]):
            nb += 1
            big = max(big, abs(bounds[j]))
    Q = np.empty((nb, 2))
    q = 0
    for j in range(bounds.shape[0]):
        if not math.isfinite(bounds[j]):
            continue
        u = bounds[j] - dirs[j, 0] * o0 - dirs[j, 1] * o1
        if not (u > 1e-9 * big):
            return np.zeros((0, 2))
        Q[q, 0] = dirs[j, 0] / u
        Q[q, 1] = dirs[j, 1] / u
        q += 1
    hv = _hull(Q, 1e-12)
    m = hv.shape[0]
    if m < 3:
        return np.zeros((0, 2))
    out = np.empty((m, 2))
    for i in range(m):
        ax, ay = hv[i, 0], hv[i, 1]
        bx, by = hv[(i + 1) % m, 0], hv[(i + 1) % m, 1]
        det = ax * by - ay * bx
        out[i, 0] = o0 + (by - ay) / det
        out[i, 1] = o1 + (ax - bx) / det
    return out


@njit(cache=True)
def _distances(poly, pts, dist, closest):
    """Distance (0 inside) from each point to the convex CCW polygon (>= 3 vertices)."""
    n = poly.shape[0]
    for p in range(pts.shape[0]):
        px, py = pts[p, 0], pts[p, 1]
        best = np.inf
        inside = True
        for e in range(n):
            ax, ay = poly[e, 0], poly[e, 1]
            bx, by = poly[(e + 1) % n, 0], poly[(e + 1) % n, 1]
            ex, ey = bx - ax, by - ay
            if ey * (px - ax) - ex * (py - ay) > 0.0:
                inside = False
            den = ex * ex + ey * ey
            s = ((px - ax) * ex + (py - ay) * ey) / den if den > 0.0 else 0.0
            s = min(1.0, max(0.0, s))
            qx, qy = ax + s * ex, ay + s * ey
            dd = math.sqrt((px - qx) ** 2 + (py - qy) ** 2)
            if dd < best:
                best = dd
                closest[p, 0], closest[p, 1] = qx, qy
        if inside:
            best = 0.0
            closest[p, 0], closest[p, 1] = px, py
        dist[p] = best


@njit(cache=True)
def region(
    data, tol, initial, max_queries, max_rounds, t_final, factor, t_warm_gap, tol_mid, tol_end
):
    """The certified inner/outer pair of the stance in ``data`` (see ``socp.compiled_region``).

    Returns ``(status, inner (N, 2), outer (M, 2), gap, queries, rounds, newton steps)``."""
    KF, R, cols, ncol, c, adir, Ka = data[0], data[1], data[2], data[3], data[4], data[5], data[6]
    n = KF.shape[2]
    w = np.empty(3)
    dirs = np.empty((max_queries, 2))
    bounds = np.empty(max_queries)
    pts = np.empty((max_queries, 2))
    ys = np.empty((max_queries, n))
    ang = np.empty(max_queries)
    nq = 0
    for j in range(initial):
        a = 2.0 * math.pi * j / initial
        dirs[j, 0], dirs[j, 1] = math.cos(a), math.sin(a)
    pending = initial
    rounds = 0
    steps = 0
    gap = np.inf
    inner = np.zeros((0, 2))
    outer = np.zeros((0, 2))
    y = np.empty(n)
    pt = np.empty(2)
    t_mid = t_final / t_warm_gap
    while pending > 0 and rounds < max_rounds:
        for j in range(nq, nq + pending):
            d = dirs[j]
            ang[j] = math.atan2(d[1], d[0])
            # warm start: the nearest solved direction's iterate at t_mid, if still feasible
            best = -1
            bd = np.inf
            for p in range(nq):
                da = abs(ang[j] - ang[p])
                da = min(da, 2.0 * math.pi - da)
                if da < bd:
                    bd = da
                    best = p
            t0 = 1.0
            if best >= 0:
                for q in range(n):
                    y[q] = ys[best, q]
                _push(KF, R, cols, ncol, adir, Ka, y, d, w, 0.05)
                if _barrier(KF, R, cols, ncol, c, y, d, t_mid, w) < np.inf:
                    t0 = t_mid
            if t0 == 1.0:
                _start(KF, R, cols, ncol, c, adir, Ka, d, y, 1.0)
            for attempt in range(2):
                if attempt == 1:  # the warm start failed: start again from scratch
                    t0 = 1.0
                    _start(KF, R, cols, ncol, c, adir, Ka, d, y, 1.0)
                got, _t, ok1 = _path(
                    KF, R, cols, ncol, c, d, y, t0, t_mid, factor, tol_mid, tol_mid
                )
                steps += got
                ys[j] = y
                got, t, ok2 = _path(
                    KF, R, cols, ncol, c, d, y, t_mid, t_final, factor, tol_mid, tol_end
                )
                steps += got
                if (ok1 and ok2) or t0 == 1.0:
                    break
            bounds[j] = _finish(data, d, y, t, pt)
            pts[j, 0], pts[j, 1] = pt[0], pt[1]
        nq += pending
        rounds += 1
        good = 0
        for j in range(nq):
            if math.isfinite(pts[j, 0]) and math.isfinite(pts[j, 1]):
                good += 1
        G = np.empty((good, 2))
        g = 0
        for j in range(nq):
            if math.isfinite(pts[j, 0]) and math.isfinite(pts[j, 1]):
                G[g] = pts[j]
                g += 1
        inner = _hull(G, 1e-12)
        if inner.shape[0] < 3:
            return DEGENERATE, inner, outer, np.inf, nq, rounds, steps
        outer = _outer(dirs[:nq], bounds[:nq], inner)
        if outer.shape[0] < 3:
            return DEGENERATE, inner, outer, np.inf, nq, rounds, steps
        m = outer.shape[0]
        dist = np.empty(m)
        closest = np.empty((m, 2))
        _distances(inner, outer, dist, closest)
        gap = dist.max()
        if gap <= tol:
            return OK, inner, outer, gap, nq, rounds, steps
        pending = 0
        for v in range(m):
            if dist[v] <= tol or nq + pending >= max_queries:
                continue
            ex = outer[v, 0] - closest[v, 0]
            ey = outer[v, 1] - closest[v, 1]
            nr = math.sqrt(ex * ex + ey * ey)
            ex, ey = ex / nr, ey / nr
            a = math.atan2(ey, ex)
            fresh = True
            for p in range(nq + pending):
                pa = math.atan2(dirs[p, 1], dirs[p, 0])
                da = abs(a - pa)
                if min(da, 2.0 * math.pi - da) <= 1e-12:
                    fresh = False
                    break
            if fresh:
                dirs[nq + pending, 0], dirs[nq + pending, 1] = ex, ey
                pending += 1
    return STALLED, inner, outer, gap, nq, rounds, steps


# Every kernel module imports the cache helper first: before any kernel runs, drop cached
# kernels built from other sources (see cache.sync_cache).
from stability._numba.cache import sync_cache  # noqa: E402

sync_cache(sys.modules[__name__])
