"""Dual bounds of the exact method: certified upper bounds on support values (docs/math.md §9).

For a direction ``d`` and any ``y = (Y, y4)`` in R^3,

    h(d) <= max_i [ d . x~_i + g_i(Y + y4 J x~_i + x_i^z d) ],
    g_i(a) = max_{v in D_i} (-a . v),  D_i = {v : (v, 1) in C_i}  (an ellipse),

by weak conic duality (the dual cone of the Coulomb cone contains ``e`` in its interior exactly
under the upward-contact assumption). This module holds the per-stance dual data, the bound of a
dual point, the closed-form candidate points ``E1 u V`` (docs/math.md §7, §8) and the dual
families that certify them: ``a_i = 0`` (V corners, type-2 flat edges), the E1
complementary-slackness duals, and the dual matched to all-on-boundary forces.

Units: metres, weight-scaled forces, world frame z up. numpy only (the compiled counterparts are
in ``stability/_numba/critical_setup.py`` and ``critical_kernels.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from stability.contact import Contact, FloatArray
from stability.critical.constants import BOUND_MARGIN, OTHERS, VERTEX_DUAL_ITERS
from stability.critical.parametrization import J2, Stance3
from stability.two_contact import two_contact_segment


@dataclass(frozen=True)
class DualData:
    """Per-stance data of the dual problem.

    Attributes:
        st: the stance matrices.
        c: (3, 2) ellipse centres of ``D_i``.
        M: (3, 2, 2) ellipse shapes: ``D_i = {c_i + M_i^(1/2) w : |w| <= 1}``.
        Jp: (3, 2) ``J x~_i`` (metres).
        scale: size of the stance (metres), for relative thresholds.
        cache: E1 dual maps per candidate set (they do not depend on the direction).
    """

    st: Stance3
    c: FloatArray
    M: FloatArray
    Jp: FloatArray
    scale: float
    cache: dict[int, tuple[object, FloatArray]] = field(default_factory=dict, compare=False)


def dual_data(st: Stance3) -> DualData:
    """The dual ellipses of the three cones and the stance scale."""
    m = 1.0 + st.mu**2
    nt, nz = st.n[:, :2], st.n[:, 2]
    Q = np.eye(2)[None] - m[:, None, None] * nt[:, :, None] * nt[:, None, :]
    Qi = np.linalg.inv(Q)
    c = np.einsum("ijk,ik->ij", Qi, (m * nz)[:, None] * nt)
    rho2 = np.einsum("ij,ijk,ik->i", c, Q, c) - 1.0 + m * nz**2
    M = rho2[:, None, None] * Qi
    Jp = st.xt @ J2.T
    scale = float(np.max(np.abs(st.p))) + float(np.max(np.ptp(st.xt, axis=0)))
    return DualData(st, c, M, Jp, scale)


def a_of_y(D: DualData, d: FloatArray, y: FloatArray) -> FloatArray:
    """``a_i = Y + y4 J x~_i + z_i d`` for d (..., 2), y (..., 3) -> (..., 3, 2)."""
    return y[..., None, :2] + y[..., None, 2:3] * D.Jp + D.st.z[:, None] * d[..., None, :]


def dual_values(D: DualData, d: FloatArray, y: FloatArray) -> FloatArray:
    """``phi_i(y) = d . x~_i + g_i(a_i)`` (..., 3); ``max_i`` is an upper bound on ``h(d)``."""
    a = a_of_y(D, d, y)
    q = np.einsum("...ik,ikl,...il->...i", a, D.M, a)
    g = -np.einsum("...ik,ik->...i", a, D.c) + np.sqrt(np.maximum(q, 0.0))
    return np.einsum("...k,ik->...i", d, D.st.xt) + g


def dual_bound(D: DualData, d: FloatArray, y: FloatArray) -> FloatArray:
    """Certified upper bound (m) on the support value ``h(d)`` from dual points ``y`` (..., 3),
    directions ``d`` broadcast against them. A small relative margin covers the floating-point
    rounding of the evaluation itself."""
    vals = np.max(dual_values(D, d, y), axis=-1)
    return vals + BOUND_MARGIN * (D.scale + np.abs(vals))


# --------------------------------------------------------------------------------------------
# Candidate points E1 u V
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Candidates:
    """The closed-form points: type-1 segment endpoints ``E1`` and single contacts ``V``.

    Attributes:
        points: (K, 2) CoM positions (metres).
        forces: (K, 3, 3) their weight-scaled forces.
        kind: ``"V"`` or ``"E1"`` per point.
        vertical: contact index of each V point (-1 otherwise).
        pairs: ``(i, j)`` of the loaded contacts of each E1 point (``(-1, -1)`` otherwise).
    """

    points: FloatArray
    forces: FloatArray
    kind: list[str]
    vertical: list[int]
    pairs: list[tuple[int, int]]


#: No candidates (the ``include_candidates=False`` demonstration of ``critical_region``).
NO_CANDIDATES = Candidates(np.zeros((0, 2)), np.zeros((0, 3, 3)), [], [], [])


def candidates(contacts: Sequence[Contact], st: Stance3) -> Candidates:
    """V points (cones holding the vertical), then the E1 endpoints of the pairs (0, 1), (1, 2),
    (2, 0) with both contacts loaded."""
    pts: list[FloatArray] = []
    frc: list[FloatArray] = []
    kind: list[str] = []
    vert: list[int] = []
    pairs: list[tuple[int, int]] = []
    for i, c in enumerate(contacts):
        if c.holds_vertical:
            f = np.zeros((3, 3))
            f[i, 2] = 1.0
            pts.append(st.xt[i].copy())
            frc.append(f)
            kind.append("V")
            vert.append(i)
            pairs.append((-1, -1))
    for i in range(3):
        j = (i + 1) % 3
        seg = two_contact_segment(contacts[i], contacts[j])
        if seg is None:
            continue
        for end in range(2):
            fi, fj = seg.forces[end]
            small = 1e-12
            if np.linalg.norm(fi) <= small or np.linalg.norm(fj) <= small:
                continue  # a single loaded contact: already a V point
            f = np.zeros((3, 3))
            f[i], f[j] = fi, fj
            pts.append(seg.endpoints[end].copy())
            frc.append(f)
            kind.append("E1")
            vert.append(-1)
            pairs.append((i, j))
    if not pts:
        return NO_CANDIDATES
    return Candidates(np.array(pts), np.array(frc), kind, vert, pairs)


# --------------------------------------------------------------------------------------------
# Dual families
# --------------------------------------------------------------------------------------------


def vertex_duals_all(D: DualData, d: FloatArray, iters: int = VERTEX_DUAL_ITERS) -> FloatArray:
    """Dual points with ``a_i = 0``, for each contact i at once (the dual optimum at a V corner
    and on a type-2 flat edge, where ``f_i`` is strictly inside its cone):
    ``Y = -y4 J x~_i - z_i d`` and ``y4`` minimising the convex 1-D function
    ``max(phi_j, phi_k)`` by bisection on the sign of its slope. Returns (N, 3, 3)."""
    st = D.st
    N = len(d)
    o = OTHERS  # (3, 2) the other two contacts of each i
    w = D.Jp[o] - D.Jp[:, None, :]  # (3, 2, 2)
    dz = st.z[o] - st.z[:, None]  # (3, 2)
    M, c = D.M[o], D.c[o]  # (3, 2, 2, 2), (3, 2, 2)
    base = (d @ st.xt.T)[:, o]  # (N, 3, 2)
    cw = np.sum(w * c, axis=-1)  # (3, 2)
    qx = dz[None] * d[:, None, None, 0]  # (N, 3, 2)
    qy = dz[None] * d[:, None, None, 1]
    wx, wy = w[..., 0], w[..., 1]
    m00, m01, m11 = M[..., 0, 0], M[..., 0, 1], M[..., 1, 1]
    cx, cy = c[..., 0], c[..., 1]
    span = dual_span(D)
    lo, hi = np.full((N, 3), -span), np.full((N, 3), span)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        ax = mid[..., None] * wx + qx
        ay = mid[..., None] * wy + qy
        mx, my = m00 * ax + m01 * ay, m01 * ax + m11 * ay
        rq = np.sqrt(np.maximum(ax * mx + ay * my, 1e-300))
        val = base - (ax * cx + ay * cy) + rq
        der = -cw + (mx * wx + my * wy) / rq
        slope = np.where(val[..., 0] >= val[..., 1], der[..., 0], der[..., 1])
        up = slope > 0
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    y4 = 0.5 * (lo + hi)  # (N, 3)
    Y = -y4[..., None] * D.Jp[None] - st.z[None, :, None] * d[:, None, :]
    return np.concatenate((Y, y4[..., None]), axis=-1)


def dual_span(D: DualData) -> float:
    """Half-width of the ``y4`` bisection interval of ``vertex_duals_all``."""
    w = D.Jp[OTHERS] - D.Jp[:, None, :]
    return 4.0 * (1.0 + D.scale) / max(float(np.min(np.linalg.norm(w, axis=-1))), 1e-12)


def edge_dual_maps(D: DualData, cand: Candidates) -> FloatArray:
    """Every E1 dual of ``cand`` as a linear map of the direction: (K_E1, 3, 2) ``G`` with
    ``y = G d`` (the 5x5 system of ``edge_duals`` has a matrix independent of d and a
    right-hand side linear in d). Cached on ``D`` per candidate set."""
    hit = D.cache.get(id(cand))
    if hit is not None and hit[0] is cand:
        return hit[1]
    eye = np.eye(2)
    maps = []
    for k, kind in enumerate(cand.kind):
        if kind == "E1":
            i, j = cand.pairs[k]
            # columns of the right-hand side for d = (1, 0) and (0, 1)
            maps.append(edge_duals(D, eye, cand.forces[k], i, j).T)
    G = np.array(maps).reshape(-1, 3, 2)
    D.cache[id(cand)] = (cand, G)
    return G


def edge_duals_all(D: DualData, cand: Candidates, d: FloatArray) -> FloatArray:
    """All E1 duals of ``cand`` for directions d (N, 2): (N, K_E1, 3)."""
    G = edge_dual_maps(D, cand)
    return np.einsum("kab,nb->nka", G, d)


def edge_duals(D: DualData, d: FloatArray, f: FloatArray, i: int, j: int) -> FloatArray:
    """Dual point for a both-on-edge type-1 point with forces ``f`` (3, 3) on contacts i, j:
    complementary slackness ``a_i = kappa_i nu~_i``, ``a_j = kappa_j nu~_j`` and equal pieces.
    Returns (N, 3) (zeros where the 5x5 system is singular: still a valid, if loose, bound)."""
    st = D.st
    nu = [-(st.B[k] @ f[k]) for k in (i, j)]
    nu = [v / np.linalg.norm(v) for v in nu]
    A = np.zeros((5, 5))
    for row, (k, v) in enumerate(zip((i, j), nu, strict=True)):
        A[2 * row : 2 * row + 2, :2] = np.eye(2)
        A[2 * row : 2 * row + 2, 2] = D.Jp[k]
        A[2 * row : 2 * row + 2, 3 + row] = -v[:2]
    A[4, 3], A[4, 4] = nu[0][2], -nu[1][2]
    if abs(np.linalg.det(A)) < 1e-14:
        return np.zeros((len(d), 3))
    rhs = np.column_stack((-st.z[i] * d, -st.z[j] * d, d @ (st.xt[j] - st.xt[i])))
    sol = np.linalg.solve(A, rhs.T).T
    return np.asarray(sol[:, :3])


def dual_from_primal(D: DualData, d: FloatArray, f: FloatArray) -> FloatArray:
    """Dual ``y`` (N, 3) matched to all-on-boundary forces f (N, 3, 3) by complementary slackness
    (``a_i = kappa_i nu~_i``, a 6x6 linear system per direction; zeros where singular)."""
    st = D.st
    nu = -np.einsum("ikl,nil->nik", st.B, f)
    N = len(d)
    A = np.zeros((N, 6, 6))
    rhs = np.zeros((N, 6))
    for i in range(3):
        A[:, 2 * i : 2 * i + 2, 0:2] = np.eye(2)
        A[:, 2 * i : 2 * i + 2, 2] = D.Jp[i]
        A[:, 2 * i : 2 * i + 2, 3 + i] = -nu[:, i, :2]
        rhs[:, 2 * i : 2 * i + 2] = -st.z[i] * d
    det = np.linalg.det(A)
    bad = ~np.isfinite(det) | (np.abs(det) < 1e-200)
    A[bad] = np.eye(6)
    sol = np.linalg.solve(A, rhs[..., None])[..., 0]
    sol[bad] = 0.0
    return np.asarray(sol[:, :3], dtype=np.float64)


def candidate_bounds(D: DualData, cand: Candidates, d: FloatArray) -> FloatArray:
    """Smallest bound (m) per direction from the ``a_i = 0`` duals (all three contacts) and the
    E1 duals."""
    more = [vertex_duals_all(D, d), edge_duals_all(D, cand, d)]
    return np.min(dual_bound(D, d[:, None, :], np.concatenate(more, axis=1)), axis=1)


__all__ = [
    "NO_CANDIDATES",
    "Candidates",
    "DualData",
    "a_of_y",
    "candidate_bounds",
    "candidates",
    "dual_bound",
    "dual_data",
    "dual_from_primal",
    "dual_span",
    "dual_values",
    "edge_dual_maps",
    "edge_duals",
    "edge_duals_all",
    "vertex_duals_all",
]
