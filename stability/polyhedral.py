"""Exact projection of the pyramid-equilibrium polytope onto the CoM plane (docs/math.md §10, §11).

With every cone replaced by an ``edges``-sided pyramid (``cones.py``), forces are
``f = W lam`` with ``lam >= 0`` and the feasible CoM region is the polygon

    { C lam : A lam = b, lam >= 0 },   A = H W (4 x m),  C = L W (2 x m),  b = (0, 0, 1, 0).

It is computed vertex for vertex by contour tracking (Ponce et al.), a parametric simplex on the
4-row standard-form LP ``max d(theta) . C lam``: one optimal basis is found with a small two-phase
simplex, then ``theta`` turns once around the circle. The reduced costs of the direction ``d`` are
``d . g_j`` with ``g_j`` the CoM displacement per unit of the non-basic column ``j``; the next
breakpoint is the first ``theta`` at which some ``d(theta) . g_j`` turns positive, and each pivot
there moves to the next polygon vertex. Ties (flat ground is highly degenerate) are resolved by a
simplex on the optimal face with the rotated objective ``d'(theta)`` and Bland's rule.

The result is then certified independently of the pivoting: each basis is re-solved from ``A``
and must be primal feasible and dual feasible (optimal) over its whole arc of directions, which
proves that the polygon's support function equals the polytope's. If that check or anything
else fails, an incremental projection with scipy's HiGHS LPs is used instead, so a wrong region
is never returned. Contacts with force limits (weight-scaled ``A f <= b``, docs/math.md §15) add
rows with slack columns (``b`` the right-hand side instead of ``e_3``); that larger LP is tracked
the same way (compiled or numpy), with the same certificate and the HiGHS fallback. All
tolerances are relative: positions are centred and divided by the stance size before solving.

The pivoting, the certificate and the clean-up run in one compiled call
(``_numba/polyhedral.py``, numba, imported on first use) when numba is available; the numpy
functions below are the same algorithm and are used otherwise (``CRAWLSTANCE_NO_NUMBA=1`` or
``USE_KERNEL = False``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from stability import geometry as polygon
from stability._numba import cache as _jit
from stability.cones import check_edges, generators, halfspace_rows, stacked_from_generators
from stability.contact import Contact, FloatArray, check_not_collinear, contact_arrays
from stability.errors import InputError
from stability.force_limits import has_limits, limit_rows
from stability.region import FeasibleRegion, empty_region

_B = np.array([0.0, 0.0, 1.0, 0.0])
_FEAS = 1e-9  #: primal feasibility (b has unit scale)
_DUAL = 1e-9  #: reduced-cost tie tolerance (normalised CoM units)
_CERT = 1e-9  #: certificate tolerance on reduced costs (normalised units)
_PIV = 1e-9  #: smallest pivot, relative to the column's largest entry
_GMIN = 1e-12  #: a column whose CoM displacement is below this does not move the CoM
_HIGHS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
_ANG = 1e-10  #: breakpoints closer than this (radians) are ties
_TWO_PI = 2.0 * math.pi
_FIVE = np.linspace(0.0, 1.0, 5)
#: How often each path ran (for tests and benchmarks): contour tracking or the HiGHS fallback.
STATS = {"fast": 0, "fallback": 0, "limits": 0}
#: Contour tracking, certificate and clean-up in the compiled kernel (``_numba/polyhedral.py``)
#: when numba is available; False forces the numpy path (tests compare the two).
USE_KERNEL = True


class _Fail(Exception):
    """The fast path could not produce a certified polygon: use the fallback."""


class _Ray(Exception):
    """The simplex found an improving column without a blocking row."""

    def __init__(self, column: int) -> None:
        super().__init__(column)
        self.column = column


class UnboundedRegion(Exception):
    """The projection is unbounded (some pyramid contains a horizontal or downward ray)."""


def polyhedral_region(
    contacts: Sequence[Contact],
    edges: int = 8,
    outer: bool = False,
    *,
    fast: bool = True,
) -> FeasibleRegion:
    """Feasible CoM region with every friction cone replaced by an ``edges``-sided pyramid.

    Args:
        contacts: k >= 1 validated contacts (world frame, metres; ``feasible_region``
            validates user input).
        edges: pyramid sides, an integer >= 3.
        outer: False for the inscribed pyramids (the region lies inside the true region), True
            for the circumscribed ones (the true region lies inside).
        fast: use contour tracking (default); False forces the incremental HiGHS projection.

    Returns:
        The exact projection of the pyramid polytope: a CCW polygon (metres, world frame), a
        segment, a point or empty. ``method`` is ``"polyhedral"`` or ``"outer"``.

    Raises:
        InputError: edges < 3 or not an integer; 3+ contacts whose horizontal projections are
            collinear or coincide; an unbounded projection (a pyramid contains a horizontal or
            downward ray, for example a steep or overhanging contact with large friction).
    """
    t0 = time.perf_counter()
    n = check_edges(edges)
    cs = list(contacts)
    if not cs:
        raise InputError("contacts: need at least one contact, got none")
    method = "outer" if outer else "polyhedral"
    p, _, _ = contact_arrays(cs)
    limited = has_limits(cs)
    if len(cs) == 1:
        # One contact must carry f = e alone (zero horizontal force, unit vertical force).
        fl = cs[0].force_limits
        holds = _in_pyramid(cs[0], n, outer) and (fl is None or fl.holds([0.0, 0.0, 1.0]))
        point = p[:1, :2].copy() if holds else np.zeros((0, 2))
        return FeasibleRegion(point, method, 0.0, time.perf_counter() - t0, edges=n)
    if not _clearly_not_collinear(p):
        check_not_collinear(cs, f"{method} region")  # raises, with the shared message

    # Normalise: centre the positions and divide by the stance size. For any equilibrium,
    # x~ = S x~' + centre_xy (sum f~ = 0 and sum f^z = 1), so the polygon maps back exactly.
    centre = p.mean(axis=0)
    scale = float(np.max(np.ptp(p, axis=0)))
    gens = generators(cs, n, outer)
    A, C = stacked_from_generators((p - centre) / scale, gens)

    verts: FloatArray | None = None
    try:
        if limited:
            # Force limits (weight-scaled): slack columns s >= 0 with lim W lam + s = b, the
            # same certified contour tracking on the larger LP, HiGHS when it cannot certify.
            A, C, b = _with_limits(cs, gens, A, C)
            try:
                if not fast:
                    raise _Fail("fast=False")
                verts = _tracked_polygon(A, C, b)
                STATS["limits"] += 1
            except _Fail:
                verts = _incremental(A, C, b=b)
                STATS["fallback"] += 1
        elif fast:
            try:
                verts = _tracked_polygon(A, C)
                STATS["fast"] += 1
            except _Fail:
                verts = None
        if verts is None:
            verts = _incremental(A, C)
            STATS["fallback"] += 1
    except UnboundedRegion:
        raise _unbounded(cs, gens, method) from None
    if len(verts) == 0:
        return empty_region(method, 0.0, time.perf_counter() - t0)
    world = verts * scale + centre[:2]
    return FeasibleRegion(world, method, 0.0, time.perf_counter() - t0, edges=n)


def _with_limits(
    cs: Sequence[Contact], gens: FloatArray, A: FloatArray, C: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The standard-form LP data with every contact's force limits ``A_i f_i <= b_i``
    (weight-scaled; ``f_i = gens_i lam_i``) as rows with slack columns: ``(A', C', b')``."""
    k, _, n = gens.shape
    lim_A, lim_b = limit_rows(cs)  # (r, 3k)
    r = len(lim_b)
    W = np.zeros((3 * k, k * n))
    for i in range(k):
        W[3 * i : 3 * i + 3, i * n : (i + 1) * n] = gens[i]
    A2 = np.zeros((4 + r, k * n + r))
    A2[:4, : k * n] = A
    A2[4:, : k * n] = lim_A @ W
    A2[4:, k * n :] = np.eye(r)
    C2 = np.zeros((2, k * n + r))
    C2[:, : k * n] = C
    b2 = np.concatenate((_B, lim_b))
    neg = b2 < 0.0  # the simplex's phase 1 starts from b >= 0: flip those equations
    A2[neg] *= -1.0
    b2[neg] *= -1.0
    return A2, C2, b2


