"""Exact projection of the pyramid-equilibrium polytope onto the CoM plane (MATH.md 10, 11).

With every cone replaced by an ``edges``-sided pyramid (``pyramid.py``), forces are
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
is never returned. All tolerances are relative: positions are centred and divided by the stance
size before solving.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from . import polygon
from .contact import Contact, FloatArray, as_contacts, check_not_collinear, contact_arrays
from .pyramid import check_edges, generators, halfspace_rows, stacked_from_generators
from .region import FeasibleRegion, empty_region

_B = np.array([0.0, 0.0, 1.0, 0.0])
_FEAS = 1e-9  #: primal feasibility (b has unit scale)
_DUAL = 1e-9  #: reduced-cost tie tolerance (normalised CoM units)
_CERT = 1e-8  #: certificate tolerance (normalised units)
_PIV = 1e-9  #: smallest pivot, relative to the column's largest entry
_GMIN = 1e-12  #: a column whose CoM displacement is below this does not move the CoM
_TWO_PI = 2.0 * math.pi


class _Fail(Exception):
    """The fast path could not produce a certified polygon: use the fallback."""


class UnboundedRegion(ValueError):
    """The projection is unbounded (some pyramid contains a horizontal or downward ray)."""


def polyhedral_region(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    edges: int = 8,
    outer: bool = False,
    *,
    fast: bool = True,
) -> FeasibleRegion:
    """Feasible CoM region with every friction cone replaced by an ``edges``-sided pyramid.

    Args:
        contacts: k >= 1 contacts (world frame, metres).
        edges: pyramid sides, an integer >= 3.
        outer: False for the inscribed pyramids (the region lies inside the true region), True
            for the circumscribed ones (the true region lies inside).
        fast: use contour tracking (default); False forces the incremental HiGHS projection.

    Returns:
        The exact projection of the pyramid polytope: a CCW polygon (metres, world frame), a
        segment, a point or empty. ``method`` is ``"polyhedral"`` or ``"outer"``.

    Raises:
        ValueError: edges < 3 or not an integer; 3+ contacts whose horizontal projections are
            collinear or coincide; an unbounded projection (a pyramid contains a horizontal or
            downward ray, for example a steep or overhanging contact with large friction).
    """
    t0 = time.perf_counter()
    n = check_edges(edges)
    cs = as_contacts(contacts)
    if not cs:
        raise ValueError("contacts: need at least one contact, got none")
    method = "outer" if outer else "polyhedral"
    p, _, _ = contact_arrays(cs)
    if len(cs) == 1:
        # One contact must carry f = e alone (zero horizontal force, unit vertical force).
        holds = _in_pyramid(cs[0], n, outer)
        verts = p[:1, :2].copy() if holds else np.zeros((0, 2))
        return FeasibleRegion(verts, method, 0.0, time.perf_counter() - t0, edges=n)
    check_not_collinear(cs, f"{method} region")

    # Normalise: centre the positions and divide by the stance size. For any equilibrium,
    # x~ = S x~' + centre_xy (sum f~ = 0 and sum f^z = 1), so the polygon maps back exactly.
    centre = p.mean(axis=0)
    scale = float(np.max(np.ptp(p, axis=0)))
    gens = generators(cs, n, outer)
    A, C = stacked_from_generators((p - centre) / scale, gens)

    verts: FloatArray | None = None
    if fast:
        try:
            verts = _contour(A, C)
        except _Fail:
            verts = None
        except UnboundedRegion:
            raise _unbounded(cs, gens, method) from None
    if verts is None:
        try:
            verts = _incremental(A, C)
        except UnboundedRegion:
            raise _unbounded(cs, gens, method) from None
    if verts is None:
        return empty_region(method, 0.0, time.perf_counter() - t0)
    world = polygon.convex_hull(verts * scale + centre[:2])
    return FeasibleRegion(world, method, 0.0, time.perf_counter() - t0, edges=n)


def _in_pyramid(contact: Contact, edges: int, outer: bool) -> bool:
    rows = halfspace_rows(contact, edges, outer)
    e = np.array([0.0, 0.0, 1.0])
    return bool(np.all(rows @ e <= 1e-12 * np.linalg.norm(rows, axis=1)))


def _unbounded(cs: list[Contact], gens: FloatArray, method: str) -> ValueError:
    low = [c.name or str(i) for i, c in enumerate(cs) if np.min(gens[i, 2]) <= 0.0]
    which = ""
    if low:
        which = f" (contacts {', '.join(low)} have pyramid edges pointing sideways or down)"
    return ValueError(
        f"{method} region: the projection is unbounded: a pyramid contains a horizontal or "
        f"downward ray{which}"
    )


# --------------------------------------------------------------------------- contour tracking


class _Tableau:
    """Dense simplex tableau: constraint rows ``[B^-1 A | B^-1 b]`` and two CoM rows
    ``[C - C_B B^-1 A | -C_B B^-1 b]`` (reduced costs of the x and y objectives)."""

    def __init__(self, A: FloatArray, C: FloatArray, basis: list[int]) -> None:
        self.A, self.C = A, C
        self.m = A.shape[1]
        self.basis = list(basis)
        self.pivots = 0
        self.refactor()

    def refactor(self) -> None:
        nr = len(self.basis)
        AB = self.A[:, self.basis]
        try:
            rhs = np.linalg.solve(AB, np.column_stack((self.A, _B)))
        except np.linalg.LinAlgError:
            raise _Fail("singular basis") from None
        M = np.empty((nr + 2, self.m + 1))
        M[:nr] = rhs
        CB = self.C[:, self.basis]
        M[nr:, : self.m] = self.C - CB @ rhs[:, : self.m]
        M[nr:, self.m] = -(CB @ rhs[:, self.m])
        M[nr:, self.basis] = 0.0
        self.M = M

    def ratio(self, q: int, bland: bool) -> int:
        """Leaving row for entering column ``q`` (-1 when the column is unbounded)."""
        nr = len(self.basis)
        col = self.M[:nr, q].tolist()
        rhs = self.M[:nr, self.m].tolist()
        tol = _PIV * max(1.0, max(abs(v) for v in col))
        best, best_ratio, best_key = -1, math.inf, 0.0
        for r in range(nr):
            a = col[r]
            if a <= tol:
                continue
            t = max(rhs[r], 0.0) / a
            if t < best_ratio - 1e-12:
                best, best_ratio = r, t
                best_key = -self.basis[r] if bland else a
            elif t <= best_ratio + 1e-12:
                key = -self.basis[r] if bland else a
                if key > best_key:
                    best, best_ratio, best_key = r, min(t, best_ratio), key
        return best

    def pivot(self, r: int, q: int) -> None:
        M = self.M
        M[r] /= M[r, q]
        col = M[:, q].copy()
        col[r] = 0.0
        M -= col[:, None] * M[r]
        M[:, q] = 0.0
        M[r, q] = 1.0
        self.basis[r] = q
        self.pivots += 1
        if self.pivots % 32 == 0:
            self.refactor()

    def reduced(self, d: tuple[float, float]) -> FloatArray:
        nr = len(self.basis)
        return d[0] * self.M[nr, : self.m] + d[1] * self.M[nr + 1, : self.m]

    def simplex(self, d: tuple[float, float], cap: int) -> None:
        """Maximise ``d . C lam`` from the current feasible basis (Dantzig, then Bland)."""
        for it in range(cap):
            red = self.reduced(d)
            if it < cap // 2:
                q = int(np.argmax(red))
                if red[q] <= _DUAL:
                    return
                bland = False
            else:
                cand = np.flatnonzero(red > _DUAL)
                if len(cand) == 0:
                    return
                q, bland = int(cand[0]), True
            r = self.ratio(q, bland)
            if r < 0:
                raise UnboundedRegion
            self.pivot(r, q)
        raise _Fail("simplex did not converge")


def _phase1(A: FloatArray, C: FloatArray) -> list[int] | None:
    """A feasible basis of ``A lam = b, lam >= 0`` (None if infeasible) via artificials."""
    nr, m = A.shape
    M = np.zeros((nr + 1, m + nr + 1))
    M[:nr, :m] = A
    M[:nr, m : m + nr] = np.eye(nr)
    M[:nr, -1] = _B
    M[nr, :m] = A.sum(axis=0)
    M[nr, -1] = _B.sum()
    basis = list(range(m, m + nr))
    cap = 50 + 4 * m
    for it in range(cap):
        red = M[nr, :m]
        if it < cap // 2:
            q = int(np.argmax(red))
            if red[q] <= 1e-12:
                break
        else:
            cand = np.flatnonzero(red > 1e-12)
            if len(cand) == 0:
                break
            q = int(cand[0])
        col = M[:nr, q]
        tol = _PIV * max(1.0, float(np.max(np.abs(col))))
        ok = col > tol
        if not np.any(ok):
            raise _Fail("phase 1 unbounded")  # impossible: sum of artificials >= 0
        ratios = np.where(ok, np.maximum(M[:nr, -1], 0.0) / np.where(ok, col, 1.0), np.inf)
        tmin = float(ratios.min())
        ties = np.flatnonzero(ratios <= tmin + 1e-12)
        r = int(ties[np.argmin([basis[i] for i in ties])]) if len(ties) > 1 else int(ties[0])
        M[r] /= M[r, q]
        cq = M[:, q].copy()
        cq[r] = 0.0
        M -= cq[:, None] * M[r]
        basis[r] = q
    else:
        raise _Fail("phase 1 did not converge")
    infeas = float(M[nr, -1])
    if infeas > 1e-7:
        return None
    if infeas > 1e-11:
        raise _Fail("phase 1 ambiguous")  # let HiGHS decide near-empty cases
    # Drive zero-level artificials out of the basis (A has full row rank for k >= 2).
    for r in range(nr):
        if basis[r] < m:
            continue
        row = np.abs(M[r, :m])
        row[[b for b in basis if b < m]] = 0.0
        q = int(np.argmax(row))
        if row[q] <= _PIV * max(1.0, float(np.max(np.abs(M[r, :m])))):
            raise _Fail("rank-deficient equilibrium matrix")
        M[r] /= M[r, q]
        cq = M[:, q].copy()
        cq[r] = 0.0
        M -= cq[:, None] * M[r]
        basis[r] = q
    return basis


def _contour(A: FloatArray, C: FloatArray) -> FloatArray | None:
    """Polygon vertices (normalised units) by contour tracking; None if empty."""
    basis = _phase1(A, C)
    if basis is None:
        return None
    tab = _Tableau(A, C, basis)
    m = tab.m
    cap = 60 + 20 * m
    tab.simplex((1.0, 0.0), cap)
    nr = len(tab.basis)
    M = tab.M

    theta = 0.0
    bases: list[list[int]] = []
    starts: list[float] = [0.0]
    ends: list[float] = []
    for _ in range(cap):
        M = tab.M
        c, s = math.cos(theta), math.sin(theta)
        gx, gy = M[nr, :m], M[nr + 1, :m]
        red = c * gx + s * gy  # d . g_j
        rot = c * gy - s * gx  # d' . g_j, d' = d turned by +90 deg
        # Ties on the optimal face: improve the rotated objective first (Bland's rule).
        elig = np.flatnonzero((np.abs(red) <= _DUAL) & (rot > _DUAL))
        if len(elig):
            q = int(elig[0])
            r = tab.ratio(q, bland=True)
            if r < 0:
                raise UnboundedRegion
            tab.pivot(r, q)
            continue
        moves = (np.abs(red) + np.abs(rot)) > _GMIN
        alpha = np.mod(np.arctan2(rot, red) - 0.5 * math.pi, _TWO_PI)
        alpha[alpha > _TWO_PI - 1e-9] = 0.0
        alpha[~moves] = np.inf
        q = int(np.argmin(alpha))
        step = float(alpha[q])
        bases.append(list(tab.basis))
        if theta + step >= _TWO_PI:
            ends.append(_TWO_PI)
            break
        theta += step
        ends.append(theta)
        starts.append(theta)
        r = tab.ratio(q, bland=True)
        if r < 0:
            raise UnboundedRegion
        tab.pivot(r, q)
    else:
        raise _Fail("contour tracking did not close")
    return _certify(A, C, np.array(bases), np.array(starts), np.array(ends))


def _certify(
    A: FloatArray, C: FloatArray, bases: Any, starts: FloatArray, ends: FloatArray
) -> FloatArray:
    """Re-solve every basis from scratch; each must be primal feasible and optimal over its
    arc ``[start, end]`` of directions (checked at 5 directions, sub-arcs <= pi/2: optimality
    is a convex cone of directions). Returns the basic solutions' CoM points."""
    K = len(bases)
    AB = np.moveaxis(A[:, bases], 0, 1)  # (K, nr, nr)
    nr = AB.shape[1]
    if np.any(np.abs(np.linalg.det(AB)) < 1e-14):
        raise _Fail("near-singular basis")
    sol = np.linalg.solve(AB, np.broadcast_to(np.column_stack((A, _B)), (K, nr, A.shape[1] + 1)))
    lam = sol[:, :, -1]
    if np.any(lam < -_FEAS * (1.0 + np.abs(lam).max())):
        raise _Fail("certificate: infeasible basis")
    if np.max(np.abs(np.einsum("kij,kj->ki", AB, lam) - _B)) > 1e-9:
        raise _Fail("certificate: equilibrium residual")
    CB = np.moveaxis(C[:, bases], 0, 1)  # (K, 2, nr)
    pts = np.einsum("kij,kj->ki", CB, lam)
    G = C[None] - CB @ sol[:, :, :-1]  # (K, 2, m) CoM displacement per unit of each column
    th = starts[:, None] + (ends - starts)[:, None] * np.linspace(0.0, 1.0, 5)[None]
    D = np.stack((np.cos(th), np.sin(th)), axis=2)  # (K, 5, 2)
    red = D @ G  # (K, 5, m)
    gnorm = np.linalg.norm(G, axis=1)[:, None, :]
    if np.any(red > _CERT * (1.0 + gnorm)):
        raise _Fail("certificate: basis not optimal on its arc")
    if not (abs(ends[-1] - _TWO_PI) < 1e-12 and starts[0] == 0.0):
        raise _Fail("certificate: arcs do not close")
    if np.any(starts[1:] != ends[:-1]) or np.any(ends < starts):
        raise _Fail("certificate: arcs not contiguous")
    return pts


