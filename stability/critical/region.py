"""The paper's exact three-contact region (Or & Rimon, Section IV; docs/math.md §6 to §9).

``critical_region`` computes the support function of the feasible CoM region ``R~`` with a
certified primal/dual pair per direction:

* **Primal (inner).** By docs/math.md §8, ``R~ = conv(Phi(B3) u E1 u V)``. ``E1`` (the type-1
  segment endpoints, closed form in ``stability.two_contact``) and ``V`` (single contacts whose
  cone holds the vertical) are candidate points (``dual.candidates``). Support points on
  ``Phi(B3)`` (all three forces on their cone boundaries: the 3A/3B critical curves) are found by
  Newton on the critical-curve (KKT) conditions (``newton``), seeded from the angle chart and
  warm-started from neighbouring directions (``refine``). Every kept point carries its forces and
  is a verified equilibrium.
* **Dual (outer).** Any dual point gives a true upper bound on the support value (``dual``); the
  Newton iterate, the ``V`` and the ``E1`` points each provide one, and at the optimum the bound
  equals ``h(d)`` (strong duality).
* ``region.tolerance`` is a proven bound on the Hausdorff distance between the inner polygon and
  the outer polygon of the support half-planes (``certify``): how far the true region reaches
  outside the returned polygon. Directions are refined until it is below the request.

Two implementations, one answer: the numpy reference (``reference_region``, this package) and
the compiled pipeline (``stability/_numba/critical_pipeline.region``), which follows it step by
step. ``critical_region`` runs the compiled one when its kernels are compiled (see
``stability._numba.loader``: a cold cache never makes a call wait), else the reference.

Units: metres, weight-scaled forces, world frame z up. Requires three upward, non-collinear
contacts (``supports``); the dispatcher uses the conic method otherwise.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from types import ModuleType

import numpy as np

from stability.contact import Contact, FloatArray, contact_arrays
from stability.critical.assumptions import supports, validated
from stability.critical.certify import SupportState, hull, outer_bound
from stability.critical.constants import CONE_TOL, METHOD, RESIDUAL_TOL, TARGET_FRACTION
from stability.critical.curves import CriticalCurves, critical_curves  # noqa: F401 (see below)
from stability.critical.dual import (
    NO_CANDIDATES,
    Candidates,
    DualData,
    candidate_bounds,
    candidates,
    dual_data,
)
from stability.critical.parametrization import Stance3, cone_residual, equilibrium_residual4
from stability.critical.refine import DEFAULT_LIMITS, Limits, Pool, refine, seed_points
from stability.region import FeasibleRegion, empty_region

#: Who ``critical_region``'s errors name.
WHO = "critical_region (use feasible_region(method='exact'), which falls back to the conic method)"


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
        contacts: three contacts satisfying ``supports`` (validated here, once).
        tolerance: requested bound (metres) on the distance from any point of the true region to
            the returned polygon, >= 1e-9.
        initial_directions: directions of the first batch.
        max_directions: safety cap on refinement.
        max_rounds: safety cap on refinement rounds.
        include_candidates: False drops the type-1 endpoints ``E1`` and the single-contact
            points ``V`` (docs/math.md §8 shows they are indispensable: on flat ground the rest
            only reaches the medial triangle). For that demonstration only: the result keeps its
            honest, then large, ``tolerance`` and never falls back (numpy reference only).

    Returns:
        ``FeasibleRegion`` with ``method="exact-critical"``, vertices that are all verified
        equilibria (forces on or in their cones, residual <= 1e-9), ``outer_vertices`` the certified
        outer polygon and ``tolerance`` the proven bound actually reached (<= the request). If the
        bound cannot be reached (or the stance is outside the assumptions), the conic method runs
        instead and ``method`` says so.

    Raises:
        InputError: the contacts do not satisfy ``supports``; OutOfRangeError: the tolerance.
    """
    t0 = time.perf_counter()
    cs, tol = validated(contacts, tolerance, WHO)
    limits = Limits(int(initial_directions), int(max_directions), int(max_rounds))
    if not include_candidates:
        return reference_region(cs, tol, limits, include_candidates=False, t0=t0)
    return critical_region_validated(cs, tol, limits, t0)


def critical_region_validated(
    cs: list[Contact], tol: float, limits: Limits = DEFAULT_LIMITS, t0: float | None = None
) -> FeasibleRegion:
    """``critical_region`` for contacts validated once by the caller (``as_contacts`` and
    ``supports_validated`` true; ``tol`` >= 1e-9 m): the compiled pipeline when its kernels are
    ready (``stability._numba.loader``), else the numpy reference. ``t0``: start time
    (``time.perf_counter``) for the region's ``seconds``."""
    t0 = time.perf_counter() if t0 is None else t0
    from stability._numba.loader import critical_pipeline

    pipe = critical_pipeline()
    if pipe is not None:
        return compiled_region(pipe, cs, tol, limits, t0)
    return reference_region(cs, tol, limits, t0=t0)


def reference_region(
    cs: list[Contact],
    tol: float,
    limits: Limits,
    include_candidates: bool = True,
    t0: float | None = None,
) -> FeasibleRegion:
    """The numpy reference of ``critical_region`` (validated contacts, tolerance in metres)."""
    t0 = time.perf_counter() if t0 is None else t0
    st = Stance3.from_validated(cs)
    D = dual_data(st)
    cand = candidates(cs, st) if include_candidates else NO_CANDIDATES
    quick = candidate_hull_region(D, cand, tol, t0)
    if quick is not None:
        return quick
    seeds = seed_points(st)
    pool = Pool(
        np.concatenate((seeds.com, cand.points)), np.concatenate((seeds.forces, cand.forces))
    )
    if len(pool.points) == 0:
        return fallback(cs, tol, t0, "no all-on-boundary equilibrium found on the chart")
    S, reached = refine(D, cand, seeds, pool, TARGET_FRACTION * tol, limits)
    # Inner polygon: hull of every verified point.
    verts, idx = hull(pool.points)
    outer, bound = outer_bound(S, verts.mean(axis=0))
    if include_candidates and (not reached or not np.isfinite(bound) or bound > tol):
        return fallback(cs, tol, t0, f"critical bound {bound:.3g} m not reached")
    if not verified(st, pool.forces[idx]):
        return fallback(cs, tol, t0, "a vertex failed equilibrium verification")
    return certified(verts, bound, outer, t0)


