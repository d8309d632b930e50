"""``critical.critical_region`` as one compiled (numba) kernel, from contact arrays to the
certified polygon.

The numpy path of ``critical.py`` is the reference: this module follows it step by step (same
candidates, seeds, dual families, Newton rules, refinement rules and certificate), one direction
at a time instead of batched, so that a region costs no Python or numpy call overhead per
refinement round. Differences that do not change what is certified:

* small linear systems (7x7 Newton steps, 6x6 and 5x5 complementary-slackness duals, 3x3 chart
  magnitudes) use an inline LU with partial pivoting instead of LAPACK;
* the support point of a direction is found by a rotating sweep over the pool's convex hull
  (the same vertex as the brute-force argmax, up to exact ties);
* the pool is pruned to its hull once per batch of directions, not once per start.

Every upper bound is ``_umax`` of an explicit dual point plus the same rounding margin as
``critical.dual_bound``; every returned vertex is re-verified here (equilibrium residual and cone
residual <= 1e-9) and ``bound`` is the same proven Hausdorff bound as ``critical._outer_bound``.

Status codes of ``region``: 0 certified; 1 no all-on-boundary equilibrium found on the chart;
2 the bound was not reached (stall, caps); 3 a vertex failed verification; 4 degenerate hull.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._critical_kernels import _umax, hull

_ALPHAS = np.array([1.0, 0.5, 0.25, 0.1, 0.03, 0.01])
_OTHERS = np.array([[1, 2], [0, 2], [0, 1]])
_TWO_PI = 2.0 * math.pi
RESIDUAL_TOL = 1e-9


# --------------------------------------------------------------------------------------------
# Small dense linear algebra
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def solve_lu(A, b, n):  # type: ignore[no-untyped-def]
    """Solve ``A x = b`` in place (x in ``b``) by LU with partial pivoting; returns the
    determinant (0 when exactly singular or non-finite, ``b`` then undefined)."""
    det = 1.0
    for k in range(n):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        if not (amax > 0.0) or not math.isfinite(amax):
            return 0.0
        if p != k:
            det = -det
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        piv = A[k, k]
        det *= piv
        for i in range(k + 1, n):
            f = A[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, n):
            s -= A[k, j] * b[j]
        b[k] = s / A[k, k]
    return det


# --------------------------------------------------------------------------------------------
# Per-stance data (critical._dual_data, parametrization.Stance3, Contact.tangents)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def setup(p, n, mu):  # type: ignore[no-untyped-def]
    """Ellipses ``D_i = {c_i + M_i^(1/2) w}``, ``J x~_i``, cone matrices ``B_i``, tangents and
    the stance scale (metres)."""
    M = np.zeros((3, 2, 2))
    c = np.zeros((3, 2))
    Jp = np.zeros((3, 2))
    B = np.zeros((3, 3, 3))
    S = np.zeros((3, 3))
    T = np.zeros((3, 3))
    for i in range(3):
        m = 1.0 + mu[i] * mu[i]
        n0, n1, n2 = n[i, 0], n[i, 1], n[i, 2]
        q00, q01, q11 = 1.0 - m * n0 * n0, -m * n0 * n1, 1.0 - m * n1 * n1
        det = q00 * q11 - q01 * q01
        i00, i01, i11 = q11 / det, -q01 / det, q00 / det
        r0, r1 = m * n2 * n0, m * n2 * n1
        c0, c1 = i00 * r0 + i01 * r1, i01 * r0 + i11 * r1
        rho2 = c0 * (q00 * c0 + q01 * c1) + c1 * (q01 * c0 + q11 * c1) - 1.0 + m * n2 * n2
        M[i, 0, 0], M[i, 0, 1], M[i, 1, 0], M[i, 1, 1] = (
            rho2 * i00,
            rho2 * i01,
            rho2 * i01,
            rho2 * i11,
        )
        c[i, 0], c[i, 1] = c0, c1
        Jp[i, 0], Jp[i, 1] = -p[i, 1], p[i, 0]
        for a in range(3):
            for b_ in range(3):
                B[i, a, b_] = (1.0 if a == b_ else 0.0) - m * n[i, a] * n[i, b_]
        # Contact.tangents: the world axis least aligned with n, s = axis x n, t = n x s
        k = 0
        for a in range(1, 3):
            if abs(n[i, a]) < abs(n[i, k]):
                k = a
        ax = np.zeros(3)
        ax[k] = 1.0
        s0 = ax[1] * n2 - ax[2] * n1
        s1 = ax[2] * n0 - ax[0] * n2
        s2 = ax[0] * n1 - ax[1] * n0
        sn = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        s0, s1, s2 = s0 / sn, s1 / sn, s2 / sn
        S[i, 0], S[i, 1], S[i, 2] = s0, s1, s2
        T[i, 0] = n1 * s2 - n2 * s1
        T[i, 1] = n2 * s0 - n0 * s2
        T[i, 2] = n0 * s1 - n1 * s0
    pmax = 0.0
    for i in range(3):
        for a in range(3):
            pmax = max(pmax, abs(p[i, a]))
    ptp = 0.0
    for a in range(2):
        lo = min(p[0, a], min(p[1, a], p[2, a]))
        hi = max(p[0, a], max(p[1, a], p[2, a]))
        ptp = max(ptp, hi - lo)
    return M, c, Jp, B, S, T, pmax + ptp


# --------------------------------------------------------------------------------------------
# Closed-form candidates E1 u V (two_contact.two_contact_segment, critical._candidates)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _planar_slopes(n, mu, h0, h1):  # type: ignore[no-untyped-def]
    """``two_contact.planar_slopes``: (ok, a-, a+)."""
    m = 1.0 + mu * mu
    nh = n[0] * h0 + n[1] * h1
    q11 = h0 * h0 + h1 * h1 - m * nh * nh
    q12 = -m * nh * n[2]
    q22 = 1.0 - m * n[2] * n[2]
    disc = q12 * q12 - q11 * q22
    if disc < 0.0 or q11 <= 0.0:
        return False, 0.0, 0.0
    r = math.sqrt(disc)
    return True, (-q12 - r) / q11, (-q12 + r) / q11


@njit(cache=True, error_model="numpy")
def _two_contact(p, n, mu, i, j, ends, forces):  # type: ignore[no-untyped-def]
    """``two_contact.two_contact_segment`` for contacts i, j: fills ``ends`` (2, 2) and
    ``forces`` (2, 2, 3); returns False when the pair has no equilibrium."""
    dx, dy = p[j, 0] - p[i, 0], p[j, 1] - p[i, 1]
    L = math.hypot(dx, dy)
    h0, h1 = dx / L, dy / L
    oki, ai0, ai1 = _planar_slopes(n[i], mu[i], h0, h1)
    okj, aj0, aj1 = _planar_slopes(n[j], mu[j], h0, h1)
    A = np.zeros((7, 2))
    r = np.zeros(7)
    A[0, 0], A[0, 1], r[0] = -1.0, 0.0, 0.0
    A[1, 0], A[1, 1], r[1] = 1.0, 0.0, 1.0
    k = 2
    if not oki:
        A[k, 1] = 1.0
        A[k + 1, 1] = -1.0
        A[k + 2, 0] = 1.0
        k += 3
    else:
        A[k, 0], A[k, 1] = ai0, -1.0
        A[k + 1, 0], A[k + 1, 1] = -ai1, 1.0
        k += 2
    if not okj:
        A[k, 1] = 1.0
        A[k + 1, 1] = -1.0
        A[k + 2, 0], r[k + 2] = -1.0, -1.0
        k += 3
    else:
        A[k, 0], A[k, 1], r[k] = aj1, -1.0, aj1
        A[k + 1, 0], A[k + 1, 1], r[k + 1] = -aj0, 1.0, -aj0
        k += 2
    dz = p[j, 2] - p[i, 2]
    smin, smax = np.inf, -np.inf
    bmin = gmin = bmax = gmax = 0.0
    found = False
    for a in range(k):
        for b in range(a + 1, k):
            det = A[a, 0] * A[b, 1] - A[a, 1] * A[b, 0]
            if abs(det) < 1e-14:
                continue
            beta = (r[a] * A[b, 1] - A[a, 1] * r[b]) / det
            g = (A[a, 0] * r[b] - A[b, 0] * r[a]) / det
            feas = True
            for t in range(k):
                if A[t, 0] * beta + A[t, 1] * g > r[t] + 1e-12 * (1.0 + abs(r[t])):
                    feas = False
                    break
            if not feas:
                continue
            found = True
            s = (1.0 - beta) * L + dz * g
            if s < smin:  # first minimum, as np.argmin
                smin, bmin, gmin = s, beta, g
            if s > smax:
                smax, bmax, gmax = s, beta, g
    if not found:
        return False
    for e in range(2):
        s = smin if e == 0 else smax
        beta = bmin if e == 0 else bmax
        g = gmin if e == 0 else gmax
        ends[e, 0], ends[e, 1] = p[i, 0] + s * h0, p[i, 1] + s * h1
        forces[e, 0, 0], forces[e, 0, 1], forces[e, 0, 2] = g * h0, g * h1, beta
        forces[e, 1, 0], forces[e, 1, 1], forces[e, 1, 2] = -g * h0, -g * h1, 1.0 - beta
    return True


@njit(cache=True, error_model="numpy")
def candidates(p, n, mu, B, Jp):  # type: ignore[no-untyped-def]
    """V points (cones holding the vertical) then E1 endpoints (pairs (0,1), (1,2), (2,0)), as
    ``critical._candidates``; plus the E1 dual maps ``y = G_k d`` of ``critical._edge_dual_maps``.

    Returns points (K, 2), forces (K, 3, 3), is_e1 (K,) and G (K, 3, 2) (zero for V points)."""
    pts = np.zeros((9, 2))
    frc = np.zeros((9, 3, 3))
    is_e1 = np.zeros(9, dtype=np.bool_)
    G = np.zeros((9, 3, 2))
    K = 0
    for i in range(3):
        nz = n[i, 2]
        if nz > 0 and math.hypot(n[i, 0], n[i, 1]) <= mu[i] * nz:
            pts[K, 0], pts[K, 1] = p[i, 0], p[i, 1]
            frc[K, i, 2] = 1.0
            K += 1
    ends = np.zeros((2, 2))
    fe = np.zeros((2, 2, 3))
    A = np.zeros((5, 5))
    rhs = np.zeros(5)
    for i in range(3):
        j = (i + 1) % 3
        if not _two_contact(p, n, mu, i, j, ends, fe):
            continue
        for e in range(2):
            ni = math.sqrt(fe[e, 0, 0] ** 2 + fe[e, 0, 1] ** 2 + fe[e, 0, 2] ** 2)
            nj = math.sqrt(fe[e, 1, 0] ** 2 + fe[e, 1, 1] ** 2 + fe[e, 1, 2] ** 2)
            if ni <= 1e-12 or nj <= 1e-12:
                continue  # a single loaded contact: already a V point
            pts[K, 0], pts[K, 1] = ends[e, 0], ends[e, 1]
            for a in range(3):
                frc[K, i, a] = fe[e, 0, a]
                frc[K, j, a] = fe[e, 1, a]
            is_e1[K] = True
            # critical._edge_duals: a_i = kappa_i nu~_i, a_j = kappa_j nu~_j, equal pieces
            nu = np.zeros((2, 3))
            for row in range(2):
                kk = i if row == 0 else j
                nrm = 0.0
                for a in range(3):
                    v = 0.0
                    for b_ in range(3):
                        v -= B[kk, a, b_] * fe[e, row, b_]
                    nu[row, a] = v
                    nrm += v * v
                nrm = math.sqrt(nrm)
                for a in range(3):
                    nu[row, a] /= nrm
            for col in range(2):
                d0 = 1.0 if col == 0 else 0.0
                d1 = 1.0 - d0
                A[:, :] = 0.0
                for row in range(2):
                    kk = i if row == 0 else j
                    for a in range(2):
                        A[2 * row + a, a] = 1.0
                        A[2 * row + a, 2] = Jp[kk, a]
                        A[2 * row + a, 3 + row] = -nu[row, a]
                A[4, 3], A[4, 4] = nu[0, 2], -nu[1, 2]
                rhs[0], rhs[1] = -p[i, 2] * d0, -p[i, 2] * d1
                rhs[2], rhs[3] = -p[j, 2] * d0, -p[j, 2] * d1
                rhs[4] = d0 * (p[j, 0] - p[i, 0]) + d1 * (p[j, 1] - p[i, 1])
                det = solve_lu(A, rhs, 5)
                if abs(det) < 1e-14:
                    G[K, :, :] = 0.0  # still a valid (if loose) bound
                    break
                for a in range(3):
                    G[K, a, col] = rhs[a]
            K += 1
    return pts[:K].copy(), frc[:K].copy(), is_e1[:K].copy(), G[:K].copy()


# --------------------------------------------------------------------------------------------
# Dual bounds (critical.dual_bound, critical._vertex_duals_all, critical._candidate_bounds)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, y2):  # type: ignore[no-untyped-def]
    """Certified upper bound on h(d) from the dual point y (``critical.dual_bound``)."""
    u = _umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2)
    return u + 1e-13 * (scale + abs(u))


@njit(cache=True, error_model="numpy")
def vertex_y4(M, c, Jp, xt, z, span, d0, d1, i, iters):  # type: ignore[no-untyped-def]
    """The ``a_i = 0`` dual of contact i (``critical._vertex_duals_all``): ``y4`` by bisection on
    the slope of ``max(phi_j, phi_k)``."""
    lo, hi = -span, span
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        best_v = -np.inf
        best_s = 0.0
        for kk in range(2):
            j = _OTHERS[i, kk]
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
            if kk == 0 or val > best_v:  # numpy keeps piece 0 on ties
                best_v = val
                best_s = der
        if best_s > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@njit(cache=True, error_model="numpy")
def _dual_span(Jp, scale):  # type: ignore[no-untyped-def]
    wmin = np.inf
    for i in range(3):
        for kk in range(2):
            j = _OTHERS[i, kk]
            wmin = min(wmin, math.hypot(Jp[j, 0] - Jp[i, 0], Jp[j, 1] - Jp[i, 1]))
    return 4.0 * (1.0 + scale) / max(wmin, 1e-12)


@njit(cache=True, error_model="numpy")
def candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1):  # type: ignore[no-untyped-def]
    """Smallest bound from the three ``a_i = 0`` duals and the E1 duals."""
    best = np.inf
    for i in range(3):
        y4 = vertex_y4(M, c, Jp, xt, z, span, d0, d1, i, 36)
        y0 = -y4 * Jp[i, 0] - z[i] * d0
        y1 = -y4 * Jp[i, 1] - z[i] * d1
        best = min(best, _bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, y4))
    for k in range(G.shape[0]):
        if is_e1[k]:
            y0 = G[k, 0, 0] * d0 + G[k, 0, 1] * d1
            y1 = G[k, 1, 0] * d0 + G[k, 1, 1] * d1
            y2 = G[k, 2, 0] * d0 + G[k, 2, 1] * d1
            best = min(best, _bound(M, c, Jp, xt, z, scale, d0, d1, y0, y1, y2))
    return best


# --------------------------------------------------------------------------------------------
# Newton on the three-active minimax conditions (critical._newton_impl, one direction)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def newton1(M, c, Jp, xt, z, scale, d0, d1, y, b, iters):  # type: ignore[no-untyped-def]
    """Newton from ``y`` (3,), ``b`` (3,) (updated in place) for direction (d0, d1)."""
    eps = 1e-13 * (1.0 + scale)
    tol = 1e-13 * (1.0 + scale)
    far_tol = 1e-3 * (1.0 + scale)
    floor = 1e-11 * (1.0 + scale)
    nal = _ALPHAS.shape[0]
    K = np.empty((7, 7))
    rhs = np.empty(7)
    phi = np.empty(3)
    hxx = np.empty(3)
    hxy = np.empty(3)
    hyy = np.empty(3)
    qq = np.empty(3)
    gr = np.empty((3, 3))
    R2 = np.empty(3)
    y0, y1, y2 = y[0], y[1], y[2]
    b0, b1, b2 = b[0], b[1], b[2]
    s = _umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2)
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
        det = solve_lu(K, rhs, 7)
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
            al = _ALPHAS[m]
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
                ut = _umax(M, c, Jp, xt, z, d0, d1, t0, t1, t2)
                good = ut <= u0 + 1e-14 * (scale + abs(u0))
            if good:
                pick = m
                break
        al = _ALPHAS[pick]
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
def newton_finish(M, c, Jp, xt, z, scale, d0, d1, y, b, f, pt):  # type: ignore[no-untyped-def]
    """``critical._newton_finish`` for one direction: forces ``f`` (3, 3) and CoM ``pt`` (2,)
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
    res = _residual4(xt, f)
    for i in range(3):
        for a in range(3):
            if not math.isfinite(f[i, a]):
                ok = False
    ok = ok and res <= RESIDUAL_TOL * 1e-2
    _com(xt, z, f, pt)
    return ok


