"""Compiled (numba) per-direction kernels of the paper's exact method (docs/math.md §9).

Used by the compiled pipeline (``critical_pipeline``, ``critical_setup``, ``critical_certify``);
imported through ``stability._numba.loader`` only (numba is slow to import). Each kernel mirrors
a function of the numpy reference in ``stability.critical``, one direction at a time instead of
batched:

- ``newton1``: the Newton iteration of ``critical.newton.newton`` on the three-active minimax
  conditions of the dual (the 7x7 quasi-definite step by ``linalg.solve7``, LU with partial
  pivoting; the same fraction-to-the-apex and backtracking rules, the same stopping rules), and
  ``newton_finish``: the forces of the iterate and their verification
  (``critical.newton.newton_finish``).
- ``vertex_y4``: the bisection of ``critical.dual.vertex_duals_all`` (the ``a_i = 0`` duals);
  ``vertex_bound``: its certified bound as the pipeline uses it (an early stop, and the dual
  line followed past the interval when its minimum lies beyond: a dual ray).
- ``dual_from_nu`` / ``dual_from_primal1``: the complementary-slackness duals of
  ``critical.dual.dual_from_primal``.
- ``certified_bound`` (``critical.dual.dual_bound``: ``umax`` plus the rounding margin) and
  ``candidate_bound`` (the E1 and ``a_i = 0`` duals, ``critical.dual.candidate_bounds``, with
  an early stop), used by the pipeline.
- ``hull``: a monotone-chain convex hull; ``umax``: ``max_i phi_i(y)``
  (``critical.dual.dual_values``); ``residual4``, ``cone_residual_max``, ``com_of_forces``:
  the checks and CoM of ``critical.parametrization``.

Nothing here certifies anything by itself: bounds are ``umax`` of explicit dual points plus a
rounding margin, and vertices are verified by the callers. Constants come from
``stability.critical.constants`` only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stability._numba.linalg import small_solve, solve7
from stability.critical.constants import (
    ALPHAS,
    BOUND_MARGIN,
    OTHERS,
    RAY_DOUBLINGS,
    RESIDUAL_TOL,
    VERTEX_DUAL_ITERS,
)


@njit(cache=True, error_model="numpy")
def umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2):
    """``max_i phi_i(y)`` as ``critical.dual.dual_values`` (sqrt of max(q, 0))."""
    u = -np.inf
    for i in range(3):
        ax = y0 + y2 * Jp[i, 0] + z[i] * d0
        ay = y1 + y2 * Jp[i, 1] + z[i] * d1
        q = ax * (M[i, 0, 0] * ax + M[i, 0, 1] * ay) + ay * (M[i, 1, 0] * ax + M[i, 1, 1] * ay)
        g = -(ax * c[i, 0] + ay * c[i, 1]) + math.sqrt(max(q, 0.0))
        v = d0 * xt[i, 0] + d1 * xt[i, 1] + g
        if v > u:
            u = v
    return u


@njit(cache=True, error_model="numpy")
def solve_lu(A, b, n):
    """Solve ``A x = b`` in place (x in ``b``, 1-D of length n; ``A`` overwritten) by the
    polyhedral kernels' LU with partial pivoting; returns the determinant (0 when singular or not
    finite, ``b`` then undefined)."""
    return small_solve(A, b.reshape((n, 1)))


@njit(cache=True, error_model="numpy")
def newton_scratch():
    """Work arrays of ``newton_into``: the 7x7 step matrix, its right-hand side, and (9, 3)
    rows for the pieces' values, Hessians and gradients."""
    return np.empty((7, 7)), np.empty(7), np.empty((9, 3))


@njit(cache=True, error_model="numpy")
def newton1(M, c, Jp, xt, z, scale, d0, d1, y, b, iters):
    """Newton from ``y`` (3,), ``b`` (3,) (updated in place) for direction (d0, d1)."""
    K, rhs, V = newton_scratch()
    newton_into(M, c, Jp, xt, z, scale, d0, d1, y, b, iters, K, rhs, V)


