"""When the paper's exact method applies: three upward, non-collinear contacts (docs/math.md §4).

``supports`` is the public test (any contact input); ``supports_validated`` and ``validated`` take
the ``Contact`` list that ``as_contacts`` returned once at a public entry, so that internals never
validate the same contacts again.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stability.contact import Contact, as_contacts, check_not_collinear
from stability.errors import InputError, OutOfRangeError

#: Smallest accepted ``(1 + mu^2) n_z^2 - mu^2`` of a contact: the dual ellipses of docs/math.md §9
#: degenerate at the upward limit, so the method keeps this margin from it.
UPWARD_MARGIN = 1e-9


def supports(contacts: Sequence[Contact]) -> bool:
    """True when this method applies: exactly three upward (``n_z > mu / sqrt(1 + mu^2)``)
    contacts whose horizontal projections are not collinear. Invalid input gives False."""
    try:
        cs = as_contacts(contacts)
    except ValueError:
        return False
    return supports_validated(cs)


def supports_validated(cs: Sequence[Contact]) -> bool:
    """``supports`` for contacts already validated by ``as_contacts``."""
    if len(cs) != 3 or not all(c.is_upward for c in cs):
        return False
    try:
        check_not_collinear(cs)
    except ValueError:
        return False
    m = np.array([1.0 + c.mu**2 for c in cs])
    nz = np.array([c.normal[2] for c in cs])
    return bool(np.all(m * nz**2 - (m - 1.0) > UPWARD_MARGIN))


def validated(
    contacts: Sequence[Contact], tolerance: float, who: str
) -> tuple[list[Contact], float]:
    """The contacts (validated once, here) and the tolerance (m, >= 1e-9). Raises
    ``OutOfRangeError`` for the tolerance and ``InputError`` naming ``who`` when the method does
    not apply (both are ``ValueError``)."""
    cs = as_contacts(contacts)
    tol = float(tolerance)
    if not (tol >= 1e-9):
        raise OutOfRangeError(f"tolerance must be >= 1e-9 m, got {tolerance!r}")
    if not supports_validated(cs):
        raise InputError(f"{who}: needs three upward, non-collinear contacts")
    return cs, tol


__all__ = ["UPWARD_MARGIN", "supports", "supports_validated", "validated"]
