"""Compiled (numba) kernels for the hot loops of ``critical.py``.

Imported only through ``critical._ckernels()`` (numba is slow to import). Each kernel mirrors a
numpy reference path of ``critical.py`` that stays in place (used when numba is missing or
``CRAWLSTANCE_NO_NUMBA=1``), one direction at a time instead of batched:

- ``newton``: the Newton iteration of ``critical._newton_impl`` on the three-active minimax
  conditions of the dual (7x7 quasi-definite solve by LAPACK gesv as in numpy,
  the same fraction-to-the-apex and backtracking rules, the same stopping rules). It returns the
  final dual iterates ``y`` and multipliers ``beta`` only; the caller builds the forces and
  verifies them exactly as on the numpy path.
- ``vertex_duals``: the bisection of ``critical._vertex_duals_all`` (the ``a_i = 0`` duals).

Nothing here certifies anything: every bound is re-evaluated by ``critical.dual_bound`` and every
vertex re-verified as an equilibrium by the caller.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_ALPHAS = np.array([1.0, 0.5, 0.25, 0.1, 0.03, 0.01])


@njit(cache=True, error_model="numpy")
def _umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2):  # type: ignore[no-untyped-def]
    """``max_i phi_i(y)`` as ``critical._dual_values`` (sqrt of max(q, 0))."""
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
def newton(M, c, Jp, xt, z, scale, d, y_in, b_in, iters):  # type: ignore[no-untyped-def]
    """Per-direction copy of ``critical._newton_impl``'s loop: returns (y, beta) (N, 3) each."""
    N = d.shape[0]
    y_out = y_in.copy()
    b_out = b_in.copy()
    eps = 1e-13 * (1.0 + scale)
    tol = 1e-13 * (1.0 + scale)
    far_tol = 1e-3 * (1.0 + scale)
    floor = 1e-11 * (1.0 + scale)
    nal = _ALPHAS.shape[0]
    K = np.zeros((7, 7))
    rhs = np.zeros(7)
    phi = np.zeros(3)
    vx = np.zeros(3)
    vy = np.zeros(3)
    hxx = np.zeros(3)
    hxy = np.zeros(3)
    hyy = np.zeros(3)
    qq = np.zeros(3)
    gr = np.zeros((3, 3))
    for n in range(N):
        d0, d1 = d[n, 0], d[n, 1]
        y0, y1, y2 = y_out[n, 0], y_out[n, 1], y_out[n, 2]
        b0, b1, b2 = b_out[n, 0], b_out[n, 1], b_out[n, 2]
        s = _umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2)
        for it in range(iters):
            for i in range(3):
                ax = y0 + y2 * Jp[i, 0] + z[i] * d0
                ay = y1 + y2 * Jp[i, 1] + z[i] * d1
                mx = M[i, 0, 0] * ax + M[i, 0, 1] * ay
                my = M[i, 1, 0] * ax + M[i, 1, 1] * ay
                q = max(ax * mx + ay * my, 1e-300)
                rq = math.sqrt(q)
                vx[i] = c[i, 0] - mx / rq
                vy[i] = c[i, 1] - my / rq
                phi[i] = d0 * xt[i, 0] + d1 * xt[i, 1] - (ax * c[i, 0] + ay * c[i, 1]) + rq
                hxx[i] = (M[i, 0, 0] - mx * mx / q) / rq
                hxy[i] = (M[i, 0, 1] - mx * my / q) / rq
                hyy[i] = (M[i, 1, 1] - my * my / q) / rq
                qq[i] = q
                gr[i, 0] = -vx[i]
                gr[i, 1] = -vy[i]
                gr[i, 2] = -(vx[i] * Jp[i, 0] + vy[i] * Jp[i, 1])
            bb = (b0, b1, b2)
            err = abs(b0 + b1 + b2 - 1.0)
            for i in range(3):
                e = abs(phi[i] - s)
                if e > err:
                    err = e
            R2 = np.zeros(3)
            for k in range(3):
                R2[k] = bb[0] * gr[0, k] + bb[1] * gr[1, k] + bb[2] * gr[2, k]
                if abs(R2[k]) > err:
                    err = abs(R2[k])
            if not (err > tol):
                break
            K[:, :] = 0.0
            sxx = sxy = syy = sjx = sjy = sjj = 0.0
            for i in range(3):
                hjx = hxx[i] * Jp[i, 0] + hxy[i] * Jp[i, 1]
                hjy = hxy[i] * Jp[i, 0] + hyy[i] * Jp[i, 1]
                hjj = hjx * Jp[i, 0] + hjy * Jp[i, 1]
                sxx += bb[i] * hxx[i]
                sxy += bb[i] * hxy[i]
                syy += bb[i] * hyy[i]
                sjx += bb[i] * hjx
                sjy += bb[i] * hjy
                sjj += bb[i] * hjj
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
            # LAPACK gesv as on the numpy path (the steps near a cone apex are ill-conditioned,
            # and a different elimination order changes which start converges).
            step = np.zeros(7)
            if np.all(np.isfinite(K)) and np.all(np.isfinite(rhs)):
                try:
                    step = np.linalg.solve(K, rhs)  # type: ignore[assignment]
                except Exception:  # exactly singular: no step, as for a non-finite one
                    step = np.zeros(7)
            fin = True
            for k in range(7):
                if not math.isfinite(step[k]):
                    fin = False
            if not fin:
                step[:] = 0.0
            u0 = max(phi[0], max(phi[1], phi[2]))
            far = err > far_tol
            pick = nal - 1
            for m in range(nal):
                al = _ALPHAS[m]
                t0 = y0 + al * step[0]
                t1 = y1 + al * step[1]
                t2 = y2 + al * step[2]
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
                    ut = _umax(M, c, Jp, xt, z, d0, d1, t0, t1, t2)
                    good = ut <= u0 + 1e-14 * (scale + abs(u0))
                if good:
                    pick = m
                    break
            al = _ALPHAS[pick]
            y0 += al * step[0]
            y1 += al * step[1]
            y2 += al * step[2]
            b0 += al * step[3]
            b1 += al * step[4]
            b2 += al * step[5]
            s += al * step[6]
            if it >= 6 and min(b0, min(b1, b2)) < -0.2:
                break
            if it >= 10 and err <= floor:
                break
        y_out[n, 0], y_out[n, 1], y_out[n, 2] = y0, y1, y2
        b_out[n, 0], b_out[n, 1], b_out[n, 2] = b0, b1, b2
    return y_out, b_out


