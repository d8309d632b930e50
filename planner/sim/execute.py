"""Execute a crawl plan on the whole robot in MuJoCo and report how it went.

The robot (:mod:`planner.sim.mujoco_model`) starts in the plan's first configuration, settles
for ``settle`` seconds holding it, then follows the plan's timeline under a controller: the
whole-body inverse-dynamics QP (:mod:`planner.sim.wbc`, the default) or joint PD with
gravity feedforward (``controller="pd"``, the simple baseline). Units: SI; frame: world, z up.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import robots
from planner.sim.mujoco_model import MujocoRobot, build_mujoco
from planner.sim.reference import Reference
from planner.sim.terrain_model import FootGround, foot_planes_hook
from planner.sim.wbc import Gains, WholeBodyController, cross3

FloatArray = NDArray[np.float64]

#: A fall: the base sinks below this fraction of its planned height above the feet, or tilts
#: more than FALL_TILT_DEG from the plan's attitude.
FALL_HEIGHT_FRACTION = 0.5
FALL_TILT_DEG = 45.0


@dataclass
class SimReport:
    """What happened when a plan was executed (lengths in m unless named _mm, times in s)."""

    robot: str
    controller: str
    fell: bool
    fall_time: float | None
    max_slip_mm: dict[str, float]
    base_error_max_m: float
    base_error_final_m: float
    attitude_error_max_deg: float
    landing_error_max_m: float
    landing_errors_m: list[dict[str, Any]]
    torque_use_max: dict[str, float]  #: joint -> max |tau| / limit
    real_time_factor: float
    sim_seconds: float
    wall_seconds: float
    qp_failures: int
    contact_normal_error_max_deg: float  #: MuJoCo's contact normals against the terrain's
    qp_statuses: dict[str, int] = field(default_factory=dict)  #: why the QP failed, how often
    trajectory: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def summary(self) -> str:
        slip = max(self.max_slip_mm.values()) if self.max_slip_mm else 0.0
        worst = max(self.torque_use_max.items(), key=lambda kv: kv[1], default=("-", 0.0))
        head = f"fell at t={self.fall_time:.2f} s" if self.fell else "walked"
        return (
            f"{self.robot} ({self.controller}): {head}; slip {slip:.1f} mm, base error max "
            f"{self.base_error_max_m * 100:.1f} cm (final {self.base_error_final_m * 100:.1f}), "
            f"attitude {self.attitude_error_max_deg:.1f} deg, landing error max "
            f"{self.landing_error_max_m * 100:.1f} cm, torque {worst[1] * 100:.0f} % of the "
            f"limit ({worst[0]}), real-time factor {self.real_time_factor:.2f}"
            + (
                f"; QP failed in {self.qp_failures} steps {self.qp_statuses}"
                if self.qp_failures
                else ""
            )
        )


def simulate_plan(
    plan: dict[str, Any] | str | Path,
    *,
    controller: str = "wbc",
    settle: float = 0.5,
    timestep: float = 1e-3,
    progress: bool = False,
    record_dt: float | None = None,
    gains: Gains | None = None,
    solver: str = "osqp",
) -> SimReport:
    """Run ``plan`` (a plan dict or a plan JSON path) and return the :class:`SimReport`."""
    from stability.io import read_json

    data: dict[str, Any] = plan if isinstance(plan, dict) else read_json(plan, "plan")
    if controller not in ("wbc", "pd"):
        raise ValueError(f"controller: expected 'wbc' or 'pd', got {controller!r}")
    from planner.terrain import terrain_from_spec

    robot = robots.load(data["robot"])
    frames = data["frames"]
    terrain = terrain_from_spec(data["terrain"])
    sim = build_mujoco(robot, timestep=timestep, floor=False, spec_hook=foot_planes_hook(robot))
    ref = Reference(robot, frames)
    ref.tabulate(timestep)
    runner = _Runner(
        sim,
        ref,
        terrain,
        controller,
        settle,
        record_dt or float(data.get("dt", 0.04)),
        gains,
        solver,
    )
    return runner.run(progress)


class _Runner:
    def __init__(
        self,
        sim: MujocoRobot,
        ref: Reference,
        terrain: Any,
        controller: str,
        settle: float,
        record_dt: float,
        gains: Gains | None = None,
        solver: str = "osqp",
    ) -> None:
        self.sim, self.ref, self.controller = sim, ref, controller
        self.terrain = terrain
        self.ground = FootGround(sim.model, sim.foot_geoms, terrain)
        self._leg_of = {g: k for k, g in enumerate(sim.foot_geoms[leg] for leg in robots.LEGS)}
        self.normal_error_max = 0.0
        self.settle, self.record_dt = settle, record_dt
        self.robot = sim.robot
        self.wbc = (
            WholeBodyController(self.robot, sim.effort, gains, solver=solver)
            if controller == "wbc"
            else None
        )
        self.slip: dict[str, float] = {leg: 0.0 for leg in robots.LEGS}
        self.anchor: dict[str, FloatArray | None] = {leg: None for leg in robots.LEGS}
        self.torque_use = np.zeros(len(sim.effort))
        self.trajectory: list[dict[str, Any]] = []
        self.landings: list[dict[str, Any]] = []
        self.base_err_max = 0.0
        self.att_err_max = 0.0
        self.qp_failures = 0
        self.qp_statuses: dict[str, int] = {}

    def run(self, progress: bool) -> SimReport:
        import mujoco

        sim, ref = self.sim, self.ref
        m, d = sim.model, sim.data
        q0 = np.asarray(ref.sample(0.0).joints)
        d.qpos[:] = sim.qpos_from_q(np.concatenate([_base_q(ref, 0.0), q0]))
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        self.ground.update(d)
        mujoco.mj_forward(m, d)
        total = self.settle + ref.duration
        steps = round(total / m.opt.timestep)
        every = max(1, round(self.record_dt / m.opt.timestep))
        bar = _progress(steps, progress, self.robot.name)
        height0 = float(d.qpos[2]) - min(
            float(p[2]) for p in self.robot.sphere_centres(sim.q_from_qpos(d.qpos)).values()
        )
        fell, fall_time = False, None
        prev_stance: tuple[str, ...] = ref.stance_at(0.0)
        wall0 = time.perf_counter()
        k = 0
        for k in range(steps):
            t_plan = k * m.opt.timestep - self.settle
            q = sim.q_from_qpos(d.qpos)
            v = _v_pinocchio(sim, d)
            sample = ref.sample(max(t_plan, 0.0))
            tau = self._torques(q, v, sample)
            d.ctrl[:] = sim.torques_to_ctrl(tau)
            self.torque_use = np.maximum(self.torque_use, np.abs(tau) / sim.effort)
            self.ground.update(d)
            mujoco.mj_step(m, d)
            if k % every == 0:
                self._record(t_plan, sim.q_from_qpos(d.qpos))
            stance = sample.stance if t_plan >= 0 else prev_stance
            if stance != prev_stance or k == 0:
                self._contacts_to_controller()
            self._feet(t_plan, stance, prev_stance)
            prev_stance = stance
            if self._fell(q, sample, height0):
                fell, fall_time = True, max(t_plan, 0.0)
                break
            if bar is not None and k % 100 == 0:
                bar.update(100)
        if bar is not None:
            bar.close()
        wall = time.perf_counter() - wall0
        sim_t = (k + 1) * m.opt.timestep
        q_end = sim.q_from_qpos(d.qpos)
        final_err = float(np.linalg.norm(q_end[:3] - ref.sample(ref.duration).base_p))
        return SimReport(
            robot=self.robot.name,
            controller=self.controller,
            fell=fell,
            fall_time=fall_time,
            max_slip_mm={leg: 1e3 * s for leg, s in self.slip.items()},
            base_error_max_m=self.base_err_max,
            base_error_final_m=final_err,
            attitude_error_max_deg=self.att_err_max,
            landing_error_max_m=max((x["error_m"] for x in self.landings), default=0.0),
            landing_errors_m=self.landings,
            torque_use_max={
                n: float(u) for n, u in zip(self.robot.joint_names, self.torque_use, strict=True)
            },
            real_time_factor=sim_t / wall if wall > 0 else math.inf,
            sim_seconds=sim_t,
            wall_seconds=wall,
            qp_failures=self.qp_failures,
            contact_normal_error_max_deg=self.normal_error_max,
            qp_statuses=dict(self.qp_statuses),
            trajectory=self.trajectory,
        )

    def _contacts_to_controller(self) -> None:
        """Tell the controller the terrain's normal and friction under each foot (at every change
        of the stance set: stance feet do not move)."""
        if self.wbc is None:
            return
        for k, leg in enumerate(robots.LEGS):
            self.wbc.set_contact(leg, self.ground.normals[k], float(self.ground.mu[k]))

    def _torques(self, q: FloatArray, v: FloatArray, sample: Any) -> FloatArray:
        if self.wbc is not None:
            cmd = self.wbc.compute(q, v, sample)
            if cmd.status != "solved":
                self.qp_failures += 1
                self.qp_statuses[cmd.status] = self.qp_statuses.get(cmd.status, 0) + 1
            return cmd.tau
        return _pd_torques(self.robot, self.sim, q, v, sample)

    def _record(self, t_plan: float, q: FloatArray) -> None:
        if t_plan < 0:
            return
        self.trajectory.append(
            {"t": round(t_plan, 6), "q": [float(a) for a in q], "stance": self._in_contact()}
        )

    def _in_contact(self) -> list[str]:
        d, feet = self.sim.data, self.sim.foot_geoms
        touching: set[int] = set()
        for i in range(d.ncon):
            c = d.contact[i]
            touching.update((int(c.geom1), int(c.geom2)))
        return [leg for leg in robots.LEGS if feet[leg] in touching]

    def _feet(self, t_plan: float, stance: tuple[str, ...], prev: tuple[str, ...]) -> None:
        """Landing errors at touchdown; slip = the sliding of each stance foot's contact point
        (the material point of the sphere at the contact, integrated over the stance: rolling
        of the sphere is not slip)."""
        import mujoco

        m, d, feet = self.sim.model, self.sim.data, self.sim.foot_geoms
        dt = float(m.opt.timestep)
        contacts = self._contact_points()
        vel = np.zeros(6)
        for leg in robots.LEGS:
            gid = feet[leg]
            if leg in stance and t_plan >= 0:
                if leg not in prev:  # touchdown: landing error against the plan
                    pos = np.array(d.geom_xpos[gid])
                    planned = self.ref.sample(t_plan + 0.1).feet_p[leg]
                    self.landings.append(
                        {"leg": leg, "t": t_plan, "error_m": float(np.linalg.norm(pos - planned))}
                    )
                    self.anchor[leg] = np.zeros(2)
                point = contacts.get(gid)
                acc = self.anchor[leg]
                if point is None or acc is None:
                    continue
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, gid, vel, 0)
                v_pt = vel[3:] + cross3(vel[:3], point - d.geom_xpos[gid])
                acc += dt * v_pt[:2]
                self.slip[leg] = max(self.slip[leg], float(np.hypot(acc[0], acc[1])))
            elif leg not in stance:
                self.anchor[leg] = None
            elif self.anchor[leg] is None:
                self.anchor[leg] = np.zeros(2)

    def _contact_points(self) -> dict[int, FloatArray]:
        """Foot geom -> contact position; also tracks how far MuJoCo's contact normals are from
        the terrain's own normal there."""
        d = self.sim.data
        out: dict[int, FloatArray] = {}
        feet = set(self.sim.foot_geoms.values())
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            foot = g1 if g1 in feet else g2 if g2 in feet else None
            if foot is None:
                continue
            pos = np.array(c.pos)
            out[foot] = pos
            n_mj = np.array(c.frame[:3]) * (1.0 if foot == g2 else -1.0)  # from terrain to foot
            n_t = self.ground.normals[self._leg_of[foot]]
            cosang = float(np.clip(n_mj @ n_t, -1.0, 1.0))
            self.normal_error_max = max(self.normal_error_max, math.degrees(math.acos(cosang)))
        return out

    def _fell(self, q: FloatArray, sample: Any, height0: float) -> bool:
        err = float(np.linalg.norm(q[:3] - sample.base_p))
        self.base_err_max = max(self.base_err_max, err)
        from robots.rotations import log_so3, quat_xyzw_to_matrix

        rot = quat_xyzw_to_matrix(q[3:7])
        att = math.degrees(float(np.linalg.norm(log_so3(rot.T @ sample.base_R))))
        self.att_err_max = max(self.att_err_max, att)
        feet_z = min(float(p[2]) for p in sample.feet_p.values())
        return (q[2] - feet_z) < FALL_HEIGHT_FRACTION * height0 or att > FALL_TILT_DEG


