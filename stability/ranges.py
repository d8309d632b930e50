"""The numerical range in which the stability methods are known to answer right, and the exact
rescaling that brings every stance into it (docs/stability.md, "Numerical range").

Two transformations change no answer and are applied before any method runs:

* **Translation and uniform scaling of the positions.** With ``p_i' = (p_i - c) / S`` and the
  same normals, friction and (weight-scaled) forces, every equilibrium of the original stance is
  one of the new stance and back: the force rows of (1) do not involve positions, and the torque
  rows about ``c`` divide by ``S``. The CoM formula (4c') of docs/math.md §2,
  ``x~ = sum_i (f_i^z x~_i - x_i^z f~_i)``, becomes ``x~ = c~ + S x~'`` because
  ``sum_i f_i^z = 1`` and ``sum_i f~_i = 0``. So the region of the original stance is
  ``c~ + S R'``, its certified tolerance ``S`` times the new one, for every method.
* **Friction on flat ground.** If every normal is exactly ``(0, 0, 1)`` and every contact has
  the same height ``z``, the region is the convex hull of the contacts' horizontal positions
  for every ``mu > 0`` and every cone model (Coulomb cones, inscribed or circumscribed
  pyramids): a cone around the vertical normal only holds forces with ``f_z >= 0`` and contains
  the vertical force, so ``x~ = sum_i f_i^z x~_i - z sum_i f~_i = sum_i f_i^z x~_i`` is a convex
  combination of the ``x~_i`` (``sum_i f~_i = 0``), and purely vertical forces reach every such
  combination. Replacing every ``mu`` by 1 there changes no answer. Not with force limits
  (``Contact.force_limits``): a limit row may involve the tangential force, so the friction then
  matters and must be in range. Translation and scaling stay exact with limits: forces are
  unchanged by them.

What remains is refused with :class:`~stability.errors.OutOfRangeError` naming the value: a
friction outside ``[MIN_MU, MAX_MU]`` (not on flat ground), a coordinate beyond
``MAX_COORDINATE``, or a stance smaller than ``MIN_RELATIVE_SIZE`` of its distance from the
origin (the positions themselves would then carry too few digits of the stance's shape).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stability.cones import FloatArray
from stability.contact import Contact
from stability.errors import OutOfRangeError
from stability.force_limits import has_limits

#: Friction coefficients the methods are valid for. Off flat ground the exact region grows like
#: ``mu`` times the contacts' height differences (at mu = 1e4 it is 1e4 stance sizes across), so a
#: certified tolerance relative to the stance size needs a relative accuracy the solvers do not
#: reach (and minutes); below ``MIN_MU`` the cones are too thin for the solvers' 1e-8 accuracy.
MIN_MU = 1e-4
MAX_MU = 100.0
#: Largest accepted absolute coordinate of a contact (metres).
MAX_COORDINATE = 1e12
#: Smallest accepted stance size (largest distance of a contact from the contacts' centroid)
#: relative to the centroid's distance from the origin.
MIN_RELATIVE_SIZE = 1e-8
#: Friction used on flat ground when a given one is outside ``[MIN_MU, MAX_MU]`` (exact, see
#: the module docstring).
FLAT_MU = 1.0


@dataclass(frozen=True)
class Normalisation:
    """``p' = (p - centre) / scale``: CoMs map back as ``xy = centre[:2] + scale * xy'``."""

    centre: FloatArray  # (3,) metres
    scale: float  # metres

    def to_world(self, xy: FloatArray) -> FloatArray:
        """Normalised (N, 2) points -> world metres."""
        return np.asarray(self.centre[:2] + self.scale * np.asarray(xy, dtype=float).reshape(-1, 2))

    def to_normalised(self, xy: FloatArray) -> FloatArray:
        """World (2,) or (N, 2) points -> normalised."""
        return np.asarray((np.asarray(xy, dtype=float) - self.centre[:2]) / self.scale)


def is_flat(contacts: Sequence[Contact]) -> bool:
    """Every normal exactly vertical and every contact at the same height."""
    z0 = float(contacts[0].position[2])
    return all(
        c.normal[0] == 0.0 and c.normal[1] == 0.0 and float(c.position[2]) == z0 for c in contacts
    )


def check_friction(contacts: Sequence[Contact]) -> list[Contact]:
    """The contacts with friction inside ``[MIN_MU, MAX_MU]``: flat ground's friction replaced
    by ``FLAT_MU`` when some is outside (exact), else ``OutOfRangeError`` naming the contact."""
    bad = [i for i, c in enumerate(contacts) if not MIN_MU <= c.mu <= MAX_MU]
    if not bad:
        return list(contacts)
    if is_flat(contacts) and not has_limits(contacts):
        # not with force limits: a limit row may make tangential forces matter
        return [Contact(c.position, c.normal, FLAT_MU, c.name) for c in contacts]
    c = contacts[bad[0]]
    raise OutOfRangeError(
        f"contacts[{bad[0]}].mu: {c.mu:g} is outside the valid range [{MIN_MU:g}, {MAX_MU:g}] "
        "(any friction is accepted on flat ground: vertical normals at one height)"
    )


def _centre_and_size(contacts: Sequence[Contact]) -> tuple[float, float, float, float]:
    """Centroid ``(cx, cy, cz)`` and size (largest distance of a contact from it) of the
    positions, after checking the coordinate and relative-size range. Plain Python: k is small
    and numpy calls cost microseconds."""
    rows = [c.position.tolist() for c in contacts]
    big = sx = sy = sz = 0.0
    for x, y, z in rows:
        sx += x
        sy += y
        sz += z
        m = max(abs(x), abs(y), abs(z))
        if m > big:
            big = m
    if big > MAX_COORDINATE:
        i, j = next((i, j) for i, r in enumerate(rows) for j in range(3) if abs(r[j]) == big)
        raise OutOfRangeError(
            f"contacts[{i}].position[{j}]: {rows[i][j]:g} m is beyond the valid range "
            f"+-{MAX_COORDINATE:g} m"
        )
    k = len(rows)
    cx, cy, cz = sx / k, sy / k, sz / k
    size2 = 0.0
    for x, y, z in rows:
        d2 = (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2
        if d2 > size2:
            size2 = d2
    size = math.sqrt(size2)
    if k > 1 and size > 0.0:
        far = math.sqrt(cx * cx + cy * cy + cz * cz)
        if size < MIN_RELATIVE_SIZE * far:
            raise OutOfRangeError(
                f"contacts: the stance size {size:g} m is below {MIN_RELATIVE_SIZE:g} of its "
                f"distance {far:g} m from the origin (translate the stance nearer the origin)"
            )
    return cx, cy, cz, size


def check_range(contacts: Sequence[Contact]) -> list[Contact]:
    """The contacts after every range check (friction, coordinates, relative size), with flat
    ground's friction replaced when needed (:func:`check_friction`); ``OutOfRangeError``
    otherwise. For methods that normalise the stance themselves."""
    cs = check_friction(contacts)
    _centre_and_size(cs)
    return cs


def normalisation(contacts: Sequence[Contact]) -> Normalisation:
    """The translation to the contacts' centroid and the scale (the largest distance of a contact
    from it; 1 for a single contact or coincident ones), after checking the coordinate range."""
    cx, cy, cz, size = _centre_and_size(contacts)
    centre = np.array([cx, cy, cz])
    if len(contacts) == 1 or size == 0.0:
        return Normalisation(centre, 1.0)
    return Normalisation(centre, size)


def normalised_contacts(contacts: Sequence[Contact], norm: Normalisation) -> list[Contact]:
    """The contacts with positions ``(p - centre) / scale`` (normals, friction, names kept)."""
    inv = 1.0 / norm.scale
    cx, cy, cz = norm.centre.tolist()
    out = []
    for c in contacts:
        x, y, z = c.position.tolist()
        out.append(c.with_position(((x - cx) * inv, (y - cy) * inv, (z - cz) * inv)))
    return out


def in_range(contacts: Sequence[Contact]) -> tuple[list[Contact], Normalisation]:
    """Validated contacts -> the equivalent normalised stance inside the valid range and the
    map back (both steps exact, see the module docstring), or ``OutOfRangeError``."""
    cs = check_friction(contacts)
    norm = normalisation(cs)
    return normalised_contacts(cs, norm), norm


__all__ = [
    "FLAT_MU",
    "MAX_COORDINATE",
    "MAX_MU",
    "MIN_MU",
    "MIN_RELATIVE_SIZE",
    "Normalisation",
    "check_friction",
    "check_range",
    "in_range",
    "is_flat",
    "normalisation",
    "normalised_contacts",
]
