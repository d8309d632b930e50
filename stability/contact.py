"""Frictional point contacts: position, unit normal and Coulomb coefficient.

Frame: world, z up, gravity along -z. Units: metres. The normal points out of the terrain into
the robot (the direction in which the ground pushes).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Contact:
    """A frictional point contact.

    Attributes:
        position: contact point in the world frame, metres, shape (3,).
        normal: unit normal pointing out of the terrain into the robot, shape (3,). A normal
            that is not unit length is normalised; a zero normal is an error.
        mu: Coulomb friction coefficient, > 0.
        name: optional label used in error messages and reports (for example ``"LF"``).
    """

    position: FloatArray
    normal: FloatArray
    mu: float
    name: str = field(default="", compare=False)

    def __init__(self, position: ArrayLike, normal: ArrayLike, mu: float, name: str = "") -> None:
        label = f"contact {name!r}" if name else "contact"
        p = _vector3(position, f"{label}: position")
        n = _vector3(normal, f"{label}: normal")
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            raise ValueError(f"{label}: normal must be nonzero, got {n.tolist()}")
        try:
            mu_f = float(mu)
        except (TypeError, ValueError):
            raise ValueError(f"{label}: mu must be a number, got {mu!r}") from None
        if not np.isfinite(mu_f) or mu_f <= 0.0:
            raise ValueError(f"{label}: mu must be finite and > 0, got {mu!r}")
        p.setflags(write=False)
        n = n / norm
        n.setflags(write=False)
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "mu", mu_f)
        object.__setattr__(self, "name", str(name))

    @property
    def label(self) -> str:
        """``contact 'LF'`` or ``contact`` for messages."""
        return f"contact {self.name!r}" if self.name else "contact"

    def tangents(self) -> tuple[FloatArray, FloatArray]:
        """Unit tangents ``(s, t)`` with ``(s, t, n)`` a right-handed orthonormal frame."""
        n = self.normal
        # Pick the world axis least aligned with n for a well-conditioned cross product.
        axis = np.zeros(3)
        axis[int(np.argmin(np.abs(n)))] = 1.0
        s = np.cross(axis, n)
        s /= np.linalg.norm(s)
        t = np.cross(n, s)
        return s, t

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
        return d


def _vector3(value: ArrayLike, what: str) -> FloatArray:
    try:
        v = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be 3 numbers, got {value!r}") from None
    if v.shape != (3,):
        raise ValueError(f"{what} must have 3 components, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{what} must be finite, got {v.tolist()}")
    return v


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
                    raise ValueError(f"missing field(s) {', '.join(missing)}")
                out.append(Contact(c["position"], c["normal"], c["mu"], c.get("name", "")))
            else:
                p, n, mu = c
                out.append(Contact(p, n, mu))
        except (ValueError, TypeError) as exc:
            raise ValueError(f"contact {i}: {exc}") from None
    return out


def contact_arrays(contacts: Sequence[Contact]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Stack contacts into ``positions (k, 3)``, ``normals (k, 3)`` and ``mus (k,)``."""
    p = np.array([c.position for c in contacts], dtype=float).reshape(-1, 3)
    n = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3)
    mu = np.array([c.mu for c in contacts], dtype=float)
    return p, n, mu


def check_not_collinear(contacts: Sequence[Contact], what: str = "this method") -> None:
    """Raise ``ValueError`` if the horizontal projections of 3+ contacts are (nearly) collinear
    or coincide. The threshold is relative to the stance size, never absolute."""
    p, _, _ = contact_arrays(contacts)
    xy = p[:, :2]
    span = float(np.max(np.ptp(xy, axis=0))) if len(xy) else 0.0
    if len(xy) >= 2 and span <= 1e-12 * max(1.0, float(np.max(np.abs(xy)))):
        raise ValueError(f"{what}: the contacts' horizontal projections coincide")
    if len(xy) >= 3:
        centred = xy - xy.mean(axis=0)
        sv = np.linalg.svd(centred, compute_uv=False)
        if sv[1] <= 1e-9 * sv[0]:
            raise ValueError(
                f"{what}: the contacts' horizontal projections are collinear "
                f"(singular values {sv[0]:.3g}, {sv[1]:.3g})"
            )
