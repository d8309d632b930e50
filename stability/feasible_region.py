"""``feasible_region``: the one dispatcher of the region methods. It validates the input once,
brings the stance into the methods' numerical range (``ranges.py``: translation to the
centroid, division by the stance size, flat ground's friction; all exact), runs the method,
maps the region back, and owns every fallback between methods.

Methods (``METHODS``), each a function of this module's registry:
    ``"exact"``: true Coulomb cones, certified. ``exact_algorithm`` (``EXACT_ALGORITHMS``) picks
        the paper's critical-curve method (``stability.critical``, Section IV, three upward
        non-collinear contacts), the conic support-function method (``socp.py``, any stance),
        or ``"auto"``: the paper's method where its assumptions hold (measured about 3x faster
        than the conic one), else the conic method. The region's ``method`` field says which ran.
    ``"polyhedral"``: inscribed ``edges``-sided pyramids; the exact projection of that polytope,
        a conservative region (``polyhedral.py``).
    ``"outer"``: circumscribed pyramids; an outer bound (``polyhedral.py``).

A new method is one function here plus its entry in ``_METHODS`` (or ``_EXACT``): every other
place (the CLI's choices, the planner) imports ``METHODS`` and ``EXACT_ALGORITHMS`` from here.

Every method also answers for an accelerating CoM (``acceleration=``, docs/math.md §14):
``gravito_inertial_region`` rotates the stance so that the gravito-inertial load is vertical,
runs the method there and returns the tilted prism (``stability.gravito_inertial``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability.cones import check_edges
from stability.contact import Contact, validated_contacts
from stability.equilibrium import GRAVITY
from stability.errors import InputError, OutOfRangeError
from stability.force_limits import has_limits, scaled_contacts, weight_of
from stability.gravito_inertial import (
    GravitoInertialRegion,
    apparent_down,
    as_acceleration,
    rotated_contacts,
    rotation_to_vertical,
)
from stability.io import real
from stability.polyhedral import polyhedral_region
from stability.ranges import Normalisation, check_range, in_range
from stability.region import FeasibleRegion

DEFAULT_TOLERANCE = 1e-4  #: metres
#: Finest accepted ``tolerance``, relative to the stance size (the largest distance of a contact
#: from the contacts' centroid): the conic solvers' accuracy is about 1e-8 of it.
MIN_RELATIVE_TOLERANCE = 1e-7


@dataclass(slots=True)
class RegionRequest:
    """What a region method gets: validated contacts normalised into the numerical range
    (centroid at the origin, size 1), the pyramid ``edges`` and the ``tolerance`` in the same
    normalised units."""

    contacts: list[Contact]
    edges: int
    tolerance: float
    exact_algorithm: str
    limited: bool = False  #: some contact carries force limits (weight-scaled by now)


RegionMethod = Callable[[RegionRequest], FeasibleRegion]
_IDENTITY = Normalisation(np.zeros(3), 1.0)


def _paper_method() -> tuple[Callable[..., FeasibleRegion], Callable[..., bool]]:
    """``critical_region`` and ``supports`` of the paper's method, for contacts validated here
    (imported on first use: the critical package loads its numba kernels lazily)."""
    from stability.critical import critical_region_validated, supports_validated

    return critical_region_validated, supports_validated


#: ``region.notes`` when force limits send ``"auto"`` to the conic method.
LIMITS_NOTE = "socp: force limits; the critical-curve method needs pure cones"


def _critical_or_socp(req: RegionRequest) -> FeasibleRegion:
    """``"auto"``: the paper's method where its assumptions hold, else the conic method."""
    if req.limited:
        return _socp(req)
    critical_region, supports = _paper_method()
    if supports(req.contacts):
        # The paper's method (closed-form pieces first, then Newton on the critical-curve
        # conditions); it hands stances it cannot certify (e.g. empty regions) to socp.
        return critical_region(req.contacts, req.tolerance)
    return _socp(req)


def _critical_only(req: RegionRequest) -> FeasibleRegion:
    if req.limited:
        raise InputError(
            "exact_algorithm: 'critical' needs pure friction cones (the critical curves of "
            "docs/math.md §6 know no force limits); use 'auto' or 'socp' with force_limits"
        )
    critical_region, supports = _paper_method()
    if not supports(req.contacts):
        raise InputError(
            "exact_algorithm: 'critical' needs three upward, non-collinear contacts "
            "(every cone above the horizontal: n_z > mu / sqrt(1 + mu^2)); "
            "use 'auto' or 'socp' for this stance"
        )
    return critical_region(req.contacts, req.tolerance)


def _socp(req: RegionRequest) -> FeasibleRegion:
    from stability.socp import socp_region

    return socp_region(req.contacts, req.tolerance)


