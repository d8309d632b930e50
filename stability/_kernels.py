"""Compiled (numba) kernels for the hot loops of ``polyhedral.py`` and ``polygon.py``.

Imported only through ``_jit.kernels()`` (it imports numba, which is slow to import). Every
kernel mirrors a numpy reference path that stays in place and is used when numba is missing:

- ``contour``: the whole contour-tracking loop of ``polyhedral._contour_numpy`` (two-phase
  simplex, the theta sweep, tie walks, Harris/Bland ratio test, periodic refactorisation) on
  dense small arrays. The caller certifies its bases exactly as before.
- ``max_excess_below`` / ``signed_distance``: point-in-convex-polygon and signed distance to the
  boundary, one pass over the points.

The tolerances are copies of ``polyhedral``'s (numba freezes globals at compile time; a test
checks that they agree).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_FEAS = 1e-9
_DUAL = 1e-9
_PIV = 1e-9
_GMIN = 1e-12
_ANG = 1e-10
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi

OK, EMPTY, FAIL, RAY = 0, 1, 2, 3  #: ``contour`` status codes


@njit(cache=True)
def _pivot(M, r, q):  # type: ignore[no-untyped-def]
    nrow, ncol = M.shape
    piv = M[r, q]
    for j in range(ncol):
        M[r, j] /= piv
    for i in range(nrow):
        if i == r:
            continue
        f = M[i, q]
        if f != 0.0:
            for j in range(ncol):
                M[i, j] -= f * M[r, j]


@njit(cache=True)
def _ratio(M, nr, q, basis):  # type: ignore[no-untyped-def]
    """Harris two-pass ratio test as ``polyhedral._ratio``: the leaving row, -1 for a ray,
    -2 for only tiny pivots (ill-conditioned)."""
    last = M.shape[1] - 1
    big = 1.0
    for r in range(nr):
        a = M[r, q]
        if a > big:
            big = a
        if -a > big:
            big = -a
    tol = _PIV * big
    tmax = np.inf
    small = False
    for r in range(nr):
        a = M[r, q]
        if a > tol:
            b = M[r, last]
            t = ((b if b > 0.0 else 0.0) + 1e-11) / a
            if t < tmax:
                tmax = t
        elif a > 1e-14 * big:
            small = True
    if tmax == np.inf:
        return -2 if small else -1
    best = -1
    best_a = 0.0
    for r in range(nr):
        a = M[r, q]
        b = M[r, last]
        if a > tol and (b if b > 0.0 else 0.0) <= tmax * a:
            if a > best_a or (a == best_a and basis[r] < basis[best]):
                best = r
                best_a = a
    return best


@njit(cache=True)
def _simplex(M, nr, orow, ncols, basis, cap):  # type: ignore[no-untyped-def]
    """Maximise with reduced costs in row ``orow`` (Dantzig, Bland after ``cap // 2``).
    Returns (status, column): OK, FAIL, or RAY with the unbounded column."""
    for it in range(cap):
        q = -1
        if it < cap // 2:
            best = -np.inf
            for j in range(ncols):
                if M[orow, j] > best:
                    best = M[orow, j]
                    q = j
            if best <= _DUAL:
                return OK, -1
        else:
            for j in range(ncols):
                if M[orow, j] > _DUAL:
                    q = j
                    break
            if q < 0:
                return OK, -1
        r = _ratio(M, nr, q, basis)
        if r == -1:
            return RAY, q
        if r < 0:
            return FAIL, -1
        _pivot(M, r, q)
        basis[r] = q
    return FAIL, -1


@njit(cache=True)
def _refactor(A, C, basis, M):  # type: ignore[no-untyped-def]
    """Fresh tableau from ``A`` (Gaussian elimination with partial pivoting) into ``M``;
    False for a singular basis."""
    nr, m = A.shape
    Bm = np.empty((nr, nr))
    T = np.zeros((nr, m + 1))
    for i in range(nr):
        for j in range(nr):
            Bm[i, j] = A[i, basis[j]]
        for j in range(m):
            T[i, j] = A[i, j]
    T[2, m] = 1.0  # b = e_3
    for k in range(nr):
        p = k
        big = abs(Bm[k, k])
        for i in range(k + 1, nr):
            if abs(Bm[i, k]) > big:
                big = abs(Bm[i, k])
                p = i
        if big == 0.0:
            return False
        if p != k:
            for j in range(nr):
                Bm[k, j], Bm[p, j] = Bm[p, j], Bm[k, j]
            for j in range(m + 1):
                T[k, j], T[p, j] = T[p, j], T[k, j]
        for i in range(k + 1, nr):
            f = Bm[i, k] / Bm[k, k]
            if f != 0.0:
                for j in range(k, nr):
                    Bm[i, j] -= f * Bm[k, j]
                for j in range(m + 1):
                    T[i, j] -= f * T[k, j]
    for k in range(nr - 1, -1, -1):
        for j in range(m + 1):
            s = T[k, j]
            for i in range(k + 1, nr):
                s -= Bm[k, i] * T[i, j]
            T[k, j] = s / Bm[k, k]
    for i in range(nr):
        for j in range(m + 1):
            M[i, j] = T[i, j]
    for i in range(2):
        for j in range(m + 1):
            s = 0.0
            for r in range(nr):
                s += C[i, basis[r]] * T[r, j]
            M[nr + i, j] = (C[i, j] if j < m else 0.0) - s
        for r in range(nr):
            M[nr + i, basis[r]] = 0.0
    return True


@njit(cache=True)
def contour(A, C, bases, starts, ends, info):  # type: ignore[no-untyped-def]
    """Contour tracking of ``{C lam : A lam = b, lam >= 0}`` (normalised units).

    Writes the optimal bases in order (``bases[:K]``, rows of column indices) with their arcs
    ``[starts[i], ends[i]]`` of directions. Returns (status, K): OK; EMPTY (the polytope is
    empty); FAIL (use the fallback); RAY (``info[0]`` is an unbounded column of the basis
    ``info[1:]``, to be confirmed by the caller). ``bases`` needs ``60 + 20 m`` rows.
    """
    nr, m = A.shape
    w = m + nr
    cap = 60 + 20 * m
    M1 = np.zeros((nr + 3, w + 1))
    for i in range(nr):
        for j in range(m):
            M1[i, j] = A[i, j]
            M1[nr + 2, j] += A[i, j]
        M1[i, m + i] = 1.0
    M1[2, w] = 1.0  # b = e_3
    M1[nr + 2, w] = 1.0
    for i in range(2):
        for j in range(m):
            M1[nr + i, j] = C[i, j]
    basis = np.empty(nr, np.int64)
    for i in range(nr):
        basis[i] = m + i
    st, q = _simplex(M1, nr, nr + 2, m, basis, cap)
    if st != OK:
        return FAIL, 0
    infeas = M1[nr + 2, w]
    if infeas > 1e-7:
        return EMPTY, 0
    if infeas > 1e-11:
        return FAIL, 0
    for r in range(nr):  # drive zero-level artificials out
        if basis[r] < m:
            continue
        big = 1.0
        best = -1.0
        q = -1
        for j in range(m):
            v = abs(M1[r, j])
            if v > big:
                big = v
            for b in basis:
                if b == j:
                    v = 0.0
            if v > best:
                best = v
                q = j
        if best <= _PIV * big:
            return FAIL, 0
        _pivot(M1, r, q)
        basis[r] = q
    M = np.empty((nr + 2, m + 1))
    for i in range(nr + 2):
        for j in range(m):
            M[i, j] = M1[i, j]
        M[i, m] = M1[i, w]
    st, q = _simplex(M, nr, nr, m, basis, cap)
    if st == RAY:
        info[0] = q
        info[1:] = basis
        return RAY, 0
    if st != OK:
        return FAIL, 0

    theta = 0.0
    K = 0
    starts[0] = 0.0
    pivots = 0
    stalls = 0
    inf = np.inf
    basic = np.zeros(m)
    for r in range(nr):
        basic[basis[r]] = inf
    key = np.empty(m)
    R0 = np.empty(m)
    R1 = np.empty(m)
    elig = np.empty(m, np.int64)
    closed = False
    for _ in range(cap):
        c = math.cos(theta)
        s = math.sin(theta)
        q = 0
        kmin = inf
        for j in range(m):
            g0 = M[nr, j]
            g1 = M[nr + 1, j]
            r0 = -c * g0 - s * g1  # -d . g_j (reduced cost, negated)
            r1 = s * g0 - c * g1  # -d' . g_j
            R0[j] = r0
            R1[j] = r1
            kj = math.atan2(r1, r0) + basic[j]
            key[j] = kj
            if kj < kmin:
                kmin = kj
                q = j
        if abs(R0[q]) + abs(R1[q]) <= _GMIN:  # columns that do not move the CoM
            q = 0
            kmin = inf
            for j in range(m):
                if abs(R0[j]) + abs(R1[j]) <= _GMIN:
                    key[j] = inf
                if key[j] < kmin:
                    kmin = key[j]
                    q = j
        step = key[q] + _HALF_PI
        if step <= _ANG:
            ne = 0
            for j in range(m):
                if key[j] <= _ANG - _HALF_PI and abs(R0[j]) + abs(R1[j]) > _GMIN:
                    elig[ne] = j
                    ne += 1
            if ne == 0:
                return FAIL, 0
            q = elig[0]
            if ne > 1 and stalls < 2 * m:
                best_gain = -inf
                best_i = 0
                first_ray = -1
                r1min = inf
                r1min_i = 0
                for ii in range(ne):
                    e = elig[ii]
                    big = 1.0
                    for r in range(nr):
                        if abs(M[r, e]) > big:
                            big = abs(M[r, e])
                    thr = _PIV * big
                    t = inf
                    for r in range(nr):
                        a = M[r, e]
                        if a > thr:
                            rhs = M[r, m] if M[r, m] > 0.0 else 0.0
                            tt = rhs / a
                            if tt < t:
                                t = tt
                    if t == inf:
                        if first_ray < 0:
                            first_ray = ii
                        gain = 0.0 * -R1[e]
                    else:
                        gain = t * -R1[e]
                    if gain > best_gain:
                        best_gain = gain
                        best_i = ii
                    if R1[e] < r1min:
                        r1min = R1[e]
                        r1min_i = ii
                if best_gain > 0.0:
                    q = elig[best_i]
                elif first_ray >= 0:
                    q = elig[first_ray]  # a ray: confirmed below
                else:
                    q = elig[r1min_i]
                    stalls += 1
            else:
                stalls += 1
        else:
            stalls = 0
            bases[K, :] = basis
            K += 1
            if theta + step >= _TWO_PI:
                ends[K - 1] = _TWO_PI
                closed = True
                break
            theta += step
            ends[K - 1] = theta
            starts[K] = theta
        r = _ratio(M, nr, q, basis)
        if r == -1:
            info[0] = q
            info[1:] = basis
            return RAY, K
        if r < 0:
            return FAIL, K
        _pivot(M, r, q)
        basic[basis[r]] = 0.0
        basic[q] = inf
        basis[r] = q
        pivots += 1
        if pivots % 32 == 0:
            if not _refactor(A, C, basis, M):
                return FAIL, K
    if not closed:
        return FAIL, K
    return OK, K


# ------------------------------------------------------------------------------ point tests


@njit(cache=True)
def max_excess_below(n, c, px, py, tol, out):  # type: ignore[no-untyped-def]
    """``out[i] = max_j (n_j . p_i - c_j) <= tol``, stopping at the first edge that exceeds."""
    ne = len(c)
    for i in range(len(px)):
        x = px[i]
        y = py[i]
        inside = True
        for j in range(ne):
            if not n[j, 0] * x + n[j, 1] * y - c[j] <= tol:  # NaN points are outside
                inside = False
                break
        out[i] = inside


@njit(cache=True)
def _segment_d2(v, j, x, y):  # type: ignore[no-untyped-def]
    """Squared distance from (x, y) to the segment from vertex j to vertex j + 1 (cyclic)."""
    k = j + 1 if j + 1 < len(v) else 0
    ax = v[j, 0]
    ay = v[j, 1]
    ex = v[k, 0] - ax
    ey = v[k, 1] - ay
    dx = x - ax
    dy = y - ay
    t = (dx * ex + dy * ey) / (ex * ex + ey * ey)
    t = min(max(t, 0.0), 1.0)
    dx -= t * ex
    dy -= t * ey
    return dx * dx + dy * dy


@njit(cache=True)
def signed_distance(v, n, c, px, py, out):  # type: ignore[no-untyped-def]
    """Signed distance to a convex CCW polygon's boundary (positive inside).

    Inside: ``-max_j (n_j . p - c_j)``. Outside: the nearest boundary point lies on the
    segment of the edge whose line the point exceeds most (if it is a vertex, ``p - v`` is in
    that vertex's normal cone, and the largest excess is on an adjacent edge). Round-off can
    swap nearly equal excesses of nearly collinear edges, so when the second largest excess is
    within a round-off margin of the largest, every edge within that margin is measured and
    the smallest segment distance kept. A polygon that is not counter-clockwise (the argument
    does not hold) gets the minimum over all segments, as ``polygon``'s numpy path does.
    """
    ne = len(c)
    cmax = 0.0
    twice_area = 0.0
    for j in range(ne):
        cmax = max(cmax, abs(c[j]))
        k = j + 1 if j + 1 < ne else 0
        twice_area += v[j, 0] * v[k, 1] - v[k, 0] * v[j, 1]
    ccw = twice_area > 0.0
    for i in range(len(px)):
        x = px[i]
        y = py[i]
        smax = -np.inf
        s2 = -np.inf
        jmax = 0
        for j in range(ne):
            e = n[j, 0] * x + n[j, 1] * y - c[j]
            if e > smax:
                s2 = smax
                smax = e
                jmax = j
            elif e > s2:
                s2 = e
        if x != x or y != y:
            out[i] = np.nan
            continue
        if not smax > 0.0:
            out[i] = -smax
            continue
        margin = 1e-12 * (abs(x) + abs(y) + cmax)
        d2 = _segment_d2(v, jmax, x, y)
        if not ccw:
            for j in range(ne):
                d2 = min(d2, _segment_d2(v, j, x, y))
        elif s2 >= smax - margin:
            for j in range(ne):
                if j != jmax and n[j, 0] * x + n[j, 1] * y - c[j] >= smax - margin:
                    d2 = min(d2, _segment_d2(v, j, x, y))
        out[i] = -math.sqrt(d2)