@njit(cache=True, error_model="numpy")
def _residual4(xt, f):  # type: ignore[no-untyped-def]
    """max |H f - (0, 0, 1, 0)| (``parametrization.equilibrium_residual4``)."""
    t0 = f[0, 0] + f[1, 0] + f[2, 0]
    t1 = f[0, 1] + f[1, 1] + f[2, 1]
    t2 = f[0, 2] + f[1, 2] + f[2, 2] - 1.0
    yaw = 0.0
    for i in range(3):
        yaw += xt[i, 0] * f[i, 1] - xt[i, 1] * f[i, 0]
    return max(max(abs(t0), abs(t1)), max(abs(t2), abs(yaw)))


@njit(cache=True, error_model="numpy")
def _cone_residual(n, mu, f):  # type: ignore[no-untyped-def]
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
def _com(xt, z, f, pt):  # type: ignore[no-untyped-def]
    """CoM ``sum_i f_i^z x~_i - z_i f~_i`` (4c')."""
    pt[0] = 0.0
    pt[1] = 0.0
    for i in range(3):
        pt[0] += f[i, 2] * xt[i, 0] - z[i] * f[i, 0]
        pt[1] += f[i, 2] * xt[i, 1] - z[i] * f[i, 1]


# --------------------------------------------------------------------------------------------
# Angle-chart seeds (critical._seed_points, parametrization.angle_chart)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):  # type: ignore[no-untyped-def]
    return (
        a00 * (a11 * a22 - a12 * a21)
        - a01 * (a10 * a22 - a12 * a20)
        + a02 * (a10 * a21 - a11 * a20)
    )


