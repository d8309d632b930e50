"""Validation of a feasibility query (contacts, CoM, method, edges): done once, at the public
entry (``is_feasible``, ``force_witness``); everything below takes the validated values."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from numpy.typing import ArrayLike

from stability.cones import FloatArray, check_edges
from stability.contact import Contact, validated_contacts
from stability.errors import InputError
from stability.force_limits import has_limits, scaled_contacts, weight_of
from stability.io import real, real_array

#: Cone models of ``is_feasible`` and ``force_witness``.
FEASIBILITY_METHODS = ("exact", "polyhedral")


def validated_query(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    com_xy: ArrayLike,
    method: str,
    edges: object,
    mass: float | None = None,
) -> tuple[list[Contact], FloatArray, int]:
    """Contacts, the CoM (2,) and the edge count (0 for true cones) of a query, or an
    ``InputError`` naming the bad field. Contacts with force limits come back with them
    weight-scaled (``mass`` in kg is then required, ``stability.force_limits``)."""
    cs = validated_contacts(contacts)
    if has_limits(cs):
        cs = scaled_contacts(cs, weight_of(mass, cs))
    elif mass is not None:
        real(mass, "mass", positive=True)
    if method not in FEASIBILITY_METHODS:
        raise InputError(
            f"method: expected one of {', '.join(FEASIBILITY_METHODS)}, got {method!r}"
        )
    xy = real_array(com_xy, "com_xy").reshape(-1)
    if xy.shape != (2,):
        raise InputError(f"com_xy: expected 2 numbers (x, y), got {xy.size}")
    n = check_edges(edges) if method == "polyhedral" else 0
    return cs, xy.astype(float, copy=True), n


__all__ = ["FEASIBILITY_METHODS", "validated_query"]
