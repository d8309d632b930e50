"""Execute a crawl plan on the whole robot in MuJoCo and report how it went.

The robot (:mod:`planner.sim.mujoco_model`) starts in the plan's first configuration, settles
for ``settle`` seconds holding it, then follows the plan's timeline under a controller: the
whole-body inverse-dynamics QP (:mod:`planner.sim.wbc`, the default) or joint PD with
gravity feedforward (``controller="pd"``, the simple baseline). The terrain is
:mod:`planner.sim.terrain_model`'s: feet on tangent planes, the legs' other geoms on height-field
tiles. With ``closed_loop=True`` (:mod:`planner.sim.closed_loop`) a planner replans each step
from the simulated robot's measured state. Units: SI; frame: world, z up.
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
from planner.sim.terrain_model import FootGround, terrain_hook
from planner.sim.wbc import Gains, WholeBodyController, cross3
from stability.errors import InputError

FloatArray = NDArray[np.float64]

#: A fall: the base sinks below this fraction of its planned height above the feet, or tilts
#: more than FALL_TILT_DEG from the plan's attitude.
FALL_HEIGHT_FRACTION = 0.5
FALL_TILT_DEG = 45.0
#: A joint counts as saturated at this fraction of its torque limit.
SATURATION = 0.999
#: The height-field tiles cover the plan's feet and base positions plus this much (m).
AREA_PAD = 0.4


@dataclass
class SimReport:
    """What happened when a plan was executed (lengths in m unless named _mm, times in s from
    the start of the plan's timeline, after the settle phase; steps count from 0)."""

    robot: str
    controller: str
    fell: bool
    fall_time: float | None
    max_slip_mm: dict[str, float]
    base_error_max_m: float
    base_error_final_m: float
    attitude_error_max_deg: float
    landing_error_max_m: float
    landing_errors_m: list[dict[str, Any]]  #: {leg, t, step, error_m} per touchdown
    torque_use_max: dict[str, float]  #: joint -> max |tau| / limit
    real_time_factor: float
    sim_seconds: float
    wall_seconds: float
    qp_failures: int
    contact_normal_error_max_deg: float  #: MuJoCo's foot contact normals against the terrain's
    qp_statuses: dict[str, int] = field(default_factory=dict)  #: why the QP failed, how often
    trajectory: list[dict[str, Any]] = field(default_factory=list)  #: {t, q, stance}
    torque_max_nm: dict[str, float] = field(default_factory=dict)  #: joint -> max |tau| (N m)
    torque_limit_nm: dict[str, float] = field(default_factory=dict)  #: joint -> limit (N m)
    saturated: dict[str, dict[str, Any]] = field(default_factory=dict)  #: joint -> first {t, step}
    slip_at: dict[str, dict[str, Any]] = field(default_factory=dict)  #: leg -> {t, step} of max
    base_error_at: dict[str, Any] = field(default_factory=dict)  #: {t, step} of the max error
    contact_friction_error_max: float = 0.0  #: |mu of a foot contact - terrain.friction there|
    contact_checks: int = 0  #: foot contacts checked against the terrain's normal and friction
    terrain_contacts: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Non-foot geoms (shins, thighs, foot cores) that touched the height field: name ->
    {first_t, step, samples}."""
    record_dt: float = 0.0  #: trajectory sampling period (s): the plan's frame period
    closed_loop: bool = False
    replans: int = 0  #: steps planned from the measured state (closed loop)
    replan_failure: str | None = None  #: why the closed loop stopped planning, if it did

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def summary(self) -> str:
        slip = max(self.max_slip_mm.values()) if self.max_slip_mm else 0.0
        worst = max(self.torque_use_max.items(), key=lambda kv: kv[1], default=("-", 0.0))
        head = f"fell at t={self.fall_time:.2f} s" if self.fell else "walked"
        extra = ""
        if self.qp_failures:
            extra += f"; QP failed in {self.qp_failures} steps {self.qp_statuses}"
        if self.terrain_contacts:
            extra += f"; non-foot terrain contacts {sorted(self.terrain_contacts)}"
        return (
            f"{self.robot} ({self.controller}{', closed loop' if self.closed_loop else ''}): "
            f"{head}; slip {slip:.1f} mm, base error max "
            f"{self.base_error_max_m * 100:.1f} cm (final {self.base_error_final_m * 100:.1f}), "
            f"attitude {self.attitude_error_max_deg:.1f} deg, landing error max "
            f"{self.landing_error_max_m * 100:.1f} cm, torque {worst[1] * 100:.0f} % of the "
            f"limit ({worst[0]}), real-time factor {self.real_time_factor:.2f}" + extra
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
    closed_loop: bool = False,
    planner: Any = None,
) -> SimReport:
    """Run ``plan`` (a plan dict or a plan JSON path) and return the :class:`SimReport`.

    ``record_dt`` (s) is the trajectory's sampling period, the plan's ``dt`` by default.
    ``closed_loop=True`` replans every step with ``planner`` (a ``CrawlPlanner`` for the plan's
    robot and terrain) from the simulated robot's measured state, towards the plan's goal; the
    plan then only gives the start, the goal and the first configuration."""
    from planner.plan import plan_robot
    from planner.terrain import terrain_from_spec
    from stability.io import read_json

    data: dict[str, Any] = plan if isinstance(plan, dict) else read_json(plan, "plan")
    if controller not in ("wbc", "pd"):
        raise InputError(f"controller: expected 'wbc' or 'pd', got {controller!r}")
    if closed_loop and planner is None:
        raise InputError("planner: closed_loop=True needs a CrawlPlanner to replan with")
    robot = plan_robot(data)  # with the plan's payload
    frames = data["frames"]
    terrain = planner.terrain if closed_loop else terrain_from_spec(data["terrain"])
    goal = np.asarray(data.get("goal", frames[-1]["q"][:2]), dtype=float)
    area = plan_area(frames, goal)
    sim = build_mujoco(
        robot, timestep=timestep, floor=False, spec_hook=terrain_hook(robot, terrain, area)
    )
    runner = Runner(
        sim,
        terrain,
        controller,
        record_dt or float(data.get("dt", 0.04)),
        gains,
        solver,
    )
    if closed_loop:
        from planner.sim.closed_loop import run_closed_loop

        bar = progress_bar(int(planner.options.max_steps), progress, robot.name)
        run_closed_loop(runner, planner, frames, goal, settle, bar)
        if bar is not None:
            bar.close()
    else:
        ref = Reference(robot, frames)
        ref.tabulate(timestep)
        runner.start(ref)
        bar = progress_bar(round((settle + ref.duration) / timestep), progress, robot.name)
        runner.run_segment(ref, 0.0, settle, bar)
        if bar is not None:
            bar.close()
    return runner.report(closed_loop)


def plan_area(frames: list[dict[str, Any]], goal: FloatArray) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) around every base position of ``frames`` and ``goal``, padded by
    ``AREA_PAD`` (m): the height-field tiles' extent."""
    xy = np.array([f["q"][:2] for f in frames] + [list(goal[:2])], dtype=float)
    lo, hi = xy.min(axis=0) - AREA_PAD, xy.max(axis=0) + AREA_PAD
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


class Runner:
    """The MuJoCo robot under a controller, run over one or more reference segments; collects
    what :class:`SimReport` reports."""

    def __init__(
        self,
        sim: MujocoRobot,
        terrain: Any,
        controller: str,
        record_dt: float,
        gains: Gains | None = None,
        solver: str = "osqp",
    ) -> None:
        self.sim, self.controller = sim, controller
        self.terrain = terrain
        self.ground = FootGround(sim.model, sim.foot_geoms, terrain)
        self._leg_of = {g: k for k, g in enumerate(sim.foot_geoms[leg] for leg in robots.LEGS)}
        m = sim.model
        self._extra_geoms = {
            i: m.geom(i).name
            for i in range(m.ngeom)
            if m.geom(i).name.startswith(("link_", "core_"))
        }
        self._tiles = {i for i in range(m.ngeom) if m.geom(i).name.startswith("terrain_")}
        self.normal_error_max = 0.0
        self.friction_error_max = 0.0
        self.contact_checks = 0
        self.record_dt = record_dt
        self.robot = sim.robot
        self.wbc = (
            WholeBodyController(self.robot, sim.effort, gains, solver=solver)
            if controller == "wbc"
            else None
        )
        self.slip: dict[str, float] = {leg: 0.0 for leg in robots.LEGS}
        self.slip_at: dict[str, dict[str, Any]] = {}
        self.anchor: dict[str, FloatArray | None] = {leg: None for leg in robots.LEGS}
        self.torque_max = np.zeros(len(sim.effort))
        self.saturated: dict[str, dict[str, Any]] = {}
        self.trajectory: list[dict[str, Any]] = []
        self.landings: list[dict[str, Any]] = []
        self.terrain_contacts: dict[str, dict[str, Any]] = {}
        self.base_err_max = 0.0
        self.base_err_at: dict[str, Any] = {}
        self.att_err_max = 0.0
        self.qp_failures = 0
        self.qp_statuses: dict[str, int] = {}
        self.fell = False
        self.fall_time: float | None = None
        self.height0 = 0.0
        self.steps_done = 0  #: lift-offs so far (the current step's index)
        self.steps_run = 0
        self.wall = 0.0
        self.replans = 0
        self.replan_failure: str | None = None
        self.final_error = 0.0

    def start(self, ref: Reference) -> None:
        """Put the robot in ``ref``'s first configuration at rest, feet on the terrain."""
        import mujoco

        sim = self.sim
        m, d = sim.model, sim.data
        q0 = np.asarray(ref.sample(0.0).joints)
        d.qpos[:] = sim.qpos_from_q(np.concatenate([_base_q(ref, 0.0), q0]))
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        self.ground.update(d)
        mujoco.mj_forward(m, d)
        self.height0 = float(d.qpos[2]) - min(
            float(p[2]) for p in self.robot.sphere_centres(sim.q_from_qpos(d.qpos)).values()
        )

    def run_segment(self, ref: Reference, t0: float, settle: float = 0.0, bar: Any = None) -> bool:
        """Follow ``ref`` (its time 0 is the plan's time ``t0``, s) after holding its first
        sample for ``settle`` s; False when the robot fell."""
        import mujoco

        if self.fell:
            return False
        sim = self.sim
        m, d = sim.model, sim.data
        dt = float(m.opt.timestep)
        steps = round((settle + ref.duration) / dt)
        settle_steps = round(settle / dt)
        every = max(1, round(self.record_dt / dt))
        prev_stance: tuple[str, ...] = ref.stance_at(0.0)
        self._contacts_to_controller()
        wall0 = time.perf_counter()
        for k in range(steps):
            t_seg = (k - settle_steps) * dt
            t_plan = t0 + t_seg
            q = sim.q_from_qpos(d.qpos)
            v = _v_pinocchio(sim, d)
            sample = ref.sample(max(t_seg, 0.0))
            stance = sample.stance if t_seg >= 0 else prev_stance
            if t_seg >= 0:
                self.steps_done += sum(1 for leg in prev_stance if leg not in stance)
            tau = self._torques(q, v, sample)
            d.ctrl[:] = sim.torques_to_ctrl(tau)
            self._torque_use(tau, t_plan)
            if k >= settle_steps and (k - settle_steps) % every == 0 and self._fresh(t_plan):
                self._record(t_plan, q)
            self.ground.update(d)
            mujoco.mj_step(m, d)
            self.steps_run += 1
            if stance != prev_stance:
                self._contacts_to_controller()
            self._feet(ref, t_seg, t_plan, stance, prev_stance)
            prev_stance = stance
            if self._fell(q, sample, t_plan):
                self.fell, self.fall_time = True, max(t_plan, 0.0)
                break
            if bar is not None and k % 100 == 0:
                bar.update(100)
        self.wall += time.perf_counter() - wall0
        q_end = sim.q_from_qpos(d.qpos)
        t_end = t0 + ref.duration
        if not self.fell and abs(t_end / self.record_dt - round(t_end / self.record_dt)) < 1e-6:
            if self._fresh(t_end - 1e-6):
                self._record(t_end, q_end)  # the state at the segment's last instant
        self.final_error = float(np.linalg.norm(q_end[:3] - ref.sample(ref.duration).base_p))
        return not self.fell

    def _fresh(self, t_plan: float) -> bool:
        """Not yet recorded at this time (segments share their end and start instants)."""
        return not self.trajectory or t_plan > self.trajectory[-1]["t"] + 1e-9

    def measured_q(self) -> FloatArray:
        """The simulated robot's configuration (Pinocchio's q)."""
        return self.sim.q_from_qpos(self.sim.data.qpos)

    def measured_contacts(self) -> dict[str, FloatArray]:
        """Foot -> where it touches the terrain now (MuJoCo's contact point, world, m)."""
        pts = self._contact_points()
        return {
            leg: pts[self.sim.foot_geoms[leg]]
            for leg in robots.LEGS
            if self.sim.foot_geoms[leg] in pts
        }

    def report(self, closed_loop: bool = False) -> SimReport:
        sim = self.sim
        sim_t = self.steps_run * float(sim.model.opt.timestep)
        names = self.robot.joint_names
        return SimReport(
            robot=self.robot.name,
            controller=self.controller,
            fell=self.fell,
            fall_time=self.fall_time,
            max_slip_mm={leg: 1e3 * s for leg, s in self.slip.items()},
            base_error_max_m=self.base_err_max,
            base_error_final_m=self.final_error,
            attitude_error_max_deg=self.att_err_max,
            landing_error_max_m=max((x["error_m"] for x in self.landings), default=0.0),
            landing_errors_m=self.landings,
            torque_use_max={
                n: float(u) for n, u in zip(names, self.torque_max / sim.effort, strict=True)
            },
            real_time_factor=sim_t / self.wall if self.wall > 0 else math.inf,
            sim_seconds=sim_t,
            wall_seconds=self.wall,
            qp_failures=self.qp_failures,
            contact_normal_error_max_deg=self.normal_error_max,
            qp_statuses=dict(self.qp_statuses),
            trajectory=self.trajectory,
            torque_max_nm={n: float(u) for n, u in zip(names, self.torque_max, strict=True)},
            torque_limit_nm={n: float(u) for n, u in zip(names, sim.effort, strict=True)},
            saturated=self.saturated,
            slip_at=self.slip_at,
            base_error_at=self.base_err_at,
            contact_friction_error_max=self.friction_error_max,
            contact_checks=self.contact_checks,
            terrain_contacts=self.terrain_contacts,
            record_dt=self.record_dt,
            closed_loop=closed_loop,
            replans=self.replans,
            replan_failure=self.replan_failure,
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
            return np.asarray(cmd.tau)
        return _pd_torques(self.robot, self.sim, q, v, sample)

    def _torque_use(self, tau: FloatArray, t_plan: float) -> None:
        a = np.minimum(np.abs(tau), self.sim.effort)
        self.torque_max = np.maximum(self.torque_max, a)
        if t_plan >= 0:
            for i in np.flatnonzero(a >= SATURATION * self.sim.effort):
                name = self.robot.joint_names[i]
                if name not in self.saturated:
                    self.saturated[name] = {"t": round(t_plan, 4), "step": self.steps_done}

    def _record(self, t_plan: float, q: FloatArray) -> None:
        self.trajectory.append(
            {"t": round(t_plan, 6), "q": [float(a) for a in q], "stance": self._in_contact()}
        )
        self._check_contacts(t_plan)

    def _in_contact(self) -> list[str]:
        d, feet = self.sim.data, self.sim.foot_geoms
        touching: set[int] = set()
        for i in range(d.ncon):
            c = d.contact[i]
            touching.update((int(c.geom1), int(c.geom2)))
        return [leg for leg in robots.LEGS if feet[leg] in touching]

    def _check_contacts(self, t_plan: float) -> None:
        """At a recorded sample: each foot contact's normal and friction against the terrain's
        at the contact point; which non-foot geoms touch the height field."""
        d = self.sim.data
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 in self._leg_of or g2 in self._leg_of:
                foot = g1 if g1 in self._leg_of else g2
                x, y = float(c.pos[0]), float(c.pos[1])
                n_mj = np.array(c.frame[:3]) * (1.0 if foot == g2 else -1.0)  # terrain to foot
                n_t = np.asarray(self.terrain.normal(x, y), dtype=float).reshape(3)
                cosang = float(np.clip(n_mj @ n_t, -1.0, 1.0))
                self.normal_error_max = max(self.normal_error_max, math.degrees(math.acos(cosang)))
                mu_t = float(self.terrain.friction(x, y))
                self.friction_error_max = max(self.friction_error_max, abs(c.friction[0] - mu_t))
                self.contact_checks += 1
                continue
            other = g1 if g1 in self._extra_geoms else g2 if g2 in self._extra_geoms else None
            if other is None or (g1 not in self._tiles and g2 not in self._tiles):
                continue
            name = self._extra_geoms[other]
            entry = self.terrain_contacts.setdefault(
                name, {"first_t": round(t_plan, 4), "step": self.steps_done, "samples": 0}
            )
            entry["samples"] += 1

    def _feet(
        self,
        ref: Reference,
        t_seg: float,
        t_plan: float,
        stance: tuple[str, ...],
        prev: tuple[str, ...],
    ) -> None:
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
            if leg in stance and t_seg >= 0:
                if leg not in prev:  # touchdown: landing error against the plan
                    pos = np.array(d.geom_xpos[gid])
                    planned = ref.sample(t_seg + 0.1).feet_p[leg]
                    self.landings.append(
                        {
                            "leg": leg,
                            "t": round(t_plan, 4),
                            "step": max(self.steps_done - 1, 0),
                            "error_m": float(np.linalg.norm(pos - planned)),
                        }
                    )
                    self.anchor[leg] = np.zeros(2)
                point = contacts.get(gid)
                acc = self.anchor[leg]
                if point is None or acc is None:
                    continue
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, gid, vel, 0)
                v_pt = vel[3:] + cross3(vel[:3], point - d.geom_xpos[gid])
                acc += dt * v_pt[:2]
                s = float(np.hypot(acc[0], acc[1]))
                if s > self.slip[leg]:
                    self.slip[leg] = s
                    self.slip_at[leg] = {"t": round(t_plan, 4), "step": self.steps_done}
            elif leg not in stance:
                self.anchor[leg] = None
            elif self.anchor[leg] is None:
                self.anchor[leg] = np.zeros(2)

    def _contact_points(self) -> dict[int, FloatArray]:
        """Foot geom -> contact position (world, m)."""
        d = self.sim.data
        out: dict[int, FloatArray] = {}
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            foot = g1 if g1 in self._leg_of else g2 if g2 in self._leg_of else None
            if foot is not None:
                out[foot] = np.array(c.pos)
        return out

    def _fell(self, q: FloatArray, sample: Any, t_plan: float) -> bool:
        err = float(np.linalg.norm(q[:3] - sample.base_p))
        if err > self.base_err_max:
            self.base_err_max = err
            self.base_err_at = {"t": round(max(t_plan, 0.0), 4), "step": self.steps_done}
        from robots.rotations import log_so3, quat_xyzw_to_matrix

        rot = quat_xyzw_to_matrix(q[3:7])
        att = math.degrees(float(np.linalg.norm(log_so3(rot.T @ sample.base_R))))
        self.att_err_max = max(self.att_err_max, att)
        feet_z = min(float(p[2]) for p in sample.feet_p.values())
        return (q[2] - feet_z) < FALL_HEIGHT_FRACTION * self.height0 or att > FALL_TILT_DEG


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
    return np.asarray(g + kp * (s.joints - q[7:]) + kd * (s.joints_v - v[6:]))


def progress_bar(total: int, show: bool, name: str) -> Any:
    """A tqdm bar of ``total`` control steps (or None when ``show`` is False)."""
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"simulating {name}", unit="step", leave=False)