def _clearly_not_collinear(p: FloatArray) -> bool:
    """Cheap pre-test (plain Python) for 3+ contacts far from collinear: the small eigenvalue of
    the horizontal scatter matrix is above 1e-10 of the large one. Anything closer goes to
    ``contact.check_not_collinear`` (threshold 1e-18 on the same ratio), which decides."""
    k = len(p)
    if k < 3:
        return False
    xs, ys = p[:, 0].tolist(), p[:, 1].tolist()
    mx, my = sum(xs) / k, sum(ys) / k
    sxx = sum((x - mx) ** 2 for x in xs)
    syy = sum((y - my) ** 2 for y in ys)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True))
    tr = sxx + syy
    det = sxx * syy - sxy * sxy
    if tr <= 0.0 or det <= 0.0:
        return False
    big = 0.5 * (tr + math.sqrt(max(tr * tr - 4.0 * det, 0.0)))
    return det / big > 1e-10 * big


def _in_pyramid(contact: Contact, edges: int, outer: bool) -> bool:
    rows = halfspace_rows(contact, edges, outer)
    e = np.array([0.0, 0.0, 1.0])
    return bool(np.all(rows @ e <= 1e-12 * np.linalg.norm(rows, axis=1)))


def _unbounded(cs: list[Contact], gens: FloatArray, method: str) -> InputError:
    low = [c.name or str(i) for i, c in enumerate(cs) if np.min(gens[i, 2]) <= 0.0]
    which = ""
    if low:
        which = f" (contacts {', '.join(low)} have pyramid edges pointing sideways or down)"
    return InputError(
        f"{method} region: the projection is unbounded: a pyramid contains a horizontal or "
        f"downward ray{which}"
    )


