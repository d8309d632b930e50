"""Direct CoM feasibility test and force witness: no region is computed.

``is_feasible(contacts, com_xy)`` answers one question with one small solve; ``force_witness``
returns the contact forces that hold the robot at ``com_xy``: the equilibrium that maximises the
smallest Euclidean distance of a force from its cone boundary (a second-order cone program solved
by clarabel, or a linear program for pyramids). World frame; forces are weight-scaled (the weight
is 1) unless a mass in kilograms is given, then newtons with g = 9.81 m/s^2.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability.contact import Contact, FloatArray, as_contacts, contact_arrays
from stability.equilibrium import (
    EQUILIBRIUM_RHS,
    equilibrium_matrix,
    equilibrium_residual,
    wrench_matrix,
)

G = 9.81  #: m/s^2, gravity used to turn weight-scaled forces into newtons
FEASIBILITY_METHODS = ("exact", "polyhedral")
WITNESS_TOLERANCE = 1e-10  #: clarabel tolerance of the force-witness problem


@dataclass(frozen=True)
class ForceWitness:
    """Contact forces holding a CoM still.

    Attributes:
        forces: (k, 3) world frame, newtons when a mass was given, else weight-scaled.
        cone_margins: (k,) Euclidean distance of each force from its cone's boundary, same units
            as ``forces`` (>= 0: inside). For ``method="polyhedral"`` the distance to the
            inscribed pyramid's boundary.
        residual: max-abs residual of the six equilibrium equations (1) for the weight-scaled
            forces (dimensionless for forces, metres for torques).
        com_xy: (2,) the CoM the forces hold, metres.
        newtons: whether ``forces`` are in newtons.
        method: ``"exact"`` or ``"polyhedral"``.
    """

    forces: FloatArray
    cone_margins: FloatArray
    residual: float
    com_xy: FloatArray
    newtons: bool
    method: str = "exact"

    @property
    def min_margin(self) -> float:
        """The smallest cone margin (units of ``forces``)."""
        return float(np.min(self.cone_margins))

    def to_dict(self) -> dict[str, Any]:
        return {
            "forces": self.forces.tolist(),
            "cone_margins": self.cone_margins.tolist(),
            "residual": self.residual,
            "com": self.com_xy.tolist(),
            "units": "N" if self.newtons else "weight",
            "method": self.method,
        }


_SETTINGS: list[Any] = []


def _settings() -> Any:
    """Shared clarabel settings (created once)."""
    if not _SETTINGS:
        _SETTINGS.append(_clarabel_settings())
    return _SETTINGS[0]


def _clarabel_settings() -> Any:
    import clarabel

    st = clarabel.DefaultSettings()
    st.verbose = False
    st.presolve_enable = False
    st.tol_gap_abs = 1e-10
    st.tol_gap_rel = 1e-10
    st.tol_feas = 1e-10
    return st


def _cone_rows(contacts: Sequence[Contact]) -> FloatArray:
    """Per contact the 3x3 ``[n; s; t]`` rows (world -> contact frame, normal first), (k, 3, 3).
    Any orthonormal tangents do: the Coulomb cone is symmetric about its normal. The tangents
    are those of ``Contact.tangents()`` (axis least aligned with n, crossed with n); plain
    Python, since k is small and each numpy call costs about a microsecond."""
    out = []
    for c in contacts:
        nx, ny, nz = (float(v) for v in c.normal)
        ax, ay, az = abs(nx), abs(ny), abs(nz)
        if ax <= ay and ax <= az:  # axis x: x cross n
            sx, sy, sz = 0.0, -nz, ny
        elif ay <= az:  # axis y
            sx, sy, sz = nz, 0.0, -nx
        else:  # axis z
            sx, sy, sz = -ny, nx, 0.0
        r = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
        sx, sy, sz = sx * r, sy * r, sz * r
        out.append(
            ((nx, ny, nz), (sx, sy, sz), (ny * sz - nz * sy, nz * sx - nx * sz, nx * sy - ny * sx))
        )
    return np.array(out, dtype=float).reshape(-1, 3, 3)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.column_stack(
        (
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        )
    )


_EMPTY_P: dict[int, Any] = {}


def _zero_csc(n: int) -> Any:
    """An n x n all-zero CSC matrix (the quadratic term of an LP/SOCP), cached."""
    if n not in _EMPTY_P:
        import scipy.sparse as sp

        _EMPTY_P[n] = sp.csc_matrix((n, n))
    return _EMPTY_P[n]


def _csc(A: FloatArray) -> Any:
    """Dense -> CSC without scipy's generic conversion overhead."""
    import scipy.sparse as sp

    cols, rows = np.nonzero(A.T)
    indptr = np.zeros(A.shape[1] + 1, dtype=np.int64)
    np.cumsum(np.bincount(cols, minlength=A.shape[1]), out=indptr[1:])
    return sp.csc_matrix((A.T[cols, rows], rows, indptr), shape=A.shape)


