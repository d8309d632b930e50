"""Compiled (numba) kernels for the hot loops of ``polyhedral.py`` and ``geometry.py``.

Imported only through ``stability._numba.cache.kernels()`` (it imports numba, which is slow to
import). Every kernel mirrors a numpy reference path that stays in place and is used when numba
is missing:

- ``contour``: the whole contour-tracking loop of ``polyhedral._contour`` (two-phase
  simplex, the theta sweep, tie walks, Harris/Bland ratio test, periodic refactorisation) on
  dense small arrays, for any right-hand side ``b >= 0`` (``e_3``, or with force limits the
  limit rows' ``b``); ``certify`` re-checks its bases as ``polyhedral._certify`` does.
- ``tracked_polygon`` (4 rows, ``b = e_3``; the batch kernels call it) and
  ``tracked_polygon_rhs`` (any ``b``): contour, certificate and clean-up in one call.
- ``max_excess_below`` / ``signed_distance``: point-in-convex-polygon and signed distance to the
  boundary, one pass over the points.

The tolerances are copies of ``polyhedral``'s (numba freezes globals at compile time; a test
checks that they agree).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numba import njit

from stability._numba.linalg import small_solve as _small_solve

_FEAS = 1e-9
_DUAL = 1e-9
_PIV = 1e-9
_GMIN = 1e-12
_ANG = 1e-10
_CERT = 1e-9
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi

OK, EMPTY, FAIL, RAY = 0, 1, 2, 3  #: ``contour`` status codes


@njit(cache=True)
def _pivot(M, r, q):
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
def _ratio(M, nr, q, basis):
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
def _simplex(M, nr, orow, ncols, basis, cap):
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
def _refactor(A, C, b, basis, M):
    """Fresh tableau ``[B^-1 A | B^-1 b ; C - C_B B^-1 A | -C_B B^-1 b]`` into ``M``; False
    for a singular basis."""
    nr, m = A.shape
    Bm = np.empty((nr, nr))
    T = np.empty((nr, m + 1))
    for i in range(nr):
        for j in range(nr):
            Bm[i, j] = A[i, basis[j]]
        for j in range(m):
            T[i, j] = A[i, j]
        T[i, m] = b[i]
    if not _small_solve(Bm, T):
        return False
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
def _first_vertex(A, C, b, basis, cap):
    """Two-phase simplex to a vertex maximising x: returns (status, M, q) with ``M`` the
    phase-2 tableau ``[B^-1 A | B^-1 b ; CoM rows]`` (nr + 2, m + 1) and ``basis`` updated;
    status OK, EMPTY, FAIL or RAY (``q`` the unbounded column)."""
    nr, m = A.shape
    w = m + nr
    M1 = np.zeros((nr + 3, w + 1))
    for i in range(nr):
        for j in range(m):
            M1[i, j] = A[i, j]
            M1[nr + 2, j] += A[i, j]
        M1[i, m + i] = 1.0
    for i in range(nr):
        M1[i, w] = b[i]
        M1[nr + 2, w] += b[i]
    for i in range(2):
        for j in range(m):
            M1[nr + i, j] = C[i, j]
    for i in range(nr):
        basis[i] = m + i
    M = np.empty((nr + 2, m + 1))
    st, q = _simplex(M1, nr, nr + 2, m, basis, cap)
    if st != OK:
        return FAIL, M, q
    infeas = M1[nr + 2, w]
    if infeas > 1e-7:
        return EMPTY, M, q
    if infeas > 1e-11:
        return FAIL, M, q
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
            for bj in basis:
                if bj == j:
                    v = 0.0
            if v > best:
                best = v
                q = j
        if best <= _PIV * big:
            return FAIL, M, q
        _pivot(M1, r, q)
        basis[r] = q
    for i in range(nr + 2):
        for j in range(m):
            M[i, j] = M1[i, j]
        M[i, m] = M1[i, w]
    st, q = _simplex(M, nr, nr, m, basis, cap)
    return st, M, q


@njit(cache=True)
def _next_breakpoint(M, nr, m, theta, basic, key, R0, R1):
    """The entering column ``q`` and the angle ``step`` to the next breakpoint of the sweep
    at direction ``theta``; fills the reduced costs ``R0`` (-d . g_j), ``R1`` (-d' . g_j)
    and the sort ``key`` of every column (inf on basic ones)."""
    inf = np.inf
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
    return q, key[q] + _HALF_PI


@njit(cache=True)
def _tie_column(M, nr, m, key, R1, R0, elig, stalls):
    """At a tie (several optimal bases at this direction) the column that walks the face
    improving ``d'`` most (greatest improvement; Bland-like after ``2 m`` stalls). Returns
    ``(q, stalls)``; ``q = -1`` when no column is eligible (FAIL)."""
    inf = np.inf
    ne = 0
    for j in range(m):
        if key[j] <= _ANG - _HALF_PI and abs(R0[j]) + abs(R1[j]) > _GMIN:
            elig[ne] = j
            ne += 1
    if ne == 0:
        return -1, stalls
    q = elig[0]
    if not (ne > 1 and stalls < 2 * m):
        return q, stalls + 1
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
        return elig[best_i], stalls
    if first_ray >= 0:
        return elig[first_ray], stalls  # a ray: confirmed by the caller's ratio test
    return elig[r1min_i], stalls + 1


@njit(cache=True)
def contour(A, C, b, bases, starts, ends, info):
    """Contour tracking of ``{C lam : A lam = b, lam >= 0}`` (normalised units; ``b >= 0``,
    ``b = e_3`` without force limits).

    Writes the optimal bases in order (``bases[:K]``, rows of column indices) with their arcs
    ``[starts[i], ends[i]]`` of directions. Returns (status, K): OK; EMPTY (the polytope is
    empty); FAIL (use the fallback); RAY (``info[0]`` is an unbounded column of the basis
    ``info[1:]``, to be confirmed by the caller). ``bases`` needs ``60 + 20 m`` rows.
    Steps: ``_first_vertex`` (two-phase simplex), then the sweep of ``theta`` once around the
    circle, each step to ``_next_breakpoint`` or, on a tie, along ``_tie_column``.
    """
    nr, m = A.shape
    cap = 60 + 20 * m
    basis = np.empty(nr, np.int64)
    st, M, q = _first_vertex(A, C, b, basis, cap)
    if st == RAY:
        info[0] = q
        info[1:] = basis
        return RAY, 0
    if st != OK:
        return st if st == EMPTY else FAIL, 0

    theta = 0.0
    K = 0
    starts[0] = 0.0
    pivots = 0
    stalls = 0
    basic = np.zeros(m)
    for r in range(nr):
        basic[basis[r]] = np.inf
    key = np.empty(m)
    R0 = np.empty(m)
    R1 = np.empty(m)
    elig = np.empty(m, np.int64)
    closed = False
    for _ in range(cap):
        q, step = _next_breakpoint(M, nr, m, theta, basic, key, R0, R1)
        if step <= _ANG:
            q, stalls = _tie_column(M, nr, m, key, R1, R0, elig, stalls)
            if q < 0:
                return FAIL, 0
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
        basic[q] = np.inf
        basis[r] = q
        pivots += 1
        if pivots % 32 == 0:
            if not _refactor(A, C, b, basis, M):
                return FAIL, K
    if not closed:
        return FAIL, K
    return OK, K


@njit(cache=True)
def certify(A, C, b, bases, K, starts, ends, pts):
    """``polyhedral._certify`` compiled: re-solve every basis from ``A``; each must be primal
    feasible and optimal over its arc of directions ``[starts[i], ends[i]]`` (checked at 5
    directions; the arcs must tile ``[0, 2 pi]``). Per basis ``B``: ``lam = B^-1 b`` and the
    duals ``Y = B^-T C_B^T``, so the CoM displacement per unit of column ``j`` is
    ``g_j = C_j - Y^T A_j``. Writes the basic solutions' CoM points into ``pts[:K]``; returns
    False if any check fails."""
    nr, m = A.shape
    if K < 1 or ends[K - 1] != _TWO_PI or starts[0] != 0.0:
        return False
    for i in range(K):
        if ends[i] < starts[i] or (i > 0 and starts[i] != ends[i - 1]):
            return False
    Bm = np.empty((nr, nr))
    lam = np.empty((nr, 1))
    Y = np.empty((nr, 2))
    cs = np.empty(5)
    sn = np.empty(5)
    bmax = 1.0  # the equilibrium residual's scale: 1 without limits (b = e_3)
    for i in range(nr):
        bmax = max(bmax, abs(b[i]))
    for kb in range(K):
        basis = bases[kb]
        for i in range(nr):
            for r in range(nr):
                Bm[i, r] = A[i, basis[r]]
            lam[i, 0] = b[i]
        if not _small_solve(Bm, lam):
            return False
        for r in range(nr):  # B^T (rows: basic columns)
            for i in range(nr):
                Bm[r, i] = A[i, basis[r]]
            Y[r, 0] = C[0, basis[r]]
            Y[r, 1] = C[1, basis[r]]
        if not _small_solve(Bm, Y):
            return False
        lmax = 0.0
        lmin = np.inf
        for r in range(nr):
            lmax = max(lmax, abs(lam[r, 0]))
            lmin = min(lmin, lam[r, 0])
        if lmin < -_FEAS * (1.0 + lmax):
            return False
        for i in range(nr):
            s = -b[i]
            for r in range(nr):
                s += A[i, basis[r]] * lam[r, 0]
            if abs(s) > 1e-9 * bmax:
                return False
        for i in range(2):
            s = 0.0
            for r in range(nr):
                s += C[i, basis[r]] * lam[r, 0]
            pts[kb, i] = s
        t0 = starts[kb]
        dt = ends[kb] - t0
        for f in range(5):
            th = t0 + dt * (0.25 * f)
            cs[f] = math.cos(th)
            sn[f] = math.sin(th)
        for j in range(m):
            g0 = C[0, j]
            g1 = C[1, j]
            for i in range(nr):
                g0 -= Y[i, 0] * A[i, j]
                g1 -= Y[i, 1] * A[i, j]
            for f in range(5):
                if cs[f] * g0 + sn[f] * g1 > _CERT:
                    return False
    return True


@njit(cache=True)
def clean(pts, eps, out):
    """``polyhedral._clean`` compiled: drop repeated and collinear points of a closed CCW
    sequence; writes the polygon into ``out`` and returns its vertex count."""
    n = len(pts)
    mg = np.empty((n, 2))
    nm = 0
    for i in range(n):
        x = pts[i, 0]
        y = pts[i, 1]
        if nm == 0 or max(abs(x - mg[nm - 1, 0]), abs(y - mg[nm - 1, 1])) > eps:
            mg[nm, 0] = x
            mg[nm, 1] = y
            nm += 1
    while nm > 1 and max(abs(mg[0, 0] - mg[nm - 1, 0]), abs(mg[0, 1] - mg[nm - 1, 1])) <= eps:
        nm -= 1
    if nm <= 2:
        out[:nm] = mg[:nm]
        return nm
    i0 = 0
    for i in range(1, nm):
        if mg[i, 0] < mg[i0, 0] or (mg[i, 0] == mg[i0, 0] and mg[i, 1] < mg[i0, 1]):
            i0 = i
    hull = np.empty((nm + 1, 2))
    nh = 0
    for ii in range(nm + 1):
        qi = (i0 + ii) % nm
        qx = mg[qi, 0]
        qy = mg[qi, 1]
        while nh >= 2:
            ax = hull[nh - 2, 0]
            ay = hull[nh - 2, 1]
            ux = qx - ax
            uy = qy - ay
            cr = ux * (hull[nh - 1, 1] - ay) - uy * (hull[nh - 1, 0] - ax)
            if cr < -eps * math.hypot(ux, uy):
                break
            nh -= 1
        hull[nh, 0] = qx
        hull[nh, 1] = qy
        nh += 1
    nh -= 1  # the closing copy of the start
    if nh >= 3:
        out[:nh] = hull[:nh]
        return nh
    far = 0
    dbest = -1.0
    for i in range(nm):
        d = (mg[i, 0] - mg[0, 0]) ** 2 + (mg[i, 1] - mg[0, 1]) ** 2
        if d > dbest:
            dbest = d
            far = i
    other = 0
    dbest = -1.0
    for i in range(nm):
        d = (mg[i, 0] - mg[far, 0]) ** 2 + (mg[i, 1] - mg[far, 1]) ** 2
        if d > dbest:
            dbest = d
            other = i
    out[0] = mg[far]
    out[1] = mg[other]
    return 2


@njit(cache=True)
def hull_keeps(verts, nv, support, ns):
    """``polyhedral._check_hull`` compiled: True if the polygon contains every support point
    to 1e-9 (always True for fewer than 3 vertices)."""
    if nv < 3 or ns == 0:
        return True
    for j in range(nv):
        k = j + 1 if j + 1 < nv else 0
        ex = verts[k, 0] - verts[j, 0]
        ey = verts[k, 1] - verts[j, 1]
        h = math.hypot(ex, ey)
        nx = ey / h
        ny = -ex / h
        cj = nx * verts[j, 0] + ny * verts[j, 1]
        for i in range(ns):
            if support[i, 0] * nx + support[i, 1] * ny - cj > 1e-9:
                return False
    return True


@njit(cache=True)
def tracked_polygon(A, C, bases, starts, ends, info, out):
    """``tracked_polygon_rhs`` without force limits (``b = e_3``, 4 rows)."""
    b = np.zeros(A.shape[0])
    b[2] = 1.0
    return tracked_polygon_rhs(A, C, b, bases, starts, ends, info, out)


@njit(cache=True)
def tracked_polygon_rhs(A, C, b, bases, starts, ends, info, out):
    """``contour``, ``certify``, ``clean`` and ``hull_keeps`` of ``{C lam : A lam = b, lam >=
    0}`` in one call (``b >= 0``; force limits add rows and slack columns). Returns (status,
    vertex count) with the polygon in ``out``; a failed certificate or clean-up is FAIL."""
    st, K = contour(A, C, b, bases, starts, ends, info)
    if st != OK:
        return st, 0
    pts = np.empty((K, 2))
    if not certify(A, C, b, bases, K, starts, ends, pts):
        return FAIL, 0
    nv = clean(pts, 1e-9, out)
    if not hull_keeps(out, nv, pts, K):
        return FAIL, 0
    return OK, nv


# ------------------------------------------------------------------------------ point tests


@njit(cache=True)
def max_excess_below(n, c, px, py, tol, out):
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
def _segment_d2(v, j, x, y):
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
def signed_distance(v, n, c, px, py, out):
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


# Before any kernel of this package runs: drop cached kernels built from other sources (numba
# checks a cached function against its own file only; see _jit.sync_cache).
from stability._numba.cache import sync_cache  # noqa: E402

sync_cache(sys.modules[__name__])