# --------------------------------------------------------------------------- contour tracking


def _pivot(M: FloatArray, r: int, q: int) -> None:
    row = M[r]
    row /= row[q]  # exact 1.0 at q, so column q becomes an exact unit vector below
    col = M[:, q].copy()
    col[r] = 0.0
    M -= np.multiply.outer(col, row)


def _ratio(M: FloatArray, nr: int, q: int, basis: list[int], bland: bool) -> int:
    """Leaving row for entering column ``q``; -1 when the column is an unbounded ray.

    Harris's two-pass rule: among the rows whose ratio is within a tiny relaxation of the
    minimum, the largest pivot wins (ill-conditioned bases ruin the certificate); equal pivots
    go to the smallest basic index (Bland). ``bland`` is kept for the callers.
    """
    col = M[:nr, q].tolist()
    rhs = M[:nr, -1].tolist()
    big = max(1.0, max(col), -min(col))
    tol = _PIV * big
    tmax = math.inf
    small = False
    for a, b in zip(col, rhs, strict=True):
        if a > tol:
            t = ((b if b > 0.0 else 0.0) + 1e-11) / a
            if t < tmax:
                tmax = t
        elif a > 1e-14 * big:
            small = True
    if tmax == math.inf:
        if small:
            raise _Fail("only tiny pivots: unbounded or ill-conditioned")
        return -1
    best, best_a = -1, 0.0
    for r in range(nr):
        a = col[r]
        if a > tol and (rhs[r] if rhs[r] > 0.0 else 0.0) <= tmax * a:
            if a > best_a or (a == best_a and basis[r] < basis[best]):
                best, best_a = r, a
    return best


def _confirm_ray(A: FloatArray, C: FloatArray, basis: list[int], q: int) -> None:
    """The tableau says column ``q`` is an unbounded ray: confirm it from the original matrices
    (raise ``UnboundedRegion``) or blame round-off in an ill-conditioned basis (``_Fail``)."""
    if q in basis:
        raise _Fail("ray check: entering column is basic")
    try:
        d = -np.linalg.solve(A[:, basis], A[:, q])
    except np.linalg.LinAlgError:
        raise _Fail("ray check: singular basis") from None
    resid = float(np.abs(A[:, basis] @ d + A[:, q]).max())
    move = C[:, q] + C[:, basis] @ d
    if d.min() >= -1e-12 and resid <= 1e-12 and float(np.abs(move).max()) > 1e-9:
        raise UnboundedRegion
    raise _Fail("ray check failed: ill-conditioned basis")


