"""A whole-body inverse-dynamics controller: one QP per control step (quadprog or OSQP).

Decision variables ``x = (dv, f_S)``: the generalized acceleration ``dv`` (nv, Pinocchio's
free-flyer convention: base linear and angular acceleration in the base frame, then joints) and
one world-frame force ``f_leg`` (3, newtons) per stance foot. The torques are eliminated with the
actuated rows of the dynamics, ``tau = M_a dv + h_a - J_a^T f`` (the standard reduced form: the
same optimum as a QP over (dv, f, tau) with those rows as equalities), so they are not variables
but their limits stay rows of the QP:

.. math::

    \\min_x \\sum_k w_k \\| A_k x - b_k \\|^2 \\quad \\text{s.t.} \\quad
    M_u dv + h_u = J_u^T f, \\quad |\\tau| \\le \\tau_{max}, \\quad
    f_{leg} \\in \\text{16-sided pyramid inscribed in } \\eta \\mu, \\quad
    n \\cdot f_{leg} \\le \\phi_{leg}(t) f_{max}

Tasks (world frame, PD on the reference with its acceleration fed forward): base position and
attitude, swing-foot positions, stance feet held (zero acceleration of the sphere's material point
at the contact, a small damping on its velocity), joint posture (a weak regularisation towards
the plan's joint angles), small force and acceleration regularisation. ``phi_leg(t)`` (from
:class:`planner.sim.reference.Reference`) hands the load over smoothly: it falls to zero before a
lift-off and rises after a touchdown; a foot out of the stance set has no force variable.

Per step: one ``pinocchio.computeAllTerms`` (M, h, joint Jacobians and the velocity-product
accelerations together), then the frame Jacobians, velocities and drifts of the base and the four
feet, stacked into preallocated arrays; the QP of the current stance set
(:mod:`planner.sim.qp`) is built once per stance set and only refilled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

import robots
from planner.sim.qp import ContactQP, make_qp, resolve_solver
from planner.sim.reference import Sample
from robots import Robot
from robots.rotations import skew
from stability import GRAVITY, Contact
from stability.cones import halfspace_rows

FloatArray = NDArray[np.float64]


#: rad/s: the joint speed over which the dry-friction compensation goes from 0 to full.
FRICTION_VELOCITY = 0.05
#: Levi-Civita symbol: ``einsum("ijk,nj,nk->ni", EPS, a, b)`` is a x b row by row.
EPS = np.zeros((3, 3, 3))
EPS[0, 1, 2] = EPS[1, 2, 0] = EPS[2, 0, 1] = 1.0
EPS[0, 2, 1] = EPS[2, 1, 0] = EPS[1, 0, 2] = -1.0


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
    #: The pyramid is inscribed in this fraction of mu: its corners keep 5 % of the cone unused
    #: (a force on the cone's edge slides at the least disturbance: a1's mu 0.2 feet slid 7.4
    #: mm at 1.0), and it holds the cone of ``held_friction`` = 0.932 mu, so every force of a
    #: plan made with ``CrawlOptions.friction_reserve`` <= 0.932 is one it may apply. It was 0.8
    #: with 8 sides (0.739 mu held): less friction than the plans rely on (a1 fell on the
    #: slippery cross slope; docs/simulation.md "The friction reserve").
    friction_fraction: float = 0.95
    pyramid_edges: int = 16
    fmax_weights: float = 3.0  #: full normal-force bound, in robot weights
    #: a landing foot's bound rises to this (robot weights) over ``reference.LOAD_TIME``
    land_weights: float = 1.0

    @property
    def held_friction(self) -> float:
        """The fraction of mu whose whole cone lies inside the controller's pyramid
        (``friction_fraction cos(pi / pyramid_edges)``, 0.932 by default): every force of a plan
        made with ``CrawlOptions.friction_reserve`` at most this is one the controller may
        apply (docs/simulation.md "The friction reserve")."""
        return self.friction_fraction * math.cos(math.pi / self.pyramid_edges)


@dataclass
class WbcCommand:
    """One control step's result."""

    tau: FloatArray  #: joint torques (N m, Pinocchio's joint order)
    forces: dict[str, FloatArray]  #: planned contact forces (N, world frame)
    status: str  #: "solved", "torque limits relaxed", or the solver's reason for failing
    dv: FloatArray = field(default_factory=lambda: np.zeros(0))