@njit(cache=True, error_model="numpy")
def newton_into(M, c, Jp, xt, z, scale, d0, d1, y, b, iters, K, rhs, V):
    """``newton1`` on the caller's work arrays (``newton_scratch``): no allocation per solve."""
    eps = 1e-13 * (1.0 + scale)
    tol = 1e-13 * (1.0 + scale)
    far_tol = 1e-3 * (1.0 + scale)
    floor = 1e-11 * (1.0 + scale)
    nal = ALPHAS.shape[0]
    phi = V[0]
    hxx = V[1]
    hxy = V[2]
    hyy = V[3]
    qq = V[4]
    R2 = V[5]
    gr = V[6:9]
    y0, y1, y2 = y[0], y[1], y[2]
    b0, b1, b2 = b[0], b[1], b[2]
    s = umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2)
    for it in range(iters):
        for i in range(3):
            ax = y0 + y2 * Jp[i, 0] + z[i] * d0
            ay = y1 + y2 * Jp[i, 1] + z[i] * d1
            mx = M[i, 0, 0] * ax + M[i, 0, 1] * ay
            my = M[i, 1, 0] * ax + M[i, 1, 1] * ay
            q = max(ax * mx + ay * my, 1e-300)
            rq = math.sqrt(q)
            vx = c[i, 0] - mx / rq
            vy = c[i, 1] - my / rq
            phi[i] = d0 * xt[i, 0] + d1 * xt[i, 1] - (ax * c[i, 0] + ay * c[i, 1]) + rq
            hxx[i] = (M[i, 0, 0] - mx * mx / q) / rq
            hxy[i] = (M[i, 0, 1] - mx * my / q) / rq
            hyy[i] = (M[i, 1, 1] - my * my / q) / rq
            qq[i] = q
            gr[i, 0] = -vx
            gr[i, 1] = -vy
            gr[i, 2] = -(vx * Jp[i, 0] + vy * Jp[i, 1])
        err = abs(b0 + b1 + b2 - 1.0)
        for i in range(3):
            err = max(err, abs(phi[i] - s))
        for k in range(3):
            R2[k] = b0 * gr[0, k] + b1 * gr[1, k] + b2 * gr[2, k]
            err = max(err, abs(R2[k]))
        if not (err > tol):
            break
        sxx = sxy = syy = sjx = sjy = sjj = 0.0
        for i in range(3):
            bi = b0 if i == 0 else (b1 if i == 1 else b2)
            hjx = hxx[i] * Jp[i, 0] + hxy[i] * Jp[i, 1]
            hjy = hxy[i] * Jp[i, 0] + hyy[i] * Jp[i, 1]
            hjj = hjx * Jp[i, 0] + hjy * Jp[i, 1]
            sxx += bi * hxx[i]
            sxy += bi * hxy[i]
            syy += bi * hyy[i]
            sjx += bi * hjx
            sjy += bi * hjy
            sjj += bi * hjj
        K[:, :] = 0.0
        K[0, 0] = sxx + eps
        K[0, 1] = K[1, 0] = sxy
        K[1, 1] = syy + eps
        K[0, 2] = K[2, 0] = sjx
        K[1, 2] = K[2, 1] = sjy
        K[2, 2] = sjj + eps
        for i in range(3):
            for k in range(3):
                K[k, 3 + i] = gr[i, k]
                K[3 + i, k] = gr[i, k]
            K[3 + i, 6] = -1.0
            K[6, 3 + i] = -1.0
        for k in range(3, 7):
            K[k, k] -= eps
        for k in range(3):
            rhs[k] = -R2[k]
            rhs[3 + k] = -(phi[k] - s)
        rhs[6] = b0 + b1 + b2 - 1.0
        det = solve7(K, rhs)
        fin = det != 0.0
        for k in range(7):
            if not math.isfinite(rhs[k]):
                fin = False
        if not fin:
            rhs[:] = 0.0
        u0 = max(phi[0], max(phi[1], phi[2]))
        far = err > far_tol
        pick = nal - 1
        for m in range(nal):
            al = ALPHAS[m]
            t0 = y0 + al * rhs[0]
            t1 = y1 + al * rhs[1]
            t2 = y2 + al * rhs[2]
            good = True
            for i in range(3):
                ax = t0 + t2 * Jp[i, 0] + z[i] * d0
                ay = t1 + t2 * Jp[i, 1] + z[i] * d1
                qt = ax * (M[i, 0, 0] * ax + M[i, 0, 1] * ay) + ay * (
                    M[i, 1, 0] * ax + M[i, 1, 1] * ay
                )
                if not (qt >= (1.0 / 16.0) * qq[i]):
                    good = False
            if good and far:
                ut = umax(M, c, Jp, xt, z, d0, d1, t0, t1, t2)
                good = ut <= u0 + 1e-14 * (scale + abs(u0))
            if good:
                pick = m
                break
        al = ALPHAS[pick]
        y0 += al * rhs[0]
        y1 += al * rhs[1]
        y2 += al * rhs[2]
        b0 += al * rhs[3]
        b1 += al * rhs[4]
        b2 += al * rhs[5]
        s += al * rhs[6]
        if it >= 6 and min(b0, min(b1, b2)) < -0.2:
            break
        if it >= 10 and err <= floor:
            break
    y[0], y[1], y[2] = y0, y1, y2
    b[0], b[1], b[2] = b0, b1, b2