def max_margin_equilibrium(
    contacts: Sequence[Contact],
    com_xy: ArrayLike | None = None,
    only: Sequence[int] | None = None,
    correct: bool = True,
) -> tuple[FloatArray, float] | None:
    """Weight-scaled equilibrium forces (k, 3) maximising the smallest cone margin, and that
    margin (possibly negative: then no equilibrium exists), by one clarabel SOCP.

    Without ``com_xy`` any CoM is allowed (the four CoM-free equations ``H f = b``); with it the
    six equations (1). The margin is capped at 1 (the weight) so the problem stays bounded when
    cones reach below the horizontal. With ``only`` just those contacts' margins are maximised
    (the others need only lie in their cones). ``correct=False`` skips the minimum-norm removal
    of the solver's equation residual (when only the margin is wanted). None when clarabel
    fails.
    """
    import clarabel

    p, _, mu = contact_arrays(contacts)
    k = len(p)
    nv = 3 * k + 1
    if com_xy is not None:
        xy = np.asarray(com_xy, dtype=float).reshape(2)
        eq = wrench_matrix(p)
        rhs = np.array([0.0, 0.0, 1.0, xy[1], -xy[0], 0.0])
    else:
        eq = equilibrium_matrix(p)
        rhs = EQUILIBRIUM_RHS
    ne = len(eq)
    A = np.zeros((ne + 1 + 3 * k, nv))
    b = np.zeros(ne + 1 + 3 * k)
    A[:ne, : 3 * k] = eq
    b[:ne] = rhs
    A[ne, -1] = 1.0  # s <= 1
    b[ne] = 1.0
    for i, (rows, m) in enumerate(zip(_cone_rows(contacts), mu, strict=True)):
        r0 = ne + 1 + 3 * i
        A[r0, 3 * i : 3 * i + 3] = -m * rows[0]
        if only is None or i in only:
            A[r0, -1] = np.sqrt(1.0 + m * m)
        A[r0 + 1 : r0 + 3, 3 * i : 3 * i + 3] = -rows[1:]
    q = np.zeros(nv)
    q[-1] = -1.0
    cones = [clarabel.ZeroConeT(ne), clarabel.NonnegativeConeT(1)]
    cones += [clarabel.SecondOrderConeT(3)] * k
    solver = clarabel.DefaultSolver(_zero_csc(nv), q, _csc(A), b, cones, _settings())
    sol = solver.solve()
    status = str(sol.status)
    if status not in ("Solved", "AlmostSolved"):
        return None
    x = np.asarray(sol.x)
    f = x[: 3 * k]
    if correct:
        # Remove the solver's equation residual (minimum-norm correction).
        f = f + np.linalg.lstsq(eq, rhs - eq @ f, rcond=None)[0]
    return f.reshape(k, 3), float(x[-1])


def strict_dual_direction(K: FloatArray) -> FloatArray | None:
    """A ``lambda`` (4,) with every ``K_i lambda`` strictly inside the second-order cone, or
    None when none exists (then the exact region is unbounded). ``K`` (k, 3, 4), see socp.py."""
    import clarabel
    import scipy.sparse as sp

    k = len(K)
    nv = 5
    A = np.zeros((8 + 3 * k, nv))
    b = np.zeros(8 + 3 * k)
    A[:4, :4] = np.eye(4)  # lambda <= 1
    b[:4] = 1.0
    A[4:8, :4] = -np.eye(4)  # -lambda <= 1
    b[4:8] = 1.0
    for i in range(k):
        r0 = 8 + 3 * i
        A[r0 : r0 + 3, :4] = -K[i]
        A[r0, 4] = 1.0
    q = np.zeros(nv)
    q[4] = -1.0
    cones = [clarabel.NonnegativeConeT(8)] + [clarabel.SecondOrderConeT(3)] * k
    solver = clarabel.DefaultSolver(
        sp.csc_matrix((nv, nv)), q, sp.csc_matrix(A), b, cones, _clarabel_settings()
    )
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    x = np.asarray(sol.x)
    if x[4] <= 1e-9:
        return None
    return x[:4]