@njit(cache=True, error_model="numpy")
def _ray4(p, n, mu, S, T, k, ang, out):  # type: ignore[no-untyped-def]
    """Boundary ray ``g_k(ang)`` (3,) in out[:3] and its yaw moment in out[3]."""
    ca, sa = math.cos(ang), math.sin(ang)
    for a in range(3):
        out[a] = n[k, a] + mu[k] * (ca * S[k, a] + sa * T[k, a])
    out[3] = p[k, 0] * out[1] - p[k, 1] * out[0]


@njit(cache=True, error_model="numpy")
def seeds(p, n, mu, S, T, ngrid):  # type: ignore[no-untyped-def]
    """All-on-boundary equilibria on an ``ngrid x ngrid`` angle-chart grid for the three solved
    contacts and both roots: CoMs (N, 2) and forces (N, 3, 3)."""
    cap = 3 * 2 * ngrid * ngrid
    com = np.empty((cap, 2))
    frc = np.empty((cap, 3, 3))
    N = 0
    ca = np.empty(4)
    cb = np.empty(4)
    cc = np.empty(4)
    C = np.empty((4, 3))
    A = np.empty((3, 3))
    r = np.empty(3)
    w0 = np.empty(4)
    ws = np.empty(4)
    wt = np.empty(4)
    om = np.empty(4)
    for k in range(3):
        ia = 0 if k != 0 else 1
        ib = 2 if k != 2 else 1
        # wrenches of n_k, mu s_k, mu t_k
        for a in range(3):
            w0[a] = n[k, a]
            ws[a] = mu[k] * S[k, a]
            wt[a] = mu[k] * T[k, a]
        w0[3] = p[k, 0] * w0[1] - p[k, 1] * w0[0]
        ws[3] = p[k, 0] * ws[1] - p[k, 1] * ws[0]
        wt[3] = p[k, 0] * wt[1] - p[k, 1] * wt[0]
        for ga in range(ngrid):
            _ray4(p, n, mu, S, T, ia, _TWO_PI * ga / ngrid + 0.1, ca)
            for gb in range(ngrid):
                _ray4(p, n, mu, S, T, ib, _TWO_PI * gb / ngrid + 0.1, cb)
                # omega: signed 3x3 minors of [ca cb e_3] (4x3), row m deleted
                for m in range(4):
                    i0 = 0 if m > 0 else 1
                    i1 = 1 if m > 1 else 2
                    i2 = 2 if m > 2 else 3
                    dm = _det3(
                        ca[i0], cb[i0], 1.0 if i0 == 2 else 0.0,
                        ca[i1], cb[i1], 1.0 if i1 == 2 else 0.0,
                        ca[i2], cb[i2], 1.0 if i2 == 2 else 0.0,
                    )  # fmt: skip
                    om[m] = dm if m % 2 == 0 else -dm
                a0 = om[0] * w0[0] + om[1] * w0[1] + om[2] * w0[2] + om[3] * w0[3]
                ac = om[0] * ws[0] + om[1] * ws[1] + om[2] * ws[2] + om[3] * ws[3]
                asn = om[0] * wt[0] + om[1] * wt[1] + om[2] * wt[2] + om[3] * wt[3]
                arg = -a0 / math.hypot(ac, asn)
                if not (abs(arg) <= 1.0):
                    continue
                base = math.atan2(asn, ac)
                delta = math.acos(min(1.0, max(-1.0, arg)))
                for sgn in range(2):
                    _ray4(p, n, mu, S, T, k, base + delta if sgn == 0 else base - delta, cc)
                    for a in range(4):
                        C[a, 0], C[a, 1], C[a, 2] = ca[a], cb[a], cc[a]
                    for u in range(3):
                        for v in range(3):
                            acc = 0.0
                            for a in range(4):
                                acc += C[a, u] * C[a, v]
                            A[u, v] = acc + (1e-14 if u == v else 0.0)
                        r[u] = C[2, u]
                    if solve_lu(A, r, 3) == 0.0:
                        continue
                    if r[0] < 0.0 or r[1] < 0.0 or r[2] < 0.0:
                        continue
                    res = 0.0
                    for a in range(4):
                        v = C[a, 0] * r[0] + C[a, 1] * r[1] + C[a, 2] * r[2]
                        res = max(res, abs(v - (1.0 if a == 2 else 0.0)))
                    if not (res <= 1e-9):
                        continue
                    for a in range(3):
                        frc[N, ia, a] = r[0] * ca[a]
                        frc[N, ib, a] = r[1] * cb[a]
                        frc[N, k, a] = r[2] * cc[a]
                    _com(p[:, :2], p[:, 2], frc[N], com[N])
                    N += 1
    return com[:N].copy(), frc[:N].copy()


