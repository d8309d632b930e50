"""``is_feasible``: can the contacts hold the robot still with its CoM above a point? No region
is computed.

Repeated queries at a stance are usually answered in microseconds by verified certificates
learnt from earlier solves (``certificates.py``: a hull of CoMs held by checked equilibria,
Farkas half-planes from checked dual multipliers); else one small clarabel solve of the
max-margin problem (``max_margin.py``), cached per stance with only its CoM-dependent right-hand
side updated (``conic.py``). World frame, metres.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from numpy.typing import ArrayLike

from stability.contact import Contact
from stability.feasibility.conic import exact_feasible, pyramid_feasible
from stability.feasibility.inputs import validated_query


def is_feasible(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    com_xy: ArrayLike,
    method: str = "exact",
    edges: int = 8,
    mass: float | None = None,
) -> bool:
    """Can the contacts hold the robot still with its CoM above ``com_xy`` (metres, world)?

    ``method="exact"``: true Coulomb cones; ``"polyhedral"``: inscribed ``edges``-sided pyramids
    (conservative). Points within about 1e-6 (of the weight, in cone margin) of the boundary may
    go either way. Bad input raises ``stability.InputError`` naming the field.

    Contacts with ``force_limits`` (``A f <= b``, newtons) need ``mass`` (kg, > 0; the weight
    is ``mass * GRAVITY``): the forces must then also satisfy the limits. Such queries always
    solve (the cached certificates know the cones only).
    """
    cs, xy, n = validated_query(contacts, com_xy, method, edges, mass)
    if method == "polyhedral":
        return pyramid_feasible(cs, xy, n)
    return exact_feasible(cs, xy)


__all__ = ["is_feasible"]