class WholeBodyController:
    """Inverse-dynamics QP for ``robot`` with per-joint torque limits ``effort`` (N m).

    ``solver`` is ``"osqp"``, ``"quadprog"`` or ``"auto"`` (quadprog when installed, else OSQP;
    :mod:`planner.sim.qp`). When a step's QP is
    infeasible with the torque limits (a torque the stance cannot avoid), it is solved again
    without them and the torques are clipped; that step's status says so."""

    def __init__(
        self,
        robot: Robot,
        effort: FloatArray,
        gains: Gains | None = None,
        contact_normals: dict[str, FloatArray] | None = None,
        mu: dict[str, float] | None = None,
        solver: str = "auto",
    ) -> None:
        import pinocchio as pin

        self.pin = pin
        self.robot = robot
        self.solver = resolve_solver(solver)
        self.gains = g = gains or Gains()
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
        self.nv = nv = int(model.nv)
        self.weight = float(robot.mass) * GRAVITY
        self.normals = {leg: np.array([0.0, 0.0, 1.0]) for leg in robots.LEGS}
        if contact_normals:
            for leg, nrm in contact_normals.items():
                self.normals[leg] = np.asarray(nrm, dtype=float) / np.linalg.norm(nrm)
        self.mu = {leg: 1.0 for leg in robots.LEGS}
        if mu:
            self.mu.update({k: float(v) for k, v in mu.items()})
        self.damping = np.asarray(robot.model.damping[6:], dtype=float)
        self.friction = np.asarray(robot.model.friction[6:], dtype=float)
        self.radius = {leg: float(robot.foot_radius[leg]) for leg in robots.LEGS}
        self._m_pattern, self._j_pattern = _patterns(model, list(self.foot_frames.values()))
        self._stances: dict[tuple[str, ...], _StanceSet] = {}
        self._kernels = compiled_kernels()
        self._P = np.zeros((nv, nv))
        self._Jpt = np.zeros((4, 3, nv))
        self._gain_vector = np.array(
            [
                g.base_kp,
                g.base_kd,
                g.attitude_kp,
                g.attitude_kd,
                math.sqrt(g.w_base),
                math.sqrt(g.w_attitude),
                g.swing_kp,
                g.swing_kd,
                g.stance_kd,
                math.sqrt(g.w_stance),
                math.sqrt(g.w_swing),
                g.w_posture,
                g.posture_kp,
                g.posture_kd,
                FRICTION_VELOCITY,
                g.fmax_weights,
            ]
        )  # fmt: skip (the order of planner.sim.wbc_kernels.N_GAINS)
        self._joint_terms = np.array([self.damping, self.friction, self.effort])
        self._out = np.zeros((4, nv - 6))
        self._joint_diag = np.arange(6, nv) * (nv + 1)  # flat indices of M's joint diagonal
        self._no_forces = {leg: np.zeros(3) for leg in robots.LEGS}
        self._last_tau = np.zeros(nv - 6)
        #: the last solved step's x and stance set; the fraction of the full normal-force bound
        #: each unloading foot's ramp started from (NaN: not unloading)
        self._last_solution: tuple[FloatArray, _StanceSet] | None = None
        self._unload_from = np.full(4, np.nan)
        self._unloading = False
        # Preallocated per-step arrays: 6 base rows and 3 rows per foot of weighted tasks.
        self._Jt = np.zeros((18, nv))
        self._bt = np.zeros(18)
        self._Jf = np.zeros((4, 6, nv))  # feet: linear then angular rows, world-aligned
        self._af = np.zeros((4, 6))  # feet: drift (classical) accelerations
        self._vf = np.zeros((4, 6))  # feet: twists
        self._pf = np.zeros((4, 3))  # sphere centres
        self._sw_base = np.sqrt(np.repeat([g.w_base, g.w_attitude], 3))
        self._sw_stance, self._sw_swing = math.sqrt(g.w_stance), math.sqrt(g.w_swing)
        self._offsets = np.zeros((4, 3))  # sphere centre -> contact point, world
        self._skews = np.zeros((4, 3, 3))
        for leg in robots.LEGS:
            self._update_offset(leg)

    def set_contact(self, leg: str, normal: FloatArray, mu: float) -> None:
        """Terrain normal (unit, world) and friction coefficient under ``leg``."""
        nrm = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
        if np.array_equal(nrm, self.normals[leg]) and float(mu) == self.mu[leg]:
            return
        self.normals[leg] = nrm
        self.mu[leg] = float(mu)
        self._update_offset(leg)
        self._stances = {key: st for key, st in self._stances.items() if leg not in key}

    def compute(self, q: FloatArray, v: FloatArray, ref: Sample) -> WbcCommand:
        """Torques for state (q, v) (Pinocchio's convention) tracking ``ref``."""
        tau, status, x = self._step(q, v, ref)
        if x is None:
            return WbcCommand(tau, {}, status)
        nv, legs = self.nv, self._stance_set(ref.stance).legs
        forces = dict(self._no_forces)
        forces.update(zip(legs, self.weight * x[nv:].reshape(-1, 3), strict=True))
        return WbcCommand(tau, forces, status, x[:nv])

    def torques(self, q: FloatArray, v: FloatArray, ref: Sample) -> tuple[FloatArray, str]:
        """:meth:`compute`'s torques (N m) and status only (the simulation loop's call)."""
        tau, status, _ = self._step(q, v, ref)
        return tau, status

    def _step(
        self, q: FloatArray, v: FloatArray, ref: Sample
    ) -> tuple[FloatArray, str, FloatArray | None]:
        """Torques, status and the QP's solution (None when it failed: the previous torques)."""
        nv, kern = self.nv, self._kernels
        st = self._stance_set(ref.stance)
        M, h = self._dynamics(q, v, twists=kern is None)
        out = self._out  # comp (h + damping + friction), tau_lo, tau_hi, fn_max
        if kern is not None:
            P, c, JT = self._P, st.c, st.JT
            base, joints, pva, load = _stacks(ref)
            load = self._bound_fractions(load, ref.unload)
            kern.assemble(
                q, v, base, ref.base_R, joints, self._Jf, self._af, self._pf, self._offsets,
                st.on, pva, self._gain_vector, self._Jt, self._bt, self._Jpt, P, c, st.idx,
                self.weight, JT, h, self._joint_terms, load, out,
            )  # fmt: skip
        else:
            P, c, JT = self._tasks_numpy(q, v, ref, st)
        fn_max = out[3, : st.ns]
        x, status = st.qp.solve(P, c, M, h, JT, out[1], out[2], fn_max)
        if x is None:
            x, why = st.qp.solve(P, c, M, h, JT, out[1], out[2], fn_max, limit_torques=False)
            status = "torque limits relaxed" if x is not None else f"{status}; relaxed: {why}"
        if x is None:
            return self._last_tau.copy(), status, None
        self._last_solution = (x, st)
        tau = np.empty(nv - 6)
        if kern is not None:
            kern.torques(M, JT, x, out, self.effort, tau)
        else:
            tau = M[6:] @ x[:nv] - JT[6:] @ x[nv:] + out[0]
            np.clip(tau, -self.effort, self.effort, out=tau)
        self._last_tau = tau
        return tau, status, x

    def _tasks_numpy(
        self, q: FloatArray, v: FloatArray, ref: Sample, st: _StanceSet
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The weighted task rows, the cost (P on dv, c on x), weight * J_S^T (nv, 3 ns) and the
        bounds in ``self._out``: the numpy reference of :func:`planner.sim.wbc_kernels.assemble`
        (the base task here from Pinocchio's frame quantities, there from q and v)."""
        nv, g = self.nv, self.gains
        Jt, bt, Jf, af, vf = self._Jt, self._bt, self._Jf, self._af, self._vf
        self._base_task(ref)
        Jpt, vpt, apt = self._contact_points()
        # Stance feet: hold the material point of the sphere that touches the ground (not the
        # centre: a sphere whose shank turns rolls, and holding its centre would make it slide).
        # Swing feet: PD on the sphere centre's planned trajectory.
        p_r, v_r, a_r = _feet_pva(ref)
        b_swing = a_r + g.swing_kp * (p_r - self._pf) + g.swing_kd * (v_r - vf[:, :3]) - af[:, :3]
        b_feet = np.where(st.mask2, -g.stance_kd * vpt - apt, b_swing)
        np.multiply(st.sw3, np.where(st.mask3, Jpt, Jf[:, :3]), out=Jt[6:].reshape(4, 3, nv))
        np.multiply(st.sw2, b_feet, out=bt[6:].reshape(4, 3))
        # Cost on dv: the stacked tasks plus the joint posture (a diagonal on the joint block).
        P = Jt.T @ Jt
        P.flat[self._joint_diag] += g.w_posture
        # The plan's joint acceleration fed forward: without it the posture term brakes every
        # fast joint motion (go2's swing feet stopped 2 mm above their footholds).
        posture = ref.joints_a + g.posture_kp * (ref.joints - q[7:])
        posture += g.posture_kd * (ref.joints_v - v[6:])
        c = np.zeros(st.qp.n)
        c[:nv] = -(Jt.T @ bt)
        c[6:nv] -= g.w_posture * posture
        JT = self.weight * Jpt[st.idx].reshape(st.nf, nv).T
        # The URDF's joint damping and dry friction (which MuJoCo applies) are compensated with
        # the planned joint velocity's sign, smoothed over FRICTION_VELOCITY rad/s.
        h = self.data.nle
        out = self._out
        out[0] = h[6:] + self.damping * v[6:]
        out[0] += self.friction * np.tanh(ref.joints_v / FRICTION_VELOCITY)
        out[1] = -self.effort - out[0]
        out[2] = self.effort - out[0]
        load = np.array([ref.fmax.get(leg, 0.0) for leg in robots.LEGS])
        load = self._bound_fractions(load, ref.unload)
        out[3, : len(st.legs)] = load[st.idx] * g.fmax_weights
        return P, c, JT

    def _bound_fractions(self, load: FloatArray, unload: FloatArray | None) -> FloatArray:
        """Each foot's normal-force bound as a fraction of the full bound (``fmax_weights``
        robot weights), from the reference's ramp fractions ``load`` (0 for a swing foot):
        a smoothstep ``S`` of the fraction times where the ramp goes. A foot unloading before
        its lift-off (``unload``) starts from the load it carried when its ramp began, so the
        bound binds from the ramp's first step and the load leaves over the whole ramp; a
        landing foot's bound rises to ``land_weights``. The full bound ramped linearly bound
        only in a ramp's last few milliseconds: the lifting foot's load went to the other
        feet in one or two control steps (docs/simulation.md "Lift-off and touchdown")."""
        start = self._unload_from
        if not self._ramping(load):
            if self._unloading:
                start[:] = np.nan
                self._unloading = False
            return load
        self._unloading = True
        ramp = (load > 0.0) & (load < 1.0)
        lifting = ramp & (unload > 0.0) if unload is not None else np.zeros(4, dtype=bool)
        start[~lifting] = np.nan
        fresh = lifting & np.isnan(start)
        if fresh.any():
            start[fresh] = np.clip(
                self._last_normal_forces()[fresh] / self.gains.fmax_weights, 0, 1
            )
        scale = np.where(lifting, start, self.gains.land_weights / self.gains.fmax_weights)
        smooth = load * load * (3.0 - 2.0 * load)
        return np.where(ramp, np.minimum(load, scale * smooth), load)

    @staticmethod
    def _ramping(load: FloatArray) -> bool:
        """Whether a foot's bound is ramping (a fraction strictly between 0 and 1): a scalar
        loop, a few times cheaper than numpy on 4 numbers."""
        for x in load.tolist():
            if 0.0 < x < 1.0:
                return True
        return False

    def _last_normal_forces(self) -> FloatArray:
        """Each foot's normal force in the last solved step (robot weights; 0 for a foot out of
        that stance set; the full bound before any step)."""
        if self._last_solution is None:
            return np.full(4, self.gains.fmax_weights)
        x, st = self._last_solution
        fn = np.zeros(4)
        forces = x[self.nv :].reshape(-1, 3)
        fn[st.idx] = np.einsum("ij,ij->i", forces, st.normals)
        return fn

    def _stance_set(self, stance: tuple[str, ...]) -> _StanceSet:
        """The per-stance-set constants and QP (made on first use, kept while the contacts
        stay)."""
        st = self._stances.get(stance)
        if st is None:
            legs = tuple(leg for leg in robots.LEGS if leg in stance)
            st = _StanceSet(legs, self._make_qp(legs), self._sw_stance, self._sw_swing)
            st.normals[:] = [self.normals[leg] for leg in legs]
            self._stances[stance] = st
        return st

    def _dynamics(
        self, q: FloatArray, v: FloatArray, twists: bool = True
    ) -> tuple[FloatArray, FloatArray]:
        """M and h (views into the data); the feet's Jacobians, drifts, centres (and twists)."""
        pin, model, data = self.pin, self.model, self.data
        pin.computeAllTerms(model, data, q, v)  # M (both triangles), h, J, and a at dv = 0
        pin.updateFramePlacements(model, data)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i, fid in enumerate(self.foot_frames.values()):
            self._Jf[i] = pin.getFrameJacobian(model, data, fid, lwa)
            self._af[i] = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
            if twists:
                self._vf[i] = pin.getFrameVelocity(model, data, fid, lwa).vector
            self._pf[i] = data.oMf[fid].translation
        return data.M, data.nle

    def _base_task(self, ref: Sample) -> None:
        """Rows 0-5 of the weighted tasks: base position and attitude, PD in the world."""
        pin, model, data, g = self.pin, self.model, self.data, self.gains
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        fid = self.base_frame
        ab = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
        vb = pin.getFrameVelocity(model, data, fid, lwa).vector
        ob = data.oMf[fid]
        rot = ob.rotation
        a_lin = ref.base_a + g.base_kp * (ref.base_p - ob.translation)
        a_lin += g.base_kd * (ref.base_v - vb[:3])
        e_rot = rot @ pin.log3(rot.T @ ref.base_R)  # world frame
        a_ang = ref.base_dw + g.attitude_kp * e_rot + g.attitude_kd * (ref.base_w - vb[3:])
        self._Jt[:6] = self._sw_base[:, None] * pin.getFrameJacobian(model, data, fid, lwa)
        self._bt[:3] = self._sw_base[:3] * (a_lin - ab[:3])
        self._bt[3:6] = self._sw_base[3:] * (a_ang - ab[3:])

    def _contact_points(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Jacobian (4, 3, nv), velocity (4, 3) and drift acceleration (4, 3) of the material
        point of each foot sphere at its contact (centre + d, d = -radius * normal)."""
        Jf, af, vf, d = self._Jf, self._af, self._vf, self._offsets
        J = Jf[:, :3] - self._skews @ Jf[:, 3:]
        w = vf[:, 3:]
        wd = np.einsum("ijk,nj,nk->ni", EPS, w, d)
        vel = vf[:, :3] + wd
        acc = af[:, :3] + np.einsum("ijk,nj,nk->ni", EPS, af[:, 3:], d)
        acc += np.einsum("ijk,nj,nk->ni", EPS, w, wd)
        return J, vel, acc

    def _update_offset(self, leg: str) -> None:
        i = robots.LEGS.index(leg)
        self._offsets[i] = -self.radius[leg] * self.normals[leg]
        self._skews[i] = skew(self._offsets[i])

    def _make_qp(self, stance: tuple[str, ...]) -> ContactQP:
        g = self.gains
        idx = [robots.LEGS.index(leg) for leg in stance]
        pyramids = [
            halfspace_rows(
                Contact(np.zeros(3), self.normals[leg], g.friction_fraction * self.mu[leg]),
                g.pyramid_edges,
            )
            for leg in stance
        ]
        return make_qp(
            self.solver,
            self.nv,
            pyramids,
            [self.normals[leg] for leg in stance],
            g.w_force,
            g.w_dv,
            self._m_pattern,
            np.repeat(self._j_pattern[:, idx], 3, axis=1),
            self._kernels,
        )


class _StanceSet:
    """What the controller keeps per stance set: its legs, QP and task-weight masks."""

    def __init__(self, legs: tuple[str, ...], qp: ContactQP, sw_stance: float, sw_swing: float):
        self.legs, self.qp = legs, qp
        self.ns = len(legs)
        on = np.array([leg in legs for leg in robots.LEGS])
        self.idx = np.flatnonzero(on)
        self.on = on.astype(float)
        self.nf = 3 * len(legs)
        self.JT = np.zeros((qp.nv, self.nf))
        self.mask2 = np.repeat(on[:, None], 3, axis=1)
        self.mask3 = on[:, None, None]
        self.sw2 = np.where(on, sw_stance, sw_swing)[:, None]
        self.sw3 = self.sw2[:, :, None]
        self.c = np.zeros(qp.n)
        self.normals = np.zeros((len(legs), 3))


def compiled_kernels() -> ModuleType | None:
    """:mod:`planner.sim.wbc_kernels` (numba, compiled on first use), or None when numba is
    off (``CRAWLSTANCE_NUMBA=off``) or missing: the numpy path then answers, same numbers."""
    from stability._numba.loader import mode

    if mode() == "off":
        return None
    try:
        from planner.sim import wbc_kernels
    except ImportError:
        return None
    return wbc_kernels


def _stacks(ref: Sample) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The sample's stacked arrays (made here for a sample that has none)."""
    if (
        ref.base_stack is not None
        and ref.joints_stack is not None
        and ref.feet_pva is not None
        and ref.load is not None
    ):
        return ref.base_stack, ref.joints_stack, ref.feet_pva, ref.load
    base = np.array([ref.base_p, ref.base_v, ref.base_a, ref.base_w, ref.base_dw], dtype=float)
    joints = np.array([ref.joints, ref.joints_v, ref.joints_a], dtype=float)
    load = np.array([ref.fmax.get(leg, 0.0) for leg in robots.LEGS])
    return base, joints, _feet_pva(ref), load


def _feet_pva(ref: Sample) -> FloatArray:
    return np.array([[f[leg] for leg in robots.LEGS] for f in (ref.feet_p, ref.feet_v, ref.feet_a)])


def _patterns(model: object, frames: list[int]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Which entries of M (nv, nv) and which dofs of each frame's Jacobian (nv, frames) can be
    non-zero: the union over a few random configurations (the zeros are the tree's)."""
    import pinocchio as pin

    nv = model.nv  # type: ignore[attr-defined]
    data = model.createData()  # type: ignore[attr-defined]
    rng = np.random.default_rng(0)
    m_pat = np.zeros((nv, nv), dtype=bool)
    j_pat = np.zeros((nv, len(frames)), dtype=bool)
    lo, hi = -np.ones(model.nq), np.ones(model.nq)  # type: ignore[attr-defined]
    for _ in range(3):
        q = pin.randomConfiguration(model, lo, hi)
        pin.computeAllTerms(model, data, q, rng.standard_normal(nv))
        pin.updateFramePlacements(model, data)
        m_pat |= data.M != 0.0
        for k, fid in enumerate(frames):
            jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            j_pat[:, k] |= np.any(jac != 0.0, axis=0)
    return m_pat, j_pat


def cross3(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b for 3-vectors (np.cross costs about 10 us a call)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