# --------------------------------------------------------------------------------------------
# Support points, certificates and new directions (critical._interval_errors_robust,
# critical._outer_bound, critical._new_directions)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _argmax_dot(P, npts, d0, d1):  # type: ignore[no-untyped-def]
    best, j = -np.inf, 0
    for k in range(npts):
        v = d0 * P[k, 0] + d1 * P[k, 1]
        if v > best:
            best, j = v, k
    return j


@njit(cache=True, error_model="numpy")
def _support_points(P, npts, convex, th, nd, out):  # type: ignore[no-untyped-def]
    """``out[k]`` = the point of ``P[:npts]`` farthest along direction ``th[k]`` (th sorted).
    With ``convex`` (P a CCW strictly convex polygon) a rotating sweep, else brute force."""
    j = 0
    for k in range(nd):
        d0, d1 = math.cos(th[k]), math.sin(th[k])
        if not convex or k == 0 or th[k] - th[k - 1] > 1.0:
            j = _argmax_dot(P, npts, d0, d1)
        else:
            for _ in range(npts):
                jn = j + 1 if j + 1 < npts else 0
                if d0 * P[jn, 0] + d1 * P[jn, 1] > d0 * P[j, 0] + d1 * P[j, 1]:
                    j = jn
                else:
                    break
        out[k, 0], out[k, 1] = P[j, 0], P[j, 1]