def _validate(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]], com_xy: ArrayLike, method: str
) -> tuple[list[Contact], FloatArray]:
    cs = as_contacts(contacts)
    if not cs:
        raise ValueError("contacts: need at least one contact, got none")
    if method not in FEASIBILITY_METHODS:
        raise ValueError(f"method must be one of {', '.join(FEASIBILITY_METHODS)}, got {method!r}")
    try:
        xy = np.asarray(com_xy, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"com_xy must be 2 numbers, got {com_xy!r}") from None
    if xy.shape != (2,):
        raise ValueError(f"com_xy must have 2 components (x, y), got {xy.size}")
    if not np.all(np.isfinite(xy)):
        raise ValueError(f"com_xy must be finite, got {xy.tolist()}")
    return cs, xy


def _check_edges(edges: int) -> None:
    if isinstance(edges, bool) or not isinstance(edges, int | np.integer) or edges < 3:
        raise ValueError(f"edges must be an integer >= 3, got {edges!r}")


def is_feasible(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    com_xy: ArrayLike,
    method: str = "exact",
    edges: int = 8,
) -> bool:
    """Can the contacts hold the robot still with its CoM above ``com_xy`` (metres, world)?

    ``method="exact"``: true Coulomb cones; ``"polyhedral"``: inscribed ``edges``-sided pyramids
    (conservative). Repeated queries at a stance are usually answered in microseconds by
    verified certificates learnt from earlier solves (feasibility_certificates.py: a hull of
    CoMs held by checked equilibria, Farkas half-planes from checked dual multipliers); else one
    small clarabel solve, the problem cached per stance with only its CoM-dependent right-hand
    side updated (feasibility_conic.py). No region is computed. Points within about 1e-6 (of
    the weight, in cone margin) of the boundary may go either way.
    """
    cs, xy = _validate(contacts, com_xy, method)
    if method == "polyhedral":
        _check_edges(edges)
        from stability.feasibility.conic import pyramid_feasible

        return pyramid_feasible(cs, xy, int(edges))
    from stability.feasibility.conic import exact_feasible

    return exact_feasible(cs, xy)


def force_witness(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    com_xy: ArrayLike,
    mass: float | None = None,
    method: str = "exact",
    edges: int = 8,
) -> ForceWitness | None:
    """Contact forces (world frame) that hold the CoM above ``com_xy``, or None if none exist.

    The forces maximise the smallest Euclidean distance of any force from its friction cone's
    boundary (``method="exact"``: true cones, an SOCP; ``"polyhedral"``: the inscribed pyramids,
    an LP), i.e. the equilibrium farthest from slipping. ``mass`` in kg gives newtons
    (``g = 9.81``); without it forces are weight-scaled.
    """
    cs, xy = _validate(contacts, com_xy, method)
    if mass is not None:
        m = float(mass)
        if not np.isfinite(m) or m <= 0:
            raise ValueError(f"mass must be finite and > 0 kg, got {mass!r}")
    from stability.feasibility.conic import solve_at

    if method == "polyhedral":
        _check_edges(edges)
        x = solve_at(cs, xy, "pyramid", int(edges), WITNESS_TOLERANCE)
    else:
        x = solve_at(cs, xy, "exact", 0, WITNESS_TOLERANCE)
    if x is None or x[-1] < -1e-9:
        return None
    f = x[:-1].reshape(-1, 3)
    p, _, _ = contact_arrays(cs)
    # Remove the solver's residual on all six equations (minimum-norm correction).
    Gm = wrench_matrix(p)
    w = np.array([0.0, 0.0, 1.0, xy[1], -xy[0], 0.0])
    fv = f.reshape(-1)
    fv = fv + np.linalg.lstsq(Gm, w - Gm @ fv, rcond=None)[0]
    f = fv.reshape(-1, 3)
    if method == "polyhedral":
        from stability.feasibility.lp import pyramid_margins

        margins = pyramid_margins(cs, f, int(edges))
    else:
        margins = exact_cone_margins(cs, f)
    residual = equilibrium_residual(cs, f, xy)
    scale = 1.0 if mass is None else float(mass) * G
    return ForceWitness(f * scale, margins * scale, residual, xy, mass is not None, method)


def exact_cone_margins(contacts: Sequence[Contact], forces: FloatArray) -> FloatArray:
    """Euclidean distance of each force (k, 3) from its Coulomb cone's boundary (>= 0 inside)."""
    out = np.empty(len(contacts))
    for i, (c, f) in enumerate(zip(contacts, np.asarray(forces).reshape(-1, 3), strict=True)):
        fn = float(f @ c.normal)
        ft = float(np.linalg.norm(f - fn * c.normal))
        out[i] = (c.mu * fn - ft) / np.sqrt(1.0 + c.mu**2)
    return out
