"""Leg inverse kinematics of a whole robot: every given foot's contact point on its target.

Each leg is solved on its own ``LegChain`` (``robots.ik``): the closed form where the leg is the
usual abduction-hip-knee chain, damped least squares otherwise and as the polish for targets
beyond reach or limits. Frames: targets and base pose in the world frame (m, rad); the chains
work in the base frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots import rotations
from robots.errors import RobotError
from robots.ik import IKResult, LegChain
from robots.legs import LEGS
from robots.values import unit, vec

__all__ = ["IK_TOLERANCE", "LegModel", "leg_ik", "limit_excess", "reachable"]

FloatArray = NDArray[np.float64]

IK_TOLERANCE = 1e-6  #: metres: a foot within this distance of its target has reached it
METHODS = ("auto", "closed-form", "dls")

_UP = np.array([0.0, 0.0, 1.0])
_UP.setflags(write=False)


class LegModel(Protocol):
    """What the leg IK needs of a robot (``robots.Robot`` is one)."""

    name: str
    nq: int
    chains: dict[str, LegChain]
    foot_radius: dict[str, float]
    leg_q_slices: dict[str, slice | None]

    @property
    def q_standing(self) -> FloatArray: ...

    def check_q(self, q: ArrayLike, what: str = "q") -> FloatArray: ...


def leg_ik(
    robot: LegModel,
    base_position: ArrayLike,
    base_rpy: ArrayLike,
    contact_targets: Mapping[str, ArrayLike],
    normals: Mapping[str, ArrayLike] | None = None,
    q_init: ArrayLike | None = None,
    method: str = "auto",
    tolerance: float = IK_TOLERANCE,
) -> IKResult:
    """Joint angles that put each given foot's contact point on its target (world frame).

    See ``Robot.leg_ik`` for the arguments; raises ``RobotError`` on bad input.
    """
    if method not in METHODS:
        raise RobotError(f"method must be 'auto', 'closed-form' or 'dls', got {method!r}")
    p_base = vec(base_position, 3, "base position")
    rpy = vec(base_rpy, 3, "base rpy")
    q_ref = robot.q_standing if q_init is None else robot.check_q(q_init, "q_init")
    q = np.empty(robot.nq)
    q[:3] = p_base
    rt, q[3:7] = rotations.rpy_rotation_t_and_quat(rpy)
    q[7:] = q_ref[7:]
    rot_t = np.array(rt)
    px, py, pz = p_base.tolist()
    ref_all = q_ref.tolist()
    errors: dict[str, float] = {}
    violations: dict[str, dict[str, float]] = {}
    methods = set()
    fast = method != "dls"
    for leg, target in contact_targets.items():
        chain = robot.chains.get(leg)
        if chain is None:
            raise RobotError(f"contact_targets: unknown leg {leg!r}; legs are {LEGS}")
        n = _UP if normals is None or leg not in normals else unit(normals[leg], f"normal of {leg}")
        tx, ty, tz = vec(target, 3, f"contact target of {leg}").tolist()
        rad = robot.foot_radius[leg]
        nx, ny, nz = n.tolist()
        cx, cy, cz = tx + rad * nx, ty + rad * ny, tz + rad * nz
        sl = robot.leg_q_slices[leg]
        if fast and chain.closed_form and sl is not None:
            # The common case in plain floats: the closed form reaches the target exactly.
            dx, dy, dz = cx - px, cy - py, cz - pz
            lx = rt[0][0] * dx + rt[0][1] * dy + rt[0][2] * dz
            ly = rt[1][0] * dx + rt[1][1] * dy + rt[1][2] * dz
            lz = rt[2][0] * dx + rt[2][1] * dy + rt[2][2] * dz
            raw, excess, exact = chain.closed_form_raw(lx, ly, lz, ref_all[sl])
            if exact and excess == 0.0:
                q[sl] = raw
                errors[leg] = 0.0
                methods.add("closed-form")
                continue
        local = rot_t @ (np.array((cx, cy, cz)) - p_base)
        q_leg, err, viol, used = solve_leg(robot, leg, local, q_ref, method, tolerance)
        q[chain.q_index] = q_leg
        errors[leg] = err
        if viol:
            violations[leg] = viol
        methods.add(used)
    if normals is not None:
        unknown = set(normals) - set(LEGS)
        if unknown:
            raise RobotError(f"normals: unknown legs {sorted(unknown)}; legs are {LEGS}")
    return _result(q, errors, violations, methods, tolerance)


def _result(
    q: FloatArray,
    errors: dict[str, float],
    violations: dict[str, dict[str, float]],
    methods: set[str],
    tolerance: float,
) -> IKResult:
    failed = [leg for leg, e in errors.items() if e > tolerance or leg in violations]
    parts = []
    for leg in failed:
        text = f"{leg} misses its target by {errors[leg] * 1000:.1f} mm"
        if leg in violations:
            joints = ", ".join(f"{j} by {v:.3f} rad" for j, v in violations[leg].items())
            text += f" (the exact solution exceeds the limits of {joints})"
        parts.append(text)
    message = "all targets reached" if not failed else "; ".join(parts)
    used_method = "+".join(sorted(methods)) or "none"
    return IKResult(q, not failed, errors, violations, message, used_method, tolerance)


def solve_leg(
    robot: LegModel,
    leg: str,
    local: FloatArray,
    q_ref: FloatArray,
    method: str,
    tolerance: float,
) -> tuple[FloatArray, float, dict[str, float], str]:
    """One leg's joint angles for a sphere-centre target ``local`` (base frame, m).

    Returns (angles, distance missed (m), joint -> radians beyond its limit that the exact
    solution needs, method used).
    """
    chain = robot.chains[leg]
    ref = q_ref[chain.q_index]
    if method == "dls" or (method == "auto" and not chain.closed_form):
        q_leg = chain.solve_dls(local, ref)
        err = float(np.linalg.norm(chain.fk(q_leg) - local))
        viol: dict[str, float] = {}
        if err > tolerance:
            # Is it the limits? Solve without them and see what the joints would need.
            free = LegChain(
                leg, chain.joint_names, chain.q_index, chain.v_index, chain.origins,
                chain.axes, chain.tip, np.full(chain.n, -np.inf), np.full(chain.n, np.inf),
            )  # fmt: skip
            q_free = free.solve_dls(local, q_leg)
            if np.linalg.norm(free.fk(q_free) - local) <= tolerance:
                viol = limit_excess(chain, q_free)
        return q_leg, err, viol, "dls"
    if not chain.closed_form:
        raise RobotError(f"{robot.name}: leg {leg} has no closed-form IK; use method='dls'")
    raw, excess, exact = chain.closed_form_raw(
        float(local[0]), float(local[1]), float(local[2]), ref.tolist()
    )
    q_leg = np.array(raw)
    err = 0.0 if exact else _dist(chain.closed_form_fk(q_leg), local)
    if err <= tolerance and excess == 0.0:
        return q_leg, err, {}, "closed-form"
    # Unreachable or beyond the limits: the closest in-limit point, polished by DLS.
    viol = limit_excess(chain, q_leg) if err <= tolerance else {}
    q_leg = chain.solve_dls(local, np.clip(q_leg, chain.lower, chain.upper))
    err = float(np.linalg.norm(chain.fk(q_leg) - local))
    return q_leg, err, viol, "closed-form+dls"


def reachable(
    robot: LegModel,
    leg: str,
    base_position: ArrayLike,
    base_rpy: ArrayLike,
    contact_target: ArrayLike,
    normal: ArrayLike | None = None,
    q_init: ArrayLike | None = None,
    tolerance: float = IK_TOLERANCE,
) -> bool:
    """True when ``leg`` can put its contact point on ``contact_target`` (world) within the
    joint limits from this base pose (see ``Robot.reachable``)."""
    if leg not in robot.chains:
        raise RobotError(f"unknown leg {leg!r}; legs are {LEGS}")
    chain = robot.chains[leg]
    n = _UP if normal is None else unit(normal, "normal")
    rot = rotations.rpy_to_matrix(vec(base_rpy, 3, "base rpy"))
    centre = vec(contact_target, 3, "contact target") + robot.foot_radius[leg] * n
    local = rot.T @ (centre - vec(base_position, 3, "base position"))
    ref = (robot.q_standing if q_init is None else robot.check_q(q_init, "q_init"))[chain.q_index]
    if not chain.closed_form:
        q_leg = chain.solve_dls(local, ref)
        return bool(np.linalg.norm(chain.fk(q_leg) - local) <= tolerance)
    raw, excess, exact = chain.closed_form_raw(
        float(local[0]), float(local[1]), float(local[2]), ref.tolist()
    )
    if excess > 0.0:
        return False
    return exact or _dist(chain.closed_form_fk(np.array(raw)), local) <= tolerance


def limit_excess(chain: LegChain, q_leg: FloatArray) -> dict[str, float]:
    """Joint name -> radians beyond its limit (positive), for the joints of ``chain`` that
    ``q_leg`` (n,) puts outside their limits."""
    out = {}
    for i, name in enumerate(chain.joint_names):
        over = max(float(chain.lower[i]) - float(q_leg[i]), float(q_leg[i]) - float(chain.upper[i]))
        if over > 1e-12:
            out[name] = over
    return out


def _dist(a: FloatArray, b: FloatArray) -> float:
    return math.sqrt(float((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2))