@njit(cache=True, error_model="numpy")
def _seg_dist(ox, oy, a, b):  # type: ignore[no-untyped-def]
    abx, aby = b[0] - a[0], b[1] - a[1]
    den = abx * abx + aby * aby
    t = ((ox - a[0]) * abx + (oy - a[1]) * aby) / (den if den > 0 else 1.0)
    t = min(1.0, max(0.0, t))
    return math.hypot(ox - a[0] - t * abx, oy - a[1] - t * aby)


@njit(cache=True, error_model="numpy")
def _kept_lines(th, up, nd, cx, cy):  # type: ignore[no-untyped-def]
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
    return np.sort(keep)


@njit(cache=True, error_model="numpy")
def _pair_errors(th, up, pt, keep, cx, cy, outer):  # type: ignore[no-untyped-def]
    """Per kept pair (a, next a): the meeting point of the two support lines (in ``outer``) and
    its distance to the segment of their support points (inf when not finite or gap >= pi)."""
    nk = keep.shape[0]
    e = np.empty(nk)
    for t in range(nk):
        a, b = keep[t], keep[(t + 1) % nk]
        da0, da1 = math.cos(th[a]), math.sin(th[a])
        db0, db1 = math.cos(th[b]), math.sin(th[b])
        ba = up[a] - (da0 * cx + da1 * cy)
        bb = up[b] - (db0 * cx + db1 * cy)
        det = da0 * db1 - da1 * db0
        ox = (ba * db1 - bb * da1) / det + cx
        oy = (da0 * bb - db0 * ba) / det + cy
        outer[t, 0], outer[t, 1] = ox, oy
        gap = (th[b] - th[a]) % _TWO_PI
        v = _seg_dist(ox, oy, pt[a], pt[b])
        e[t] = v if (math.isfinite(v) and gap < math.pi) else np.inf
    return e


