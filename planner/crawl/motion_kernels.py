"""Compiled (numba) swing sampling: the loop of ``motion.swing_configs`` (which stays the
reference and the fallback) for a closed-form leg, sample by sample in one call: the leg's IK
at every trajectory sample from the previous sample's angles (``robots.ik_kernels``, the same
kernel ``CrawlKinematics.solve_feet`` calls), the foot's miss measured by the closed form's
forward kinematics, the joint-limit excess and the joint jump, stopping at the first sample
that fails. World frame, metres, radians. Compiled on first use and cached on disk by numba
(``cache=True``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from planner.terrain.height_kernels import sync_cache
from robots import ik_kernels
from robots.ik_kernels import legs_ik_measured

FloatArray = Any

#: why a sample fails (the second item ``swing_samples`` returns)
OK, MISSES, LIMITS, FLIPS = 0, 1, 2, 3


@njit(cache=True)
def swing_samples(
    q0: FloatArray,
    centers: FloatArray,
    params: FloatArray,
    qidx: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    ik_tol: float,
    joint_tol: float,
    max_step: float,
    qs: FloatArray,
) -> tuple[int, int, float]:
    """The configurations of the swing samples ``centers`` (n, 3) (the foot sphere centre,
    world) into ``qs`` (n, nq), from ``q0``'s base pose and angles, the leg ``params`` (1,
    PARAMS), ``qidx`` (1, 3) as ``CrawlKinematics`` packs them. Returns (samples done, why the
    next one fails: ``OK`` when none, ``MISSES`` the foot misses by more than ``ik_tol`` m,
    ``LIMITS`` a joint exceeds ``lower``/``upper`` by more than ``joint_tol`` rad, ``FLIPS`` a
    joint turns more than ``max_step`` rad; and by how much)."""
    q = q0.copy()
    nq = q.shape[0]
    target = np.empty((1, 3))
    for i in range(centers.shape[0]):
        target[0, 0], target[0, 1], target[0, 2] = centers[i, 0], centers[i, 1], centers[i, 2]
        out, _, err = legs_ik_measured(q, target, params, qidx)
        if err[0] > ik_tol:
            return i, MISSES, err[0]
        worst = -math.inf
        for j in range(7, nq):
            worst = max(worst, max(lower[j - 7] - out[j], out[j] - upper[j - 7]))
        excess = max(0.0, worst)
        if excess > joint_tol:
            return i, LIMITS, excess
        jump = 0.0
        for j in range(7, nq):
            jump = max(jump, abs(out[j] - q[j]))
        if jump > max_step:
            return i, FLIPS, jump
        q = out
        qs[i] = out
    return centers.shape[0], OK, 0.0


@njit(cache=True)
def shift_samples(
    q0: FloatArray,
    bases: FloatArray,
    q_end: FloatArray,
    targets: FloatArray,
    params: FloatArray,
    qidx: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    ik_tol: float,
    joint_tol: float,
    max_step: float,
    qs: FloatArray,
) -> tuple[int, int, float]:
    """The body shift's configurations into ``qs`` (n, nq): sample ``k`` puts the base at
    ``bases[k]`` (7: position, quaternion x y z w) on the previous sample's angles (the first
    on ``q0``'s, the last on ``q_end``'s: ``q_end`` itself) and every leg of ``params`` (k, PARAMS),
    ``qidx`` on its foot's ``targets`` (k, 3). Returns (samples done, why the next fails:
    ``OK``; ``MISSES`` a foot misses by more than ``ik_tol`` m or a joint exceeds its limits by
    more than ``joint_tol`` rad, the value the worst miss; ``FLIPS`` a joint turns more than
    ``max_step`` rad, the value that turn)."""
    q = q0.copy()
    nq = q.shape[0]
    n = bases.shape[0]
    for i in range(n):
        qb = q_end.copy() if i == n - 1 else q.copy()
        if i < n - 1:
            for j in range(7):
                qb[j] = bases[i, j]
        out, _, err = legs_ik_measured(qb, targets, params, qidx)
        worst = err[0]
        for k in range(1, err.shape[0]):
            worst = max(worst, err[k])
        limit = -math.inf
        for j in range(7, nq):
            limit = max(limit, max(lower[j - 7] - out[j], out[j] - upper[j - 7]))
        if worst > ik_tol or max(0.0, limit) > joint_tol:
            return i, MISSES, worst
        jump = 0.0
        for j in range(7, nq):
            jump = max(jump, abs(out[j] - q[j]))
        if jump > max_step:
            return i, FLIPS, jump
        q = out
        qs[i] = out
    return n, OK, 0.0


sync_cache(swing_samples, (Path(ik_kernels.__file__),))