def _simplex(
    M: FloatArray, nr: int, obj: FloatArray, ncols: int, basis: list[int], cap: int
) -> None:
    """Maximise the objective whose reduced costs are the row view ``obj`` (Dantzig's rule,
    Bland's after ``cap // 2`` pivots)."""
    for it in range(cap):
        red = obj[:ncols]
        if it < cap // 2:
            q = int(red.argmax())
            if red[q] <= _DUAL:
                return
            bland = False
        else:
            cand = np.flatnonzero(red > _DUAL)
            if len(cand) == 0:
                return
            q, bland = int(cand[0]), True
        r = _ratio(M, nr, q, basis, bland)
        if r < 0:
            raise _Ray(q)
        _pivot(M, r, q)
        basis[r] = q
    raise _Fail("simplex did not converge")


def _refactor(A: FloatArray, C: FloatArray, basis: list[int], b: FloatArray = _B) -> FloatArray:
    """Fresh tableau ``[B^-1 A | B^-1 b ; C - C_B B^-1 A | -C_B B^-1 b]``."""
    nr, m = A.shape
    try:
        top = np.linalg.solve(A[:, basis], np.column_stack((A, b)))
    except np.linalg.LinAlgError:
        raise _Fail("singular basis") from None
    M = np.empty((nr + 2, m + 1))
    M[:nr] = top
    M[nr:] = -(C[:, basis] @ top)
    M[nr:, :m] += C
    M[nr:, basis] = 0.0
    return M


def _tracked_polygon(A: FloatArray, C: FloatArray, b: FloatArray = _B) -> FloatArray:
    """The certified, cleaned polygon (normalised units, CCW) of ``{C lam : A lam = b, lam >=
    0}`` (``b >= 0``) by contour tracking; (0, 2) when the polytope is empty. In one compiled
    call (``_numba/polyhedral.tracked_polygon_rhs``: the same pivoting rules, certificate and
    clean-up as below) when numba is available, else with numpy. Raises ``_Fail`` (use the
    fallback) or ``UnboundedRegion``."""
    k = _jit.kernels() if USE_KERNEL else None
    if k is None:
        support = _contour(A, C, b)
        verts = _clean(support)
        _check_hull(verts, support)
        return verts
    A = np.ascontiguousarray(A, dtype=float)
    C = np.ascontiguousarray(C, dtype=float)
    nr, m = A.shape
    cap = 60 + 20 * m
    bases = np.empty((cap, nr), dtype=np.int64)
    starts = np.empty(cap + 1)
    ends = np.empty(cap)
    info = np.empty(nr + 1, dtype=np.int64)
    out = np.empty((cap, 2))
    b = np.ascontiguousarray(b, dtype=float)
    status, nv = k.tracked_polygon_rhs(A, C, b, bases, starts, ends, info, out)
    if status == k.EMPTY:
        return np.zeros((0, 2))
    if status == k.RAY:
        _confirm_ray(A, C, info[1:].tolist(), int(info[0]))
    if status != k.OK:
        raise _Fail("contour kernel: no certified polygon")
    return out[:nv].copy()