@njit(cache=True, error_model="numpy")
def interval_errors(th, up, pt, nd, cx, cy, err):  # type: ignore[no-untyped-def]
    """``critical._interval_errors_robust``: the bound of the outer vertex each interval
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
    e = _pair_errors(th, up, pt, keep, cx, cy, outer)
    nk = keep.shape[0]
    t = -1  # index of the last kept line <= k; before the first one: the wrap-around pair
    for k in range(nd):
        while t + 1 < nk and keep[t + 1] <= k:
            t += 1
        err[k] = e[t] if t >= 0 else e[nk - 1]


@njit(cache=True, error_model="numpy")
def outer_bound(th, up, pt, nd, cx, cy):  # type: ignore[no-untyped-def]
    """``critical._outer_bound``: outer polygon (K, 2) and its proven Hausdorff bound (inf when
    not certified)."""
    if nd < 3:
        return np.zeros((0, 2)), np.inf
    keep = _kept_lines(th, up, nd, cx, cy)
    if keep.shape[0] < 3:
        return np.zeros((0, 2)), np.inf
    outer = np.empty((keep.shape[0], 2))
    e = _pair_errors(th, up, pt, keep, cx, cy, outer)
    worst = 0.0
    for t in range(keep.shape[0]):
        if not (e[t] < np.inf):
            return np.zeros((0, 2)), np.inf
        worst = max(worst, e[t])
    return outer, worst


@njit(cache=True, error_model="numpy")
def new_directions(th, pt, nd, bad, nbad, ratio):  # type: ignore[no-untyped-def]
    """``critical._new_directions``: per bad interval the chord normal, then uniform splits not
    within ``0.5 / m`` of it. Returns (theta, ia, ib, w)."""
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
        has = math.hypot(chx, chy) > 0 and tc > 0.02 * gap and tc < 0.98 * gap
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
# Cold starts and the per-direction solve (critical._cold_start, critical._solve_directions)
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def dual_from_primal1(B, Jp, z, f, d0, d1, y):  # type: ignore[no-untyped-def]
    """``critical._dual_from_primal`` for one direction: y (3,) from the 6x6 complementary-
    slackness system with ``nu_i = -B_i f_i`` (zeros when singular)."""
    A = np.zeros((6, 6))
    r = np.empty(6)
    for i in range(3):
        for a in range(2):
            nu = 0.0
            for b_ in range(3):
                nu -= B[i, a, b_] * f[i, b_]
            A[2 * i + a, a] = 1.0
            A[2 * i + a, 2] = Jp[i, a]
            A[2 * i + a, 3 + i] = -nu
            r[2 * i + a] = -z[i] * (d0 if a == 0 else d1)
    det = solve_lu(A, r, 6)
    if not math.isfinite(det) or abs(det) < 1e-200:
        y[:] = 0.0
        return
    for a in range(3):
        y[a] = r[a] if math.isfinite(r[a]) else 0.0


@njit(cache=True, error_model="numpy")
def cold_start(M, c, Jp, xt, z, B, scale, scom, sfrc, G, is_e1, d0, d1, y, b):  # type: ignore[no-untyped-def]
    """Start from the best chart seed of the direction (``scom`` its hull); the dual start is
    the lowest-bound smooth one of the seed's complementary-slackness dual and the E1 duals."""
    if scom.shape[0] == 0:
        y[:] = 0.0
        b[:] = 1.0 / 3.0
        return
    j = _argmax_dot(scom, scom.shape[0], d0, d1)
    f = sfrc[j]
    dual_from_primal1(B, Jp, z, f, d0, d1, y)
    qlim = (1e-6 * scale) ** 2
    best = _umax(M, c, Jp, xt, z, d0, d1, y[0], y[1], y[2])
    if _qmin(M, Jp, z, d0, d1, y[0], y[1], y[2]) < qlim:
        best = np.inf
    for k in range(G.shape[0]):
        if not is_e1[k]:
            continue
        y0 = G[k, 0, 0] * d0 + G[k, 0, 1] * d1
        y1 = G[k, 1, 0] * d0 + G[k, 1, 1] * d1
        y2 = G[k, 2, 0] * d0 + G[k, 2, 1] * d1
        u = _umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2)
        if _qmin(M, Jp, z, d0, d1, y0, y1, y2) < qlim:
            u = np.inf
        if u < best:
            best = u
            y[0], y[1], y[2] = y0, y1, y2
    for i in range(3):
        b[i] = f[i, 2]


@njit(cache=True, error_model="numpy")
def _qmin(M, Jp, z, d0, d1, y0, y1, y2):  # type: ignore[no-untyped-def]
    qm = np.inf
    for i in range(3):
        ax = y0 + y2 * Jp[i, 0] + z[i] * d0
        ay = y1 + y2 * Jp[i, 1] + z[i] * d1
        q = ax * (M[i, 0, 0] * ax + M[i, 0, 1] * ay) + ay * (M[i, 1, 0] * ax + M[i, 1, 1] * ay)
        qm = min(qm, q)
    return qm


@njit(cache=True, error_model="numpy")
def _near_candidate(cp, x, y, tol):  # type: ignore[no-untyped-def]
    for k in range(cp.shape[0]):
        if math.hypot(cp[k, 0] - x, cp[k, 1] - y) <= tol:
            return True
    return False


@njit(cache=True, error_model="numpy")
def _prune(pp, pf, npool):  # type: ignore[no-untyped-def]
    """Keep the pool's hull vertices (CCW) at its front; returns (size, is_convex)."""
    if npool < 3:
        return npool, False
    idx = hull(pp[:npool])
    h = idx.shape[0]
    if h < 3:
        return npool, False
    tp = pp[idx].copy()
    tf = pf[idx].copy()
    pp[:h] = tp
    pf[:h] = tf
    return h, True


# --------------------------------------------------------------------------------------------
# The region
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _verified(xt, n, mu, frc):  # type: ignore[no-untyped-def]
    for k in range(frc.shape[0]):
        if _residual4(xt, frc[k]) > RESIDUAL_TOL or _cone_residual(n, mu, frc[k]) > 1e-9:
            return False
    return True