# ------------------------------------------------------------------- fallback: HiGHS LPs


def _incremental(A: FloatArray, C: FloatArray, tol: float = 1e-8) -> FloatArray | None:
    """Incremental projection (MATH.md 11) with scipy HiGHS LPs, normalised units; None if
    empty. Slower (about 2 ms per LP) but independent of the pivoting code above."""
    from scipy.optimize import linprog  # loaded on first use

    m = A.shape[1]

    def support(d: FloatArray) -> FloatArray | None:
        res = linprog(-(d @ C), A_eq=A, b_eq=_B, bounds=(0, None), method="highs")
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
            ls, *_ = np.linalg.lstsq(A[:, supp], _B, rcond=None)
            if np.all(ls >= 0) and np.max(np.abs(A[:, supp] @ ls - _B)) < 1e-12:
                lam = np.zeros(m)
                lam[supp] = ls
        return np.asarray(C @ lam)

    pts: list[FloatArray] = []
    for a in (0.0, 2 * np.pi / 3, 4 * np.pi / 3):
        x = support(np.array([np.cos(a), np.sin(a)]))
        if x is None:
            return None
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
            key = (round(float(nrm[0]), 12), round(float(nrm[1]), 12))
            if key in done:
                continue
            x = support(nrm)
            if x is None:
                return None
            if float(nrm @ (x - on)) > tol:
                pts.append(x)
                grew = True
            else:
                done.add(key)
        if not grew:
            return hull
    raise RuntimeError("polyhedral fallback: incremental projection did not converge")