def _contour(A: FloatArray, C: FloatArray, b: FloatArray = _B) -> FloatArray:
    """Polygon vertices (normalised units, CCW, possibly repeated) by contour tracking;
    an empty (0, 2) array when the polytope is empty (numpy path, the reference of
    ``_numba/polyhedral.contour``)."""
    nr, m = A.shape
    w = m + nr
    # Phase 1 tableau: constraints, the two CoM rows, the phase-1 row; artificial columns m..w-1.
    M = np.zeros((nr + 3, w + 1))
    M[:nr, :m] = A
    M[:nr, m:w] = np.eye(nr)
    M[:nr, w] = b
    M[nr : nr + 2, :m] = C
    M[nr + 2, :m] = A.sum(axis=0)
    M[nr + 2, w] = b.sum()
    basis = list(range(m, w))
    cap = 60 + 20 * m
    try:
        _simplex(M, nr, M[nr + 2], m, basis, cap)  # maximise -(sum of artificials)
    except _Ray:
        raise _Fail("phase 1 unbounded") from None  # impossible in exact arithmetic
    infeas = float(M[nr + 2, w])
    if infeas > 1e-7:
        return np.zeros((0, 2))
    if infeas > 1e-11:
        raise _Fail("phase 1 ambiguous")  # let HiGHS decide near-empty cases
    for r in range(nr):  # drive zero-level artificials out (A has full row rank for k >= 2)
        if basis[r] < m:
            continue
        row = np.abs(M[r, :m])
        row[[b for b in basis if b < m]] = 0.0
        q = int(row.argmax())
        if row[q] <= _PIV * max(1.0, float(np.abs(M[r, :m]).max())):
            raise _Fail("rank-deficient equilibrium matrix")
        _pivot(M, r, q)
        basis[r] = q
    M = M[: nr + 2, [*range(m), w]]  # drop the artificials and the phase-1 row
    try:
        _simplex(M, nr, M[nr], m, basis, cap)  # a vertex maximising x
    except _Ray as ray:
        _confirm_ray(A, C, basis, ray.column)

    theta = 0.0
    bases: list[list[int]] = []
    starts: list[float] = [0.0]
    ends: list[float] = []
    pivots = 0
    stalls = 0  # consecutive tie pivots without progress
    half_pi = 0.5 * math.pi
    inf = math.inf
    G = M[nr:, :m]  # CoM displacement g_j per unit of column j (a view into the tableau)
    R2 = np.empty((2, 2))
    # inf on basic columns (their g_j is exactly 0), kept up to date by the pivots below.
    basic = np.zeros(m)
    basic[basis] = inf
    for _ in range(cap):
        c, s = math.cos(theta), math.sin(theta)
        R2[0, 0], R2[0, 1], R2[1, 0], R2[1, 1] = -c, -s, s, -c
        RG = R2 @ G  # rows: -d . g_j (d = (cos, sin): reduced costs), -d' . g_j (d' = d + 90 deg)
        # key_j - pi/2 = angle(-g_j) - theta + pi/2 is the CCW angle from d to where d . g_j
        # turns positive; it is continuous over the candidates (its branch cut is at g_j = +d).
        key = np.arctan2(RG[1], RG[0])
        key += basic
        q = int(key.argmin())
        if abs(RG[0, q]) + abs(RG[1, q]) <= _GMIN:  # columns that do not move the CoM
            np.putmask(key, np.abs(RG).sum(axis=0) <= _GMIN, inf)
            q = int(key.argmin())
        step = float(key[q]) + half_pi
        if step <= _ANG:
            # Tie: several bases are optimal at this direction (a face of the polytope, often
            # many vertices mapping onto one polygon edge). Walk the face improving d' with the
            # greatest-improvement rule; Bland's rule after many degenerate steps (no cycling).
            moving = np.abs(RG).sum(axis=0) > _GMIN
            elig = np.flatnonzero((key <= _ANG - half_pi) & moving)
            q = int(elig[0])
            if len(elig) > 1 and stalls < 2 * m:
                T = M[:nr, elig]
                pos = T > _PIV * np.maximum(1.0, np.abs(T).max(axis=0))
                rhs = np.maximum(M[:nr, -1:], 0.0)
                t = np.where(pos, rhs / np.where(pos, T, 1.0), inf).min(axis=0)
                gain = np.where(np.isfinite(t), t, 0.0) * -RG[1, elig]
                best = int(gain.argmax())
                if gain[best] > 0.0:
                    q = int(elig[best])
                elif not np.all(np.isfinite(t)):
                    q = int(elig[int(np.argmin(np.isfinite(t)))])  # a ray: confirm it below
                else:
                    q = int(elig[int(RG[1, elig].argmin())])
                    stalls += 1
            else:
                stalls += 1
        else:
            stalls = 0
            bases.append(basis.copy())
            if theta + step >= _TWO_PI:
                ends.append(_TWO_PI)
                break
            theta += step
            ends.append(theta)
            starts.append(theta)
        r = _ratio(M, nr, q, basis, bland=True)
        if r < 0:
            _confirm_ray(A, C, basis, q)
        _pivot(M, r, q)
        basic[basis[r]] = 0.0
        basic[q] = inf
        basis[r] = q
        pivots += 1
        if pivots % 32 == 0:
            M = _refactor(A, C, basis, b)
            G = M[nr:, :m]
    else:
        raise _Fail("contour tracking did not close")
    return _certify(A, C, np.array(bases), np.array(starts), np.array(ends), b)