@njit(cache=True, error_model="numpy")
def newton_finish(M, c, Jp, xt, z, scale, d0, d1, y, b, f, pt):
    """``critical.newton.newton_finish`` for one direction: forces ``f`` (3, 3) and CoM ``pt`` (2,)
    of the iterate, and whether they are a verified all-on-boundary equilibrium."""
    ok = min(b[0], min(b[1], b[2])) >= -1e-12
    for i in range(3):
        ax = y[0] + y[2] * Jp[i, 0] + z[i] * d0
        ay = y[1] + y[2] * Jp[i, 1] + z[i] * d1
        mx = M[i, 0, 0] * ax + M[i, 0, 1] * ay
        my = M[i, 1, 0] * ax + M[i, 1, 1] * ay
        q = max(ax * mx + ay * my, 1e-300)
        rq = math.sqrt(q)
        bi = max(b[i], 0.0)
        f[i, 0] = bi * (c[i, 0] - mx / rq)
        f[i, 1] = bi * (c[i, 1] - my / rq)
        f[i, 2] = bi
        if not (q > 1e-24 * scale * scale):
            ok = False
    res = residual4(xt, f)
    for i in range(3):
        for a in range(3):
            if not math.isfinite(f[i, a]):
                ok = False
    ok = ok and res <= RESIDUAL_TOL * 1e-2
    com_of_forces(xt, z, f, pt)
    return ok


@njit(cache=True, error_model="numpy")
def residual4(xt, f):
    """max |H f - (0, 0, 1, 0)| (``parametrization.equilibrium_residual4``)."""
    t0 = f[0, 0] + f[1, 0] + f[2, 0]
    t1 = f[0, 1] + f[1, 1] + f[2, 1]
    t2 = f[0, 2] + f[1, 2] + f[2, 2] - 1.0
    yaw = 0.0
    for i in range(3):
        yaw += xt[i, 0] * f[i, 1] - xt[i, 1] * f[i, 0]
    return max(max(abs(t0), abs(t1)), max(abs(t2), abs(yaw)))