@njit(cache=True, error_model="numpy")
def vertex_duals(M, c, Jp, xt, z, others, span, d, iters):  # type: ignore[no-untyped-def]
    """Per-direction copy of ``critical._vertex_duals_all``: returns y4 (N, 3), the bisection
    midpoints; the caller assembles ``Y = -y4 J x~_i - z_i d``."""
    N = d.shape[0]
    out = np.empty((N, 3))
    for n in range(N):
        d0, d1 = d[n, 0], d[n, 1]
        for i in range(3):
            lo, hi = -span, span
            for _ in range(iters):
                mid = 0.5 * (lo + hi)
                best_v = -np.inf
                best_s = 0.0
                for kk in range(2):
                    j = others[i, kk]
                    wx = Jp[j, 0] - Jp[i, 0]
                    wy = Jp[j, 1] - Jp[i, 1]
                    dz = z[j] - z[i]
                    ax = mid * wx + dz * d0
                    ay = mid * wy + dz * d1
                    mx = M[j, 0, 0] * ax + M[j, 0, 1] * ay
                    my = M[j, 0, 1] * ax + M[j, 1, 1] * ay
                    rq = math.sqrt(max(ax * mx + ay * my, 1e-300))
                    base = d0 * xt[j, 0] + d1 * xt[j, 1]
                    val = base - (ax * c[j, 0] + ay * c[j, 1]) + rq
                    der = -(wx * c[j, 0] + wy * c[j, 1]) + (mx * wx + my * wy) / rq
                    if kk == 0 or val > best_v:
                        # numpy keeps piece 0 on ties (val0 >= val1)
                        best_v = val
                        best_s = der
                if best_s > 0:
                    hi = mid
                else:
                    lo = mid
            out[n, i] = 0.5 * (lo + hi)
    return out


