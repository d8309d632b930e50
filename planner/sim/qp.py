"""The controller's QP behind one call: ``min 1/2 x^T P x + c^T x  s.t.  l <= A x <= u``.

The problem's structure is fixed between control steps (dense P and A of fixed shape, the same
rows are equalities and the same bounds are infinite), only the numbers change. Two solvers:

- ``"osqp"``: OSQP (ADMM, warm-started from the previous step), the default;
- ``"quadprog"``: Goldfarb-Idnani's dense active-set method (``pip install quadprog``), about
  four times faster on these small dense problems (30 variables, 54 rows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Bounds at or beyond this magnitude are infinite.
INFINITY = 1e29
SOLVERS = ("osqp", "quadprog")


@dataclass
class QPResult:
    x: FloatArray | None
    status: str  #: "solved", or the solver's reason for not solving


class DenseQP:
    """A QP of ``n`` variables and ``m`` constraint rows whose pattern never changes."""

    def __init__(self, n: int, m: int, lower: FloatArray, upper: FloatArray, solver: str) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"solver: expected one of {', '.join(SOLVERS)}, got {solver!r}")
        self.n, self.m, self.solver = n, m, solver
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        self.eq = np.isclose(lower, upper) & (np.abs(lower) < INFINITY)
        self.has_lo = ~self.eq & (lower > -INFINITY)
        self.has_up = ~self.eq & (upper < INFINITY)
        self._mask_t = np.triu(np.ones((n, n))).T.astype(bool)  # CSC order of P's upper part
        if solver == "osqp":
            import osqp
            from scipy import sparse

            self._osqp = osqp.OSQP()
            self._osqp.setup(
                sparse.csc_matrix(np.triu(np.ones((n, n)))),
                np.zeros(n),
                sparse.csc_matrix(np.ones((m, n))),
                np.where(lower > -INFINITY, lower, -1e30),
                np.where(upper < INFINITY, upper, 1e30),
                verbose=False,
                warm_starting=True,
                polishing=False,
                eps_abs=1e-5,
                eps_rel=1e-5,
                max_iter=400,
                adaptive_rho=True,
            )
        else:
            import quadprog

            self._quadprog = quadprog

    def solve(
        self, P: FloatArray, c: FloatArray, A: FloatArray, lower: FloatArray, upper: FloatArray
    ) -> QPResult:
        """Solve with this step's numbers (P symmetric; only its upper triangle is read)."""
        if self.solver == "osqp":
            self._osqp.update(
                q=c,
                l=np.where(lower > -INFINITY, lower, -1e30),
                u=np.where(upper < INFINITY, upper, 1e30),
                Px=P.T[self._mask_t],
                Ax=A.flatten(order="F"),
            )
            res = self._osqp.solve(raise_error=False)  # a failed step keeps the last torques
            status = str(res.info.status)
            # "solved inaccurate" (iteration limit with small residuals) is still a usable
            # control; anything else keeps the previous step's torques.
            ok = status.startswith("solved") and res.x is not None
            return QPResult(np.array(res.x) if ok else None, "solved" if ok else status)
        G = np.triu(P) + np.triu(P, 1).T
        C = np.vstack([A[self.eq], A[self.has_lo], -A[self.has_up]]).T
        b = np.concatenate([lower[self.eq], lower[self.has_lo], -upper[self.has_up]])
        try:
            x = self._quadprog.solve_qp(G, -c, C, b, int(self.eq.sum()))[0]
        except ValueError as exc:  # quadprog reports infeasibility as ValueError
            return QPResult(None, str(exc))
        return QPResult(np.asarray(x), "solved")