def _certify(
    A: FloatArray,
    C: FloatArray,
    bases: Any,
    starts: FloatArray,
    ends: FloatArray,
    b: FloatArray = _B,
) -> FloatArray:
    """Re-solve every basis from scratch; each must be primal feasible and optimal over its
    arc ``[start, end]`` of directions (checked at 5 directions, sub-arcs <= pi/2: optimality
    is a convex cone of directions). Returns the basic solutions' CoM points."""
    if not (ends[-1] == _TWO_PI and np.all(starts[1:] == ends[:-1]) and np.all(ends >= starts)):
        raise _Fail("certificate: arcs do not cover the circle")
    AB = A[:, bases].transpose(1, 0, 2)  # (K, nr, nr)
    try:
        inv = np.linalg.inv(AB)
    except np.linalg.LinAlgError:
        raise _Fail("certificate: singular basis") from None
    lam = inv[:, :, 2] if b is _B else (inv @ b)  # B^-1 b (b = e_3 without limits)
    if lam.min() < -_FEAS * (1.0 + np.abs(lam).max()):
        raise _Fail("certificate: infeasible basis")
    if np.abs((AB @ lam[:, :, None])[:, :, 0] - b).max() > 1e-9 * (1.0 + np.abs(b).max()):
        raise _Fail("certificate: equilibrium residual")
    CB = C[:, bases].transpose(1, 0, 2)  # (K, 2, nr)
    pts = (CB @ lam[:, :, None])[:, :, 0]
    G = C - (CB @ inv) @ A  # (K, 2, m): CoM displacement per unit of each column
    th = starts[:, None] + (ends - starts)[:, None] * _FIVE
    red = np.cos(th)[:, :, None] * G[:, None, 0, :] + np.sin(th)[:, :, None] * G[:, None, 1, :]
    # Absolute (normalised units): for any feasible lam, d.C lam <= d.x_B + max(red) * sum(lam).
    if red.max() > _CERT:
        raise _Fail("certificate: basis not optimal on its arc")
    return pts


def _check_hull(verts: FloatArray, support: FloatArray) -> None:
    """The cleaned polygon must still contain every certified support point (to 1e-9)."""
    if len(verts) < 3 or len(support) == 0:
        return
    e = np.roll(verts, -1, axis=0) - verts
    n = np.column_stack((e[:, 1], -e[:, 0])) / np.hypot(e[:, 0], e[:, 1])[:, None]
    excess = support @ n.T - (n * verts).sum(axis=1)
    if excess.max() > 1e-9:
        raise _Fail("vertex clean-up lost a support point")