@njit(cache=True, error_model="numpy")
def _quick(M, c, Jp, xt, z, n, mu, scale, span, cp, cf, is_e1, G, tol):  # type: ignore[no-untyped-def]
    """``critical._candidate_hull_region``: the hull of E1 u V when its edge normals are
    certified by the closed-form duals alone. Returns (ok, verts, forces, outer, bound)."""
    empty2 = np.zeros((0, 2))
    empty3 = np.zeros((0, 3, 3))
    idx = hull(cp)
    nv = idx.shape[0]
    if nv < 3:
        return False, empty2, empty3, empty2, np.inf
    verts = cp[idx].copy()
    th = np.empty(nv)
    for k in range(nv):
        k2 = (k + 1) % nv
        ex, ey = verts[k2, 0] - verts[k, 0], verts[k2, 1] - verts[k, 1]
        th[k] = math.atan2(-ex, ey) % _TWO_PI
    order = np.argsort(th, kind="mergesort")
    ths = th[order]
    up = np.empty(nv)
    pt = np.empty((nv, 2))
    for t in range(nv):
        d0, d1 = math.cos(ths[t]), math.sin(ths[t])
        up[t] = candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1)
        pt[t, 0], pt[t, 1] = verts[order[t], 0], verts[order[t], 1]
        if up[t] - (d0 * pt[t, 0] + d1 * pt[t, 1]) > 0.5 * tol:
            return False, empty2, empty3, empty2, np.inf
    cx, cy = np.mean(verts[:, 0]), np.mean(verts[:, 1])
    outer, bound = outer_bound(ths, up, pt, nv, cx, cy)
    if not (bound <= tol):
        return False, empty2, empty3, empty2, np.inf
    frc = cf[idx].copy()
    if not _verified(xt, n, mu, frc):
        return False, empty2, empty3, empty2, np.inf
    return True, verts, frc, outer, bound


