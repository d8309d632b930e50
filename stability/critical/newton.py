"""Newton on the critical-curve (KKT) conditions, vectorised over directions (docs/math.md §6, §9).

For a direction ``d``, the support point of ``Phi(B3)`` (all three forces on their cone
boundaries: a 3A/3B critical curve) solves the three-active minimax conditions of the dual

    phi_i(y) = s (i = 1..3),  sum beta_i grad phi_i(y) = 0,  sum beta_i = 1.

The second group is the equilibrium of the primal forces ``f_i = beta_i (v_i, 1)`` with
``v_i = argmax_{D_i} -a_i . v`` on their cone boundaries; the first makes ``y`` the dual optimum,
i.e. ``d`` normal to the critical curve. Every iterate ``y`` is also a dual point: its
``dual_bound`` is a certified upper bound whether Newton converged or not.

numpy only; ``stability/_numba/critical_kernels.newton1`` is the compiled one-direction version.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stability.contact import FloatArray
from stability.critical.constants import ALPHAS, NEWTON_ITERS, RESIDUAL_TOL
from stability.critical.dual import DualData, a_of_y, dual_values
from stability.critical.parametrization import Mask, equilibrium_residual4


@dataclass
class NewtonResult:
    """Final iterates of a batch of directions.

    Attributes:
        y: (N, 3) dual iterates; beta: (N, 3) multipliers (the vertical forces).
        ok: (N,) whether the forces are a verified all-on-boundary equilibrium.
        forces: (N, 3, 3) weight-scaled forces; points: (N, 2) their CoM (metres).
    """

    y: FloatArray
    beta: FloatArray
    ok: Mask
    forces: FloatArray
    points: FloatArray


@dataclass(frozen=True)
class Pieces:
    """The dual pieces at ``y`` and their derivatives, written out for 2x2 blocks.

    ``phi`` (n, 3); ``vx``, ``vy`` (n, 3) the primal boundary points ``v_i``; ``hxx``, ``hxy``,
    ``hyy`` (n, 3) the Hessian blocks of ``g_i`` in ``a``; ``q`` (n, 3) ``a_i^T M_i a_i``."""

    phi: FloatArray
    vx: FloatArray
    vy: FloatArray
    hxx: FloatArray
    hxy: FloatArray
    hyy: FloatArray
    q: FloatArray


def pieces(D: DualData, d: FloatArray, y: FloatArray) -> Pieces:
    """The dual pieces of directions d (n, 2) at dual points y (n, 3)."""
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
    return Pieces(phi, vx, vy, hxx, hxy, hyy, q)


def newton(
    D: DualData, d: FloatArray, y: FloatArray, beta: FloatArray, iters: int = NEWTON_ITERS
) -> NewtonResult:
    """Newton from dual points ``y`` (N, 3) and multipliers ``beta`` (N, 3) for directions
    ``d`` (N, 2); the forces of the final iterates are verified (``newton_finish``)."""
    with np.errstate(all="ignore"):
        y, beta = _iterate(D, d, y.copy(), beta.copy(), iters)
        return newton_finish(D, d, y, beta)


def _iterate(
    D: DualData, d: FloatArray, y: FloatArray, beta: FloatArray, iters: int
) -> tuple[FloatArray, FloatArray]:
    s = np.max(dual_values(D, d, y), axis=-1)
    tol = 1e-13 * (1.0 + D.scale)
    idx = np.arange(len(d))  # directions still iterating
    for it in range(iters):
        if len(idx) == 0:
            break
        yy, bb, ss, dd = y[idx], beta[idx], s[idx], d[idx]
        pc = pieces(D, dd, yy)
        vt = pc.vx * D.Jp[:, 0] + pc.vy * D.Jp[:, 1]  # (J x~_i) . v_i
        grad = -np.stack((pc.vx, pc.vy, vt), axis=-1)  # (n, 3 pieces, 3)
        R1 = pc.phi - ss[:, None]
        R2 = np.sum(bb[..., None] * grad, axis=1)
        R3 = bb.sum(-1) - 1.0
        err = np.maximum(np.max(np.abs(R1), -1), np.maximum(np.max(np.abs(R2), -1), np.abs(R3)))
        live = err > tol
        if not np.any(live):
            break
        step = _step(D, pc, grad, bb, R1, R2, R3)
        step[~live] = 0.0
        alpha = _step_length(D, dd, yy, pc, step, live & (err > 1e-3 * (1.0 + D.scale)))
        y[idx] = yy + alpha[:, None] * step[:, :3]
        beta[idx] = bb + alpha[:, None] * step[:, 3:6]
        s[idx] = ss + alpha * step[:, 6]
        # Directions whose multipliers stay clearly negative have no three-active optimum (their
        # support point is an E1/V candidate): stop iterating them (speed only).
        hopeless = (it >= 6) & (np.min(beta[idx], axis=-1) < -0.2)
        # ... and those stuck at the rounding floor of R (already accurate to ~1e-11).
        hopeless |= (it >= 10) & (err <= 1e-11 * (1.0 + D.scale))
        idx = idx[live & ~hopeless]
    return y, beta


def _step(
    D: DualData,
    pc: Pieces,
    grad: FloatArray,
    bb: FloatArray,
    R1: FloatArray,
    R2: FloatArray,
    R3: FloatArray,
) -> FloatArray:
    """The Newton step (n, 7) ``(dy, dbeta, ds)`` of the symmetric quasi-definite 7x7 system."""
    Jp = D.Jp
    eps = 1e-13 * (1.0 + D.scale)
    # H = sum_i beta_i A_i^T Ha_i A_i, A_i = [I | J x~_i]
    hjx = pc.hxx * Jp[:, 0] + pc.hxy * Jp[:, 1]
    hjy = pc.hxy * Jp[:, 0] + pc.hyy * Jp[:, 1]
    hjj = hjx * Jp[:, 0] + hjy * Jp[:, 1]
    n = len(bb)
    K = np.zeros((n, 7, 7))
    K[:, 0, 0] = np.sum(bb * pc.hxx, 1) + eps
    K[:, 0, 1] = K[:, 1, 0] = np.sum(bb * pc.hxy, 1)
    K[:, 1, 1] = np.sum(bb * pc.hyy, 1) + eps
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
    return np.asarray(step)


def _step_length(
    D: DualData, dd: FloatArray, yy: FloatArray, pc: Pieces, step: FloatArray, far: Mask
) -> FloatArray:
    """The first of ``ALPHAS`` that keeps every ``|a_i|_M`` above a quarter of its value
    (fraction to the apex: the pieces ``g_i`` are not smooth at ``a_i = 0``, their curvature grows
    like ``1 / |a_i|``) and, while ``far`` from the solution, decreases the convex dual objective
    ``max_i phi_i`` (backtracking); the smallest when none does."""
    a_tr = a_of_y(D, dd[:, None, :], yy[:, None, :] + ALPHAS[None, :, None] * step[:, None, :3])
    q_tr = np.einsum("nmik,ikl,nmil->nmi", a_tr, D.M, a_tr)
    good = np.all(q_tr >= (1.0 / 16.0) * pc.q[:, None, :], axis=-1)
    if np.any(far):
        u0 = np.max(pc.phi, axis=-1)
        f_idx = np.nonzero(far)[0]
        trial = yy[f_idx, None, :] + ALPHAS[None, :, None] * step[f_idx, None, :3]
        ut = np.max(dual_values(D, dd[f_idx, None, :], trial), axis=-1)
        u0f = u0[f_idx, None]
        good[f_idx] &= ut <= u0f + 1e-14 * (D.scale + np.abs(u0f))
    pick = np.where(np.any(good, axis=1), np.argmax(good, axis=1), len(ALPHAS) - 1)
    return np.asarray(ALPHAS[pick])


def newton_finish(D: DualData, d: FloatArray, y: FloatArray, beta: FloatArray) -> NewtonResult:
    """Forces ``f_i = max(beta_i, 0) (v_i, 1)`` of the iterates, their CoM, and whether they are
    a verified equilibrium (finite, ``beta >= -1e-12``, residual <= 1e-2 RESIDUAL_TOL, away from
    the ellipse apexes)."""
    st = D.st
    pc = pieces(D, d, y)
    bclip = np.maximum(beta, 0.0)
    f = np.stack((bclip * pc.vx, bclip * pc.vy, bclip), axis=-1)
    res = np.max(np.abs(equilibrium_residual4(st, f)), axis=-1)
    ok = (
        np.all(np.isfinite(f), axis=(1, 2))
        & (np.min(beta, axis=-1) >= -1e-12)
        & (res <= RESIDUAL_TOL * 1e-2)
        & np.all(pc.q > 1e-24 * D.scale**2, axis=-1)
    )
    pts = np.sum(f[..., 2:3] * st.xt - st.z[:, None] * f[..., :2], axis=-2)
    return NewtonResult(y=y, beta=beta, ok=ok, forces=f, points=pts)


__all__ = ["NewtonResult", "Pieces", "newton", "newton_finish", "pieces"]