@njit(cache=True, error_model="numpy")
def cone_residual_max(n, mu, f):
    """max_i (|f_t| - mu f_n) / |f| (``parametrization.cone_residual``; 0 for a zero force)."""
    worst = -np.inf
    for i in range(3):
        fn = f[i, 0] * n[i, 0] + f[i, 1] * n[i, 1] + f[i, 2] * n[i, 2]
        tx, ty, tz = f[i, 0] - fn * n[i, 0], f[i, 1] - fn * n[i, 1], f[i, 2] - fn * n[i, 2]
        ft = math.sqrt(tx * tx + ty * ty + tz * tz)
        nrm = math.sqrt(f[i, 0] ** 2 + f[i, 1] ** 2 + f[i, 2] ** 2)
        v = (ft - mu[i] * fn) / nrm if nrm > 0 else 0.0
        worst = max(worst, v)
    return worst


@njit(cache=True, error_model="numpy")
def com_of_forces(xt, z, f, pt):
    """CoM ``sum_i f_i^z x~_i - z_i f~_i`` (4c')."""
    pt[0] = 0.0
    pt[1] = 0.0
    for i in range(3):
        pt[0] += f[i, 2] * xt[i, 0] - z[i] * f[i, 0]
        pt[1] += f[i, 2] * xt[i, 1] - z[i] * f[i, 1]


@njit(cache=True, error_model="numpy", inline="always")
def _upper_piece(M, c, Jp, xt, z, d0, d1, i, y4):
    """``max(phi_j, phi_k)`` of the two contacts other than i on the ``a_i = 0`` dual line at
    ``y4``, and its slope there (the piece that attains it; numpy keeps piece 0 on ties)."""
    best_v = -np.inf
    best_s = 0.0
    for kk in range(2):
        j = OTHERS[i, kk]
        wx = Jp[j, 0] - Jp[i, 0]
        wy = Jp[j, 1] - Jp[i, 1]
        dz = z[j] - z[i]
        ax = y4 * wx + dz * d0
        ay = y4 * wy + dz * d1
        mx = M[j, 0, 0] * ax + M[j, 0, 1] * ay
        my = M[j, 0, 1] * ax + M[j, 1, 1] * ay
        rq = math.sqrt(max(ax * mx + ay * my, 1e-300))
        base = d0 * xt[j, 0] + d1 * xt[j, 1]
        val = base - (ax * c[j, 0] + ay * c[j, 1]) + rq
        der = -(wx * c[j, 0] + wy * c[j, 1]) + (mx * wx + my * wy) / rq
        if kk == 0 or val > best_v:
            best_v = val
            best_s = der
    return best_v, best_s


@njit(cache=True, error_model="numpy")
def vertex_y4(M, c, Jp, xt, z, span, d0, d1, i, iters):
    """The ``a_i = 0`` dual of contact i (``critical.dual.vertex_duals_all``): ``y4`` by
    bisection on the slope of ``max(phi_j, phi_k)``."""
    lo, hi = -span, span
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        _, best_s = _upper_piece(M, c, Jp, xt, z, d0, d1, i, mid)
        if best_s > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@njit(cache=True, error_model="numpy")
def qmin(M, Jp, z, d0, d1, y0, y1, y2):
    qm = np.inf
    for i in range(3):
        ax = y0 + y2 * Jp[i, 0] + z[i] * d0
        ay = y1 + y2 * Jp[i, 1] + z[i] * d1
        q = ax * (M[i, 0, 0] * ax + M[i, 0, 1] * ay) + ay * (M[i, 1, 0] * ax + M[i, 1, 1] * ay)
        qm = min(qm, q)
    return qm


@njit(cache=True, error_model="numpy")
def argmax_dot(P, npts, d0, d1):
    best, j = -np.inf, 0
    for k in range(npts):
        v = d0 * P[k, 0] + d1 * P[k, 1]
        if v > best:
            best, j = v, k
    return j


