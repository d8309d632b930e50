"""Static equilibrium of k contact forces against gravity (paper Section II, docs/math.md §2).

Forces are scaled by the robot's weight (``|f_g| = 1``). The stacked force vector is
``f = (f_1, ..., f_k)`` in R^{3k}, world frame.

Equilibrium (1) splits into four equations that do not involve the CoM,

    H f = b,   H = [ sum of horizontal forces (2 rows); sum of vertical forces; vertical torque ],
               b = (0, 0, 1, 0),

and an explicit, linear CoM formula (4c'):

    x~ = L f = sum_i ( f_i^z x~_i - x_i^z f~_i ).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stability.cones import FloatArray, FrictionCone

#: Standard gravity (m/s^2): the one value crawlstance uses to turn weight-scaled forces into
#: newtons and masses into weights.
GRAVITY = 9.81

#: Right-hand side of ``H f = b``: zero horizontal force, unit vertical force, zero yaw torque.
EQUILIBRIUM_RHS: FloatArray = np.array([0.0, 0.0, 1.0, 0.0])


def equilibrium_matrix(positions: FloatArray) -> FloatArray:
    """``H`` (4 x 3k): rows are sum f_x, sum f_y, sum f_z and the vertical torque
    ``sum (x_i x f_i)_z = sum (x_i f_iy - y_i f_ix)`` about the world origin."""
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    k = len(p)
    H = np.zeros((4, 3 * k))
    for i in range(k):
        H[0, 3 * i] = 1.0
        H[1, 3 * i + 1] = 1.0
        H[2, 3 * i + 2] = 1.0
        H[3, 3 * i] = -p[i, 1]
        H[3, 3 * i + 1] = p[i, 0]
    return H


def com_matrix(positions: FloatArray) -> FloatArray:
    """``L`` (2 x 3k) with ``x~ = L f``: equation (4c') of docs/math.md §2."""
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    k = len(p)
    L = np.zeros((2, 3 * k))
    for i in range(k):
        L[0, 3 * i] = -p[i, 2]
        L[1, 3 * i + 1] = -p[i, 2]
        L[0, 3 * i + 2] = p[i, 0]
        L[1, 3 * i + 2] = p[i, 1]
    return L


def wrench_matrix(positions: FloatArray) -> FloatArray:
    """``G`` (6 x 3k) of equation (14): net force and net torque about the origin."""
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    k = len(p)
    G = np.zeros((6, 3 * k))
    for i in range(k):
        G[:3, 3 * i : 3 * i + 3] = np.eye(3)
        G[3:, 3 * i : 3 * i + 3] = _skew(p[i])
    return G


def gravity_wrench(com_xy: FloatArray) -> FloatArray:
    """Right-hand side of (1) for a CoM at ``com_xy``: ``(e, x x e)``, ``x x e = (y, -x, 0)``."""
    x, y = float(com_xy[0]), float(com_xy[1])
    return np.array([0.0, 0.0, 1.0, y, -x, 0.0])


def equilibrium_residual(
    contacts: Sequence[FrictionCone], forces: FloatArray, com_xy: FloatArray
) -> float:
    """Max-abs residual of the six equilibrium equations (1) for weight-scaled ``forces`` (k, 3)."""
    p = np.array([c.position for c in contacts], dtype=float).reshape(-1, 3)
    f = np.asarray(forces, dtype=float).reshape(-1)
    return float(np.max(np.abs(wrench_matrix(p) @ f - gravity_wrench(com_xy))))


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