#: ``exact_algorithm`` name -> method.
_EXACT: dict[str, RegionMethod] = {
    "auto": _critical_or_socp,
    "critical": _critical_only,
    "socp": _socp,
}


def _exact(req: RegionRequest) -> FeasibleRegion:
    return _EXACT[req.exact_algorithm](req)


def _polyhedral(req: RegionRequest) -> FeasibleRegion:
    return polyhedral_region(req.contacts, req.edges, outer=False)


def _outer(req: RegionRequest) -> FeasibleRegion:
    return polyhedral_region(req.contacts, req.edges, outer=True)


#: ``method`` name -> method. Pyramid methods (they take ``edges``) are listed in
#: ``PYRAMID_METHODS``, certified-tolerance methods in ``TOLERANCE_METHODS``.
_METHODS: dict[str, RegionMethod] = {"exact": _exact, "polyhedral": _polyhedral, "outer": _outer}
METHODS = tuple(_METHODS)
EXACT_ALGORITHMS = tuple(_EXACT)
PYRAMID_METHODS = ("polyhedral", "outer")
TOLERANCE_METHODS = ("exact",)


def feasible_region(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    method: str = "exact",
    edges: int = 8,
    tolerance: float = DEFAULT_TOLERANCE,
    exact_algorithm: str = "auto",
    acceleration: ArrayLike | None = None,
    com_height: float = 0.0,
    mass: float | None = None,
) -> FeasibleRegion:
    """Horizontal CoM positions at which the contacts can hold the robot still against gravity
    (or, with ``acceleration``, hold its CoM accelerating with no change of angular momentum).

    Args:
        contacts: 1 <= k <= ``stability.contact.MAX_CONTACTS`` contacts (``Contact``, dicts or
            ``(position, normal, mu)`` tuples; world frame, metres).
        method: one of ``METHODS``: ``"exact"``, ``"polyhedral"`` or ``"outer"``.
        edges: pyramid sides for ``"polyhedral"`` and ``"outer"`` (an integer >= 3).
        tolerance: for ``"exact"``, the certified bound (metres) on the distance from any point
            of the true region to the returned polygon; at least ``MIN_RELATIVE_TOLERANCE``
            times the stance size.
        exact_algorithm: one of ``EXACT_ALGORITHMS``, for ``"exact"``: ``"auto"`` (the paper's
            critical-curve method for three upward, non-collinear contacts, else the conic
            method), ``"critical"`` (the paper's method only; ``InputError`` when the stance is
            outside its assumptions) or ``"socp"`` (the conic method for every stance). Every
            choice is certified; the region's ``method`` field says which ran (the paper's
            method hands stances it cannot certify to the conic method).
        acceleration: ``None`` (static) or the CoM acceleration (m/s^2, world frame, 3 or 2
            numbers): the region is then the cut at ``com_height`` of the tilted prism
            (``gravito_inertial_region(...).at_height(com_height)``, docs/math.md §14).
        com_height: the CoM height (m, world z) the region is for; only with ``acceleration``
            (the static region is the same at every height).
        mass: the robot's mass (kg, > 0; weight ``mass * GRAVITY``), required when a contact
            carries ``force_limits`` (newtons), ignored otherwise (but validated). With limits
            ``"exact"`` runs the conic method (``region.notes`` says so; ``"critical"`` raises
            ``InputError``), ``"polyhedral"`` and ``"outer"`` intersect their pyramids with the
            limits (docs/math.md §15).

    Returns:
        A ``FeasibleRegion`` (possibly empty: an empty region is an answer, not an error).

    Raises:
        InputError: bad input (the message names the field and value), collinear contacts, an
            unbounded region; ``OutOfRangeError`` (a subclass) for values outside the methods'
            numerical range (docs/stability.md, "Numerical range").
    """
    t0 = time.perf_counter()
    cs = validated_contacts(contacts)
    limited = has_limits(cs)
    weight = weight_of(mass, cs) if mass is not None or limited else GRAVITY  # newtons
    if acceleration is not None:
        region_at = gravito_inertial_region(
            cs, acceleration, method, edges, tolerance, exact_algorithm, mass=mass
        ).at_height(com_height)
        return FeasibleRegion(
            region_at.vertices,
            region_at.method,
            region_at.tolerance,
            time.perf_counter() - t0,
            outer_vertices=region_at.outer_vertices,
            edges=region_at.edges,
            notes=region_at.notes,
        )
    if limited:
        cs = scaled_contacts(cs, weight)  # weight-scaled from here on (force_limits.py)
    if method not in _METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    n = check_edges(edges) if method in PYRAMID_METHODS else 8
    tol = DEFAULT_TOLERANCE
    if method in TOLERANCE_METHODS:
        tol = real(tolerance, "tolerance", positive=True)
        if exact_algorithm not in _EXACT:
            raise InputError(
                f"exact_algorithm: expected one of {', '.join(EXACT_ALGORITHMS)}, "
                f"got {exact_algorithm!r}"
            )
    if method in PYRAMID_METHODS:
        # polyhedral_region centres and scales the stance itself (the same exact map), so only
        # the range is checked here
        normalised, norm = check_range(cs), _IDENTITY
    else:
        normalised, norm = in_range(cs)
    if method in TOLERANCE_METHODS and tol < MIN_RELATIVE_TOLERANCE * norm.scale:
        raise OutOfRangeError(
            f"tolerance: {tol:g} m is below {MIN_RELATIVE_TOLERANCE:g} of the stance size "
            f"{norm.scale:g} m (the finest certified accuracy)"
        )
    region = _METHODS[method](
        RegionRequest(normalised, n, tol / norm.scale, exact_algorithm, limited)
    )
    if limited and method == "exact" and LIMITS_NOTE not in region.notes:
        # the conic method's own note (which oracle answered) follows the dispatcher's
        region = replace(region, notes="; ".join(n for n in (LIMITS_NOTE, region.notes) if n))
    if method in TOLERANCE_METHODS and region.tolerance > tol / norm.scale * (1.0 + 1e-9):
        raise OutOfRangeError(
            f"tolerance: {tol:g} m could not be certified for this stance (reached "
            f"{region.tolerance * norm.scale:.3g} m); ask for a larger tolerance"
        )
    if norm is _IDENTITY:
        return region  # the method ran on the stance as given (its ``seconds`` are its own)
    outer = None if region.outer_vertices is None else norm.to_world(region.outer_vertices)
    return FeasibleRegion(
        norm.to_world(region.vertices),
        region.method,
        region.tolerance * norm.scale,
        time.perf_counter() - t0,
        outer_vertices=outer,
        edges=region.edges,
        notes=region.notes,
    )


