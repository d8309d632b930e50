"""The paper's exact three-contact region (Or & Rimon, Section IV; MATH.md sections 6 to 9).

``critical_region`` computes the support function of the feasible CoM region ``R~`` with a
certified primal/dual pair per direction, vectorised over all directions at once:

* **Primal (inner).** By MATH.md section 8, ``R~ = conv(Phi(B3) u E1 u V)``. ``E1`` (the type-1
  segment endpoints, closed form in ``two_contact.py``) and ``V`` (single contacts whose cone holds
  the vertical) are candidate points. Support points on ``Phi(B3)`` (all three forces on their cone
  boundaries: the 3A/3B critical curves) are found by Newton on the critical-curve (KKT)
  conditions, seeded from the angle chart ``f_i = t_i g_i(phi_i)`` and warm-started from
  neighbouring directions. Every kept point carries its forces and is a verified equilibrium.
* **Dual (outer).** For a direction ``d``, any ``y = (Y, y4)`` in R^3 gives a true upper bound

      h(d) <= max_i [ d . x~_i + g_i(Y + y4 J x~_i + x_i^z d) ],
      g_i(a) = max_{v in D_i} (-a . v),  D_i = {v : (v, 1) in C_i}  (an ellipse),

  by weak conic duality (the dual cone of the Coulomb cone contains ``e`` in its interior exactly
  under the upward-contact assumption). The Newton iterate, the ``V`` and the ``E1`` points each
  provide such a ``y``; at the optimum the bound equals ``h(d)`` (strong duality).
* ``region.tolerance`` is the Hausdorff distance between the inner polygon and the outer polygon of
  the support half-planes, bounded from above segment by segment: a proven bound on how far the
  true region reaches outside the returned polygon. Directions are refined adaptively until it is
  below the requested tolerance.

``critical_curves`` returns the paper's critical curves themselves (types 1, 2, 3A, 3B) in the
``r`` plane and their ``Phi`` images, for study and plots.

Units: metres, weight-scaled forces, world frame z up. Requires three upward, non-collinear
contacts (``supports``); the dispatcher uses the conic method otherwise.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stability.contact import Contact, FloatArray, as_contacts, check_not_collinear, contact_arrays
from stability.critical.parametrization import (
    J2,
    Mask,
    Stance3,
    angle_chart,
    cone_residual,
    equilibrium_residual4,
)
from stability.region import FeasibleRegion

METHOD = "exact-critical"
#: Largest accepted equilibrium residual of a returned vertex (weight-scaled forces).
RESIDUAL_TOL = 1e-9


def supports(contacts: Sequence[Contact]) -> bool:
    """True when this method applies: exactly three upward (``n_z > mu / sqrt(1 + mu^2)``)
    contacts whose horizontal projections are not collinear."""
    try:
        cs = as_contacts(contacts)
    except ValueError:
        return False
    if len(cs) != 3 or not all(c.is_upward for c in cs):
        return False
    try:
        check_not_collinear(cs)
    except ValueError:
        return False
    m = np.array([1.0 + c.mu**2 for c in cs])
    nz = np.array([c.normal[2] for c in cs])
    # Keep a margin from the upward limit: the dual ellipses degenerate at it.
    return bool(np.all(m * nz**2 - (m - 1.0) > 1e-9))


# --------------------------------------------------------------------------------------------
# Per-stance data of the dual problem
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Dual:
    st: Stance3
    c: FloatArray  # (3, 2) ellipse centres of D_i
    M: FloatArray  # (3, 2, 2) ellipse shape: D_i = {c + M^(1/2) w : |w| <= 1}
    Jp: FloatArray  # (3, 2) J x~_i
    scale: float  # size of the stance (metres), for relative thresholds
    # E1 dual maps per candidate set (they do not depend on the direction): see _edge_dual_maps
    cache: dict[int, tuple[object, FloatArray]] = field(default_factory=dict, compare=False)


def _dual_data(st: Stance3) -> _Dual:
    m = 1.0 + st.mu**2
    nt, nz = st.n[:, :2], st.n[:, 2]
    Q = np.eye(2)[None] - m[:, None, None] * nt[:, :, None] * nt[:, None, :]
    Qi = np.linalg.inv(Q)
    c = np.einsum("ijk,ik->ij", Qi, (m * nz)[:, None] * nt)
    rho2 = np.einsum("ij,ijk,ik->i", c, Q, c) - 1.0 + m * nz**2
    M = rho2[:, None, None] * Qi
    Jp = st.xt @ J2.T
    scale = float(np.max(np.abs(st.p))) + float(np.max(np.ptp(st.xt, axis=0)))
    return _Dual(st, c, M, Jp, scale)


def _a_of_y(D: _Dual, d: FloatArray, y: FloatArray) -> FloatArray:
    """``a_i = Y + y4 J x~_i + z_i d`` for d (..., 2), y (..., 3) -> (..., 3, 2)."""
    return y[..., None, :2] + y[..., None, 2:3] * D.Jp + D.st.z[:, None] * d[..., None, :]


def _dual_values(D: _Dual, d: FloatArray, y: FloatArray) -> FloatArray:
    """``phi_i(y) = d . x~_i + g_i(a_i)`` (..., 3); ``max_i`` is an upper bound on ``h(d)``."""
    a = _a_of_y(D, d, y)
    q = np.einsum("...ik,ikl,...il->...i", a, D.M, a)
    g = -np.einsum("...ik,ik->...i", a, D.c) + np.sqrt(np.maximum(q, 0.0))
    return np.einsum("...k,ik->...i", d, D.st.xt) + g


def dual_bound(D: _Dual, d: FloatArray, y: FloatArray) -> FloatArray:
    """Certified upper bound on the support value ``h(d)`` from a dual point ``y`` (..., 3).

    A small relative margin covers floating-point rounding of the evaluation itself.
    """
    ck = _ckernels()
    dd = yy = None
    if ck is not None and d.shape[0] == y.shape[0]:
        if d.ndim == 2 and y.ndim == 2:  # (N, 2) with (N, 3)
            dd, yy = d, y[:, None, :]
        elif d.ndim == 3 and y.ndim == 3 and d.shape[1] == 1:  # (N, 1, 2) with (N, K, 3)
            dd, yy = d[:, 0, :], y
    if dd is not None and yy is not None and ck is not None:
        u, _ = ck.dual_values_max(
            D.M, D.c, D.Jp, D.st.xt, D.st.z, np.ascontiguousarray(dd), np.ascontiguousarray(yy)
        )
        vals = u if y.ndim == 3 else u[:, 0]
        return vals + 1e-13 * (D.scale + np.abs(vals))
    vals = np.max(_dual_values(D, d, y), axis=-1)
    return vals + 1e-13 * (D.scale + np.abs(vals))


# --------------------------------------------------------------------------------------------
# Candidate points E1 u V and their dual certificates
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Candidates:
    points: FloatArray  # (K, 2)
    forces: FloatArray  # (K, 3, 3)
    kind: list[str]  # "V" or "E1"
    vertical: list[int]  # contact index for V points (-1 otherwise)
    pairs: list[tuple[int, int]]  # (i, j) of the loaded contacts for both-on-edge E1 points


def _candidates(contacts: Sequence[Contact], st: Stance3) -> _Candidates:
    from stability.two_contact import two_contact_segment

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
        return _Candidates(np.zeros((0, 2)), np.zeros((0, 3, 3)), [], [], [])
    return _Candidates(np.array(pts), np.array(frc), kind, vert, pairs)


_OTHERS = np.array([[1, 2], [0, 2], [0, 1]])


def _vertex_duals_all(D: _Dual, d: FloatArray, iters: int = 36) -> FloatArray:
    """Dual points with ``a_i = 0``, for each contact i at once (the dual optimum at a V corner
    and on a type-2 flat edge, where ``f_i`` is strictly inside its cone):
    ``Y = -y4 J x~_i - z_i d`` and ``y4`` minimising the convex 1-D function
    ``max(phi_j, phi_k)`` by bisection on the sign of its slope. Returns (N, 3, 3)."""
    st = D.st
    N = len(d)
    o = _OTHERS  # (3, 2) the other two contacts of each i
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
    span = 4.0 * (1.0 + D.scale) / max(float(np.min(np.linalg.norm(w, axis=-1))), 1e-12)
    ck = _ckernels()
    if ck is not None:
        y4 = ck.vertex_duals(
            D.M, D.c, D.Jp, st.xt, st.z, float(span), np.ascontiguousarray(d), iters
        )
        Y = -y4[..., None] * D.Jp[None] - st.z[None, :, None] * d[:, None, :]
        return np.concatenate((Y, y4[..., None]), axis=-1)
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


def _edge_dual_maps(D: _Dual, cand: _Candidates) -> FloatArray:
    """Every E1 dual of ``cand`` as a linear map of the direction: (K_E1, 3, 2) ``G`` with
    ``y = G d`` (the 5x5 system of ``_edge_duals`` has a matrix independent of d and a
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
            maps.append(_edge_duals(D, eye, cand.forces[k], i, j).T)
    G = np.array(maps).reshape(-1, 3, 2)
    D.cache[id(cand)] = (cand, G)
    return G


def _edge_duals_all(D: _Dual, cand: _Candidates, d: FloatArray) -> FloatArray:
    """All E1 duals of ``cand`` for directions d (N, 2): (N, K_E1, 3)."""
    G = _edge_dual_maps(D, cand)
    return np.einsum("kab,nb->nka", G, d)


def _edge_duals(D: _Dual, d: FloatArray, f: FloatArray, i: int, j: int) -> FloatArray:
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
    rhs = np.column_stack(
        (
            -st.z[i] * d,
            -st.z[j] * d,
            d @ (st.xt[j] - st.xt[i]),
        )
    )
    sol = np.linalg.solve(A, rhs.T).T
    return sol[:, :3]


# --------------------------------------------------------------------------------------------
# Newton on the critical-curve (KKT) conditions, vectorised over directions
# --------------------------------------------------------------------------------------------


def _dual_from_primal(D: _Dual, d: FloatArray, f: FloatArray) -> FloatArray:
    """Dual ``y`` (N, 3) matched to all-on-boundary forces f (N, 3, 3) by complementary slackness
    (``a_i = kappa_i nu~_i``, a 6x6 linear system per direction)."""
    st = D.st
    nu = -np.einsum("ikl,nil->nik", st.B, f)
    ck = _ckernels()
    if ck is not None:
        return np.asarray(
            ck.dual_from_primal(D.Jp, st.z, np.ascontiguousarray(nu), np.ascontiguousarray(d))
        )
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


_ALPHAS = np.array([1.0, 0.5, 0.25, 0.1, 0.03, 0.01])


@dataclass
class _NewtonResult:
    y: FloatArray
    beta: FloatArray
    ok: Mask
    forces: FloatArray
    points: FloatArray


def _newton(
    D: _Dual, d: FloatArray, y: FloatArray, beta: FloatArray, iters: int = 30
) -> _NewtonResult:
    """Newton on the three-active minimax conditions of the dual:

        phi_i(y) = s (i = 1..3),  sum beta_i grad phi_i(y) = 0,  sum beta_i = 1.

    The second group is the equilibrium of the primal forces ``f_i = beta_i (v_i, 1)`` with
    ``v_i = argmax_{D_i} -a_i . v`` on their cone boundaries; the first makes ``y`` the dual
    optimum, i.e. ``d`` normal to the critical curve (a 3A/3B support point).
    """
    with np.errstate(all="ignore"):
        ck = _ckernels()
        if ck is None:
            return _newton_impl(D, d, y, beta, iters)
        st = D.st
        yk, bk = ck.newton(
            D.M,
            D.c,
            D.Jp,
            st.xt,
            st.z,
            float(D.scale),
            np.ascontiguousarray(d),
            np.ascontiguousarray(y, dtype=np.float64),
            np.ascontiguousarray(beta, dtype=np.float64),
            iters,
        )
        return _newton_finish(D, d, yk, bk)


def _ckernels() -> ModuleType | None:
    """The compiled ``_critical_kernels`` module, or None (numba missing or disabled: the numpy
    paths below give the same results)."""
    try:
        return _CK_STATE["mod"]
    except KeyError:
        pass
    from stability._numba.cache import kernels

    mod: ModuleType | None = None
    if kernels() is not None:
        try:
            from stability._numba import critical_kernels as _critical_kernels

            mod = _critical_kernels
        except Exception:  # numba broken: the numpy paths stay correct
            mod = None
    _CK_STATE["mod"] = mod
    return mod


_CK_STATE: dict[str, ModuleType | None] = {}


def _cpipeline() -> ModuleType | None:
    """The compiled whole-region kernel module ``_critical_pipeline``, or None (then the numpy
    control flow below runs, with the ``_critical_kernels`` hot loops when those are available)."""
    if _ckernels() is None:
        return None
    try:
        return _CK_STATE["pipe"]
    except KeyError:
        pass
    mod: ModuleType | None
    try:
        from stability._numba import critical_pipeline as _critical_pipeline

        mod = _critical_pipeline
    except Exception:  # numba broken: the numpy paths stay correct
        mod = None
    _CK_STATE["pipe"] = mod
    if mod is not None and not _compiled_cache_present(mod):
        print(COMPILE_NOTICE, file=sys.stderr, flush=True)
    return mod


#: Printed (stderr) before the first exact three-contact region of an install compiles.
COMPILE_NOTICE = (
    "crawlstance: compiling the exact three-contact kernels (numba; once per install, about 30 s)"
)


def _compiled_cache_present(mod: ModuleType) -> bool:
    """Whether numba's on-disk cache holds a compiled ``region`` for the current source (numba's
    private cache API; True when that cannot be told, so that no false notice is printed)."""
    try:
        return len(mod.region._cache._cache_file._load_index()) > 0
    except Exception:
        return True


def _pieces(D: _Dual, d: FloatArray, y: FloatArray):
    """Dual pieces and their derivatives, written out for 2x2 blocks (no einsum in the hot loop).

    Returns phi (n, 3), v (n, 3, 2) (the primal boundary points ``v_i``), and the Hessian blocks
    of ``g_i`` in ``a``: (hxx, hxy, hyy) each (n, 3)."""
    M, c, Jp, xt, z = D.M, D.c, D.Jp, D.st.xt, D.st.z
    ax = y[:, None, 0] + y[:, None, 2] * Jp[:, 0] + z * d[:, None, 0]
    ay = y[:, None, 1] + y[:, None, 2] * Jp[:, 1] + z * d[:, None, 1]
    mx = M[:, 0, 0] * ax + M[:, 0, 1] * ay
    my = M[:, 1, 0] * ax + M[:, 1, 1] * ay
    q = np.maximum(ax * mx + ay * my, 1e-300)
    rq = np.sqrt(q)
    vx, vy = c[:, 0] - mx / rq, c[:, 1] - my / rq
    phi = d[:, None, 0] * xt[:, 0] + d[:, None, 1] * xt[:, 1] - (ax * c[:, 0] + ay * c[:, 1]) + rq
    hxx = (M[:, 0, 0] - mx * mx / q) / rq
    hxy = (M[:, 0, 1] - mx * my / q) / rq
    hyy = (M[:, 1, 1] - my * my / q) / rq
    return phi, vx, vy, hxx, hxy, hyy, q


def _newton_impl(
    D: _Dual, d: FloatArray, y: FloatArray, beta: FloatArray, iters: int
) -> _NewtonResult:
    N = len(d)
    y = y.copy()
    beta = beta.copy()
    s = np.max(_dual_values(D, d, y), axis=-1)
    Jp = D.Jp
    eps = 1e-13 * (1.0 + D.scale)
    tol = 1e-13 * (1.0 + D.scale)
    idx = np.arange(N)  # directions still iterating
    for it in range(iters):
        if len(idx) == 0:
            break
        yy, bb, ss, dd = y[idx], beta[idx], s[idx], d[idx]
        phi, vx, vy, hxx, hxy, hyy, _q = _pieces(D, dd, yy)
        vt = vx * Jp[:, 0] + vy * Jp[:, 1]  # (J x~_i) . v_i
        grad = -np.stack((vx, vy, vt), axis=-1)  # (n, 3 pieces, 3)
        R1 = phi - ss[:, None]
        R2 = np.sum(bb[..., None] * grad, axis=1)
        R3 = bb.sum(-1) - 1.0
        err = np.maximum(np.max(np.abs(R1), -1), np.maximum(np.max(np.abs(R2), -1), np.abs(R3)))
        live = err > tol
        if not np.any(live):
            break
        # H = sum_i beta_i A_i^T Ha_i A_i, A_i = [I | J x~_i]
        hjx = hxx * Jp[:, 0] + hxy * Jp[:, 1]
        hjy = hxy * Jp[:, 0] + hyy * Jp[:, 1]
        hjj = hjx * Jp[:, 0] + hjy * Jp[:, 1]
        n = len(idx)
        K = np.zeros((n, 7, 7))
        K[:, 0, 0] = np.sum(bb * hxx, 1) + eps
        K[:, 0, 1] = K[:, 1, 0] = np.sum(bb * hxy, 1)
        K[:, 1, 1] = np.sum(bb * hyy, 1) + eps
        K[:, 0, 2] = K[:, 2, 0] = np.sum(bb * hjx, 1)
        K[:, 1, 2] = K[:, 2, 1] = np.sum(bb * hjy, 1)
        K[:, 2, 2] = np.sum(bb * hjj, 1) + eps
        # Symmetric quasi-definite form (never singular): rows R2, R1, -R3; unknowns dy, db, ds.
        K[:, 0:3, 3:6] = np.swapaxes(grad, 1, 2)
        K[:, 3:6, 0:3] = grad
        K[:, 3:6, 6] = -1.0
        K[:, 6, 3:6] = -1.0
        K[:, 3:7, 3:7] -= eps * np.eye(4)
        rhs = -np.concatenate((R2, R1, -R3[:, None]), axis=-1)
        step = np.linalg.solve(K, rhs[..., None])[..., 0]
        step[~np.all(np.isfinite(step), axis=-1)] = 0.0
        step[~live] = 0.0
        # Backtracking on the convex dual objective U(y) = max_i phi_i(y) while far from the
        # solution; full steps in the local phase.
        u0 = np.max(phi, axis=-1)
        far = live & (err > 1e-3 * (1.0 + D.scale))
        alpha = np.ones(n)
        # Fraction-to-the-apex rule: the pieces g_i are not smooth at a_i = 0 (their curvature
        # grows like 1/|a_i|), so a step may shrink |a_i|_M by at most a factor 4.
        a_tr = _a_of_y(
            D, dd[:, None, :], yy[:, None, :] + _ALPHAS[None, :, None] * step[:, None, :3]
        )
        q_tr = np.einsum("nmik,ikl,nmil->nmi", a_tr, D.M, a_tr)
        good = np.all(q_tr >= (1.0 / 16.0) * _q[:, None, :], axis=-1)
        if np.any(far):
            f_idx = np.nonzero(far)[0]
            trial = yy[f_idx, None, :] + _ALPHAS[None, :, None] * step[f_idx, None, :3]
            ut = np.max(_dual_values(D, dd[f_idx, None, :], trial), axis=-1)
            u0f = u0[f_idx, None]
            good[f_idx] &= ut <= u0f + 1e-14 * (D.scale + np.abs(u0f))
        pick = np.where(np.any(good, axis=1), np.argmax(good, axis=1), len(_ALPHAS) - 1)
        alpha = _ALPHAS[pick]
        y[idx] = yy + alpha[:, None] * step[:, :3]
        beta[idx] = bb + alpha[:, None] * step[:, 3:6]
        s[idx] = ss + alpha * step[:, 6]
        # Directions whose multipliers stay clearly negative have no three-active optimum (their
        # support point is an E1/V candidate): stop iterating them (speed only).
        hopeless = (it >= 6) & (np.min(beta[idx], axis=-1) < -0.2)
        # ... and those stuck at the rounding floor of R (already accurate to ~1e-11).
        hopeless |= (it >= 10) & (err <= 1e-11 * (1.0 + D.scale))
        idx = idx[live & ~hopeless]
    return _newton_finish(D, d, y, beta)


def _newton_finish(D: _Dual, d: FloatArray, y: FloatArray, beta: FloatArray) -> _NewtonResult:
    """Forces of the final iterates and their verification (same for both paths)."""
    st = D.st
    _phi, vx, vy, _, _, _, q = _pieces(D, d, y)
    bclip = np.maximum(beta, 0.0)
    f = np.stack((bclip * vx, bclip * vy, bclip), axis=-1)
    res = np.max(np.abs(equilibrium_residual4(st, f)), axis=-1)
    ok = (
        np.all(np.isfinite(f), axis=(1, 2))
        & (np.min(beta, axis=-1) >= -1e-12)
        & (res <= RESIDUAL_TOL * 1e-2)
        & np.all(q > 1e-24 * D.scale**2, axis=-1)
    )
    pts = np.sum(f[..., 2:3] * st.xt - st.z[:, None] * f[..., :2], axis=-2)
    return _NewtonResult(y=y, beta=beta, ok=ok, forces=f, points=pts)


# --------------------------------------------------------------------------------------------
# Adaptive certified support-function refinement
# --------------------------------------------------------------------------------------------


@dataclass
class _State:
    theta: FloatArray
    upper: FloatArray  # (N,) certified upper bound on h(d)
    y: FloatArray  # (N, 3) Newton dual iterate (warm start)
    beta: FloatArray  # (N, 3)
    newton_ok: Mask  # (N,)
    point: FloatArray  # (N, 2) best verified point per direction (from the pool)


@dataclass
class _Pool:
    """Every verified feasible equilibrium found so far (its CoM and its forces)."""

    points: FloatArray
    forces: FloatArray

    def add(self, p: FloatArray, f: FloatArray) -> None:
        """Add points and keep only the hull vertices (interior points never support)."""
        pts = np.concatenate((self.points, p))
        frc = np.concatenate((self.forces, f))
        if len(pts) >= 3:
            _, idx = _hull(pts)
            pts, frc = pts[idx], frc[idx]
        self.points, self.forces = pts, frc


def _solve_directions(
    D: _Dual,
    cand: _Candidates,
    pool: _Pool,
    theta: FloatArray,
    starts: list[tuple[FloatArray, FloatArray]],
    prev: _State | None = None,
) -> _State:
    """Newton from each warm start, keep the best converged one per direction, add its point to
    the pool, and certify every direction with the smallest of its dual bounds."""
    d = np.column_stack((np.cos(theta), np.sin(theta)))
    N = len(d)
    best_val = np.full(N, -np.inf)
    y_best = np.zeros((N, 3))
    b_best = np.full((N, 3), 1.0 / 3.0)
    ok_any = np.zeros(N, dtype=bool)
    upper = np.full(N, np.inf)
    tight = np.zeros(N, dtype=bool)
    done_extra = np.zeros(N, dtype=bool)
    gap_tol = 1e-11 * (1.0 + D.scale)
    # Directions whose best known point is an E1/V candidate: try its closed-form duals first;
    # when they certify the candidate, no Newton is needed (V corners, type-1 edges).
    if len(cand.points):
        point = pool.points[np.argmax(d @ pool.points.T, axis=1)]
        dist = np.min(np.linalg.norm(point[:, None, :] - cand.points[None], axis=-1), axis=1)
        at_cand = np.nonzero(dist <= 1e-12 * (1.0 + D.scale))[0]
        if len(at_cand):
            upper[at_cand] = _candidate_bounds(D, cand, d[at_cand])
            tight[at_cand] = (
                upper[at_cand] - np.einsum("nk,nk->n", d[at_cand], point[at_cand]) <= gap_tol
            )
            done_extra[at_cand] = True
    ok_any |= tight  # certified: no Newton needed
    for si, (y0, b0) in enumerate(starts):
        # Later starts only for the directions where the earlier ones did not converge.
        run = np.nonzero(~ok_any)[0]
        if len(run) == 0:
            break
        nr = _newton(D, d[run], y0[run], b0[run])
        upper[run] = np.minimum(upper[run], dual_bound(D, d[run], nr.y))
        val = np.where(nr.ok, np.einsum("nk,nk->n", d[run], nr.points), -np.inf)
        better = val > best_val[run]
        sel = run[better]
        best_val[sel] = val[better]
        y_best[sel], b_best[sel] = nr.y[better], nr.beta[better]
        if si == 0:
            y_best[run[~better]] = nr.y[~better]
            b_best[run[~better]] = nr.beta[~better]
        ok_any[run] |= nr.ok
        if np.any(nr.ok):
            pool.add(nr.points[nr.ok], nr.forces[nr.ok])
    newton_ok = ok_any & ~tight
    # Continuation along the critical curve for the directions no start solved (and no
    # closed-form dual certifies), from the nearest converged direction of either set.
    fail = np.nonzero(~ok_any)[0]
    if len(fail):
        fresh = fail[~done_extra[fail]]
        upper[fresh] = np.minimum(upper[fresh], _candidate_bounds(D, cand, d[fresh]))
        done_extra[fail] = True
        best = pool.points[np.argmax(d[fail] @ pool.points.T, axis=1)]
        fail = fail[upper[fail] - np.einsum("nk,nk->n", d[fail], best) > gap_tol]
    src_th = np.concatenate((prev.theta, theta)) if prev is not None else theta
    src_ok = np.concatenate((prev.newton_ok, newton_ok)) if prev is not None else newton_ok
    if len(fail) and np.any(src_ok):
        src_y = np.concatenate((prev.y, y_best)) if prev is not None else y_best
        src_b = np.concatenate((prev.beta, b_best)) if prev is not None else b_best
        conv = np.nonzero(src_ok)[0]
        dist = np.abs(np.mod(theta[fail, None] - src_th[None, conv] + np.pi, 2 * np.pi) - np.pi)
        j = conv[np.argmin(dist, axis=1)]  # first minimum, as the compiled loop
        okc, yc, bc = _continuation(D, pool, src_th[j], src_y[j], src_b[j], theta[fail])
        sel = fail[okc]
        y_best[sel], b_best[sel] = yc[okc], bc[okc]
        upper[sel] = np.minimum(upper[sel], dual_bound(D, d[sel], yc[okc]))
        newton_ok[sel] = True
    point = pool.points[np.argmax(d @ pool.points.T, axis=1)]
    # Where the Newton dual is not tight, try the other dual families: a_i = 0 for each contact
    # (V corners, type-2 flat edges) and the E1 complementary-slackness duals.
    loose = (upper - np.einsum("nk,nk->n", d, point) > gap_tol) & ~done_extra
    if np.any(loose):
        upper[loose] = np.minimum(upper[loose], _candidate_bounds(D, cand, d[loose]))
    ok_any = newton_ok
    return _State(theta, upper, y_best, b_best, ok_any, point)


#: Continuation: at most this many Newton solves per direction, steps down to this (radians).
CONTINUATION_STEPS = 24
CONTINUATION_MIN_STEP = 1e-7
#: A chord normal this close (fraction of the interval) to an end is not used as a new direction.
CHORD_MARGIN = 0.001


def _continuation(
    D: _Dual, pool: _Pool, th0: FloatArray, y0: FloatArray, b0: FloatArray, th1: FloatArray
) -> tuple[Mask, FloatArray, FloatArray]:
    """Newton warm-started along directions from converged ones ``th0`` (with their iterates
    ``y0``, ``b0``) to ``th1``: the step (a fraction of the way) doubles on success and halves on
    failure. Every converged intermediate point joins the pool (it is a verified equilibrium).
    Returns (converged at th1, y, beta), all (N,) / (N, 3)."""
    N = len(th1)
    delta = np.mod(th1 - th0 + np.pi, 2 * np.pi) - np.pi
    yc, bc = y0.copy(), b0.copy()
    y_out, b_out = np.zeros((N, 3)), np.zeros((N, 3))
    done, h = np.zeros(N), np.full(N, 0.25)
    ok = np.zeros(N, dtype=bool)
    active = np.ones(N, dtype=bool)
    for _ in range(CONTINUATION_STEPS):
        idx = np.nonzero(active)[0]
        if len(idx) == 0:
            break
        frac = np.minimum(1.0, done[idx] + h[idx])
        t = th0[idx] + frac * delta[idx]
        nr = _newton(D, np.column_stack((np.cos(t), np.sin(t))), yc[idx], bc[idx])
        if np.any(nr.ok):
            pool.add(nr.points[nr.ok], nr.forces[nr.ok])
        fin = nr.ok & (frac >= 1.0)
        ok[idx[fin]] = True
        y_out[idx[fin]], b_out[idx[fin]] = nr.y[fin], nr.beta[fin]
        active[idx[fin]] = False
        adv = nr.ok & (frac < 1.0)
        ia = idx[adv]
        done[ia], yc[ia], bc[ia] = frac[adv], nr.y[adv], nr.beta[adv]
        h[ia] *= 2.0
        ib = idx[~nr.ok]
        h[ib] *= 0.5
        active[ib[h[ib] * np.abs(delta[ib]) < CONTINUATION_MIN_STEP]] = False
    return ok, y_out, b_out


def _candidate_bounds(D: _Dual, cand: _Candidates, d: FloatArray) -> FloatArray:
    """Smallest bound from the a_i = 0 duals (all three contacts) and the E1 duals."""
    more = [_vertex_duals_all(D, d), _edge_duals_all(D, cand, d)]
    return np.min(dual_bound(D, d[:, None, :], np.concatenate(more, axis=1)), axis=1)


def _merge(a: _State, b: _State, pool: _Pool) -> _State:
    theta = np.concatenate((a.theta, b.theta))
    order = np.argsort(theta, kind="stable")
    d = np.column_stack((np.cos(theta[order]), np.sin(theta[order])))
    return _State(
        theta[order],
        np.concatenate((a.upper, b.upper))[order],
        np.concatenate((a.y, b.y))[order],
        np.concatenate((a.beta, b.beta))[order],
        np.concatenate((a.newton_ok, b.newton_ok))[order],
        pool.points[np.argmax(d @ pool.points.T, axis=1)],
    )


def _interval_errors(S: _State) -> tuple[FloatArray, FloatArray]:
    """Per interval ``(k, k+1)``: the vertex ``o_k`` of consecutive support lines and the bound
    ``dist(o_k, segment(p_k, p_{k+1}))`` (the segment lies in the inner polygon)."""
    d = np.column_stack((np.cos(S.theta), np.sin(S.theta)))
    d2 = np.roll(d, -1, axis=0)
    u2 = np.roll(S.upper, -1)
    det = d[:, 0] * d2[:, 1] - d[:, 1] * d2[:, 0]
    with np.errstate(all="ignore"):
        ox = (S.upper * d2[:, 1] - u2 * d[:, 1]) / det
        oy = (d[:, 0] * u2 - d2[:, 0] * S.upper) / det
    o = np.column_stack((ox, oy))
    err = _seg_dist(o, S.point, np.roll(S.point, -1, axis=0))
    err[~np.isfinite(err)] = np.inf
    return o, err


def _interval_errors_robust(S: _State, centre: FloatArray) -> FloatArray:
    """Per interval ``(k, k+1)``: the bound of the outer vertex it belongs to, with redundant
    (loose) half-planes removed as in ``_outer_bound``. Naive consecutive intersections would
    blow up next to a loose line (its meeting point with a close neighbour flies away) and make
    the refinement insert ever closer directions there."""
    n = len(S.theta)
    d = np.column_stack((np.cos(S.theta), np.sin(S.theta)))
    b = S.upper - d @ centre
    if n < 3 or np.any(b <= 0) or not np.all(np.isfinite(b)):
        return _interval_errors(S)[1]
    _, keep = _hull(d / b[:, None])
    keep = np.sort(keep)
    if len(keep) < 3:
        return _interval_errors(S)[1]
    dk, bk = d[keep], b[keep]
    d2, b2 = np.roll(dk, -1, axis=0), np.roll(bk, -1)
    with np.errstate(all="ignore"):
        o = _consecutive_intersections(dk, bk, d2, b2, centre)
    e, owner = _vertex_errors(S, keep, o)
    gap = np.mod(np.roll(S.theta[keep], -1) - S.theta[keep], 2 * np.pi)
    e[~np.isfinite(e) | (gap >= np.pi)] = np.inf
    return e[owner]


def _vertex_errors(
    S: _State, keep: NDArray[Any], o: FloatArray
) -> tuple[FloatArray, NDArray[np.intp]]:
    """Bound on the distance from each outer vertex ``o_t`` (kept pair ``keep[t], keep[t+1]``)
    to the inner polygon: the smallest distance to the segments ``(p_k, p_{k+1})`` of the support
    points of every direction from ``keep[t]`` to ``keep[t+1]`` (each segment joins two verified
    inner points, so lies in the inner polygon). Also returns each interval's pair index."""
    n = len(S.theta)
    # interval k belongs to the kept pair whose first line is the last kept index <= k
    owner = (np.searchsorted(keep, np.arange(n), side="right") - 1) % len(keep)
    with np.errstate(all="ignore"):
        seg = _seg_dist(o[owner], S.point, np.roll(S.point, -1, axis=0))
    seg[~np.isfinite(seg)] = np.inf
    e = np.full(len(keep), np.inf)
    np.minimum.at(e, owner, seg)
    return e, owner


def _consecutive_intersections(
    dk: FloatArray, bk: FloatArray, d2: FloatArray, b2: FloatArray, centre: FloatArray
) -> FloatArray:
    """Intersections of the support lines ``dk . (x - centre) = bk`` with the next ones
    ``d2 . (x - centre) = b2`` (Cramer's rule; parallel lines give inf/nan)."""
    det = dk[:, 0] * d2[:, 1] - dk[:, 1] * d2[:, 0]
    return (
        np.column_stack(
            ((bk * d2[:, 1] - b2 * dk[:, 1]) / det, (dk[:, 0] * b2 - d2[:, 0] * bk) / det)
        )
        + centre
    )


def _seg_dist(o: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    ab = b - a
    den = np.einsum("nk,nk->n", ab, ab)
    t = np.clip(np.einsum("nk,nk->n", o - a, ab) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    return np.linalg.norm(o - a - t[:, None] * ab, axis=1)


def _outer_bound(S: _State, centre: FloatArray) -> tuple[FloatArray, float]:
    """Outer polygon of the support half-planes and a proven bound on its Hausdorff distance to
    the inner polygon.

    With ``centre`` strictly inside the inner polygon, the half-planes ``d_k . (x - c) <= b_k``
    (``b_k > 0``) that are not redundant are exactly the vertices of the hull of the dual points
    ``d_k / b_k``, in angular order. Every outer vertex is then the meeting point of two
    consecutive kept lines ``a, b``, and its distance to the inner polygon is at most its distance
    to the segment between their (verified, inner) support points.
    """
    d = np.column_stack((np.cos(S.theta), np.sin(S.theta)))
    b = S.upper - d @ centre
    if np.any(b <= 0) or len(b) < 3:
        return np.zeros((0, 2)), np.inf
    _, keep = _hull(d / b[:, None])
    keep = np.sort(keep)  # angular order (theta is sorted)
    dk, bk = d[keep], b[keep]
    d2, b2 = np.roll(dk, -1, axis=0), np.roll(bk, -1)
    gap = np.mod(np.roll(S.theta[keep], -1) - S.theta[keep], 2 * np.pi)
    if len(keep) < 3 or np.any(gap >= np.pi):
        return np.zeros((0, 2)), np.inf
    o = _consecutive_intersections(dk, bk, d2, b2, centre)
    err, _ = _vertex_errors(S, keep, o)
    return o, float(np.max(err))


def critical_region(
    contacts: Sequence[Contact],
    tolerance: float = 1e-4,
    initial_directions: int = 24,
    max_directions: int = 2000,
    max_rounds: int = 25,
    include_candidates: bool = True,
) -> FeasibleRegion:
    """Exact feasible CoM region of three upward, non-collinear contacts (paper Section IV).

    Args:
        contacts: three contacts satisfying ``supports``.
        tolerance: requested bound (metres) on the distance from any point of the true region to
            the returned polygon, >= 1e-9.
        initial_directions: directions of the first vectorised batch.
        max_directions: safety cap on refinement.
        max_rounds: safety cap on refinement rounds.
        include_candidates: False drops the type-1 endpoints ``E1`` and the single-contact
            points ``V`` (MATH.md section 8 shows they are indispensable: on flat ground the rest
            only reaches the medial triangle). For that demonstration only: the result keeps its
            honest, then large, ``tolerance`` and never falls back.

    Returns:
        ``FeasibleRegion`` with ``method="exact-critical"``, vertices that are all verified
        equilibria (forces on or in their cones, residual <= 1e-9), ``outer_vertices`` the certified
        outer polygon and ``tolerance`` the proven bound actually reached (<= the request). If the
        bound cannot be reached (or the stance is outside the assumptions), the conic method runs
        instead and ``method`` says so.
    """
    t0 = time.perf_counter()
    who = (
        "critical_region (use feasible_region(method='exact'), which falls back to the conic "
        "method)"
    )
    pipe = _cpipeline() if include_candidates else None
    if pipe is not None:
        cs, tol = _validated(contacts, tolerance, who)
        return _compiled_region(pipe, cs, tol, t0, initial_directions, max_directions, max_rounds)
    cs, tol, st = _prepare(contacts, tolerance, who)
    D = _dual_data(st)
    cand = _candidates(cs, st)
    if not include_candidates:
        cand = _Candidates(np.zeros((0, 2)), np.zeros((0, 3, 3)), [], [], [])
    quick = _candidate_hull_region(D, cand, cs, tol, t0)
    if quick is not None:
        return quick
    seeds = _seed_points(st)
    pool = _Pool(
        np.concatenate((seeds.com, cand.points)), np.concatenate((seeds.forces, cand.forces))
    )
    if len(pool.points) == 0:
        return _fallback(cs, tol, t0, "no all-on-boundary equilibrium found on the chart")
    theta = np.linspace(0.0, 2.0 * np.pi, initial_directions, endpoint=False)
    S = _solve_directions(D, cand, pool, theta, [_cold_start(D, seeds, cand, theta)])
    target = 0.9 * tol
    reached = False
    stall, best_worst = 0, np.inf
    for _ in range(max_rounds):
        if len(S.theta) >= max_directions:
            break
        err = _interval_errors_robust(S, pool.points.mean(axis=0))
        bad = np.nonzero(err > target)[0]
        if len(bad) == 0:
            reached = True
            break
        # Stagnation (loose certificates that refinement does not tighten): give up early and
        # let the conic method answer, rather than refining forever.
        worst = float(np.max(err))
        stall = stall + 1 if worst > 0.7 * best_worst else 0
        best_worst = min(best_worst, worst)
        if stall >= 3:
            break
        nt, ia, ib, w = _new_directions(S, bad, err[bad] / target)
        if len(S.theta) + len(nt) > max_directions:
            break  # refinement is not converging: the conic method answers instead
        cold_y, cold_b = _cold_start(D, seeds, cand, nt)
        # First start: the nearer converged neighbour; second: the other one (or the seed).
        near_a = w <= 0.5
        j1 = np.where(near_a, ia, ib)
        j2 = np.where(near_a, ib, ia)
        ok1, ok2 = S.newton_ok[j1], S.newton_ok[j2]
        first = np.where(ok1, j1, j2)
        ok_first = ok1 | ok2
        # Both converged: interpolate in angle (second-order accurate on smooth arcs).
        both = (ok1 & ok2)[:, None]
        wa = w[:, None]
        y_i = (1 - wa) * S.y[ia] + wa * S.y[ib]
        b_i = (1 - wa) * S.beta[ia] + wa * S.beta[ib]
        starts = [
            (
                np.where(both, y_i, np.where(ok_first[:, None], S.y[first], cold_y)),
                np.where(both, b_i, np.where(ok_first[:, None], S.beta[first], cold_b)),
            ),
            (
                np.where(ok_first[:, None], S.y[first], cold_y),
                np.where(ok_first[:, None], S.beta[first], cold_b),
            ),
            (
                np.where((ok1 & ok2)[:, None], S.y[j2], cold_y),
                np.where((ok1 & ok2)[:, None], S.beta[j2], cold_b),
            ),
        ]
        S = _merge(S, _solve_directions(D, cand, pool, nt, starts, S), pool)
    # Inner polygon: hull of every verified point.
    pts, frc = pool.points, pool.forces
    verts, idx = _hull(pts)
    centre = verts.mean(axis=0)
    outer, bound = _outer_bound(S, centre)
    if include_candidates and (not reached or not np.isfinite(bound) or bound > tol):
        return _fallback(cs, tol, t0, f"critical bound {bound:.3g} m not reached")
    res = np.max(np.abs(equilibrium_residual4(st, frc[idx])), axis=-1)
    cone = np.max(cone_residual(st, frc[idx]), axis=-1)
    if np.any(res > RESIDUAL_TOL) or np.any(cone > 1e-9):
        return _fallback(cs, tol, t0, "a vertex failed equilibrium verification")
    return _certified(verts, bound, outer, t0)


def _new_directions(
    S: _State, bad: NDArray[np.intp], ratio: FloatArray
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """New directions inside the intervals ``bad``: the outer normal of the chord between the two
    support points (MATH.md section 11: exact on flat edges, a bisection on arcs), plus uniform
    splits where the error is large (on smooth arcs it scales with the square of the gap)."""
    n = len(S.theta)
    th0 = S.theta[bad]
    th1 = np.where(bad + 1 < n, S.theta[(bad + 1) % n], S.theta[0] + 2 * np.pi)
    gap = th1 - th0
    ch = S.point[(bad + 1) % n] - S.point[bad]
    tc = np.mod(np.arctan2(-ch[:, 0], ch[:, 1]) - th0, 2 * np.pi)
    has = (
        (np.hypot(ch[:, 0], ch[:, 1]) > 0)
        & (tc > CHORD_MARGIN * gap)
        & (tc < (1.0 - CHORD_MARGIN) * gap)
    )
    fc = np.where(has, tc / np.where(gap > 0, gap, 1.0), 0.5)
    ratio = np.where(np.isfinite(ratio), ratio, 64.0)
    # (Near corners with a slowly tightening bound the error is only linear in the gap: small
    # ratios get a linear split so that the last rounds do not halve one interval at a time.)
    m = np.clip(np.ceil(np.where(ratio <= 4.0, ratio, 1.3 * np.sqrt(ratio))), 1, 12).astype(int)
    # Per interval k: the chord fraction fc_k, then the uniform splits j / m_k (j = 1..m_k-1)
    # that are not within 0.5 / m_k of it (flattened, intervals in order).
    k_of = np.repeat(np.arange(len(m)), m - 1)
    start = np.cumsum(m - 1) - (m - 1)
    j = np.arange(len(k_of)) - start[k_of] + 1
    frac = j / m[k_of]
    keep = np.abs(frac - fc[k_of]) > 0.5 / m[k_of]
    ks = np.concatenate((np.arange(len(m)), k_of[keep]))
    ws = np.concatenate((fc, frac[keep]))
    pos = np.concatenate((np.full(len(m), -1.0), frac[keep]))
    order = np.lexsort((pos, ks))  # each interval: chord fraction first, then the splits
    w = ws[order]
    ia = bad[ks[order]].astype(int)
    nt = np.mod(S.theta[ia] + w * gap[np.searchsorted(bad, ia)], 2 * np.pi)
    return nt, ia, (ia + 1) % n, w


def _cold_start(
    D: _Dual, seeds: _Seeds, cand: _Candidates, theta: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Start from the best angle-chart seed of each direction; the dual start is the best (lowest
    bound) of the seed's complementary-slackness dual and the candidates' duals."""
    d = np.column_stack((np.cos(theta), np.sin(theta)))
    if len(seeds.com) == 0:
        return np.zeros((len(d), 3)), np.full((len(d), 3), 1.0 / 3.0)
    f = seeds.forces[np.argmax(d @ seeds.com.T, axis=1)]
    # (The a_i = 0 duals are not smooth starting points, so only these two families.)
    ys = [_dual_from_primal(D, d, f)[:, None, :], _edge_duals_all(D, cand, d)]
    Y = np.concatenate(ys, axis=1)
    ck = _ckernels()
    if ck is not None:
        u, qmin = ck.dual_values_max(
            D.M, D.c, D.Jp, D.st.xt, D.st.z, np.ascontiguousarray(d), np.ascontiguousarray(Y)
        )
    else:
        u = np.max(_dual_values(D, d[:, None, :], Y), axis=-1)
        a = _a_of_y(D, d[:, None, :], Y)
        qmin = np.min(np.einsum("nmik,ikl,nmil->nmi", a, D.M, a), axis=-1)
    # Newton needs a smooth start: skip dual points with some a_i = 0 (the V/type-2 family).
    u[qmin < (1e-6 * D.scale) ** 2] = np.inf
    y = Y[np.arange(len(d)), np.argmin(u, axis=1)]
    return y, f[:, :, 2].copy()


def closed_form_region(
    contacts: Sequence[Contact], tolerance: float = 1e-4
) -> FeasibleRegion | None:
    """The region when it is the convex hull of the closed-form pieces alone, else ``None``.

    The type-1 segment endpoints ``E1`` and the single-contact points ``V`` (MATH.md sections 7
    and 8) are computed in closed form; when their hull's edges are certified by the dual bounds
    of the same pieces (to ``tolerance`` metres), that hull is the exact region (for example the
    support triangle whenever every cone holds the vertical, on any terrain). This is the cheap
    first step of ``critical_region``; ``None`` means the region has curved boundary pieces
    (images of the 3A/3B critical curves) and needs the full method or the conic one.
    """
    t0 = time.perf_counter()
    cs, tol, st = _prepare(contacts, tolerance, "closed_form_region")
    return _candidate_hull_region(_dual_data(st), _candidates(cs, st), cs, tol, t0)


def _validated(
    contacts: Sequence[Contact], tolerance: float, who: str
) -> tuple[list[Contact], float]:
    """Validated contacts and tolerance (m); ``ValueError`` naming ``who``."""
    cs = as_contacts(contacts)
    tol = float(tolerance)
    if not (tol >= 1e-9):
        raise ValueError(f"tolerance must be >= 1e-9 m, got {tolerance!r}")
    if not supports(cs):
        raise ValueError(f"{who}: needs three upward, non-collinear contacts")
    return cs, tol


def _prepare(
    contacts: Sequence[Contact], tolerance: float, who: str
) -> tuple[list[Contact], float, Stance3]:
    """Validated contacts, tolerance (m) and the stance data; ``ValueError`` naming ``who``."""
    cs, tol = _validated(contacts, tolerance, who)
    return cs, tol, Stance3.from_contacts(cs)


_WHY = {
    1: "no all-on-boundary equilibrium found on the chart",
    2: "critical bound not reached",
    3: "a vertex failed equilibrium verification",
    4: "degenerate inner polygon",
}


def _compiled_region(
    pipe: ModuleType,
    cs: list[Contact],
    tol: float,
    t0: float,
    initial_directions: int,
    max_directions: int,
    max_rounds: int,
) -> FeasibleRegion:
    """``critical_region`` by the compiled pipeline (``_critical_pipeline.region``), which
    follows the numpy path below step by step and verifies its own vertices."""
    p, n, mu = contact_arrays(cs)
    status, verts, _forces, outer, bound, _ndir = pipe.region(
        p, n, mu, tol, int(initial_directions), int(max_directions), int(max_rounds)
    )
    if status != 0:
        return _fallback(cs, tol, t0, _WHY.get(int(status), "unknown"))
    return _certified(verts, bound, outer, t0)


def _candidate_hull_region(
    D: _Dual, cand: _Candidates, cs: list[Contact], tol: float, t0: float
) -> FeasibleRegion | None:
    """Fast path: when the hull of the closed-form points E1 u V is already the region (e.g. the
    support triangle when every cone holds the vertical), its edge normals are certified by the
    a_i = 0 / E1 duals alone. Returns ``None`` unless the certified bound is below ``tol``."""
    if len(cand.points) < 3:
        return None
    verts, idx = _hull(cand.points)
    if len(verts) < 3:
        return None
    e = np.roll(verts, -1, axis=0) - verts
    nrm = np.column_stack((e[:, 1], -e[:, 0]))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    theta = np.mod(np.arctan2(nrm[:, 1], nrm[:, 0]), 2 * np.pi)
    order = np.argsort(theta)
    d = nrm[order]
    upper = _candidate_bounds(D, cand, d)
    point = verts[order]  # each edge's first vertex supports its normal
    if np.any(upper - np.einsum("nk,nk->n", d, point) > 0.5 * tol):
        return None
    S = _State(
        theta[order],
        upper,
        np.zeros((len(d), 3)),
        np.zeros((len(d), 3)),
        np.zeros(len(d), dtype=bool),
        point,
    )
    outer, bound = _outer_bound(S, verts.mean(axis=0))
    if not (np.isfinite(bound) and bound <= tol):
        return None
    st = D.st
    frc = cand.forces[idx]
    res = np.max(np.abs(equilibrium_residual4(st, frc)), axis=-1)
    cone = np.max(cone_residual(st, frc), axis=-1)
    if np.any(res > RESIDUAL_TOL) or np.any(cone > 1e-9):
        return None
    return _certified(verts, bound, outer, t0)


def _certified(verts: FloatArray, bound: float, outer: FloatArray, t0: float) -> FeasibleRegion:
    """The region of this method: inner polygon, its proven bound (m) and outer polygon."""
    return FeasibleRegion(
        verts,
        METHOD,
        tolerance=float(bound),
        seconds=time.perf_counter() - t0,
        outer_vertices=outer,
    )


def _fallback(cs: list[Contact], tol: float, t0: float, why: str) -> FeasibleRegion:
    from stability.socp import socp_region

    r = socp_region(cs, max(tol, 1e-6))
    return FeasibleRegion(
        r.vertices,
        r.method,
        r.tolerance,
        time.perf_counter() - t0,
        outer_vertices=r.outer_vertices,
        edges=r.edges,
    )


def _hull(pts: FloatArray) -> tuple[FloatArray, FloatArray]:
    """CCW hull vertices and their indices into ``pts`` (scipy's qhull; merged near-duplicates)."""
    ck = _ckernels()
    if ck is not None:
        idx = ck.hull(np.ascontiguousarray(pts, dtype=np.float64))
        if len(idx) >= 3:
            return pts[idx], idx
        return _hull_degenerate(pts)
    from scipy.spatial import ConvexHull

    try:
        h = ConvexHull(pts)
    except Exception:  # degenerate (segment or point): keep the extreme points
        return _hull_degenerate(pts)
    idx = h.vertices
    return pts[idx], idx


def _hull_degenerate(pts: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The extreme points of a degenerate (collinear or single-point) set."""
    c = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    proj = c @ vt[0]
    idx = np.array(sorted({int(np.argmin(proj)), int(np.argmax(proj))}))
    return pts[idx], idx


@dataclass(frozen=True)
class _Seeds:
    com: FloatArray
    forces: FloatArray
    phi: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))


def _seed_points(st: Stance3, n: int = 8) -> _Seeds:
    """All-on-boundary equilibria on an ``n x n`` angle-chart grid, for the three choices of the
    solved contact and both sheets (MATH.md section 9, E-CRIT step 2)."""
    g = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False) + 0.1
    A, B = np.meshgrid(g, g, indexing="ij")
    coms, fs, phis = [], [], []
    for k in range(3):
        cp = angle_chart(st, A, B, solved=k)
        coms.append(cp.com)
        fs.append(cp.forces)
        phis.append(cp.phi)
    return _Seeds(np.concatenate(coms), np.concatenate(fs), np.concatenate(phis))


# The critical curves themselves (study tool): re-exported from curves.py.
from stability.critical.curves import CriticalCurves, CurvePiece, critical_curves  # noqa: E402

__all__ = [
    "METHOD",
    "CriticalCurves",
    "CurvePiece",
    "critical_curves",
    "critical_region",
    "dual_bound",
    "supports",
]
