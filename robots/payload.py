"""A payload: a point mass (kg) rigidly fixed at a point (m) of the base frame.

The base frame is the frame of the free-flyer joint, which is the URDF root link's frame (the
trunk's, or a ``base`` link fixed to it). ``Robot.with_payload`` adds the point mass to the
base body's inertia of a copy of the Pinocchio model, so the whole-body CoM, its Jacobian, the
total mass, RNEA and the leg force polytopes' gravity torques all include it.

Text form (``--payload``): ``M@X,Y,Z``, for example ``3.0@0.1,0,0.05``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from robots.errors import RobotError

__all__ = ["Payload", "add_payload", "check_payload", "format_payload", "parse_payload"]

#: (mass kg, (x, y, z) m in the base frame).
Payload = tuple[float, tuple[float, float, float]]


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool):
        raise RobotError(f"payload {what} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise RobotError(f"payload {what} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise RobotError(f"payload {what} must be finite, got {value!r}")
    return x


def check_payload(mass: Any, point: Any) -> Payload:
    """``(mass, point)`` as floats, or ``RobotError`` naming the bad value: the mass must be
    finite and >= 0 (kg), the point three finite numbers (m, base frame)."""
    m = _number(mass, "mass (kg)")
    if m < 0.0:
        raise RobotError(f"payload mass (kg) must be >= 0, got {mass!r}")
    try:
        items = list(point)
    except TypeError:
        raise RobotError(f"payload point must be three numbers (m), got {point!r}") from None
    if len(items) != 3:
        raise RobotError(f"payload point must be three numbers (m), got {point!r}")
    x, y, z = (_number(v, f"point.{a} (m)") for v, a in zip(items, "xyz", strict=True))
    return m, (x, y, z)


def parse_payload(text: str) -> Payload:
    """``"M@X,Y,Z"`` (kg @ m, base frame) as ``(mass, (x, y, z))``; ``RobotError`` naming the
    value on bad syntax, a negative mass or a non-finite number."""
    if not isinstance(text, str):
        raise RobotError(f"payload must be text M@X,Y,Z (kg @ m), got {text!r}")
    mass, at, rest = text.strip().partition("@")
    parts = rest.split(",")
    if not at or len(parts) != 3 or not mass.strip() or any(not p.strip() for p in parts):
        raise RobotError(
            f"payload {text!r}: expected M@X,Y,Z (mass kg @ point m in the base frame, for "
            "example 3.0@0.1,0,0.05)"
        )
    return check_payload(mass.strip(), [p.strip() for p in parts])


def format_payload(payload: Payload) -> str:
    """The text form ``M@X,Y,Z`` of ``payload`` (``parse_payload`` reads it back exactly)."""
    m, p = payload
    return f"{m!r}@{p[0]!r},{p[1]!r},{p[2]!r}"


def add_payload(model: Any, payload: Payload) -> Any:
    """A copy of the Pinocchio ``model`` with the point mass added to the free-flyer body
    (joint 1): mass m at lever ``point``, no rotational inertia of its own."""
    import pinocchio as pin

    m, p = payload
    out = model.copy()
    point_mass = pin.Inertia(m, np.array(p, dtype=float), np.zeros((3, 3)))
    out.inertias[1] = out.inertias[1] + point_mass
    return out
