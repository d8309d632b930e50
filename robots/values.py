"""Strict readers for the small vectors that ``robots`` takes (positions, angles, normals)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.errors import RobotError

__all__ = ["unit", "vec"]

FloatArray = NDArray[np.float64]


def vec(value: ArrayLike, n: int, what: str) -> FloatArray:
    """``value`` as a finite float array of shape (n,), or ``RobotError`` naming ``what``."""
    if isinstance(value, (str, bytes)):
        raise RobotError(f"{what} must be {n} numbers, got {value!r}")
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise RobotError(f"{what} must be {n} numbers, got {value!r}") from None
    if v.shape != (n,):
        raise RobotError(f"{what} must have {n} components, got {v.size}")
    if not all(map(math.isfinite, v.tolist())):  # cheaper than a numpy reduction for n <= 7
        raise RobotError(f"{what} must be finite, got {v.tolist()}")
    return v


def unit(value: ArrayLike, what: str) -> FloatArray:
    """``value`` (3 numbers) normalised to unit length, or ``RobotError`` naming ``what``."""
    v = vec(value, 3, what)
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise RobotError(f"{what} must be nonzero, got {v.tolist()}")
    return v / norm
