"""The QPs of the body-pose SQP (``body_pose.solve_body_pose``): each by quadprog
(Goldfarb-Idnani, exact; ``dense_qp``) or by OSQP (ADMM, warm-started across the SQP's
iterations; ``admm_qp`` through OSQP's extension module without the wrapper's conversions),
the hard QP first and, when it is infeasible, the L1-penalised one (slacks per group).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

DEBUG = False


def solve_pose_qp(
    osqp: Any,
    pmat: np.ndarray,
    g: np.ndarray,
    rows: list[np.ndarray],
    hi: list[np.ndarray],
    nb: int,
    groups: list[np.ndarray],
    trust: tuple[float, float],
    dense: bool,
    n_groups: int,
    warm: dict[str, Any],
) -> tuple[np.ndarray | None, str]:
    """Solve the hard-constrained QP over ``nb`` base motion coordinates (then ``n_groups``
    slacks); if it is infeasible, the L1-penalised one (slacks). By OSQP, warm-started from
    the previous iteration's solution (``warm``); with ``dense`` the Goldfarb-Idnani
    active-set solver (quadprog, exact) answers and OSQP only when it cannot. ``trust``: the
    step's bound (m, rad: ``PoseOptions.trust_linear``, ``trust_angular``)."""
    amat = np.vstack(rows)
    uvec = np.concatenate(hi)
    grp = np.concatenate(groups)
    box = np.array([trust[0]] * 3 + [trust[1]] * 3)
    if nb < 6:
        box = np.full(nb, trust[0])
    return solve_stacked(osqp, pmat, g, amat, uvec, grp, box, dense, nb, n_groups, warm)


def solve_stacked(
    osqp: Any, pmat: np.ndarray, g: np.ndarray, amat: np.ndarray, uvec: np.ndarray,
    grp: np.ndarray, trust: np.ndarray, dense: bool, nb: int, n_groups: int,
    warm: dict[str, Any],
) -> tuple[np.ndarray | None, str]:  # fmt: skip
    """``solve_pose_qp`` on the stacked rows, bounds and groups (``trust``: the box)."""
    if not dense:
        return _osqp_qp(osqp, pmat, g, amat, uvec, _soft(amat, grp, n_groups), trust, nb, n_groups,
                        pmat.shape[0], warm)  # fmt: skip
    x = dense_qp(pmat[:nb, :nb], g[:nb], amat, uvec, -trust, trust)
    if isinstance(x, np.ndarray):
        return np.concatenate((x, np.zeros(n_groups))), "solved"
    nx = pmat.shape[0]
    a_soft = _soft(amat, grp, n_groups)
    lo_soft = np.concatenate((-trust, np.zeros(n_groups)))
    hi_soft = np.concatenate((trust, np.full(n_groups, np.inf)))
    if x == "infeasible":
        # Infeasible (out of reach within one trust step, or for good): minimise the
        # violations instead (exact L1 penalty), so the iteration still moves towards
        # feasibility.
        xs = dense_qp(pmat, g, a_soft, uvec, lo_soft, hi_soft)
        if isinstance(xs, np.ndarray):
            return xs, "penalised"
    return _osqp_qp(osqp, pmat, g, amat, uvec, a_soft, trust, nb, n_groups, nx, warm)


def _soft(amat: np.ndarray, grp: np.ndarray, n_groups: int) -> np.ndarray:
    """The constraint rows with each row's slack group (``A x - s_group <= upper``)."""
    slack = np.zeros((amat.shape[0], n_groups))
    slack[np.arange(amat.shape[0]), grp] = -1.0
    return np.hstack((amat, slack))


def dense_qp(
    pmat: np.ndarray, g: np.ndarray, amat: np.ndarray, upper: np.ndarray,
    lo: np.ndarray, hi: np.ndarray,
) -> np.ndarray | str:  # fmt: skip
    """``argmin 1/2 x'Px + g'x`` s.t. ``A x <= upper``, ``lo <= x <= hi`` (infinite bounds
    dropped) by quadprog; ``"infeasible"`` when the constraints are inconsistent, ``"failed"``
    when quadprog cannot answer or is not installed (then OSQP does)."""
    try:  # an optional dependency (the sim extra): OSQP answers without it
        import quadprog
    except ImportError:
        return "failed"
    n = len(g)
    eye = np.eye(n)
    fin_u = np.isfinite(upper)
    fin_lo, fin_hi = np.isfinite(lo), np.isfinite(hi)
    c = np.vstack((-amat[fin_u], eye[fin_lo], -eye[fin_hi])).T
    b = np.concatenate((-upper[fin_u], lo[fin_lo], -hi[fin_hi]))
    try:
        x = quadprog.solve_qp(0.5 * (pmat + pmat.T), -g, c, b, 0)[0]
    except ValueError as exc:
        return "infeasible" if "inconsistent" in str(exc) else "failed"
    if not np.all(np.isfinite(x)):
        return "failed"
    # quadprog is exact up to rounding; a constraint broken beyond it means trouble
    viol = float(np.max(b - c.T @ x, initial=0.0))
    return x if viol <= 1e-9 * (1.0 + float(np.max(np.abs(b), initial=0.0))) else "failed"


