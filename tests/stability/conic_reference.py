"""An independent conic formulation of static equilibrium, for tests only.

It shares no code with ``stability`` beyond reading contact attributes: the six wrench equations
are written out here (net force = weight, net torque about the origin = CoM torque), tangent
frames come from an SVD null space, and each Coulomb cone is the second-order cone
``(mu n.f, s.f, t.f)`` with the CoM as a free variable when a support value is wanted.
Clarabel solves it.
"""

from __future__ import annotations

import clarabel
import numpy as np
import scipy.sparse as sp


def _settings() -> clarabel.DefaultSettings:
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = 1e-11
    st.tol_gap_rel = 1e-11
    st.tol_feas = 1e-11
    return st


def _tangents(n: np.ndarray) -> np.ndarray:
    """Two orthonormal vectors spanning the plane orthogonal to n (SVD null space)."""
    _, _, vt = np.linalg.svd(n.reshape(1, 3))
    return vt[1:]


def _cross_matrix(a: np.ndarray) -> np.ndarray:
    x, y, z = a
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _problem(contacts, com=None):
    """Rows of ``A v + s = b`` for v = (f_1..f_k, x, y); cones."""
    k = len(contacts)
    nv = 3 * k + 2
    A_eq = np.zeros((6, nv))
    b_eq = np.zeros(6)
    for i, c in enumerate(contacts):
        A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i : 3 * i + 3] = _cross_matrix(np.asarray(c.position, dtype=float))
    # Weight -e at (x, y, 0): sum f = e, sum p x f = -(x, y, 0) x (-e) = (y, -x, 0)... moved left.
    b_eq[2] = 1.0
    A_eq[3, 3 * k + 1] = -1.0  # torque_x = y
    A_eq[4, 3 * k] = 1.0  # torque_y = -x
    rows = [A_eq]
    rhs = [b_eq]
    cones = [clarabel.ZeroConeT(6)]
    if com is not None:
        A_c = np.zeros((2, nv))
        A_c[0, 3 * k] = 1.0
        A_c[1, 3 * k + 1] = 1.0
        rows.append(A_c)
        rhs.append(np.asarray(com, dtype=float))
        cones[0] = clarabel.ZeroConeT(8)
    for i, c in enumerate(contacts):
        n = np.asarray(c.normal, dtype=float)
        n = n / np.linalg.norm(n)
        st = _tangents(n)
        blk = np.zeros((3, nv))
        blk[0, 3 * i : 3 * i + 3] = -c.mu * n
        blk[1:, 3 * i : 3 * i + 3] = -st
        rows.append(blk)
        rhs.append(np.zeros(3))
        cones.append(clarabel.SecondOrderConeT(3))
    return np.vstack(rows), np.concatenate(rhs), cones, nv


def conic_feasible(contacts, com_xy) -> bool | None:
    """True/False when clarabel proves feasibility/infeasibility of holding the CoM at com_xy;
    None when it cannot decide (boundary cases)."""
    A, b, cones, nv = _problem(contacts, com_xy)
    sol = clarabel.DefaultSolver(
        sp.csc_matrix((nv, nv)), np.zeros(nv), sp.csc_matrix(A), b, cones, _settings()
    ).solve()
    s = str(sol.status)
    if s in ("Solved", "AlmostSolved"):
        # Reduced accuracy is accepted only if the returned forces verify: equations and cones.
        v = np.asarray(sol.x)
        slack = b - A @ v
        n_eq = 8  # six wrench equations and the two CoM coordinates
        if np.max(np.abs(slack[:n_eq])) > 1e-7:
            return None
        blocks = slack[n_eq:].reshape(-1, 3)
        if np.any(np.linalg.norm(blocks[:, 1:], axis=1) > blocks[:, 0] + 1e-7):
            return None
        return True
    if s in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        return False
    return None


def conic_support(contacts, direction) -> float:
    """max d . (x, y) over all equilibria (inf when unbounded, -inf when infeasible)."""
    A, b, cones, nv = _problem(contacts)
    q = np.zeros(nv)
    q[-2:] = -np.asarray(direction, dtype=float)
    sol = clarabel.DefaultSolver(
        sp.csc_matrix((nv, nv)), q, sp.csc_matrix(A), b, cones, _settings()
    ).solve()
    s = str(sol.status)
    if s in ("Solved", "AlmostSolved"):
        return -float(sol.obj_val)
    if s == "PrimalInfeasible":
        return -np.inf
    if s == "DualInfeasible":
        return np.inf
    raise RuntimeError(f"reference conic solve failed: {s}")


def polygon_support(vertices, direction) -> float:
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    return float(np.max(v @ np.asarray(direction, dtype=float))) if len(v) else -np.inf