def _base_q(ref: Reference, t: float) -> FloatArray:
    import pinocchio as pin

    s = ref.sample(t)
    quat = pin.Quaternion(s.base_R)
    quat.normalize()
    return np.concatenate([s.base_p, [quat.x, quat.y, quat.z, quat.w]])


def _v_pinocchio(sim: MujocoRobot, d: Any) -> FloatArray:
    """Pinocchio's v from MuJoCo's qvel: base linear velocity to the base frame (MuJoCo's free
    joint gives it in the world frame, the angular one in the body frame, as Pinocchio)."""
    from robots.rotations import quat_xyzw_to_matrix

    q = sim.q_from_qpos(d.qpos)
    rot = quat_xyzw_to_matrix(q[3:7])
    v = np.zeros(sim.robot.nv)
    v[:3] = rot.T @ d.qvel[:3]
    v[3:6] = d.qvel[3:6]
    v[6:] = d.qvel[sim.dof_index]
    return v


def _pd_torques(robot: Any, sim: MujocoRobot, q: FloatArray, v: FloatArray, s: Any) -> FloatArray:
    """Joint PD around the plan plus gravity compensation of the legs (the baseline)."""
    import pinocchio as pin

    kp, kd = (5.0, 0.2) if robot.mass < 5 else (60.0, 2.0)
    g = pin.computeGeneralizedGravity(robot.model, robot.data, q)[6:]
    return g + kp * (s.joints - q[7:]) + kd * (s.joints_v - v[6:])


def _progress(total: int, show: bool, name: str) -> Any:
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"simulating {name}", unit="step", leave=False)