@njit(cache=True, error_model="numpy")
def dual_from_nu(Jp, z, nu, d0, d1, y):
    """The 6x6 complementary-slackness system ``a_i = kappa_i nu_i`` for one direction (nu (3, 3)
    the cone normals ``-B_i f_i``): y (3,) in place, zeros when singular."""
    A = np.zeros((6, 6))
    r = np.empty(6)
    for i in range(3):
        for a in range(2):
            A[2 * i + a, a] = 1.0
            A[2 * i + a, 2] = Jp[i, a]
            A[2 * i + a, 3 + i] = -nu[i, a]
            r[2 * i + a] = -z[i] * (d0 if a == 0 else d1)
    det = solve_lu(A, r, 6)
    if not math.isfinite(det) or abs(det) < 1e-200:
        y[:] = 0.0
        return
    for a in range(3):
        y[a] = r[a] if math.isfinite(r[a]) else 0.0


@njit(cache=True, error_model="numpy")
def dual_from_primal1(B, Jp, z, f, d0, d1, y):
    """``critical.dual.dual_from_primal`` for one direction and forces f (3, 3): y (3,) in place."""
    nu = np.zeros((3, 3))
    for i in range(3):
        for a in range(3):
            for b_ in range(3):
                nu[i, a] -= B[i, a, b_] * f[i, b_]
    dual_from_nu(Jp, z, nu, d0, d1, y)


@njit(cache=True, error_model="numpy")
def _pop_non_left(pts, h, k, stop, i):
    """Monotone-chain step: drop chain ends (down to ``stop`` entries) that do not turn strictly
    left towards point ``i``; returns the new chain length."""
    while k >= stop:
        a, b = h[k - 2], h[k - 1]
        ux, uy = pts[b, 0] - pts[a, 0], pts[b, 1] - pts[a, 1]
        wx, wy = pts[i, 0] - pts[a, 0], pts[i, 1] - pts[a, 1]
        # |u| |w| as one square root (hypot is several times slower; it only matters when
        # the squares overflow)
        uw = (ux * ux + uy * uy) * (wx * wx + wy * wy)
        nuw = math.sqrt(uw) if uw < 1e300 else math.hypot(ux, uy) * math.hypot(wx, wy)
        if ux * wy - uy * wx > 1e-13 * nuw:
            break
        k -= 1
    return k


@njit(cache=True, error_model="numpy")
def _lexsort_xy(pts):
    """Indices sorting ``pts`` (n, 2) by x, then y, then index (a stable bottom-up merge sort:
    the order of two stable argsorts, without their seconds of compilation)."""
    n = pts.shape[0]
    a = np.arange(n)
    b = np.empty(n, dtype=np.int64)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            i, j, k = lo, mid, lo
            while i < mid and j < hi:
                p, q = a[i], a[j]
                if pts[q, 0] < pts[p, 0] or (pts[q, 0] == pts[p, 0] and pts[q, 1] < pts[p, 1]):
                    b[k] = q
                    j += 1
                else:
                    b[k] = p
                    i += 1
                k += 1
            while i < mid:
                b[k] = a[i]
                i += 1
                k += 1
            while j < hi:
                b[k] = a[j]
                j += 1
                k += 1
        a, b = b, a
        width *= 2
    return a


@njit(cache=True, error_model="numpy")
def argsort1(x):
    """Stable argsort of a 1-D array (``np.argsort(kind="mergesort")``)."""
    pts = np.zeros((x.shape[0], 2))
    for k in range(x.shape[0]):
        pts[k, 0] = x[k]
    return _lexsort_xy(pts)


@njit(cache=True, error_model="numpy")
def take1(x, idx):
    """``x[idx]`` for a 1-D array, as a loop (fancy indexing is slow to compile)."""
    out = np.empty(idx.shape[0], dtype=x.dtype)
    for k in range(idx.shape[0]):
        out[k] = x[idx[k]]
    return out


@njit(cache=True, error_model="numpy")
def take2(X, idx):
    """``X[idx]`` for a 2-D float array, as a loop."""
    out = np.empty((idx.shape[0], X.shape[1]))
    for k in range(idx.shape[0]):
        for a in range(X.shape[1]):
            out[k, a] = X[idx[k], a]
    return out