def _osqp_qp(
    osqp: Any, pmat: np.ndarray, g: np.ndarray, amat: np.ndarray, uvec: np.ndarray,
    a_soft: np.ndarray, trust: np.ndarray, nb: int, n_groups: int, nx: int,
    warm: dict[str, Any],
) -> tuple[np.ndarray | None, str]:  # fmt: skip
    """The hard QP, then the penalised one, by OSQP (ADMM). The hard QP starts from
    ``warm["start"]`` (primal, dual: the last hard solution of this solve, when the shapes
    agree): successive SQP iterations differ little, so ADMM needs a fraction of its
    cold-start iterations (less than half on recorded walks). A solved hard QP leaves its
    duals in ``warm["y"]`` and ``warm["solved"] = True``."""
    a_hard = np.vstack((amat, np.eye(nb)))
    l_hard = np.concatenate((np.full(len(uvec), -np.inf), -trust))
    u_hard = np.concatenate((uvec, trust))
    start = warm.pop("start", None)
    if start is not None and (len(start[0]) != nb or len(start[1]) != a_hard.shape[0]):
        start = None
    status, x, y = admm_qp(osqp, np.triu(pmat[:nb, :nb]), g[:nb], a_hard, l_hard, u_hard, start)
    if DEBUG:
        print("hard", status)
    if status == "solved" and x is not None:
        warm["y"], warm["solved"] = y, True
    if status in ("solved", "solved inaccurate") and x is not None:
        return np.concatenate((x, np.zeros(n_groups))), "solved"
    a_full = np.vstack((a_soft, np.eye(nx)))
    l_soft = np.concatenate((np.full(len(uvec), -np.inf), -trust, np.zeros(n_groups)))
    u_soft = np.concatenate((uvec, trust, np.full(n_groups, np.inf)))
    status, x, _ = admm_qp(osqp, np.triu(pmat), g, a_full, l_soft, u_soft, None)
    if DEBUG:
        print("soft", status)
    if x is None or not np.all(np.isfinite(x)):
        return None, status
    return x, "penalised"


#: OSQP's settings for the pose QPs (accurate: the SQP's steps end at 5e-5)
_OSQP_SETTINGS = dict(
    verbose=False, eps_abs=1e-7, eps_rel=1e-7, polishing=False, max_iter=4000,
    eps_prim_inf=1e-6, eps_dual_inf=1e-6, check_termination=5,
)  # fmt: skip


def _osqp_ext() -> Any:
    """OSQP's builtin-algebra extension module, or None."""
    try:
        from osqp import ext_builtin
    except ImportError:
        return None
    return ext_builtin


def admm_qp(
    osqp: Any, p_triu: np.ndarray, g: np.ndarray, amat: np.ndarray, lo: np.ndarray,
    up: np.ndarray, start: tuple[np.ndarray, np.ndarray] | None,
) -> tuple[str, np.ndarray | None, np.ndarray | None]:  # fmt: skip
    """``min 1/2 x'Px + g'x`` s.t. ``lo <= A x <= up`` by OSQP (``p_triu``: P's upper
    triangle; ``start``: a warm start, primal and dual): its status, x and y. Through OSQP's
    extension module when it has the one this was written for (the Python wrapper's checks
    and scipy conversions cost as much as the solver's setup on these small problems: the
    same calls, the same answers), else through ``osqp.OSQP``."""
    ext = _osqp_ext()
    solver_cls = getattr(ext, "OSQPSolver", None)
    if solver_cls is None:
        solver = osqp.OSQP(algebra="builtin")
        solver.setup(_csc(p_triu), g, _csc(amat), lo, up, **_OSQP_SETTINGS)
        if start is not None:
            solver.warm_start(x=start[0], y=start[1])
        res = solver.solve(raise_error=False)
        x = None if res.x is None else np.array(res.x)
        return str(res.info.status), x, None if res.y is None else np.array(res.y)
    assert ext is not None
    settings = ext.OSQPSettings()
    ext.osqp_set_default_settings(settings)
    for k, v in _OSQP_SETTINGS.items():
        setattr(settings, k, v)
    inf = float(ext.OSQP_INFTY)
    m, n = amat.shape
    solver = solver_cls(
        ext.CSC(_Csc(p_triu)), np.ascontiguousarray(g, dtype=float), ext.CSC(_Csc(amat)),
        np.maximum(lo, -inf), np.minimum(up, inf), m, n, settings,
    )  # fmt: skip
    if start is not None:
        solver.warm_start(start[0], start[1])
    solver.solve()
    sol = solver.solution
    x = None if sol.x is None else np.array(sol.x)
    y = None if sol.y is None else np.array(sol.y)
    return str(solver.info.status), x, y


class _Csc:
    """A dense array's nonzeros, column by column, as OSQP's extension module reads a CSC
    matrix (``shape``, ``nnz``, ``data``, ``indices``, ``indptr``: scipy's names)."""

    def __init__(self, mat: np.ndarray) -> None:
        mt = mat.T
        nz = mt != 0
        _, rows = np.nonzero(nz)
        self.shape = mat.shape
        self.data = mt[nz]
        self.nnz = len(self.data)
        self.indices = rows.astype(np.int32)
        self.indptr = np.zeros(mat.shape[1] + 1, dtype=np.int32)
        np.cumsum(np.count_nonzero(nz, axis=1), out=self.indptr[1:])


def _csc(mat: np.ndarray) -> sp.csc_matrix:
    """``scipy.sparse.csc_matrix(mat)`` of a dense array, from ``_Csc``'s index arrays."""
    c = _Csc(mat)
    return sp.csc_matrix((c.data, c.indices, c.indptr), shape=c.shape)
