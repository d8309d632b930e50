"""The controller's QP for one stance set, packed for its solver once and refilled every step.

Variables ``x = (dv, f_S)``: the generalized acceleration ``dv`` (nv) and the world-frame force
of each stance foot (3 per foot, in robot weights). The torques are eliminated with the actuated
rows of the dynamics, ``tau = M_a dv + h_a - J_a^T f`` (torque and force limits stay as rows on
x), so the problem is

.. math::

    \\min_x \\tfrac12 x^T G x + c^T x \\quad \\text{s.t.} \\quad
    M_u dv - J_u^T f = -h_u, \\quad
    \\tau_{lo} \\le M_a dv - J_a^T f \\le \\tau_{hi}, \\quad
    R_{leg} f_{leg} \\le 0, \\quad n_{leg} \\cdot f_{leg} \\le \\phi_{leg}

(``R_leg`` the friction pyramid's rows, which imply ``n . f >= 0``). Only the numbers of ``G``'s
dv block, ``c``, ``M``, ``J``, ``h`` and the bounds change from step to step; a new stance set or
new contacts make a new problem (a few times a gait cycle). Two solvers:

- ``"quadprog"``: Goldfarb-Idnani's dense dual active-set method (``pip install quadprog``); the
  problem is small (nv + 3 per stance foot variables, at most 30);
- ``"osqp"``: OSQP (ADMM) on the problem's fixed sparsity (the tree structure of M and of the
  foot Jacobians), warm-started from the previous step; only the values are updated.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

SOLVERS = ("osqp", "quadprog")
#: ``solver="auto"``: quadprog when it is installed (exact, and 2 to 4 times faster than OSQP on
#: these 24 to 30 variable problems, docs/simulation.md), else OSQP (a dependency).
AUTO = "auto"


def default_solver() -> str:
    """The solver ``"auto"`` stands for: ``"quadprog"`` if importable, else ``"osqp"``."""
    try:
        import quadprog  # noqa: F401
    except ImportError:
        return "osqp"
    return "quadprog"


def resolve_solver(solver: str) -> str:
    """``solver`` with ``"auto"`` resolved (:func:`default_solver`)."""
    return default_solver() if solver == AUTO else solver


#: OSQP's stand-in for an infinite bound.
OSQP_INFINITY = 1e30
#: OSQP's settings (tolerances on rows scaled to robot weights and newton metres). Polishing
#: (an active-set refinement of ADMM's answer) is on: without it hyq's stance feet slid 2.6 mm
#: in the first 4 s of its flat plan (5.1 mm over the plan, above the 5 mm bound), with it 1.0
#: (quadprog's exact answer: 0.5); a tighter eps (1e-6) alone gave 2.9. ``max_iter`` 4000:
#: with the 16-sided pyramids (``wbc.Gains``) 400 iterations left some a1 steps unsolved, and
#: a cold start with an unloading foot's bound and a torque limit both active took 1250
#: (warm-started steps in a simulation take far fewer; the limit only bounds the worst).
OSQP_SETTINGS: dict[str, object] = {
    "verbose": False,
    "warm_starting": True,
    "polishing": True,
    "eps_abs": 1e-5,
    "eps_rel": 1e-5,
    "max_iter": 4000,
    "adaptive_rho": True,
}


class ContactQP:
    """One stance set's QP. ``pyramids[i]`` (edges, 3) and ``normals[i]`` (3,) are the friction
    rows and the unit normal of stance foot ``i``; ``weight`` (N) scales the forces."""

    def __init__(
        self,
        nv: int,
        pyramids: list[FloatArray],
        normals: list[FloatArray],
        w_force: float,
        w_dv: float,
    ) -> None:
        self.nv, self.nj, self.ns = nv, nv - 6, len(pyramids)
        self.nf = 3 * self.ns
        self.n = nv + self.nf
        self.ne = pyramids[0].shape[0] if pyramids else 0
        self.G = np.zeros((self.n, self.n))
        self.G[nv:, nv:] = w_force * np.eye(self.nf)
        self._w_dv = w_dv * np.eye(nv)
        self._pyramids, self._normals = pyramids, normals

    def _cone_blocks(self, first_row: int) -> list[tuple[int, slice, FloatArray, FloatArray]]:
        """Each stance foot's friction rows from ``first_row`` on: (its first row, its force
        columns, its pyramid rows (ne, 3), its normal (3,)); ``ne + 1`` rows a foot (the
        pyramid, then the normal-force bound)."""
        nv, ne = self.nv, self.ne
        return [
            (first_row + i * (ne + 1), slice(nv + 3 * i, nv + 3 * i + 3), rows, nrm)
            for i, (rows, nrm) in enumerate(zip(self._pyramids, self._normals, strict=True))
        ]

    def solve(
        self,
        P: FloatArray,
        c: FloatArray,
        M: FloatArray,
        h: FloatArray,
        JT: FloatArray,
        tau_lo: FloatArray,
        tau_hi: FloatArray,
        fn_max: FloatArray,
        limit_torques: bool = True,
    ) -> tuple[FloatArray | None, str]:
        """``x`` (or None) and "solved" or the solver's reason. ``P`` (nv, nv) and ``c`` (n,)
        are the cost on x without the regularisation; ``JT`` (nv, 3 ns) the stance Jacobians'
        transpose already scaled by the robot weight; ``tau_lo``/``tau_hi`` the bounds on
        ``M_a dv - J_a^T f``; ``fn_max`` the normal-force bounds (robot weights)."""
        raise NotImplementedError


class QuadprogQP(ContactQP):
    """quadprog: ``min 1/2 x^T G x - a^T x  s.t.  C^T x >= b`` (the first ``meq`` equalities).

    ``kernels``: :mod:`planner.sim.wbc_kernels` (or None: numpy) packs the step's numbers."""

    def __init__(
        self,
        nv: int,
        pyramids: list[FloatArray],
        normals: list[FloatArray],
        w_force: float,
        w_dv: float,
        kernels: ModuleType | None = None,
    ) -> None:
        super().__init__(nv, pyramids, normals, w_force, w_dv)
        import quadprog

        self._kernels = kernels
        self._w_dv_scalar = w_dv

        self._quadprog = quadprog
        nv, nj, ne = self.nv, self.nj, self.ne
        self.m = 6 + 2 * nj + self.ns * (ne + 1)
        self.Ct = np.zeros((self.m, self.n))  # rows of C^T
        self.b = np.zeros(self.m)
        for r, cols, rows, nrm in self._cone_blocks(6 + 2 * nj):
            self.Ct[r : r + ne, cols] = -rows
            self.Ct[r + ne, cols] = -nrm
        self._fn_rows = 6 + 2 * nj + ne + np.arange(self.ns) * (ne + 1)

    def solve(
        self,
        P: FloatArray,
        c: FloatArray,
        M: FloatArray,
        h: FloatArray,
        JT: FloatArray,
        tau_lo: FloatArray,
        tau_hi: FloatArray,
        fn_max: FloatArray,
        limit_torques: bool = True,
    ) -> tuple[FloatArray | None, str]:
        nv, nj = self.nv, self.nj
        G, Ct, b = self.G, self.Ct, self.b
        if self._kernels is not None:
            self._kernels.pack_quadprog(
                G, Ct, b, P, self._w_dv_scalar, M, h, JT, tau_lo, tau_hi, self._fn_rows, fn_max
            )
        else:
            G[:nv, :nv] = P + self._w_dv
            Ct[: 6 + nj, :nv] = M
            Ct[: 6 + nj, nv:] = -JT
            Ct[6 + nj : 6 + 2 * nj] = -Ct[6 : 6 + nj]
            b[:6] = -h[:6]
            b[6 : 6 + nj] = tau_lo
            b[6 + nj : 6 + 2 * nj] = -tau_hi
            b[self._fn_rows] = -fn_max
        C, bb = (Ct, b) if limit_torques else (self._no_torque_rows(Ct), self._no_torque_rows(b))
        try:
            x = self._quadprog.solve_qp(G, -c, C.T, bb, 6)[0]
        except ValueError as exc:  # quadprog reports infeasibility as ValueError
            return None, str(exc)
        return x, "solved"

    def _no_torque_rows(self, a: FloatArray) -> FloatArray:
        return np.concatenate([a[:6], a[6 + 2 * self.nj :]])