def _clean(pts: FloatArray, eps: float = 1e-9) -> FloatArray:
    """Drop repeated and collinear points of a closed CCW sequence of support points (plain
    Python: a few dozen points). Normalised units, so ``eps`` is relative to the stance size;
    it is the accuracy of the certified points, far above their round-off."""
    merged: list[list[float]] = []
    for q in pts.tolist():
        if not merged or max(abs(q[0] - merged[-1][0]), abs(q[1] - merged[-1][1])) > eps:
            merged.append(q)
    while len(merged) > 1 and max(abs(merged[0][i] - merged[-1][i]) for i in (0, 1)) <= eps:
        merged.pop()
    if len(merged) <= 2:
        return np.array(merged).reshape(-1, 2)
    # Start at the lowest-leftmost point (always a vertex), then one stack sweep around.
    i0 = min(range(len(merged)), key=lambda i: (merged[i][0], merged[i][1]))
    seq = merged[i0:] + merged[:i0]
    hull: list[list[float]] = []
    for q in [*seq, seq[0]]:
        while len(hull) >= 2:
            a, b = hull[-2], hull[-1]
            ux, uy = q[0] - a[0], q[1] - a[1]
            # b stays only if it sticks out of the chord a-q (to the right, CCW) by > eps.
            if ux * (b[1] - a[1]) - uy * (b[0] - a[0]) < -eps * math.hypot(ux, uy):
                break
            hull.pop()
        hull.append(q)
    hull.pop()  # the closing copy of the start
    if len(hull) >= 3:
        return np.array(hull)
    # A segment (k = 2 or a degenerate region): its two extreme points.
    far = max(merged, key=lambda q: (q[0] - merged[0][0]) ** 2 + (q[1] - merged[0][1]) ** 2)
    other = max(merged, key=lambda q: (q[0] - far[0]) ** 2 + (q[1] - far[1]) ** 2)
    return np.array([far, other])


# ------------------------------------------------------------------- fallback: HiGHS LPs


def _incremental(A: FloatArray, C: FloatArray, tol: float = 1e-9, b: FloatArray = _B) -> FloatArray:
    """Incremental projection (docs/math.md §11) with scipy HiGHS LPs of ``{C lam : A lam = b,
    lam >= 0}``, normalised units; (0, 2) if empty. Slower (about 2 ms per LP) but independent
    of the pivoting code above."""
    from scipy.optimize import linprog  # loaded on first use

    m = A.shape[1]

    def support(d: FloatArray) -> FloatArray | None:
        res = linprog(-(d @ C), A_eq=A, b_eq=b, bounds=(0, None), method="highs", options=_HIGHS)
        if res.status == 2:
            return None
        if res.status == 3:
            raise UnboundedRegion
        if res.status != 0:
            raise RuntimeError(f"polyhedral fallback LP failed: {res.message}")
        lam = np.asarray(res.x)
        # Polish: re-solve the equalities on the LP's support so the point is exactly feasible.
        supp = np.flatnonzero(lam > 1e-10 * max(1.0, float(lam.max())))
        if 0 < len(supp) <= A.shape[0]:
            ls, *_ = np.linalg.lstsq(A[:, supp], b, rcond=None)
            if np.all(ls >= 0) and np.max(np.abs(A[:, supp] @ ls - b)) < 1e-12:
                lam = np.zeros(m)
                lam[supp] = ls
        return np.asarray(C @ lam)

    pts: list[FloatArray] = []
    for a in (0.0, 2 * np.pi / 3, 4 * np.pi / 3):
        x = support(np.array([np.cos(a), np.sin(a)]))
        if x is None:
            return np.zeros((0, 2))
        pts.append(x)
    done: set[tuple[float, float]] = set()
    for _ in range(10 * m + 50):
        hull = polygon.convex_hull(np.array(pts), rel_tol=1e-10)
        if len(hull) == 1:
            return hull  # three support lines 120 deg apart through one point
        if len(hull) == 2:
            t = hull[1] - hull[0]
            t /= np.linalg.norm(t)
            nrm = np.array([t[1], -t[0]])
            queries = [(nrm, hull[0]), (-nrm, hull[0]), (t, hull[1]), (-t, hull[0])]
        else:
            nrms, _ = polygon.edge_normals(hull)
            queries = list(zip(nrms, hull, strict=True))
        grew = False
        for nrm, on in queries:
            # Each direction is asked once: its answer stays in the point set, so an edge with
            # that normal is a support line from then on (also when HiGHS's round-off moves the
            # answer by more than ``tol`` between nearly equal queries).
            key = (round(float(nrm[0]), 9), round(float(nrm[1]), 9))
            if key in done:
                continue
            done.add(key)
            x = support(nrm)
            if x is None:
                return np.zeros((0, 2))
            if float(nrm @ (x - on)) > tol:
                pts.append(x)
                grew = True
        if not grew:
            return hull
    raise RuntimeError("polyhedral fallback: incremental projection did not converge")
