"""``feasible_region``: one entry point for every method (DESIGN.md, "The stability contract").

Methods:
    ``"exact"``: true Coulomb cones, certified. ``exact_algorithm`` picks the paper's
        critical-curve method (``critical.py``, Section IV, three upward non-collinear contacts),
        the conic support-function method (``socp.py``, any stance), or ``"auto"``: the paper's
        method where its assumptions hold (measured about 3x faster than the conic one), else
        the conic method. The region's ``method`` field says which one ran.
    ``"polyhedral"``: inscribed ``edges``-sided pyramids; the exact projection of that polytope,
        a conservative region (``polyhedral.py``).
    ``"outer"``: circumscribed pyramids; an outer bound (``polyhedral.py``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from stability.contact import Contact, as_contacts
from stability.region import METHODS, FeasibleRegion

DEFAULT_TOLERANCE = 1e-4  #: metres
MIN_TOLERANCE = 1e-6  #: metres
EXACT_ALGORITHMS = ("auto", "critical", "socp")


def feasible_region(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    method: str = "exact",
    edges: int = 8,
    tolerance: float = DEFAULT_TOLERANCE,
    exact_algorithm: str = "auto",
) -> FeasibleRegion:
    """Horizontal CoM positions at which the contacts can hold the robot still against gravity.

    Args:
        contacts: k >= 1 contacts (``Contact``, dicts or ``(position, normal, mu)`` tuples).
        method: ``"exact"``, ``"polyhedral"`` or ``"outer"``.
        edges: pyramid sides for ``"polyhedral"`` and ``"outer"`` (>= 3).
        tolerance: for ``"exact"``, the certified bound (metres) on the distance from any point
            of the true region to the returned polygon, in ``[1e-6, inf)``.
        exact_algorithm: for ``"exact"``: ``"auto"`` (the paper's critical-curve method for
            three upward, non-collinear contacts, else the conic method), ``"critical"`` (the
            paper's method only; ``ValueError`` when the stance is outside its assumptions) or
            ``"socp"`` (the conic method for every stance). Every choice is
            certified; the region's ``method`` field says which ran (the paper's method hands
            stances it cannot certify to the conic method).

    Returns:
        A ``FeasibleRegion`` (possibly empty: an empty region is an answer, not an error).
    """
    cs = as_contacts(contacts)
    if not cs:
        raise ValueError("contacts: need at least one contact, got none")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "exact":
        tol = float(tolerance)
        if not (tol >= MIN_TOLERANCE):  # also rejects NaN
            raise ValueError(f"tolerance must be >= {MIN_TOLERANCE} m, got {tolerance!r}")
        if exact_algorithm not in EXACT_ALGORITHMS:
            raise ValueError(
                f"exact_algorithm must be one of {', '.join(EXACT_ALGORITHMS)}, "
                f"got {exact_algorithm!r}"
            )
        return _exact(cs, tol, exact_algorithm)
    if isinstance(edges, bool) or not isinstance(edges, int) or edges < 3:
        raise ValueError(f"edges must be an integer >= 3, got {edges!r}")
    from stability.polyhedral import polyhedral_region

    return polyhedral_region(cs, edges, outer=(method == "outer"))


def _exact(contacts: list[Contact], tolerance: float, algorithm: str) -> FeasibleRegion:
    if algorithm != "socp":
        from stability.critical.region import critical_region, supports

        if supports(contacts):
            # The paper's method (closed-form pieces first, then Newton on the critical-curve
            # conditions); it hands stances it cannot certify (e.g. empty regions) to socp.
            return critical_region(contacts, tolerance)
        if algorithm == "critical":
            raise ValueError(
                "exact_algorithm 'critical' needs three upward, non-collinear contacts "
                "(every cone above the horizontal: n_z > mu / sqrt(1 + mu^2)); "
                "use 'auto' or 'socp' for this stance"
            )
    from stability.socp import socp_region

    return socp_region(contacts, tolerance)
