"""An independent conic formulation of equilibrium with force limits, for tests only.

Forces ``f_i`` in the true Coulomb cones (tangents from an SVD null space), ``A_i f_i <= b_i``
per contact (newtons), net force ``m (a - g_vec)``, net torque about the CoM zero. The largest
margin ``t`` (the smaller of every cone margin and every limit's distance, capped at the weight)
is returned in newtons: the CoM is feasible iff ``t >= 0``. Shares nothing with ``stability``
beyond reading ``position``, ``normal``, ``mu`` and the limit arrays.

The problem is solved with the forces in units of the weight first (every entry of order one),
then in newtons if clarabel does not solve that one (a reduced-accuracy ``AlmostSolved`` is
taken only when neither scaling is ``Solved``): clarabel's answer on a CoM near a vertex
of the region can flip from ``Solved`` to ``InsufficientProgress`` when the CoM moves by 1e-18 m
(a drawn stance of test_socp_compiled.py), and a failed solve says nothing about feasibility.
"""

from __future__ import annotations

import clarabel
import numpy as np
import scipy.sparse as sp

G = 9.81


class ReferenceFailure(RuntimeError):
    """The reference could not answer (no formulation solved): not a verdict on the CoM."""


def _settings() -> clarabel.DefaultSettings:
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-10
    return st


def _cross(a: np.ndarray) -> np.ndarray:
    x, y, z = a
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def reference_margin(contacts, limits, mass, com, acceleration=(0.0, 0.0, 0.0)) -> float:
    """Best margin (newtons) of forces holding a CoM ``com`` (x, y) or (x, y, z); ``limits`` a
    list of ``(A (m, 3), b (m,))`` or None per contact; ``-inf`` when clarabel proves the
    equations infeasible. Raises ``ReferenceFailure`` when neither scaling solves."""
    statuses, almost = [], []
    for unit in (mass * G, 1.0):
        status, t = _margin(contacts, limits, mass, com, acceleration, unit)
        if status == "Solved":
            return t * unit
        if status == "PrimalInfeasible":
            return -np.inf
        if status == "AlmostSolved":  # reduced accuracy: only when the other scaling fails
            almost.append(t * unit)
        statuses.append(status)
    if almost:
        return almost[0]
    raise ReferenceFailure(f"reference_margin at {com}: clarabel {statuses}")


def _margin(contacts, limits, mass, com, acceleration, unit) -> tuple[str, float]:
    """(clarabel status, margin in units of ``unit`` newtons)."""
    k = len(contacts)
    nv = 3 * k + 1
    c3 = np.zeros(3)
    c3[: len(com)] = com
    load = mass * (np.asarray(acceleration, dtype=float) + np.array([0.0, 0.0, G])) / unit
    A_eq = np.zeros((6, nv))
    for i, c in enumerate(contacts):
        A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i : 3 * i + 3] = _cross(np.asarray(c.position, dtype=float) - c3)
    b_eq = np.concatenate((load, np.zeros(3)))
    rows, rhs = [A_eq], [b_eq]
    cones = [clarabel.ZeroConeT(6)]
    cap = np.zeros((1, nv))
    cap[0, -1] = 1.0
    lin_rows, lin_b = [cap], [np.array([mass * G / unit])]
    for i, lim in enumerate(limits):
        if lim is None:
            continue
        A, b = (np.asarray(v, dtype=float) for v in lim)
        blk = np.zeros((len(A), nv))
        blk[:, 3 * i : 3 * i + 3] = A
        blk[:, -1] = np.linalg.norm(A, axis=1)
        lin_rows.append(blk)
        lin_b.append(b / unit)
    lin = np.vstack(lin_rows)
    rows.append(lin)
    rhs.append(np.concatenate(lin_b))
    cones.append(clarabel.NonnegativeConeT(len(lin)))
    for i, c in enumerate(contacts):
        n = np.asarray(c.normal, dtype=float)
        n = n / np.linalg.norm(n)
        _, _, vt = np.linalg.svd(n.reshape(1, 3))
        blk = np.zeros((3, nv))
        blk[0, 3 * i : 3 * i + 3] = -c.mu * n
        blk[0, -1] = np.sqrt(1.0 + c.mu**2)
        blk[1:, 3 * i : 3 * i + 3] = -vt[1:]
        rows.append(blk)
        rhs.append(np.zeros(3))
        cones.append(clarabel.SecondOrderConeT(3))
    q = np.zeros(nv)
    q[-1] = -1.0
    solver = clarabel.DefaultSolver(
        sp.csc_matrix((nv, nv)),
        q,
        sp.csc_matrix(np.vstack(rows)),
        np.concatenate(rhs),
        cones,
        _settings(),
    )
    sol = solver.solve()
    return str(sol.status), float(sol.x[-1])