@njit(cache=True, error_model="numpy")
def _pop_non_left(pts, h, k, stop, i):  # type: ignore[no-untyped-def]
    """Monotone-chain step: drop chain ends (down to ``stop`` entries) that do not turn strictly
    left towards point ``i``; returns the new chain length."""
    while k >= stop:
        a, b = h[k - 2], h[k - 1]
        ux, uy = pts[b, 0] - pts[a, 0], pts[b, 1] - pts[a, 1]
        wx, wy = pts[i, 0] - pts[a, 0], pts[i, 1] - pts[a, 1]
        if ux * wy - uy * wx > 1e-13 * math.hypot(ux, uy) * math.hypot(wx, wy):
            break
        k -= 1
    return k


@njit(cache=True, error_model="numpy")
def hull(pts):  # type: ignore[no-untyped-def]
    """Indices of the CCW convex-hull vertices of ``pts`` (n, 2) (Andrew's monotone chain).

    A point is kept only if it turns left by more than ``1e-13 |ab| |ac|`` (scale-free: the
    sine of the turn exceeds 1e-13; exact duplicates and collinear points are dropped). Dropping
    such a point only removes a constraint (outer polygon) or a verified point (inner polygon):
    both stay valid. Fewer than three indices means a degenerate (collinear) set; the caller
    handles it."""
    n = pts.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    o1 = np.argsort(pts[:, 1], kind="mergesort")
    o = o1[np.argsort(pts[o1, 0], kind="mergesort")]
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


@njit(cache=True, error_model="numpy")
def dual_values_max(M, c, Jp, xt, z, d, Y):  # type: ignore[no-untyped-def]
    """``max_i phi_i(y)`` (as ``critical._dual_values``) and ``min_i a_i^T M_i a_i`` for
    directions d (N, 2) and dual points Y (N, K, 3): two (N, K) arrays."""
    N, K = Y.shape[0], Y.shape[1]
    u = np.empty((N, K))
    qmin = np.empty((N, K))
    for n in range(N):
        d0, d1 = d[n, 0], d[n, 1]
        for k in range(K):
            y0, y1, y2 = Y[n, k, 0], Y[n, k, 1], Y[n, k, 2]
            best = -np.inf
            qm = np.inf
            for i in range(3):
                ax = y0 + y2 * Jp[i, 0] + z[i] * d0
                ay = y1 + y2 * Jp[i, 1] + z[i] * d1
                q = ax * (M[i, 0, 0] * ax + M[i, 0, 1] * ay) + ay * (
                    M[i, 1, 0] * ax + M[i, 1, 1] * ay
                )
                v = d0 * xt[i, 0] + d1 * xt[i, 1] - (ax * c[i, 0] + ay * c[i, 1])
                v += math.sqrt(max(q, 0.0))
                if v > best or i == 0:
                    best = v
                if q < qm or i == 0:
                    qm = q
            u[n, k] = best
            qmin[n, k] = qm
    return u, qmin


@njit(cache=True, error_model="numpy")
def dual_from_primal(Jp, z, nu, d):  # type: ignore[no-untyped-def]
    """``critical._dual_from_primal``'s 6x6 complementary-slackness systems, one per direction
    (nu (N, 3, 3) the cone normals ``-B_i f_i``): returns y (N, 3), zeros where singular."""
    N = d.shape[0]
    out = np.zeros((N, 3))
    A = np.zeros((6, 6))
    r = np.zeros(6)
    for n in range(N):
        A[:, :] = 0.0
        for i in range(3):
            for a in range(2):
                A[2 * i + a, a] = 1.0
                A[2 * i + a, 2] = Jp[i, a]
                A[2 * i + a, 3 + i] = -nu[n, i, a]
                r[2 * i + a] = -z[i] * d[n, a]
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(r))):
            continue
        det = np.linalg.det(A)  # LAPACK, as on the numpy path
        if not math.isfinite(det) or abs(det) < 1e-200:
            continue
        try:
            x = np.linalg.solve(A, r)
        except Exception:  # exactly singular
            continue
        out[n, 0], out[n, 1], out[n, 2] = x[0], x[1], x[2]
    return out
