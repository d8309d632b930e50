"""A whole-body inverse-dynamics controller: one QP (OSQP) per control step.

Decision variables ``x = (dv, f)``: the generalized acceleration ``dv`` (nv, Pinocchio's
free-flyer convention: base linear and angular acceleration in the base frame, then joints) and
one world-frame force ``f_leg`` (3, newtons) per foot. The torques follow from the dynamics,
``tau = M_a dv + h_a - J_a^T f`` (actuated rows), so they are not variables.

.. math::

    \\min_x \\sum_k w_k \\| A_k x - b_k \\|^2 \\quad \\text{s.t.} \\quad
    M_u dv + h_u = J_u^T f, \\quad |\\tau| \\le \\tau_{max}, \\quad
    f_{leg} \\in \\text{8-sided pyramid inscribed in } \\eta \\mu, \\quad
    0 \\le n \\cdot f_{leg} \\le \\phi_{leg}(t) f_{max}

Tasks (world frame, PD on the reference with its acceleration fed forward): base position and
attitude, swing-foot positions, stance feet held (zero acceleration, a small damping on their
velocity), joint posture (a weak regularisation towards the plan's joint angles), small force
and acceleration regularisation. ``phi_leg(t)`` (from :class:`planner.sim.reference.Reference`)
hands the load over smoothly: it falls to zero before a lift-off and rises after a touchdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

import robots
from planner.sim.qp import DenseQP
from planner.sim.reference import Sample
from robots import Robot
from robots.rotations import log_so3, skew
from stability import GRAVITY, Contact
from stability.cones import halfspace_rows

FloatArray = NDArray[np.float64]


#: rad/s: the joint speed over which the dry-friction compensation goes from 0 to full.
FRICTION_VELOCITY = 0.05


@dataclass
class Gains:
    """Task gains (1/s^2 for stiffness, 1/s for damping) and weights (dimensionless)."""

    base_kp: float = 200.0
    base_kd: float = 2.0 * math.sqrt(200.0)
    attitude_kp: float = 200.0
    attitude_kd: float = 2.0 * math.sqrt(200.0)
    swing_kp: float = 600.0
    swing_kd: float = 2.0 * math.sqrt(600.0)
    stance_kd: float = 20.0
    posture_kp: float = 50.0
    posture_kd: float = 2.0 * math.sqrt(50.0)
    w_base: float = 10.0
    w_attitude: float = 10.0
    w_swing: float = 10.0
    w_stance: float = 1000.0
    w_posture: float = 0.05
    w_force: float = 1e-4
    w_dv: float = 1e-6
    friction_fraction: float = 0.8  #: the pyramid is inscribed in this fraction of mu
    pyramid_edges: int = 8
    fmax_weights: float = 3.0  #: full normal-force bound, in robot weights


@dataclass
class WbcCommand:
    """One control step's result."""

    tau: FloatArray  #: joint torques (N m, Pinocchio's joint order)
    forces: dict[str, FloatArray]  #: planned contact forces (N, world frame)
    status: str  #: OSQP's status
    dv: FloatArray = field(default_factory=lambda: np.zeros(0))


