"""Leg force polytopes: the foot forces a stance leg's motors can hold, as ``A f <= b``.

For a configuration q and a stance leg with joints j = 1..n (base to foot), static
equilibrium of the whole robot (v = 0, a = 0) is Pinocchio's equation of motion

    g(q) = S^T tau + sum_legs J_c(q)^T f_c,

with g the generalised gravity, tau the joint torques and f_c the force **the ground applies to
the foot** (on the robot) at the contact point c, world frame, newtons: the convention of
``stability.Contact``. Its rows of the leg's joints read

    tau = g_leg(q) - J^T f,

where ``J`` (3 x n) holds the columns of the leg's joints of the contact point's world-frame
linear Jacobian (the point of the foot sphere that touches the surface, rigidly attached to the
foot's last link, not the foot frame's origin) and ``g_leg`` the torques that hold the leg's
own weight (every joint of the leg supports only the links below it). With the limits
``|tau_j| <= tau_max_j`` (``Robot.effort_limits``, times ``effort_scale``) the feasible forces
are the polytope

    [-J^T; J^T] f <= [tau_max - g_leg; tau_max + g_leg]     (2n rows),

rows with an infinite limit dropped. Where a leg cannot even hold its own weight some
``b`` is negative and the polytope may be empty. ``tests/robots/test_force_polytope.py``
checks it against Pinocchio's RNEA with the force applied at the foot.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.efforts import missing_efforts
from robots.errors import RobotError
from robots.ik import LegChain
from robots.legs import LEGS

__all__ = ["LegForceLimits", "force_limits", "leg_force_limits"]

FloatArray = NDArray[np.float64]


class _RobotLike(Protocol):
    """What the polytope reads of a ``robots.Robot`` (this module cannot import ``model``)."""

    name: str
    model: Any
    data: Any
    chains: dict[str, LegChain]
    foot_frame_ids: dict[str, int]

    def check_q(self, q: ArrayLike, what: str = "q") -> FloatArray: ...

    def contact_points(
        self, q: ArrayLike, normals: Mapping[str, ArrayLike] | ArrayLike | None = None
    ) -> dict[str, FloatArray]: ...

    def known_effort_limits(self) -> FloatArray: ...


@dataclass(frozen=True)
class LegForceLimits:
    """The foot forces one stance leg can hold within its torque limits: ``A f <= b``.

    ``f`` is the force the ground applies to the foot (on the robot) at ``point``, world frame,
    newtons. Attributes:
        leg: the leg (one of ``robots.LEGS``).
        A: (m, 3), m <= 2n: rows ``-J^T`` (tau_j <= tau_max_j) then ``J^T`` (tau_j >=
            -tau_max_j), rows of infinite limits dropped.
        b: (m,) N m.
        joints: the leg's joint names, base to foot (n).
        tau_max: (n,) the limits used (N m): ``effort_scale`` x ``Robot.effort_limits``.
        gravity_torque: (n,) ``g_leg(q)``, the torques that hold the leg's own weight (N m).
        jacobian: (3, n) the contact point's world-frame linear Jacobian, the leg's columns.
        point: (3,) the contact point (world, m).
    """

    leg: str
    A: FloatArray
    b: FloatArray
    joints: list[str]
    tau_max: FloatArray
    gravity_torque: FloatArray
    jacobian: FloatArray
    point: FloatArray

    def torques(self, f: ArrayLike) -> FloatArray:
        """Joint torques (n,) (N m) that hold the foot force ``f`` (3,): g_leg - J^T f."""
        force = np.asarray(f, dtype=float).reshape(3)
        return np.asarray(self.gravity_torque - self.jacobian.T @ force, dtype=float)

    def contains(self, f: ArrayLike, tol: float = 0.0) -> bool:
        """True when ``A f <= b + tol``."""
        force = np.asarray(f, dtype=float).reshape(3)
        return bool(np.all(self.A @ force <= self.b + tol))

    def usage(self, f: ArrayLike) -> FloatArray:
        """|tau_j| / tau_max_j (n,) at the foot force ``f``: above 1 a limit is exceeded."""
        return np.asarray(np.abs(self.torques(f)) / self.tau_max, dtype=float)


def _skew(r: FloatArray) -> FloatArray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _scale(effort_scale: float) -> float:
    try:
        s = float(effort_scale)
    except (TypeError, ValueError):
        raise RobotError(f"effort_scale must be a positive number, got {effort_scale!r}") from None
    if math.isnan(s) or not s > 0.0:
        raise RobotError(f"effort_scale must be a positive number, got {effort_scale!r}")
    return s


def leg_force_limits(
    robot: _RobotLike,
    q: ArrayLike,
    leg: str,
    *,
    effort_scale: float = 1.0,
    normal: ArrayLike | None = None,
) -> LegForceLimits:
    """The force polytope of ``leg`` at configuration ``q`` (nq,) (module docstring).

    Args:
        robot: a ``robots.Robot``.
        q: configuration (base position m, quaternion x y z w, joint angles rad).
        leg: one of ``robots.LEGS``.
        effort_scale: multiplies every torque limit (0.8 keeps 20 % in reserve).
        normal: unit surface normal at the foot (default +z): where the sphere touches, as
            ``Robot.contact_points``.

    Raises:
        RobotError: unknown leg, bad q or scale, or a joint of the leg without a known torque
            limit (named).
    """
    import pinocchio as pin

    if leg not in LEGS:
        raise RobotError(f"leg must be one of {', '.join(LEGS)}, got {leg!r}")
    scale = _scale(effort_scale)
    qq = robot.check_q(q)
    chain = robot.chains[leg]
    iv = np.array(chain.v_index, dtype=np.int64)
    efforts = robot.known_effort_limits()[iv - 6]
    missing_efforts(robot.name, list(chain.joint_names), efforts)
    tau_max = scale * efforts
    point = robot.contact_points(qq, None if normal is None else {leg: normal})[leg]
    model, data = robot.model, robot.data
    gravity = np.array(pin.computeGeneralizedGravity(model, data, qq)[iv], dtype=float)
    pin.computeJointJacobians(model, data, qq)
    jid = int(model.frames[robot.foot_frame_ids[leg]].parentJoint)
    j6 = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    r = point - np.asarray(data.oMi[jid].translation, dtype=float)
    # v_point = v_origin + omega x r (world frame, LOCAL_WORLD_ALIGNED columns)
    jac = np.asarray(j6[:3, iv] - _skew(r) @ j6[3:, iv], dtype=float)
    a = np.vstack([-jac.T, jac.T])
    b = np.concatenate([tau_max - gravity, tau_max + gravity])
    keep = np.isfinite(b)
    return LegForceLimits(
        leg=leg,
        A=np.ascontiguousarray(a[keep]),
        b=b[keep],
        joints=list(chain.joint_names),
        tau_max=tau_max,
        gravity_torque=gravity,
        jacobian=jac,
        point=np.asarray(point, dtype=float),
    )


def force_limits(
    robot: _RobotLike,
    q: ArrayLike,
    legs: Iterable[str] = LEGS,
    *,
    effort_scale: float = 1.0,
    normals: Mapping[str, ArrayLike] | None = None,
) -> dict[str, LegForceLimits]:
    """leg -> ``leg_force_limits`` for each of ``legs`` (default all four) at ``q``."""
    ns = normals or {}
    out = {}
    for leg in legs:
        out[leg] = leg_force_limits(robot, q, leg, effort_scale=effort_scale, normal=ns.get(leg))
    return out