@njit(cache=True, error_model="numpy")
def take3(X, idx):
    """``X[idx]`` for a 3-D float array, as a loop."""
    out = np.empty((idx.shape[0], X.shape[1], X.shape[2]))
    for k in range(idx.shape[0]):
        for a in range(X.shape[1]):
            for b in range(X.shape[2]):
                out[k, a, b] = X[idx[k], a, b]
    return out


@njit(cache=True, error_model="numpy")
def hull(pts):
    """Indices of the CCW convex-hull vertices of ``pts`` (n, 2) (Andrew's monotone chain).

    A point is kept only if it turns left by more than ``1e-13 |ab| |ac|`` (scale-free: the
    sine of the turn exceeds 1e-13; exact duplicates and collinear points are dropped). Dropping
    such a point only removes a constraint (outer polygon) or a verified point (inner polygon):
    both stay valid. Fewer than three indices means a degenerate (collinear) set; the caller
    handles it."""
    n = pts.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    o = _lexsort_xy(pts)
    h = np.empty(2 * n + 1, dtype=np.int64)
    k = 0
    for t in range(n):  # lower chain
        i = o[t]
        k = _pop_non_left(pts, h, k, 2, i)
        h[k] = i
        k += 1
    lower = k + 1
    for t in range(n - 2, -1, -1):  # upper chain
        i = o[t]
        k = _pop_non_left(pts, h, k, lower, i)
        h[k] = i
        k += 1
    return h[: max(k - 1, 1)].copy()


# ------------------------------------------------------------------------------------------
# Closed-form dual bounds (critical.dual.dual_bound, candidate_bounds)
# ------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def certified_bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, y2):
    """Certified upper bound on h(d) from the dual point y (``critical.dual.dual_bound``)."""
    u = umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2)
    return u + BOUND_MARGIN * (scale + abs(u))


@njit(cache=True, error_model="numpy")
def dual_span(Jp, scale):
    wmin = np.inf
    for i in range(3):
        for kk in range(2):
            j = OTHERS[i, kk]
            wmin = min(wmin, math.hypot(Jp[j, 0] - Jp[i, 0], Jp[j, 1] - Jp[i, 1]))
    return 4.0 * (1.0 + scale) / max(wmin, 1e-12)


@njit(cache=True, error_model="numpy")
def ray_margin(M, c, Jp, z, y0, y1, y2):
    """Rounding margin of ``umax`` at a dual point far outside the stance's scale (``|y|`` up to
    thousands): 18 units of roundoff of the largest ``|a_i|`` term times the Lipschitz constant of
    ``phi_i`` in ``a_i`` (``|c_i| + sqrt(|M_i|)``); ``BOUND_MARGIN`` covers points of the
    stance's own scale only."""
    worst = 0.0
    for i in range(3):
        r = abs(y0) + abs(y1) + abs(y2) * (abs(Jp[i, 0]) + abs(Jp[i, 1])) + abs(z[i])
        lip = 1.0 + abs(c[i, 0]) + abs(c[i, 1])
        lip += math.sqrt(abs(M[i, 0, 0]) + abs(M[i, 0, 1]) + abs(M[i, 1, 1]))
        worst = max(worst, r * lip)
    return 2e-15 * worst


