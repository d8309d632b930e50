"""Fast kinematics for the crawl planner: feet held on world points, the body pose free.

Built on a ``robots.Robot``: its per-leg chains (closed-form leg IK in the base frame) for the
feet and Pinocchio for the whole-body CoM and its Jacobian. Everything here works with foot
*sphere centres* (world frame, metres); the contact point on a surface of normal ``n`` is
``centre - radius * n``.

Base motion is parameterised like Pinocchio's free flyer: ``dv = (v_lin, w)`` in the base frame,
``p' = p + R v_lin``, ``R' = R exp([w]x)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from robots import LEGS, Robot
from robots.rotations import exp_so3, quat_xyzw_to_matrix, skew


@dataclass
class FeetSolution:
    """Joint angles holding every given foot on its target, and how far each one misses."""

    q: np.ndarray
    errors: dict[str, float]

    @property
    def worst(self) -> float:
        return max(self.errors.values()) if self.errors else 0.0


def quat_from_rotation(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (x y z w, w >= 0) of a rotation matrix."""
    import pinocchio as pin

    qt = pin.Quaternion(np.asarray(rot, dtype=float))
    qt.normalize()
    v = np.array([qt.x, qt.y, qt.z, qt.w])
    return v if v[3] >= 0 else -v


class CrawlKinematics:
    """The robot seen by the planner: foot sphere centres, leg IK, CoM and its linearisation."""

    def __init__(self, robot: Robot) -> None:
        import pinocchio as pin

        self.robot = robot
        self.model = robot.model
        self.data = pin.Data(self.model)  # our own scratch buffer
        self.chains = robot.chains
        self.radius = {leg: float(robot.foot_radius[leg]) for leg in LEGS}
        self.nq = int(self.model.nq)
        self.nv = int(self.model.nv)
        self.lower, self.upper = robot.joint_limits
        self.q_standing = np.array(robot.q_standing, dtype=float)
        self.mass = float(robot.mass)
        self.q_index = {leg: np.array(self.chains[leg].q_index) for leg in LEGS}
        self.frame_ids = {leg: int(robot.foot_frame_ids[leg]) for leg in LEGS}
        self.offset = {leg: np.array(robot.foot_offset[leg], dtype=float) for leg in LEGS}
        self.v_index = {leg: np.array(self.chains[leg].v_index) for leg in LEGS}
        # Hip (second joint of the chain: HFE, or the first for 2-joint legs) and leg reach.
        self.hip = {}
        self.reach = {}
        for leg in LEGS:
            ch = self.chains[leg]
            i_hip = 1 if ch.n >= 3 else 0
            self.hip[leg] = np.array(ch.origins[i_hip], dtype=float)
            q = self.q_standing[self.q_index[leg]].copy()
            dists = []
            for k in np.linspace(-np.pi, np.pi, 181):
                q[-1] = k
                dists.append(float(np.linalg.norm(ch.fk(q) - self.hip[leg])))
            self.reach[leg] = (min(dists), max(dists))
        lengths = [self.reach[leg][1] for leg in LEGS]
        self.leg_length = float(np.mean(lengths))  #: hip-to-foot length, leg straight (m)

    # --- poses --------------------------------------------------------------------------------
    @staticmethod
    def base(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base position (3,) and rotation (3, 3) of q."""
        return np.array(q[:3], dtype=float), quat_xyzw_to_matrix(q[3:7])

    @staticmethod
    def with_base(q: np.ndarray, p: np.ndarray, rot: np.ndarray) -> np.ndarray:
        out = np.array(q, dtype=float)
        out[:3] = p
        out[3:7] = quat_from_rotation(rot)
        return out

    @staticmethod
    def integrate_base(q: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """q with the base moved by dv = (v_lin, w) in the base frame (joints unchanged)."""
        p, rot = CrawlKinematics.base(q)
        return CrawlKinematics.with_base(q, p + rot @ dv[:3], rot @ exp_so3(dv[3:]))

    # --- feet ---------------------------------------------------------------------------------
    def _fk(self, q: np.ndarray) -> None:
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, q)
        for fid in self.frame_ids.values():
            pin.updateFramePlacement(self.model, self.data, fid)

    def _centre_now(self, leg: str) -> np.ndarray:
        oMf = self.data.oMf[self.frame_ids[leg]]
        return oMf.rotation @ self.offset[leg] + oMf.translation

    def centres(self, q: np.ndarray, legs: tuple[str, ...] = LEGS) -> dict[str, np.ndarray]:
        """Foot sphere centres (world) of q."""
        self._fk(q)
        return {leg: self._centre_now(leg) for leg in legs}

    def solve_feet(self, q: np.ndarray, targets: Mapping[str, np.ndarray]) -> FeetSolution:
        """Joint angles putting each given foot's sphere centre on its world target, from the
        base pose of ``q`` (its joint angles pick the branch). Other legs keep their angles.
        ``errors`` (m) are measured with Pinocchio's forward kinematics."""
        p, rot = self.base(q)
        out = np.array(q, dtype=float)
        for leg, target in targets.items():
            ch = self.chains[leg]
            local = rot.T @ (np.asarray(target, dtype=float) - p)
            ref = out[self.q_index[leg]]
            if ch.closed_form:
                ql = ch.solve_closed_form(local, ref)
            else:
                ql = ch.solve_dls(local, ref)
            out[self.q_index[leg]] = ql
        self._fk(out)
        errors = {
            leg: float(np.linalg.norm(self._centre_now(leg) - np.asarray(t, dtype=float)))
            for leg, t in targets.items()
        }
        return FeetSolution(out, errors)

    def joint_excess(self, q: np.ndarray) -> float:
        """Largest joint-limit violation (rad, 0 when within limits)."""
        qj = q[7:]
        return float(max(0.0, np.max(self.lower - qj), np.max(qj - self.upper)))

    # --- CoM ----------------------------------------------------------------------------------
    def com(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.centerOfMass(self.model, self.data, q, False))

    def com_linearisation(
        self, q: np.ndarray, held: tuple[str, ...]
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """CoM (3,), d CoM / d dv (3, 6) with the ``held`` feet fixed in the world (the other
        legs keep their joint angles) and the maps d q_leg / d dv (n_leg, 6)."""
        import pinocchio as pin

        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jc = pin.jacobianCenterOfMass(model, data, False)
        com = np.array(data.com[0])
        a = np.array(jc[:, :6])
        maps = {}
        for leg in held:
            fid = self.frame_ids[leg]
            j6 = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            o_w = data.oMf[fid].rotation @ self.offset[leg]
            jp = j6[:3] - skew(o_w) @ j6[3:]  # velocity of the sphere centre (world)
            vi = self.v_index[leg]
            # Foot fixed in the world: J_base dv + J_leg dq = 0.
            jl = jp[:, vi]
            # Damped least squares: well defined at a straight (singular) knee too.
            m = -np.linalg.solve(jl.T @ jl + 1e-8 * np.eye(len(vi)), jl.T @ jp[:, :6])
            maps[leg] = m
            a += jc[:, vi] @ m
        return com, a, maps

    def hip_positions(self, q: np.ndarray) -> dict[str, np.ndarray]:
        p, rot = self.base(q)
        return {leg: p + rot @ self.hip[leg] for leg in LEGS}
