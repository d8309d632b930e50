"""Frictional point contacts: position, unit normal and Coulomb coefficient.

Frame: world, z up, gravity along -z. Units: metres. The normal points out of the terrain into
the robot (the direction in which the ground pushes).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability.cones import FloatArray, tangent_frame
from stability.errors import InputError, OutOfRangeError
from stability.force_limits import ForceLimits, as_force_limits
from stability.io import real, real_array


@dataclass(frozen=True)
class Contact:
    """A frictional point contact.

    Attributes:
        position: contact point in the world frame, metres, shape (3,).
        normal: unit normal pointing out of the terrain into the robot, shape (3,). A normal
            that is not unit length is normalised; a zero normal is an error.
        mu: Coulomb friction coefficient, > 0.
        name: optional label used in error messages and reports (for example ``"LF"``).
        force_limits: optional linear limits ``A f <= b`` on the force the ground applies here
            (world frame, newtons; ``stability.force_limits``), beside the cone. A dict
            ``{"A": [[...]], "b": [...]}`` is accepted. Regions then need the robot's ``mass``.
    """

    position: FloatArray
    normal: FloatArray
    mu: float
    name: str = field(default="", compare=False)
    force_limits: ForceLimits | None = field(default=None, compare=False)

    def __init__(
        self,
        position: ArrayLike,
        normal: ArrayLike,
        mu: float,
        name: str = "",
        *,
        force_limits: ForceLimits | dict[str, Any] | None = None,
    ) -> None:
        label = f"contact {name!r}" if name else "contact"
        p = _vector3(position, f"{label}: position")
        n = _vector3(normal, f"{label}: normal")
        norm = float(np.linalg.norm(n))
        if not norm >= 1e-12:  # also a norm that overflowed
            raise InputError(f"{label}: normal must be nonzero and finite, got {n.tolist()}")
        mu_f = real(mu, f"{label}: mu", positive=True)
        p.setflags(write=False)
        n = n / norm
        n.setflags(write=False)
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "mu", mu_f)
        object.__setattr__(self, "name", str(name))
        object.__setattr__(
            self, "force_limits", as_force_limits(force_limits, f"{label}: force_limits")
        )

    def with_limits(self, force_limits: ForceLimits | None) -> Contact:
        """This contact with other (already validated) limits; nothing else changes."""
        out = object.__new__(Contact)
        for key in ("position", "normal", "mu", "name"):
            object.__setattr__(out, key, getattr(self, key))
        object.__setattr__(out, "force_limits", force_limits)
        return out

    def with_position(self, position: tuple[float, float, float]) -> Contact:
        """This contact moved to ``position`` (three finite floats, metres; e.g. a normalised
        stance's); the normal, friction and name are kept without validating them again."""
        x, y, z = position
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            raise InputError(f"{self.label}: position must be finite, got {list(position)}")
        p = np.array(position, dtype=float)
        p.setflags(write=False)
        out = object.__new__(Contact)
        object.__setattr__(out, "position", p)
        object.__setattr__(out, "normal", self.normal)
        object.__setattr__(out, "mu", self.mu)
        object.__setattr__(out, "name", self.name)
        object.__setattr__(out, "force_limits", self.force_limits)
        return out

    @property
    def label(self) -> str:
        """``contact 'LF'`` or ``contact`` for messages."""
        return f"contact {self.name!r}" if self.name else "contact"

    def tangents(self) -> tuple[FloatArray, FloatArray]:
        """Unit tangents ``(s, t)`` with ``(s, t, n)`` a right-handed orthonormal frame."""
        return tangent_frame(self.normal)

    def frame(self) -> FloatArray:
        """Rotation ``R = [s t n]`` (3x3) from the contact frame to the world frame."""
        s, t = self.tangents()
        return np.column_stack((s, t, self.normal))

    @property
    def is_upward(self) -> bool:
        """True when every nonzero force of the cone has a positive vertical component.

        This is the paper's upward-contact assumption: ``n_z > mu / sqrt(1 + mu^2)``, i.e. the
        tilt of the normal is below ``90 deg - atan(mu)``.
        """
        return bool(self.normal[2] > self.mu / np.sqrt(1.0 + self.mu**2))

    @property
    def holds_vertical(self) -> bool:
        """True when the vertical force ``e = (0, 0, 1)`` lies in the friction cone."""
        nz = self.normal[2]
        return bool(nz > 0 and np.hypot(self.normal[0], self.normal[1]) <= self.mu * nz)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict ``{"position", "normal", "mu"}`` (plus ``"name"`` when set)."""
        d: dict[str, Any] = {
            "position": [float(v) for v in self.position],
            "normal": [float(v) for v in self.normal],
            "mu": self.mu,
        }
        if self.name:
            d["name"] = self.name
        if self.force_limits is not None:
            d["force_limits"] = self.force_limits.to_dict()
        return d


def _vector3(value: ArrayLike, what: str) -> FloatArray:
    """Three finite real numbers (no strings, bools or complex numbers) as a fresh array."""
    return np.array(real_array(value, what, (3,)), dtype=float)


def as_contacts(contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]]) -> list[Contact]:
    """Validate a sequence of contacts, accepting ``Contact``, dicts or ``(p, n, mu)`` tuples.

    Errors name the offending contact by its index (and name, when it has one).
    """
    out: list[Contact] = []
    for i, c in enumerate(contacts):
        try:
            if isinstance(c, Contact):
                out.append(c)
            elif isinstance(c, dict):
                missing = [k for k in ("position", "normal", "mu") if k not in c]
                if missing:
                    raise InputError(f"missing field(s) {', '.join(missing)}")
                out.append(
                    Contact(
                        c["position"],
                        c["normal"],
                        c["mu"],
                        c.get("name", ""),
                        force_limits=c.get("force_limits"),
                    )
                )
            else:
                p, n, mu = c
                out.append(Contact(p, n, mu))
        except (ValueError, TypeError) as exc:
            raise InputError(f"contact {i}: {exc}") from None
    return out


#: Most contacts a stance may have (see docs/stability.md, "Numerical range"): a stance has a
#: handful of contacts and a foot patch a few hundred; the region methods cost about k^2 (the
#: pyramid contour's tableau, the conic solver's factorisations), so larger inputs are refused
#: rather than left to run for minutes.
MAX_CONTACTS = 1000


def validated_contacts(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]], field: str = "contacts"
) -> list[Contact]:
    """:func:`as_contacts` for a public entry point: at least one and at most
    :data:`MAX_CONTACTS` contacts, else an ``InputError`` (``OutOfRangeError`` for too many)."""
    if isinstance(contacts, list) and 0 < len(contacts) <= MAX_CONTACTS:
        return as_contacts(contacts)
    if isinstance(contacts, (str, bytes)) or not isinstance(contacts, Iterable):
        raise InputError(f"{field}: expected a list of contacts, got {type(contacts).__name__}")
    cs: list[Contact] = []
    for c in contacts:
        cs.append(c)  # type: ignore[arg-type]
        if len(cs) > MAX_CONTACTS:
            raise OutOfRangeError(
                f"{field}: more than {MAX_CONTACTS} contacts (the documented maximum k)"
            )
    if not cs:
        raise InputError(f"{field}: need at least one contact, got none")
    return as_contacts(cs)


def contact_arrays(contacts: Sequence[Contact]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Stack contacts into ``positions (k, 3)``, ``normals (k, 3)`` and ``mus (k,)``."""
    p = np.array([c.position for c in contacts], dtype=float).reshape(-1, 3)
    n = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3)
    mu = np.array([c.mu for c in contacts], dtype=float)
    return p, n, mu


def check_not_collinear(contacts: Sequence[Contact], what: str = "this method") -> None:
    """Raise ``InputError`` if the horizontal projections of 3+ contacts are (nearly) collinear
    or coincide. The threshold is relative to the stance size, never absolute."""
    p, _, _ = contact_arrays(contacts)
    xy = p[:, :2]
    span = float(np.max(np.ptp(xy, axis=0))) if len(xy) else 0.0
    if len(xy) >= 2 and span <= 1e-12 * max(1.0, float(np.max(np.abs(xy)))):
        raise InputError(f"{what}: the contacts' horizontal projections coincide")
    if len(xy) >= 3:
        centred = xy - xy.mean(axis=0)
        sv = np.linalg.svd(centred, compute_uv=False)
        if sv[1] <= 1e-9 * sv[0]:
            raise InputError(
                f"{what}: the contacts' horizontal projections are collinear "
                f"(singular values {sv[0]:.3g}, {sv[1]:.3g})"
            )
