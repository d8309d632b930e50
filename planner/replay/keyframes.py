"""Key-frame reduction of animation tracks: keep only the keys the viewer's interpolation needs.

three.js (meshcat's viewer) interpolates a ``vector3`` track linearly and a ``quaternion``
track by slerp (the shorter arc) between keys. A key is dropped when the interpolation between
the keys kept on either side reproduces it, at every original key time, within a tolerance:
``POSITION_TOLERANCE`` metres for positions and scales, ``ANGLE_TOLERANCE_DEG`` degrees for
rotations. The kept keys are chosen by recursive splitting at the worst key (Douglas-Peucker on
the time axis), so the bound holds at every original time by construction; the first and last
keys are always kept. Nothing here changes a kept value.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Largest position error (m) of any animated node at an original frame time.
POSITION_TOLERANCE = 5e-4
#: Largest rotation error (degrees) of any animated node at an original frame time.
ANGLE_TOLERANCE_DEG = 0.2


def _times(times: ArrayLike, n: int) -> FloatArray:
    t = np.asarray(times, dtype=float).reshape(-1)
    if t.shape != (n,):
        raise ValueError(f"times: expected {n} values, got {t.size}")
    if n > 1 and np.any(np.diff(t) < 0):
        raise ValueError("times: must be non-decreasing")
    return t


def _split(n: int, error) -> IntArray:
    """Indices kept: 0, n-1 and every split point of the segments whose worst interior error
    (``error(i, j)`` -> errors of keys i+1..j-1) is above tolerance (``error`` returns values
    already divided by the tolerance)."""
    if n <= 2:
        return np.arange(n, dtype=np.int64)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        e = error(i, j)
        k = int(np.argmax(e))
        if e[k] > 1.0:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return np.flatnonzero(keep).astype(np.int64)


def _fractions(t: FloatArray, i: int, j: int) -> FloatArray:
    span = t[j] - t[i]
    if span <= 0:
        return np.zeros(j - i - 1)
    return (t[i + 1 : j] - t[i]) / span


def reduce_linear(times: ArrayLike, values: ArrayLike, tolerance: float) -> IntArray:
    """Indices of the keys to keep in a linearly interpolated track (``values`` (n, d)) so that
    every dropped key is reproduced within ``tolerance`` (Euclidean norm, the values' unit)."""
    v = np.asarray(values, dtype=float)
    v = v.reshape(len(v), -1)
    t = _times(times, len(v))

    def error(i: int, j: int) -> FloatArray:
        u = _fractions(t, i, j)[:, None]
        fit = (1.0 - u) * v[i] + u * v[j]
        return np.linalg.norm(fit - v[i + 1 : j], axis=1) / tolerance

    return _split(len(v), error)


def continuous_quaternions(quats: ArrayLike) -> FloatArray:
    """Unit quaternions (n, 4), each sign-flipped to the same hemisphere as the one before (the
    same rotations; slerp then never takes the long way)."""
    q = np.array(quats, dtype=float).reshape(-1, 4)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for k in range(1, len(q)):
        if float(q[k] @ q[k - 1]) < 0.0:
            q[k] = -q[k]
    return q


def slerp(qa: FloatArray, qb: FloatArray, u: FloatArray) -> FloatArray:
    """Slerp along the shorter arc from unit quaternion ``qa`` to ``qb`` at fractions ``u``
    (m,) -> (m, 4); any component order, the same for both."""
    d = float(qa @ qb)
    if d < 0.0:
        qb, d = -qb, -d
    u = np.asarray(u, dtype=float)[:, None]
    if d > 1.0 - 1e-12:
        out = (1.0 - u) * qa + u * qb
    else:
        theta = np.arccos(min(d, 1.0))
        out = (np.sin((1.0 - u) * theta) * qa + np.sin(u * theta) * qb) / np.sin(theta)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def rotation_angle(qa: FloatArray, qb: FloatArray) -> FloatArray:
    """Angle (rad) of the rotation between unit quaternions, row by row."""
    d = np.abs(np.sum(qa * qb, axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def reduce_slerp(times: ArrayLike, quats: ArrayLike, tolerance_rad: float) -> IntArray:
    """Indices of the keys to keep in a slerp-interpolated rotation track (``quats`` (n, 4),
    unit) so that every dropped key is reproduced within ``tolerance_rad``."""
    q = continuous_quaternions(quats)
    t = _times(times, len(q))

    def error(i: int, j: int) -> FloatArray:
        fit = slerp(q[i], q[j], _fractions(t, i, j))
        return rotation_angle(fit, q[i + 1 : j]) / tolerance_rad

    return _split(len(q), error)


def reduce_discrete(values: list) -> list[int]:
    """Indices of a step track's keys where the value changes (and the first and last)."""
    n = len(values)
    keep = [k for k in range(n) if k == 0 or k == n - 1 or values[k] != values[k - 1]]
    return keep