@njit(cache=True, error_model="numpy")
def region(p, n, mu, tol, initial_directions, max_directions, max_rounds):  # type: ignore[no-untyped-def]
    """``critical.critical_region`` (with the candidates): returns
    (status, vertices (V, 2), their forces (V, 3, 3), outer polygon (K, 2), bound, directions)."""
    empty2 = np.zeros((0, 2))
    empty3 = np.zeros((0, 3, 3))
    M, c, Jp, B, S, T, scale = setup(p, n, mu)
    xt = p[:, :2].copy()
    z = p[:, 2].copy()
    span = _dual_span(Jp, scale)
    cp, cf, is_e1, G = candidates(p, n, mu, B, Jp)
    nc = cp.shape[0]
    if nc >= 3:
        ok, verts, vf, outer, bound = _quick(
            M, c, Jp, xt, z, n, mu, scale, span, cp, cf, is_e1, G, tol
        )
        if ok:
            return 0, verts, vf, outer, bound, verts.shape[0]
    scom, sfrc = seeds(p, n, mu, S, T, 8)
    ns = scom.shape[0]
    if ns + nc == 0:
        return 1, empty2, empty3, empty2, np.inf, 0
    if ns >= 3:
        sh = hull(scom)
        if sh.shape[0] >= 3:
            scom, sfrc = scom[sh].copy(), sfrc[sh].copy()
            ns = scom.shape[0]
    # the pool of verified equilibria (CoM, forces); its hull is kept at the front
    pcap = ns + nc + 3 * max_directions + 64
    pp = np.empty((pcap, 2))
    pf = np.empty((pcap, 3, 3))
    pp[:ns] = scom
    pf[:ns] = sfrc
    pp[ns : ns + nc] = cp
    pf[ns : ns + nc] = cf
    npool, convex = _prune(pp, pf, ns + nc)
    # per-direction state, sorted by angle
    cap = max_directions + 16
    th = np.empty(cap)
    up = np.empty(cap)
    Y = np.empty((cap, 3))
    Bt = np.empty((cap, 3))
    nok = np.zeros(cap, dtype=np.bool_)
    pt = np.empty((cap, 2))
    err = np.empty(cap)
    gap_tol = 1e-11 * (1.0 + scale)
    cand_tol = 1e-12 * (1.0 + scale)
    yw = np.empty(3)
    bw = np.empty(3)
    yc = np.empty(3)
    bc = np.empty(3)
    fw = np.empty((3, 3))
    pw = np.empty(2)
    done_extra = np.zeros(cap, dtype=np.bool_)
    nd = 0
    # the first batch: uniform directions, cold starts
    n0 = initial_directions
    new_th = np.empty(n0)
    for k in range(n0):
        new_th[k] = _TWO_PI * k / n0
    new_ia = np.full(n0, -1, dtype=np.int64)
    new_ib = np.full(n0, -1, dtype=np.int64)
    new_w = np.zeros(n0)
    target = 0.9 * tol
    reached = False
    stall = 0
    best_worst = np.inf
    for rnd in range(max_rounds + 1):
        # --- solve the new directions, appended after the nd sorted ones
        nb = new_th.shape[0]
        for t in range(nb):
            q = nd + t
            d0, d1 = math.cos(new_th[t]), math.sin(new_th[t])
            th[q] = new_th[t]
            up[q] = np.inf
            best_val = -np.inf
            Y[q, :] = 0.0
            Bt[q, :] = 1.0 / 3.0
            ok_any = False
            tight = False
            done_extra[q] = False
            ia, ib, w = new_ia[t], new_ib[t], new_w[t]
            if nc > 0:
                if ia < 0:
                    j = _argmax_dot(pp, npool, d0, d1)
                    px, py = pp[j, 0], pp[j, 1]
                else:
                    va = d0 * pt[ia, 0] + d1 * pt[ia, 1]
                    vb = d0 * pt[ib, 0] + d1 * pt[ib, 1]
                    px, py = (pt[ia, 0], pt[ia, 1]) if va >= vb else (pt[ib, 0], pt[ib, 1])
                if _near_candidate(cp, px, py, cand_tol):
                    up[q] = candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1)
                    tight = up[q] - (d0 * px + d1 * py) <= gap_tol
                    done_extra[q] = True
            ok_any = tight
            have_cold = False
            if ia >= 0:
                near_a = w <= 0.5
                j1 = ia if near_a else ib
                j2 = ib if near_a else ia
                ok1, ok2 = nok[j1], nok[j2]
                first = j1 if ok1 else j2
                ok_first = ok1 or ok2
                both = ok1 and ok2
                nstart = 3
            else:
                nstart = 1
                both = ok_first = False
                first = j1 = j2 = 0
            prev_kind = -1
            for si in range(nstart):
                if ok_any:
                    break
                # start kinds: 0 interpolated, 1 a converged neighbour, 2 the other one, 3 cold
                if si == 0:
                    kind = 0 if both else (1 if ok_first else 3)
                elif si == 1:
                    kind = 1 if ok_first else 3
                else:
                    kind = 2 if both else 3
                if kind == prev_kind:
                    continue  # the same start again: the same answer
                prev_kind = kind
                if kind == 0:
                    for a in range(3):
                        yw[a] = (1.0 - w) * Y[ia, a] + w * Y[ib, a]
                        bw[a] = (1.0 - w) * Bt[ia, a] + w * Bt[ib, a]
                elif kind == 1:
                    yw[:] = Y[first]
                    bw[:] = Bt[first]
                elif kind == 2:
                    yw[:] = Y[j2]
                    bw[:] = Bt[j2]
                else:
                    if not have_cold:
                        cold_start(M, c, Jp, xt, z, B, scale, scom, sfrc, G, is_e1, d0, d1, yc, bc)
                        have_cold = True
                    yw[:] = yc
                    bw[:] = bc
                newton1(M, c, Jp, xt, z, scale, d0, d1, yw, bw, 30)
                up[q] = min(up[q], _bound(M, c, Jp, xt, z, scale, d0, d1, yw[0], yw[1], yw[2]))
                okn = newton_finish(M, c, Jp, xt, z, scale, d0, d1, yw, bw, fw, pw)
                val = d0 * pw[0] + d1 * pw[1] if okn else -np.inf
                if val > best_val or si == 0:
                    if val > best_val:
                        best_val = val
                    Y[q, :] = yw
                    Bt[q, :] = bw
                if okn:
                    ok_any = True
                    pp[npool] = pw
                    pf[npool] = fw
                    npool += 1
            nok[q] = ok_any and not tight
        # --- merge: prune the pool, sort all directions, support points, loose certificates
        npool, convex = _prune(pp, pf, npool)
        ntot = nd + nb
        order = np.argsort(th[:ntot], kind="mergesort")
        th[:ntot] = th[:ntot][order]
        up[:ntot] = up[:ntot][order]
        Y[:ntot] = Y[:ntot][order]
        Bt[:ntot] = Bt[:ntot][order]
        nok[:ntot] = nok[:ntot][order]
        is_new = order >= nd
        done_extra[:ntot] = done_extra[:ntot][order]
        nd = ntot
        _support_points(pp, npool, convex, th, nd, pt)
        for k in range(nd):
            if is_new[k] and not done_extra[k]:
                d0, d1 = math.cos(th[k]), math.sin(th[k])
                if up[k] - (d0 * pt[k, 0] + d1 * pt[k, 1]) > gap_tol:
                    cb = candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1)
                    up[k] = min(up[k], cb)
        if rnd == max_rounds or nd >= max_directions:
            break
        # --- certificate per interval, refinement
        cx = np.mean(pp[:npool, 0])
        cy = np.mean(pp[:npool, 1])
        interval_errors(th, up, pt, nd, cx, cy, err)
        nbad = 0
        worst = 0.0
        for k in range(nd):
            if err[k] > target:
                nbad += 1
            worst = max(worst, err[k])
        if nbad == 0:
            reached = True
            break
        stall = stall + 1 if worst > 0.7 * best_worst else 0
        best_worst = min(best_worst, worst)
        if stall >= 3:
            break
        bad = np.empty(nbad, dtype=np.int64)
        ratio = np.empty(nbad)
        t = 0
        for k in range(nd):
            if err[k] > target:
                bad[t] = k
                ratio[t] = err[k] / target
                t += 1
        new_th, new_ia, new_ib, new_w = new_directions(th, pt, nd, bad, nbad, ratio)
        if nd + new_th.shape[0] > max_directions:
            break
    # --- the inner polygon, its certificate and the verification of every vertex
    idx = hull(pp[:npool])
    if idx.shape[0] < 3:
        return 4, empty2, empty3, empty2, np.inf, nd
    verts = pp[idx].copy()
    vf = pf[idx].copy()
    if not reached:
        return 2, empty2, empty3, empty2, np.inf, nd
    outer, bound = outer_bound(th, up, pt, nd, np.mean(verts[:, 0]), np.mean(verts[:, 1]))
    if not (bound <= tol):
        return 2, empty2, empty3, empty2, bound, nd
    if not _verified(xt, n, mu, vf):
        return 3, empty2, empty3, empty2, bound, nd
    return 0, verts, vf, outer, bound, nd
