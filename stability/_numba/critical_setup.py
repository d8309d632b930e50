"""Compiled (numba) per-stance data of the paper's exact method: the dual ellipses and frames
(``critical.dual.dual_data``, ``critical.parametrization.Stance3``, ``Contact.tangents``), the
closed-form candidates E1 u V with their dual maps (``two_contact.two_contact_segment``,
``critical.dual.candidates``, ``critical.dual.edge_dual_maps``) and the angle-chart seeds
(``critical.refine.seed_points``, ``critical.parametrization.angle_chart``); docs/math.md §5,
§7, §9.

Used by ``critical_pipeline.region``; each function mirrors the numpy code it names, and
``tests/stability/critical/test_critical_kernels.py`` compares them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stability._numba.critical_kernels import com_of_forces, solve_lu
from stability._numba.linalg import solve3

_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def setup(p, n, mu):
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


@njit(cache=True, error_model="numpy")
def _planar_slopes(n, mu, h0, h1):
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
def _two_contact(p, n, mu, i, j, ends, forces):
    """``two_contact.two_contact_segment`` for contacts i, j: fills ``ends`` (2, 2) and
    ``forces`` (2, 2, 3); returns False when the pair has no equilibrium."""
    dx, dy = p[j, 0] - p[i, 0], p[j, 1] - p[i, 1]
    L = math.hypot(dx, dy)
    h0, h1 = dx / L, dy / L
    oki, ai0, ai1 = _planar_slopes(n[i], mu[i], h0, h1)
    okj, aj0, aj1 = _planar_slopes(n[j], mu[j], h0, h1)
    A = np.zeros((8, 2))  # 2 + (2 or 3) + (2 or 3) half-planes
    r = np.zeros(8)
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
def candidates(p, n, mu, B, Jp):
    """V points (cones holding the vertical) then E1 endpoints (pairs (0,1), (1,2), (2,0)), as
    ``critical.dual.candidates``; plus the E1 dual maps ``y = G_k d`` of
    ``critical.dual.edge_dual_maps``.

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
            # critical.dual.edge_duals: a_i = kappa_i nu~_i, a_j = kappa_j nu~_j, equal pieces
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


@njit(cache=True, error_model="numpy")
def _ray4(p, n, mu, S, T, k, ang, out):
    """Boundary ray ``g_k(ang)`` (3,) in out[:3] and its yaw moment in out[3]."""
    _ray4cs(p, n, mu, S, T, k, math.cos(ang), math.sin(ang), out)


@njit(cache=True, error_model="numpy")
def _ray4cs(p, n, mu, S, T, k, ca, sa, out):
    """``_ray4`` from the angle's cosine and sine."""
    for a in range(3):
        out[a] = n[k, a] + mu[k] * (ca * S[k, a] + sa * T[k, a])
    out[3] = p[k, 0] * out[1] - p[k, 1] * out[0]


@njit(cache=True, error_model="numpy")
def seeds(p, n, mu, S, T, ngrid):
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
    rb = np.empty((ngrid, 4))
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
        for gb in range(ngrid):  # contact ib's rays, once for every ga
            _ray4(p, n, mu, S, T, ib, _TWO_PI * gb / ngrid + 0.1, cb)
            for a in range(4):
                rb[gb, a] = cb[a]
        for ga in range(ngrid):
            _ray4(p, n, mu, S, T, ia, _TWO_PI * ga / ngrid + 0.1, ca)
            for gb in range(ngrid):
                for a in range(4):
                    cb[a] = rb[gb, a]
                # omega: signed 3x3 minors of [ca cb e_3] (4x3), row m deleted; e_3's column
                # makes each a 2x2 minor (the same products as the 3x3 expansion) and om[2] 0
                om[0] = cb[1] * ca[3] - ca[1] * cb[3]
                om[1] = ca[0] * cb[3] - cb[0] * ca[3]
                om[2] = 0.0
                om[3] = cb[0] * ca[1] - ca[0] * cb[1]
                a0 = om[0] * w0[0] + om[1] * w0[1] + om[2] * w0[2] + om[3] * w0[3]
                ac = om[0] * ws[0] + om[1] * ws[1] + om[2] * ws[2] + om[3] * ws[3]
                asn = om[0] * wt[0] + om[1] * wt[1] + om[2] * wt[2] + om[3] * wt[3]
                hyp = math.sqrt(ac * ac + asn * asn)  # (unit-scale values: no overflow)
                arg = -a0 / hyp
                if not (abs(arg) <= 1.0):
                    continue
                # the two roots base +- delta (base = atan2(asn, ac), cos delta = arg) by their
                # cosines and sines, without the angles
                cbase, sbase = ac / hyp, asn / hyp
                cd = min(1.0, max(-1.0, arg))
                sd = math.sqrt(max(0.0, 1.0 - cd * cd))
                for sgn in range(2):
                    sg = 1.0 if sgn == 0 else -1.0
                    cr = cbase * cd - sg * sbase * sd
                    sr = sbase * cd + sg * cbase * sd
                    _ray4cs(p, n, mu, S, T, k, cr, sr, cc)
                    for a in range(4):
                        C[a, 0], C[a, 1], C[a, 2] = ca[a], cb[a], cc[a]
                    for u in range(3):
                        for v in range(3):
                            acc = 0.0
                            for a in range(4):
                                acc += C[a, u] * C[a, v]
                            A[u, v] = acc + (1e-14 if u == v else 0.0)
                        r[u] = C[2, u]
                    if solve3(A, r) == 0.0:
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
                    com_of_forces(p[:, :2], p[:, 2], frc[N], com[N])
                    N += 1
    return com[:N].copy(), frc[:N].copy()