class OsqpQP(ContactQP):
    """OSQP: ``min 1/2 x^T G x + c^T x  s.t.  l <= A x <= u`` on a fixed sparsity.

    ``m_pattern`` (nv, nv) and ``jt_pattern`` (nv, 3 ns) say which entries of M and of the
    stance Jacobians' transpose can be non-zero (the robot's tree structure)."""

    def __init__(
        self,
        nv: int,
        pyramids: list[FloatArray],
        normals: list[FloatArray],
        w_force: float,
        w_dv: float,
        m_pattern: BoolArray,
        jt_pattern: BoolArray,
    ) -> None:
        super().__init__(nv, pyramids, normals, w_force, w_dv)
        import osqp
        from scipy import sparse

        nv, nj, nf, ne, n = self.nv, self.nj, self.nf, self.ne, self.n
        self.m = 6 + nj + self.ns * (ne + 1)
        self.A = np.zeros((self.m, n))
        self.lo = np.full(self.m, -OSQP_INFINITY)
        self.up = np.zeros(self.m)
        mask = np.zeros((self.m, n), dtype=bool)
        mask[: 6 + nj, :nv] = m_pattern
        mask[: 6 + nj, nv:] = jt_pattern
        for r, cols, rows, nrm in self._cone_blocks(6 + nj):
            self.A[r : r + ne, cols] = rows
            self.A[r + ne, cols] = nrm
            mask[r : r + ne + 1, cols] = True
            self.lo[r + ne] = 0.0
        self._fn_rows = 6 + nj + ne + np.arange(self.ns) * (ne + 1)
        p_mask = np.zeros((n, n), dtype=bool)
        p_mask[:nv, :nv] = np.triu(np.ones((nv, nv), dtype=bool))
        p_mask[nv:, nv:] = np.eye(nf, dtype=bool)
        # Flat (C-order) indices of the pattern's entries in CSC order (column by column).
        self._a_idx = _csc_order(mask)
        self._p_idx = _csc_order(p_mask)
        self._osqp = osqp.OSQP()
        self._osqp.setup(
            sparse.csc_matrix((np.ones(len(self._p_idx)), _ij(p_mask)), shape=(n, n)),
            np.zeros(n),
            sparse.csc_matrix((np.ones(len(self._a_idx)), _ij(mask)), shape=(self.m, n)),
            self.lo,
            np.full(self.m, OSQP_INFINITY),
            **OSQP_SETTINGS,
        )
        self._relaxed = False

    def solve(
        self,
        P: FloatArray,
        c: FloatArray,
        M: FloatArray,
        h: FloatArray,
        JT: FloatArray,
        tau_lo: FloatArray,
        tau_hi: FloatArray,
        fn_max: FloatArray,
        limit_torques: bool = True,
    ) -> tuple[FloatArray | None, str]:
        nv, nj = self.nv, self.nj
        G, A, lo, up = self.G, self.A, self.lo, self.up
        G[:nv, :nv] = P + self._w_dv
        A[: 6 + nj, :nv] = M
        A[: 6 + nj, nv:] = -JT
        lo[:6] = up[:6] = -h[:6]
        if limit_torques:
            lo[6 : 6 + nj], up[6 : 6 + nj] = tau_lo, tau_hi
        else:
            lo[6 : 6 + nj], up[6 : 6 + nj] = -OSQP_INFINITY, OSQP_INFINITY
        up[self._fn_rows] = fn_max
        self._osqp.update(q=c, l=lo, u=up, Px=np.take(G, self._p_idx), Ax=np.take(A, self._a_idx))
        res = self._osqp.solve(raise_error=False)
        status = str(res.info.status)
        # "solved inaccurate" (iteration limit with small residuals) is still a usable control.
        if status.startswith("solved") and res.x is not None and np.all(np.isfinite(res.x)):
            return np.array(res.x), "solved"
        return None, status


def make_qp(
    solver: str,
    nv: int,
    pyramids: list[FloatArray],
    normals: list[FloatArray],
    w_force: float,
    w_dv: float,
    m_pattern: BoolArray,
    jt_pattern: BoolArray,
    kernels: ModuleType | None = None,
) -> ContactQP:
    """The QP of one stance set for ``solver`` (one of :data:`SOLVERS`, or ``"auto"``)."""
    solver = resolve_solver(solver)
    if solver == "quadprog":
        return QuadprogQP(nv, pyramids, normals, w_force, w_dv, kernels)
    if solver == "osqp":
        return OsqpQP(nv, pyramids, normals, w_force, w_dv, m_pattern, jt_pattern)
    from stability.errors import InputError

    raise InputError(f"solver: expected auto, {', '.join(SOLVERS)}, got {solver!r}")


def _ij(mask: BoolArray) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Row and column indices of ``mask``'s entries in CSC order (column by column)."""
    cols, rows = np.nonzero(mask.T)
    return rows, cols


def _csc_order(mask: BoolArray) -> NDArray[np.intp]:
    """Flat (C-order) indices of ``mask``'s entries in CSC order."""
    rows, cols = _ij(mask)
    return rows * mask.shape[1] + cols