@njit(cache=True, error_model="numpy")
def vertex_bound(M, c, Jp, xt, z, scale, span, d0, d1, i, stop=-np.inf):
    """Certified bound from the ``a_i = 0`` dual of contact i (``critical.dual.vertex_duals_all``:
    ``y4`` by ``VERTEX_DUAL_ITERS`` bisection steps on ``[-span, span]``, as ``vertex_y4``), with
    two additions: the bisection stops at a midpoint whose certified bound is already <= ``stop``
    (what the caller needs), and when the minimum lies at an end of the interval (the bound
    keeps decreasing along the dual line: a dual ray, as for a region that is one point) the
    line is followed beyond it, doubling ``y4`` up to ``RAY_DOUBLINGS`` times while the bound
    (with ``ray_margin`` for the larger dual point) decreases. Any dual point gives a valid
    bound: these only change which one is used."""
    lo, hi = -span, span
    own = d0 * xt[i, 0] + d1 * xt[i, 1]  # phi_i at a_i = 0
    slack = 1e-15 * (1.0 + scale)
    for _ in range(VERTEX_DUAL_ITERS):
        mid = 0.5 * (lo + hi)
        best_v, best_s = _upper_piece(M, c, Jp, xt, z, d0, d1, i, mid)
        u = max(best_v, own)
        if u + BOUND_MARGIN * (scale + abs(u)) <= stop - slack:  # (then check it exactly)
            y0 = -mid * Jp[i, 0] - z[i] * d0
            y1 = -mid * Jp[i, 1] - z[i] * d1
            b = certified_bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, mid)
            if b <= stop:
                return b
        if best_s > 0:
            hi = mid
        else:
            lo = mid
    y4 = 0.5 * (lo + hi)
    y0 = -y4 * Jp[i, 0] - z[i] * d0
    y1 = -y4 * Jp[i, 1] - z[i] * d1
    best = certified_bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, y4)
    if abs(y4) < span * (1.0 - 1e-6):
        return best  # an interior minimum of a convex function: nothing lower on the line
    t = y4
    for _ in range(RAY_DOUBLINGS):
        t *= 2.0
        y0 = -t * Jp[i, 0] - z[i] * d0
        y1 = -t * Jp[i, 1] - z[i] * d1
        b = certified_bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, t)
        b += ray_margin(M, c, Jp, z, y0, y1, t)
        if not (b < best):
            break
        best = b
        if best <= stop:
            break
    return best


@njit(cache=True, error_model="numpy")
def candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1, own, stop, others=True):
    """Smallest bound from the E1 duals and the three ``a_i = 0`` duals, these in the order
    ``own`` (the contact of the V point at hand, or -1) first; the search stops as soon as the
    bound is <= ``stop`` (-inf: never; the rest could lower it by less than what the caller
    needs: ``stop`` is the support value it has plus its gap tolerance). Without ``others``,
    only the E1 duals and ``own``'s."""
    best = np.inf
    for k in range(G.shape[0]):  # one umax each: before the bisections
        if is_e1[k]:
            y0 = G[k, 0, 0] * d0 + G[k, 0, 1] * d1
            y1 = G[k, 1, 0] * d0 + G[k, 1, 1] * d1
            y2 = G[k, 2, 0] * d0 + G[k, 2, 1] * d1
            best = min(best, certified_bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, y2))
    if best <= stop:
        return best
    if own >= 0:
        best = min(best, vertex_bound(M, c, Jp, xt, z, scale, span, d0, d1, own, stop))
        if best <= stop:
            return best
    for i in range(3):
        if i != own and others:
            best = min(best, vertex_bound(M, c, Jp, xt, z, scale, span, d0, d1, i, stop))
            if best <= stop:
                return best
    return best


@njit(cache=True, error_model="numpy")
def own_contact(xt, cp, k):
    """The contact of candidate k when it is a V point (its position is the contact's), or -1."""
    if k < 0:
        return -1
    for i in range(3):
        if cp[k, 0] == xt[i, 0] and cp[k, 1] == xt[i, 1]:
            return i
    return -1


# --------------------------------------------------------------------------------------------
# Cold starts, continuation and the pool (critical.refine)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def near_candidate(cp, x, y, tol):
    """The first candidate within ``tol`` of (x, y), or -1."""
    tol2 = tol * tol
    for k in range(cp.shape[0]):
        dx, dy = cp[k, 0] - x, cp[k, 1] - y
        if dx * dx + dy * dy <= tol2:
            return k
    return -1