def closed_form_region(
    contacts: Sequence[Contact], tolerance: float = 1e-4
) -> FeasibleRegion | None:
    """The region when it is the convex hull of the closed-form pieces alone, else ``None``.

    The type-1 segment endpoints ``E1`` and the single-contact points ``V`` (docs/math.md §7 and
    §8) are computed in closed form; when their hull's edges are certified by the dual bounds of
    the same pieces (to ``tolerance`` metres), that hull is the exact region (for example the
    support triangle whenever every cone holds the vertical, on any terrain). This is the cheap
    first step of ``critical_region``; ``None`` means the region has curved boundary pieces
    (images of the 3A/3B critical curves) and needs the full method or the conic one.
    """
    t0 = time.perf_counter()
    cs, tol = validated(contacts, tolerance, "closed_form_region")
    st = Stance3.from_validated(cs)
    return candidate_hull_region(dual_data(st), candidates(cs, st), tol, t0)


#: ``critical_pipeline.region``'s certified answers: a polygon, the empty region, a point or
#: a segment (its module docstring).
CERTIFIED = (0, 5, 6)
#: ``critical_pipeline.region``'s other status codes, as fallback reasons.
WHY = {
    1: "no all-on-boundary equilibrium found on the chart and no emptiness certificate",
    2: "critical bound not reached",
    3: "a vertex failed equilibrium verification",
    4: "degenerate inner polygon (a point or a segment) not certified",
}


def compiled_region(
    pipe: ModuleType, cs: list[Contact], tol: float, limits: Limits, t0: float
) -> FeasibleRegion:
    """``critical_region`` by the compiled pipeline (``critical_pipeline.region``), which
    follows the numpy reference step by step and verifies its own vertices."""
    p, n, mu = contact_arrays(cs)
    status, verts, _forces, outer, bound, _ndir = pipe.region(
        p, n, mu, tol, limits.initial_directions, limits.max_directions, limits.max_rounds
    )
    if status not in CERTIFIED:
        return fallback(cs, tol, t0, WHY.get(int(status), "unknown"))
    if len(verts) == 0:  # certified empty (a Farkas vector, status 5)
        return empty_region(METHOD, 0.0, time.perf_counter() - t0)
    return certified(verts, bound, outer, t0)


def candidate_hull_region(
    D: DualData, cand: Candidates, tol: float, t0: float
) -> FeasibleRegion | None:
    """Fast path: when the hull of the closed-form points E1 u V is already the region (e.g. the
    support triangle when every cone holds the vertical), its edge normals are certified by the
    a_i = 0 / E1 duals alone. Returns ``None`` unless the certified bound is below ``tol``."""
    if len(cand.points) < 3:
        return None
    verts, idx = hull(cand.points)
    if len(verts) < 3:
        return None
    e = np.roll(verts, -1, axis=0) - verts
    nrm = np.column_stack((e[:, 1], -e[:, 0]))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    theta = np.mod(np.arctan2(nrm[:, 1], nrm[:, 0]), 2 * np.pi)
    order = np.argsort(theta)
    d = nrm[order]
    upper = candidate_bounds(D, cand, d)
    point = verts[order]  # each edge's first vertex supports its normal
    if np.any(upper - np.einsum("nk,nk->n", d, point) > 0.5 * tol):
        return None
    none = np.zeros((len(d), 3))
    S = SupportState(theta[order], upper, none, none, np.zeros(len(d), dtype=bool), point)
    outer, bound = outer_bound(S, verts.mean(axis=0))
    if not (np.isfinite(bound) and bound <= tol):
        return None
    if not verified(D.st, cand.forces[idx]):
        return None
    return certified(verts, bound, outer, t0)


def verified(st: Stance3, forces: FloatArray) -> bool:
    """Whether every force set (K, 3, 3) holds the unit weight (residual <= RESIDUAL_TOL) with
    every force in its cone (cone residual <= CONE_TOL)."""
    res = np.max(np.abs(equilibrium_residual4(st, forces)), axis=-1)
    cone = np.max(cone_residual(st, forces), axis=-1)
    return not (np.any(res > RESIDUAL_TOL) or np.any(cone > CONE_TOL))


def certified(verts: FloatArray, bound: float, outer: FloatArray, t0: float) -> FeasibleRegion:
    """The region of this method: inner polygon, its proven bound (m) and outer polygon."""
    return FeasibleRegion(
        verts,
        METHOD,
        tolerance=float(bound),
        seconds=time.perf_counter() - t0,
        outer_vertices=outer,
    )


def fallback(cs: list[Contact], tol: float, t0: float, why: str) -> FeasibleRegion:
    """The conic method's region (``stability.socp``) when this one cannot certify (``why``)."""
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


# ``critical_curves`` and ``CriticalCurves`` are re-exported for callers that still import them
# from this module (planner/plots/critical.py); new code imports them from ``stability.critical``.

__all__ = [
    "CERTIFIED",
    "DEFAULT_LIMITS",
    "METHOD",
    "WHY",
    "Limits",
    "closed_form_region",
    "compiled_region",
    "critical_region",
    "critical_region_validated",
    "reference_region",
    "supports",
]
