"""The max-margin equilibrium problem, built in this one place for every caller (the cached
``is_feasible`` problems, the force witness, the exact region's emptiness test).

Variables ``(f_1, ..., f_k, s)``: weight-scaled contact forces (world frame) and the smallest
cone margin ``s``, maximised and capped at 1 (the weight) so that the problem stays bounded when
cones reach below the horizontal. Constraints: the equilibrium rows (the six wrench equations
``G f = (e, x x e)`` at a CoM, or the four CoM-free ones ``H f = b``, docs/math.md §2), ``s <= 1``
and, per contact, the margin ``s`` inside its true Coulomb cone (SOC) or inscribed pyramid (LP)
and inside its force limits, when it has any (weight-scaled ``A f + s |A| <= b``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability.cones import FloatArray, FrictionCone, normal_frames, unit_face_rows
from stability.equilibrium import EQUILIBRIUM_RHS, equilibrium_matrix, wrench_matrix
from stability.feasibility.solver import csc, settings, solved, zero_csc
from stability.force_limits import limit_rows


@dataclass
class MaxMarginProblem:
    """Data of one max-margin problem (clarabel's form ``A x + s = b, s in cones``).

    Attributes:
        A, b: constraint matrix (dense) and right-hand side; rows 3 and 4 of ``b`` are the
            CoM-dependent torque rows ``(y, -x)`` when the problem has a CoM.
        q: linear objective (``-s``).
        cones: clarabel cone list.
        eq: the equilibrium matrix (``G`` or ``H``), ``neq`` its row count.
        rows: the pyramids' unit face rows (k, edges, 3), or None for true cones.
    """

    A: FloatArray
    b: FloatArray
    q: FloatArray
    cones: list[Any]
    eq: FloatArray
    neq: int
    rows: FloatArray | None

    def solver(self, tol: float = 1e-10) -> Any:
        """A clarabel solver of this problem."""
        import clarabel

        nv = self.A.shape[1]
        return clarabel.DefaultSolver(
            zero_csc(nv), self.q, csc(self.A), self.b, self.cones, settings(tol)
        )


def max_margin_problem(
    contacts: Sequence[FrictionCone],
    kind: str = "exact",
    edges: int = 0,
    com_xy: FloatArray | None = None,
    with_com: bool = True,
    only: Sequence[int] | None = None,
) -> MaxMarginProblem:
    """The problem for validated contacts. ``kind`` ``"exact"`` (Coulomb cones) or
    ``"pyramid"`` (inscribed ``edges``-pyramids); ``with_com``: the six wrench equations at
    ``com_xy`` (zero CoM when None: set rows 3 and 4 of ``b`` later), else the four CoM-free
    ones. With ``only`` just those contacts' margins enter ``s`` (true cones only)."""
    import clarabel

    p = np.array([c.position for c in contacts], dtype=float).reshape(-1, 3)
    k = len(p)
    nv = 3 * k + 1
    if with_com:
        eq = wrench_matrix(p)
        rhs = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
        if com_xy is not None:
            rhs[3], rhs[4] = com_xy[1], -com_xy[0]
    else:
        eq = equilibrium_matrix(p)
        rhs = EQUILIBRIUM_RHS.copy()
    ne = len(eq)
    rows: FloatArray | None = None
    if kind == "exact":
        n = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3)
        nst = normal_frames(n)
        cone_rows = np.zeros((3 * k, nv))
        for i, c in enumerate(contacts):
            blk = cone_rows[3 * i : 3 * i + 3]
            blk[0, 3 * i : 3 * i + 3] = -c.mu * nst[i, 0]
            if only is None or i in only:
                blk[0, -1] = np.sqrt(1.0 + c.mu * c.mu)
            blk[1:, 3 * i : 3 * i + 3] = -nst[i, 1:]
        tail = [clarabel.SecondOrderConeT(3)] * k
    else:
        n = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3)
        mu = np.array([c.mu for c in contacts], dtype=float)
        rows = unit_face_rows(n, mu, edges)
        cone_rows = np.zeros((k * edges, nv))
        for i in range(k):
            cone_rows[i * edges : (i + 1) * edges, 3 * i : 3 * i + 3] = rows[i]
        cone_rows[:, -1] = 1.0
        tail = [clarabel.NonnegativeConeT(len(cone_rows))]
    # Force limits A_i f_i + s |A_i| <= b_i (weight-scaled, docs/math.md §15): the margin s is
    # also the distance from every limit's hyperplane, so s > 0 is strictly inside them too.
    lim_A, lim_b = limit_rows(contacts)
    lim = np.zeros((len(lim_A), nv))
    lim[:, : 3 * k] = lim_A
    r = 0
    for i, c in enumerate(contacts):
        fl = getattr(c, "force_limits", None)
        if fl is None:
            continue
        if only is None or i in only:
            lim[r : r + fl.rows, -1] = np.linalg.norm(fl.A, axis=1)
        r += fl.rows
    A = np.zeros((ne + 1 + len(lim) + len(cone_rows), nv))
    A[:ne, : 3 * k] = eq
    A[ne, -1] = 1.0  # s <= 1
    A[ne + 1 : ne + 1 + len(lim)] = lim
    A[ne + 1 + len(lim) :] = cone_rows
    b = np.zeros(len(A))
    b[:ne] = rhs
    b[ne] = 1.0
    b[ne + 1 : ne + 1 + len(lim)] = lim_b
    q = np.zeros(nv)
    q[-1] = -1.0
    cones = [clarabel.ZeroConeT(ne), clarabel.NonnegativeConeT(1 + len(lim)), *tail]
    return MaxMarginProblem(A, b, q, cones, eq, ne, rows)


def max_margin_equilibrium(
    contacts: Sequence[FrictionCone],
    com_xy: ArrayLike | None = None,
    only: Sequence[int] | None = None,
    correct: bool = True,
) -> tuple[FloatArray, float] | None:
    """Weight-scaled equilibrium forces (k, 3) maximising the smallest cone margin, and that
    margin (possibly negative: then no equilibrium exists), by one clarabel SOCP.

    Without ``com_xy`` any CoM is allowed (the four CoM-free equations ``H f = b``); with it the
    six equations (1). With ``only`` just those contacts' margins are maximised (the others need
    only lie in their cones). ``correct=False`` skips the minimum-norm removal of the solver's
    equation residual (when only the margin is wanted). None when clarabel fails.
    """
    xy = None if com_xy is None else np.asarray(com_xy, dtype=float).reshape(2)
    prob = max_margin_problem(contacts, "exact", 0, xy, with_com=xy is not None, only=only)
    sol = prob.solver().solve()
    if not solved(sol):
        return None
    x = np.asarray(sol.x)
    k = len(contacts)
    f = x[: 3 * k]
    if correct:
        # Remove the solver's equation residual (minimum-norm correction).
        rhs = prob.b[: prob.neq]
        f = f + np.linalg.lstsq(prob.eq, rhs - prob.eq @ f, rcond=None)[0]
    return f.reshape(k, 3), float(x[-1])


__all__ = ["MaxMarginProblem", "max_margin_equilibrium", "max_margin_problem"]