class WholeBodyController:
    """Inverse-dynamics QP for ``robot`` with per-joint torque limits ``effort`` (N m)."""

    def __init__(
        self,
        robot: Robot,
        effort: FloatArray,
        gains: Gains | None = None,
        contact_normals: dict[str, FloatArray] | None = None,
        mu: dict[str, float] | None = None,
        solver: str = "osqp",
    ) -> None:
        import pinocchio as pin

        self.pin = pin
        self.robot = robot
        self.gains = gains or Gains()
        self.effort = np.asarray(effort, dtype=float)
        model = robot.model.copy()
        # Operational frames at the foot-sphere centres and at the base joint.
        data0 = model.createData()
        q0 = np.array(robot.q_standing)
        pin.forwardKinematics(model, data0, q0)
        pin.updateFramePlacements(model, data0)
        centres = robot.sphere_centres(q0)
        self.foot_frames: dict[str, int] = {}
        for leg in robots.LEGS:
            fid = robot.foot_frame_ids[leg]
            jid = int(model.frames[fid].parentJoint)
            local = data0.oMi[jid].actInv(pin.SE3(np.eye(3), np.asarray(centres[leg])))
            frame = pin.Frame(f"sphere_{leg}", jid, fid, local, pin.FrameType.OP_FRAME)
            self.foot_frames[leg] = int(model.addFrame(frame))
        self.base_frame = int(
            model.addFrame(pin.Frame("wbc_base", 1, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        )
        self.model = model
        self.data = model.createData()
        self.nv = int(model.nv)
        self._zero_v = np.zeros(self.nv)
        self._select_joints = np.hstack([np.zeros((self.nv - 6, 6)), np.eye(self.nv - 6)])
        self.nf = 3 * len(robots.LEGS)
        n = self.nv + self.nf
        self.n = n
        self.weight = float(robot.mass) * GRAVITY
        self.normals = {leg: np.array([0.0, 0.0, 1.0]) for leg in robots.LEGS}
        if contact_normals:
            for leg, nrm in contact_normals.items():
                self.normals[leg] = np.asarray(nrm, dtype=float) / np.linalg.norm(nrm)
        self.mu = {leg: 1.0 for leg in robots.LEGS}
        self.damping = np.asarray(robot.model.damping[6:], dtype=float)
        self.friction = np.asarray(robot.model.friction[6:], dtype=float)
        self.radius = {leg: float(robot.foot_radius[leg]) for leg in robots.LEGS}
        if mu:
            self.mu.update({k: float(v) for k, v in mu.items()})
        ne = self.gains.pyramid_edges
        self.m_rows = 6 + (self.nv - 6) + len(robots.LEGS) * (ne + 1)
        lower, upper = self._bounds_pattern()
        self.qp = DenseQP(n, self.m_rows, lower, upper, solver)
        self._friction: FloatArray | None = None
        self._friction_lo = np.zeros(0)
        self._last_tau = np.zeros(self.nv - 6)

    def set_contact(self, leg: str, normal: FloatArray, mu: float) -> None:
        """Terrain normal (unit, world) and friction coefficient under ``leg``."""
        self.normals[leg] = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
        self.mu[leg] = float(mu)
        self._friction = None

    def compute(self, q: FloatArray, v: FloatArray, ref: Sample) -> WbcCommand:
        """Torques for state (q, v) (Pinocchio's convention) tracking ``ref``."""
        pin, model, data, g = self.pin, self.model, self.data, self.gains
        nv = self.nv
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = np.array(pin.nonLinearEffects(model, data, q, v))
        pin.forwardKinematics(model, data, q, v, self._zero_v)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        tasks: list[tuple[FloatArray, FloatArray, float]] = []
        # Base position and attitude.
        Jb = pin.getFrameJacobian(model, data, self.base_frame, lwa)
        ab = pin.getFrameClassicalAcceleration(model, data, self.base_frame, lwa)
        vb = pin.getFrameVelocity(model, data, self.base_frame, lwa)
        ob = data.oMf[self.base_frame]
        a_lin = (
            ref.base_a
            + g.base_kp * (ref.base_p - ob.translation)
            + g.base_kd * (ref.base_v - vb.linear)
        )
        e_rot = ob.rotation @ log_so3(ob.rotation.T @ ref.base_R)  # world frame
        a_ang = ref.base_dw + g.attitude_kp * e_rot + g.attitude_kd * (ref.base_w - vb.angular)
        tasks.append((Jb[:3], a_lin - ab.linear, math.sqrt(g.w_base)))
        tasks.append((Jb[3:], a_ang - ab.angular, math.sqrt(g.w_attitude)))
        # Feet.
        Jc: dict[str, FloatArray] = {}
        for leg in robots.LEGS:
            fid = self.foot_frames[leg]
            Jf = pin.getFrameJacobian(model, data, fid, lwa)
            acc = pin.getFrameClassicalAcceleration(model, data, fid, lwa)
            twist = pin.getFrameVelocity(model, data, fid, lwa)
            J, drift, vel = Jf[:3], acc.linear, twist.linear
            if leg in ref.stance:
                # Hold the material point of the sphere that touches the ground (not the centre:
                # a sphere whose shank turns rolls, and holding its centre would make it slide).
                d = -self.radius[leg] * self.normals[leg]
                w, dw = twist.angular, acc.angular
                J = J - skew(d) @ Jf[3:]
                wd = cross3(w, d)
                drift = drift + cross3(dw, d) + cross3(w, wd)
                vel = vel + wd
                tasks.append((J, -g.stance_kd * vel - drift, math.sqrt(g.w_stance)))
            else:
                p = data.oMf[fid].translation
                a = (
                    ref.feet_a[leg]
                    + g.swing_kp * (ref.feet_p[leg] - p)
                    + g.swing_kd * (ref.feet_v[leg] - vel)
                )
                tasks.append((J, a - drift, math.sqrt(g.w_swing)))
            Jc[leg] = J
        # Joint posture.
        Sj = self._select_joints
        a_post = g.posture_kp * (ref.joints - q[7:]) + g.posture_kd * (ref.joints_v - v[6:])
        tasks.append((Sj, a_post, math.sqrt(g.w_posture)))
        P, qv = self._cost(tasks)
        A, lo, up = self._constraints(M, h, Jc, ref)
        res = self.qp.solve(P, qv, A, lo, up)
        status, x = res.status, res.x
        if x is None or not np.all(np.isfinite(x)):
            return WbcCommand(self._last_tau.copy(), {}, status)
        dv, f = x[:nv], self.weight * x[nv:]  # forces are solved for in robot weights
        JT = np.hstack([Jc[leg].T for leg in robots.LEGS])  # (nv, 12)
        tau = M[6:] @ dv + h[6:] - JT[6:] @ f
        # The URDF's joint damping and dry friction (which MuJoCo applies) are compensated with
        # the planned joint velocity's sign, smoothed over FRICTION_VELOCITY rad/s.
        vj = v[6:]
        tau = tau + self.damping * vj + self.friction * np.tanh(ref.joints_v / FRICTION_VELOCITY)
        tau = np.clip(tau, -self.effort, self.effort)
        self._last_tau = tau
        forces = {leg: f[3 * i : 3 * i + 3].copy() for i, leg in enumerate(robots.LEGS)}
        return WbcCommand(tau, forces, status, dv)

    def _bounds_pattern(self) -> tuple[FloatArray, FloatArray]:
        """Bounds with the pattern of every step's (which rows are equalities, which infinite)."""
        ne, nl = self.gains.pyramid_edges, len(robots.LEGS)
        lower = np.concatenate(
            [np.zeros(6), -np.ones(self.nv - 6), np.tile([*np.full(ne, -1e30), 0.0], nl)]
        )
        upper = np.concatenate(
            [np.zeros(6), np.ones(self.nv - 6), np.tile([*np.zeros(ne), 1.0], nl)]
        )
        return lower, upper

    def _cost(self, tasks: list[tuple[FloatArray, FloatArray, float]]) -> tuple[Any, FloatArray]:
        n, nv, g = self.n, self.nv, self.gains
        H = np.zeros((n, n))
        c = np.zeros(n)
        J = np.vstack([sw * Jk for Jk, _, sw in tasks])
        b = np.concatenate([sw * bk for _, bk, sw in tasks])
        H[:nv, :nv] = J.T @ J
        c[:nv] = -(J.T @ b)
        H[:nv, :nv] += g.w_dv * np.eye(nv)
        H[nv:, nv:] += g.w_force * np.eye(self.nf)
        return np.triu(H), c

    def _constraints(
        self, M: FloatArray, h: FloatArray, Jc: dict[str, FloatArray], ref: Sample
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        g, nv = self.gains, self.nv
        rows, lo, up = [], [], []
        JT = np.hstack([Jc[leg].T for leg in robots.LEGS])  # (nv, 12)
        # Unactuated dynamics: M_u dv - J_u^T f = -h_u.
        rows.append(np.hstack([M[:6], -JT[:6]]))
        lo.append(-h[:6])
        up.append(-h[:6])
        # Torque limits: -tau_max <= M_a dv + h_a - J_a^T f <= tau_max.
        rows.append(np.hstack([M[6:], -JT[6:]]))
        lo.append(-self.effort - h[6:])
        up.append(self.effort - h[6:])
        if self._friction is None:
            self._friction = self._friction_rows()
        rows.append(self._friction)
        ne = g.pyramid_edges
        lo.append(self._friction_lo)
        up.append(
            np.concatenate([[*np.zeros(ne), ref.fmax[leg] * g.fmax_weights] for leg in robots.LEGS])
        )
        A = np.vstack(rows)
        A[:6, nv:] *= self.weight  # dynamics and torque rows: forces in robot weights
        A[6:nv, nv:] *= self.weight
        return A, np.concatenate(lo), np.concatenate(up)

    def _friction_rows(self) -> FloatArray:
        """Pyramid rows (8 per foot) and the normal-force row of every foot, world frame."""
        g, nv = self.gains, self.nv
        ne = g.pyramid_edges
        blocks = []
        for i, leg in enumerate(robots.LEGS):
            n_ = self.normals[leg]
            cone = Contact(np.zeros(3), n_, g.friction_fraction * self.mu[leg])
            block = np.zeros((ne + 1, self.n))
            block[:ne, nv + 3 * i : nv + 3 * i + 3] = halfspace_rows(cone, ne)  # inscribed pyramid
            block[ne, nv + 3 * i : nv + 3 * i + 3] = n_
            blocks.append(block)
        self._friction_lo = np.tile(np.concatenate([np.full(ne, -1e30), [0.0]]), len(robots.LEGS))
        return np.vstack(blocks)


def cross3(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b for 3-vectors (np.cross costs about 10 us a call)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
