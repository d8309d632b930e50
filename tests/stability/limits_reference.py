"""Independent conic formulations of equilibrium with force limits, for tests only.

Forces ``f_i`` in the true Coulomb cones (tangents from an SVD null space), ``A_i f_i <= b_i``
per contact (newtons). ``reference_margin``: net force ``m (a - g_vec)``, net torque about the
CoM zero, the largest margin ``t`` (the smaller of every cone margin and every limit's distance,
capped at the weight) in newtons: the CoM is feasible iff ``t >= 0``. ``limited_support``: the
support function of the feasible CoM region. They share nothing with ``stability`` beyond
reading ``position``, ``normal``, ``mu`` and the limit arrays.

Only a ``Solved`` clarabel answer counts. Each problem is tried at the tightest tolerance
first, with the forces in units of the weight (every entry of order one) then in newtons, with
clarabel's default settings, without equilibration and with a larger static regularisation,
until one is ``Solved``; ``ReferenceFailure`` when none is. On drawn stances of
test_socp_compiled.py clarabel's answer at a CoM near a vertex of the region flipped from
``Solved`` to ``InsufficientProgress`` when the CoM moved by 1e-18 m (read as infeasible
before), and an ``AlmostSolved`` support value was 1.1e-6 m off (the tests' slack is 1e-8 m).
"""

from __future__ import annotations

from collections.abc import Callable

import clarabel
import numpy as np
import scipy.sparse as sp

G = 9.81
#: clarabel settings tried in turn (after the defaults) when a solve is not ``Solved``.
_VARIANTS = ({}, {"equilibrate_enable": False}, {"static_regularization_constant": 1e-7})


class ReferenceFailure(RuntimeError):
    """The reference could not answer (no formulation solved): not a verdict on the CoM."""


def _cross(a: np.ndarray) -> np.ndarray:
    x, y, z = a
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _solve(build: Callable, units, tolerances, what: str):
    """``(unit, solution)`` of the first ``Solved`` (or ``PrimalInfeasible``) clarabel solve of
    ``build(unit) -> (q, A, b, cones)`` (no quadratic term) over tolerances, units, settings."""
    statuses = []
    for tol in tolerances:
        for unit in units:
            q, A, b, cones = build(unit)
            for variant in _VARIANTS:
                st = clarabel.DefaultSettings()
                st.verbose = False
                st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = tol
                for key, value in variant.items():
                    setattr(st, key, value)
                n = len(q)
                solver = clarabel.DefaultSolver(
                    sp.csc_matrix((n, n)), q, sp.csc_matrix(A), b, cones, st
                )
                sol = solver.solve()
                status = str(sol.status)
                if status in ("Solved", "PrimalInfeasible"):
                    return unit, sol
                statuses.append(status)
    raise ReferenceFailure(f"{what}: clarabel {statuses}")


def _cone_rows(contacts, nv: int, margin_col: int | None):
    """Rows (3 per contact, SOC) of ``mu n.f - sqrt(1+mu^2) t >= |f_t|`` (``t`` at column
    ``margin_col``, or no margin)."""
    rows = []
    for i, c in enumerate(contacts):
        n = np.asarray(c.normal, dtype=float)
        n = n / np.linalg.norm(n)
        _, _, vt = np.linalg.svd(n.reshape(1, 3))
        blk = np.zeros((3, nv))
        blk[0, 3 * i : 3 * i + 3] = -c.mu * n
        if margin_col is not None:
            blk[0, margin_col] = np.sqrt(1.0 + c.mu**2)
        blk[1:, 3 * i : 3 * i + 3] = -vt[1:]
        rows.append(blk)
    return rows


def reference_margin(contacts, limits, mass, com, acceleration=(0.0, 0.0, 0.0)) -> float:
    """Best margin (newtons) of forces holding a CoM ``com`` (x, y) or (x, y, z); ``limits`` a
    list of ``(A (m, 3), b (m,))`` or None per contact; ``-inf`` when clarabel proves the
    equations infeasible. Raises ``ReferenceFailure`` when no formulation solves."""
    k = len(contacts)
    nv = 3 * k + 1
    c3 = np.zeros(3)
    c3[: len(com)] = com
    weight = mass * G

    def build(unit):
        load = mass * (np.asarray(acceleration, dtype=float) + np.array([0.0, 0.0, G])) / unit
        A_eq = np.zeros((6, nv))
        for i, c in enumerate(contacts):
            A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
            A_eq[3:, 3 * i : 3 * i + 3] = _cross(np.asarray(c.position, dtype=float) - c3)
        cap = np.zeros((1, nv))
        cap[0, -1] = 1.0
        lin_rows, lin_b = [cap], [np.array([weight / unit])]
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
        rows = [A_eq, lin, *_cone_rows(contacts, nv, nv - 1)]
        rhs = np.concatenate((load, np.zeros(3), np.concatenate(lin_b), np.zeros(3 * k)))
        cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(len(lin))]
        cones += [clarabel.SecondOrderConeT(3)] * k
        q = np.zeros(nv)
        q[-1] = -1.0
        return q, np.vstack(rows), rhs, cones

    unit, sol = _solve(build, (weight, 1.0), (1e-10, 1e-9), f"reference_margin at {com}")
    if str(sol.status) == "PrimalInfeasible":
        return -np.inf
    return float(sol.x[-1]) * unit


def limited_support(contacts, d, weight) -> float:
    """``max d . (x, y)`` (metres) over CoMs held by forces in the Coulomb cones and within
    every contact's ``A f <= b`` (newtons, weight ``weight``): variables (f_1..f_k, x, y), the
    six wrench equations written out, clarabel at 1e-11, else 1e-10 or 1e-9 (about one drawn
    stance in five has a direction clarabel solves only so). Raises ``ReferenceFailure``."""
    k = len(contacts)
    nv = 3 * k + 2

    def build(unit):
        w = weight / unit
        A_eq = np.zeros((6, nv))
        for i, c in enumerate(contacts):
            A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
            A_eq[3:, 3 * i : 3 * i + 3] = _cross(np.asarray(c.position, dtype=float))
        # net torque about the origin: sum p_i x f_i = (x, y, 0) x (0, 0, w) = (w y, -w x, 0)
        A_eq[3, 3 * k + 1] = -w
        A_eq[4, 3 * k] = w
        rows, rhs = [A_eq], [np.array([0.0, 0.0, w, 0.0, 0.0, 0.0])]
        cones = [clarabel.ZeroConeT(6)]
        lin, lin_b = [], []
        for i, c in enumerate(contacts):
            if c.force_limits is None:
                continue
            blk = np.zeros((len(c.force_limits.b), nv))
            blk[:, 3 * i : 3 * i + 3] = c.force_limits.A
            lin.append(blk)
            lin_b.append(c.force_limits.b / unit)
        if lin:
            rows.append(np.vstack(lin))
            rhs.append(np.concatenate(lin_b))
            cones.append(clarabel.NonnegativeConeT(len(rhs[-1])))
        rows += _cone_rows(contacts, nv, None)
        rhs.append(np.zeros(3 * k))
        cones += [clarabel.SecondOrderConeT(3)] * k
        q = np.zeros(nv)
        q[3 * k :] = -np.asarray(d, dtype=float)
        return q, np.vstack(rows), np.concatenate(rhs), cones

    _, sol = _solve(build, (weight, 1.0), (1e-11, 1e-10, 1e-9), f"limited_support along {d}")
    if str(sol.status) != "Solved":
        raise ReferenceFailure(f"limited_support along {d}: clarabel {sol.status}")
    return float(-sol.obj_val)
