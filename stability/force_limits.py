"""Linear force limits of one contact: ``A f <= b`` beside the friction cone (docs/math.md §15).

``f`` is the force the ground applies to the robot at the contact, world frame, **newtons**
(for example a leg's torque limits ``|J^T f + g_leg| <= tau_max`` written as rows). The region
methods work with weight-scaled forces (the weight is 1): the dispatcher turns the limits into
that unit once, with ``ForceLimits.scaled(m * GRAVITY)`` (``b`` divided by the weight), and every
method below it reads ``Contact.force_limits`` as weight-scaled (``scaled_contacts``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability.cones import FloatArray
from stability.equilibrium import GRAVITY
from stability.errors import InputError
from stability.io import real, real_array

#: A contact as this module sees it (``stability.contact.Contact``, which imports this module).
Contact = Any

#: Most rows one contact's limits may have (a leg's torque polytope has 2 per joint; a
#: linearised cone or a box a few dozen).
MAX_ROWS = 256


@dataclass(frozen=True, eq=False)
class ForceLimits:
    """``A @ f <= b`` for the contact force ``f`` (3,), world frame, newtons.

    Attributes:
        A: (m, 3) finite floats, 1 <= m <= ``MAX_ROWS``; no zero row.
        b: (m,) finite floats (newtons).
        name: optional label (for example ``"LF torque limits"``) for messages and reports.

    Equality is identity (arrays are not compared); frozen, its arrays read-only.
    """

    A: FloatArray
    b: FloatArray
    name: str = field(default="")

    def __post_init__(self) -> None:
        what = f"force_limits {self.name!r}" if self.name else "force_limits"
        if not isinstance(self.name, str):
            raise InputError(f"force_limits.name: expected a string, got {self.name!r}")
        A = np.array(real_array(self.A, f"{what}.A"), dtype=float)
        if A.ndim != 2 or A.shape[1] != 3:
            raise InputError(f"{what}.A: expected shape (m, 3), got {A.shape}")
        m = A.shape[0]
        if not 1 <= m <= MAX_ROWS:
            raise InputError(f"{what}.A: expected 1 to {MAX_ROWS} rows, got {m}")
        b = np.array(real_array(self.b, f"{what}.b"), dtype=float).reshape(-1)
        if np.ndim(self.b) != 1 or b.shape != (m,):
            raise InputError(f"{what}.b: expected shape ({m},) to match A, got {np.shape(self.b)}")
        norms = np.linalg.norm(A, axis=1)
        if not np.all(norms > 0.0) or not np.all(np.isfinite(norms)):
            i = int(np.flatnonzero(~(norms > 0.0) | ~np.isfinite(norms))[0])
            raise InputError(f"{what}.A: row {i} is zero (or overflows): {A[i].tolist()}")
        A.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "b", b)

    @property
    def rows(self) -> int:
        """Number of rows m."""
        return int(self.A.shape[0])

    def scaled(self, weight: float) -> ForceLimits:
        """The same limits for forces in units of ``weight`` (newtons, > 0): ``b / weight``."""
        w = real(weight, "weight", positive=True)
        with np.errstate(over="ignore"):
            b = self.b / w
        if not np.all(np.isfinite(b)):
            raise InputError(f"weight: {w!r} overflows the limits {self.name!r} (b / weight)")
        # A and the name are validated already: skip __post_init__ (region calls scale every
        # contact's limits once; the validation cost more than the polyhedral projection)
        out = object.__new__(ForceLimits)
        b.setflags(write=False)
        object.__setattr__(out, "A", self.A)
        object.__setattr__(out, "b", b)
        object.__setattr__(out, "name", self.name)
        return out

    def rotated(self, rotation: FloatArray) -> ForceLimits:
        """The limits in a frame rotated by ``rotation`` (3x3, ``f' = R f``): ``A R^T f' <= b``."""
        return ForceLimits(self.A @ np.asarray(rotation, dtype=float).T, self.b, self.name)

    def holds(self, force: ArrayLike, slack: float = 0.0) -> bool:
        """Whether ``A f <= b + slack`` (same units as ``b``)."""
        f = np.asarray(force, dtype=float).reshape(3)
        return bool(np.all(self.A @ f <= self.b + slack))

    def to_dict(self) -> dict[str, Any]:
        """The stance JSON form ``{"A": [[...], ...], "b": [...]}`` (plus ``"name"`` when set)."""
        d: dict[str, Any] = {"A": self.A.tolist(), "b": self.b.tolist()}
        if self.name:
            d["name"] = self.name
        return d

    @classmethod
    def from_dict(cls, d: Any, where: str = "force_limits") -> ForceLimits:
        """Read ``{"A": [[...]], "b": [...], "name"?}`` strictly (``stability.io``); errors name
        ``where`` and the field."""
        if not isinstance(d, dict):
            raise InputError(f"{where}: expected an object with 'A' and 'b'")
        missing = [k for k in ("A", "b") if k not in d]
        if missing:
            raise InputError(f"{where}: missing field(s) {', '.join(missing)}")
        extra = sorted(set(d) - {"A", "b", "name"})
        if extra:
            raise InputError(f"{where}: unknown field(s) {', '.join(extra)}")
        name = d.get("name", "")
        if not isinstance(name, str):
            raise InputError(f"{where}.name: expected a string, got {name!r}")
        A = real_array(d["A"], f"{where}.A", (-1, 3))
        b = real_array(d["b"], f"{where}.b", (-1,))
        try:
            return cls(A, b, name)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None


def as_force_limits(value: Any, where: str = "force_limits") -> ForceLimits | None:
    """``None``, a ``ForceLimits`` or its dict form -> ``ForceLimits | None``."""
    if value is None or isinstance(value, ForceLimits):
        return value
    return ForceLimits.from_dict(value, where)


def has_limits(contacts: Sequence[Contact]) -> bool:
    """Whether any contact carries force limits."""
    return any(c.force_limits is not None for c in contacts)


def weight_of(mass: float | None, contacts: Sequence[Contact], gravity: float = GRAVITY) -> float:
    """The weight ``mass * gravity`` (newtons) the limits are scaled by; ``InputError`` naming
    ``mass`` when limits are present and ``mass`` is missing or not > 0."""
    if mass is None:
        named = [c.name or str(i) for i, c in enumerate(contacts) if c.force_limits is not None]
        raise InputError(
            "mass: required (kg, > 0) when contacts carry force limits (contacts "
            f"{', '.join(named)}): the limits are in newtons, the regions weight-scaled"
        )
    return real(mass, "mass", positive=True) * gravity


def scaled_contacts(contacts: Sequence[Contact], weight: float) -> list[Contact]:
    """The contacts with their limits in units of ``weight`` (newtons); others unchanged."""
    return [
        c if c.force_limits is None else c.with_limits(c.force_limits.scaled(weight))
        for c in contacts
    ]


def limit_rows(contacts: Sequence[Contact]) -> tuple[FloatArray, FloatArray]:
    """Every contact's limits stacked for the force vector ``(f_1, ..., f_k)``: ``(r, 3k)``
    rows and ``(r,)`` right-hand sides (the units of the contacts' limits)."""
    k = len(contacts)
    blocks, rhs = [], []
    for i, c in enumerate(contacts):
        fl = c.force_limits
        if fl is None:
            continue
        blk = np.zeros((fl.rows, 3 * k))
        blk[:, 3 * i : 3 * i + 3] = fl.A
        blocks.append(blk)
        rhs.append(fl.b)
    if not blocks:
        return np.zeros((0, 3 * k)), np.zeros(0)
    return np.vstack(blocks), np.concatenate(rhs)


def limits_key(contacts: Sequence[Contact]) -> tuple[Any, ...]:
    """A hashable key of every contact's limits (for caches)."""
    return tuple(
        None if c.force_limits is None else (c.force_limits.A.tobytes(), c.force_limits.b.tobytes())
        for c in contacts
    )


__all__ = [
    "MAX_ROWS",
    "ForceLimits",
    "as_force_limits",
    "has_limits",
    "limit_rows",
    "limits_key",
    "scaled_contacts",
    "weight_of",
]