def gravito_inertial_region(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    acceleration: ArrayLike,
    method: str = "exact",
    edges: int = 8,
    tolerance: float = DEFAULT_TOLERANCE,
    exact_algorithm: str = "auto",
    gravity: float = GRAVITY,
    mass: float | None = None,
) -> GravitoInertialRegion:
    """The CoM positions at which the contacts hold ``m (g_vec - a)`` with no change of angular
    momentum: a prism along the apparent down ``d = (g_vec - a) / |g_vec - a|`` (docs/math.md
    §14). Exact reduction: the stance is rotated about its centroid so that ``d`` points down,
    ``method`` computes the static region of the rotated contacts (the prism's cross-section),
    and the result maps it back (``GravitoInertialRegion.at_height``, ``.margin``,
    ``.contains`` for CoMs at their own heights).

    Args:
        contacts, method, edges, exact_algorithm: as for ``feasible_region``.
        acceleration: the CoM acceleration (m/s^2, world frame; 3 numbers, or 2 for a
            horizontal one); ``a_z > -g`` and the load not within ``MIN_VERTICAL`` of the
            horizontal, else ``InputError``.
        tolerance: for ``"exact"``, the certified bound (m) on the distance from the true
            region to the polygon, in the world-horizontal cut at any height (the section is
            computed to ``tolerance * -d^z``, since the cut stretches it by ``1 / -d^z``).
        gravity: m/s^2 (``GRAVITY``).
        mass: kg, required with ``force_limits`` (newtons): the load the contacts hold is
            ``mass |g_vec - a|``, and the limits rotate with the frame (``A Rot^T f' <= b``).
    """
    cs = validated_contacts(contacts)
    d, load = apparent_down(acceleration, gravity)
    if mass is not None or has_limits(cs):
        weight_of(mass, cs)  # validates mass
    rot = rotation_to_vertical(d)
    pivot = np.mean([c.position for c in cs], axis=0)
    tol = real(tolerance, "tolerance", positive=True) * float(-d[2])
    # the section's weight is mass * load; feasible_region counts mass * GRAVITY
    m_section = None if mass is None else float(mass) * load / GRAVITY
    section = feasible_region(
        rotated_contacts(cs, rot, pivot), method, edges, tol, exact_algorithm, mass=m_section
    )
    return GravitoInertialRegion(section, rot, pivot, as_acceleration(acceleration), float(gravity))


__all__ = [
    "DEFAULT_TOLERANCE",
    "EXACT_ALGORITHMS",
    "LIMITS_NOTE",
    "METHODS",
    "MIN_RELATIVE_TOLERANCE",
    "PYRAMID_METHODS",
    "TOLERANCE_METHODS",
    "RegionRequest",
    "feasible_region",
    "gravito_inertial_region",
]
