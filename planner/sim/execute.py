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
from planner.sim.wbc import Gains, WholeBodyController, compiled_kernels
from stability.errors import InputError

FloatArray = NDArray[np.float64]

#: A fall: the base sinks below this fraction of its planned height above the feet, or tilts
#: more than FALL_TILT_DEG from the plan's attitude.
FALL_HEIGHT_FRACTION = 0.5
FALL_TILT_DEG = 45.0
#: A joint counts as saturated at this fraction of its torque limit.
SATURATION = 0.999
#: With every foot in stance the feet's planes are re-placed every this many control steps
#: (stance feet only roll, by far less than a millimetre in that time); with a foot in the air,
#: every step.
GROUND_EVERY = 10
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
    #: joint -> control steps of the plan's timeline it spent at its torque limit
    saturated_steps: dict[str, int] = field(default_factory=dict)
    saturated_fraction: float = 0.0  #: of the plan's control steps, those with any joint at it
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
    feet_waits: int = 0  #: closed loop: 0.04 s holds waiting for a foot to touch down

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
    solver: str = "auto",
    closed_loop: bool = False,
    planner: Any = None,
) -> SimReport:
    """Run ``plan`` (a plan dict or a plan JSON path) and return the :class:`SimReport`.

    ``record_dt`` (s) is the trajectory's sampling period, the plan's ``dt`` by default.
    ``solver``: the controller's QP solver, ``"quadprog"``, ``"osqp"`` or ``"auto"`` (quadprog
    when installed, else OSQP).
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
        solver: str = "auto",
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
        self.slip_at: dict[str, dict[str, Any]] = {}
        # Slip: each stance foot's contact-point sliding, integrated over its stance (m, xy).
        self._slip = np.zeros(4)
        self._acc = np.zeros((4, 2))
        self._acc_on = np.zeros(4, dtype=bool)
        # Per-step index arrays (one fancy index instead of per-leg Python).
        self._qsel = np.concatenate([[0, 1, 2, 4, 5, 6, 3], sim.qpos_index]).astype(np.intp)
        self._vsel = np.concatenate([np.arange(6), sim.dof_index]).astype(np.intp)
        feet_ids = np.array([sim.foot_geoms[leg] for leg in robots.LEGS], dtype=np.intp)
        self._foot_geom = feet_ids
        self._foot_body = np.asarray(m.geom_bodyid[feet_ids], dtype=np.intp)
        self._foot_root = np.asarray(m.body_rootid[self._foot_body], dtype=np.intp)
        self._leg_lookup = np.full(m.ngeom, -1, dtype=np.intp)
        self._leg_lookup[feet_ids] = np.arange(4)
        self._saturation = SATURATION * sim.effort
        self._grew = np.zeros(4, dtype=bool)
        self._kernels = compiled_kernels()
        self.torque_max = np.zeros(len(sim.effort))
        self._abs_tau = np.zeros(len(sim.effort))
        self.saturated: dict[str, dict[str, Any]] = {}
        self._sat_steps = np.zeros(len(sim.effort), dtype=np.int64)
        self._sat_any = 0
        self._plan_steps = 0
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
        self.waits = 0  #: closed loop: holds until every foot was down before a replan
        self.t_end = 0.0  #: closed loop: the plan time the last segment ended at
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
        table = ref.grid(dt)
        last = len(table) - 1
        prev_stance: tuple[str, ...] = table[0].stance
        self._contacts_to_controller(ref, 0.0)
        wall0 = time.perf_counter()
        for k in range(steps):
            j = k - settle_steps
            t_plan = t0 + j * dt
            q, v, rot = self._measure()
            sample = table[min(max(j, 0), last)]
            stance = sample.stance if j >= 0 else prev_stance
            changed = stance != prev_stance
            if changed:
                self.steps_done += sum(1 for leg in prev_stance if leg not in stance)
            tau = self._torques(q, v, sample)
            d.ctrl[sim.actuator_index] = tau
            self._torque_use(tau, t_plan)
            if j >= 0 and j % every == 0 and self._fresh(t_plan):
                self._record(t_plan, q)
            if len(stance) < 4 or k % GROUND_EVERY == 0:
                self.ground.update(d)
            mujoco.mj_step(m, d)
            self.steps_run += 1
            if changed:
                self._contacts_to_controller(ref, j * dt)
                self._stance_change(ref, j * dt, t_plan, stance, prev_stance)
            if j >= 0:
                self._slide(dt, stance, t_plan)
            prev_stance = stance
            if self._fell(q, rot, sample, t_plan):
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

    def _measure(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Pinocchio's q and v of MuJoCo's state, and the base rotation (world from base).
        MuJoCo's free joint gives the base's linear velocity in the world frame, Pinocchio's
        in the base frame; the angular one is in the base frame in both."""
        d = self.sim.data
        q = d.qpos[self._qsel]
        x, y, z, w = q[3:7].tolist()
        rot = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        v = d.qvel[self._vsel]
        v[:3] = rot.T @ v[:3]
        return q, v, rot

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
            max_slip_mm=dict(zip(robots.LEGS, (1e3 * self._slip).tolist(), strict=True)),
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
            saturated_steps={
                n: int(c) for n, c in zip(names, self._sat_steps, strict=True) if c > 0
            },
            saturated_fraction=self._sat_any / max(self._plan_steps, 1),
            slip_at=self.slip_at,
            base_error_at=self.base_err_at,
            contact_friction_error_max=self.friction_error_max,
            contact_checks=self.contact_checks,
            terrain_contacts=self.terrain_contacts,
            record_dt=self.record_dt,
            closed_loop=closed_loop,
            replans=self.replans,
            replan_failure=self.replan_failure,
            feet_waits=self.waits,
        )

    def _contacts_to_controller(self, ref: Reference, t_seg: float) -> None:
        """Tell the controller the terrain's normal and friction under each foot (at every change
        of the stance set: stance feet do not move). The friction is the lower of the
        terrain's at the contact and the plan's for the foot's stance (a foothold next to a
        slippery patch is planned with the patch's friction, since a rolling foot's contact
        reaches it: docs/simulation.md "a1 on the slippery band")."""
        if self.wbc is None:
            return
        planned = ref.planned_friction(t_seg)
        for k, leg in enumerate(robots.LEGS):
            mu = min(float(self.ground.mu[k]), planned.get(leg, math.inf))
            self.wbc.set_contact(leg, self.ground.normals[k], mu)

    def _torques(self, q: FloatArray, v: FloatArray, sample: Any) -> FloatArray:
        if self.wbc is not None:
            tau, status = self.wbc.torques(q, v, sample)
            if status != "solved":
                self.qp_failures += 1
                self.qp_statuses[status] = self.qp_statuses.get(status, 0) + 1
            return tau
        return _pd_torques(self.robot, self.sim, q, v, sample)

    def _torque_use(self, tau: FloatArray, t_plan: float) -> None:
        a = np.abs(tau, out=self._abs_tau)
        np.minimum(a, self.sim.effort, out=a)
        np.maximum(self.torque_max, a, out=self.torque_max)
        if t_plan < 0:
            return
        self._plan_steps += 1
        if (a >= self._saturation).any():
            self._sat_any += 1
            self._sat_steps += a >= self._saturation
            for i in np.flatnonzero(a >= self._saturation):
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

    def _stance_change(
        self,
        ref: Reference,
        t_seg: float,
        t_plan: float,
        stance: tuple[str, ...],
        prev: tuple[str, ...],
    ) -> None:
        """At a change of the stance set: a landing foot's error against its planned foothold
        (the sphere centre 0.1 s after the planned touchdown) and a new slip integral; a lifted
        foot's integral ends."""
        d = self.sim.data
        for k, leg in enumerate(robots.LEGS):
            if leg in stance and leg not in prev and t_seg >= 0:
                pos = np.array(d.geom_xpos[self._foot_geom[k]])
                planned = ref.sample(t_seg + 0.1).feet_p[leg]
                self.landings.append(
                    {
                        "leg": leg,
                        "t": round(t_plan, 4),
                        "step": max(self.steps_done - 1, 0),
                        "error_m": float(np.linalg.norm(pos - planned)),
                    }
                )
                self._acc[k] = 0.0
                self._acc_on[k] = True
            elif leg not in stance:
                self._acc_on[k] = False

    def _slide(self, dt: float, stance: tuple[str, ...], t_plan: float) -> None:
        """Slip = the sliding of each stance foot's contact point (the material point of the
        sphere at the contact, integrated over the stance: rolling of the sphere is not slip).
        Its velocity from MuJoCo's body velocities (``cvel``: angular, then linear at the
        subtree's CoM, world frame) at the step's contacts, all feet at once."""
        d = self.sim.data
        on = self._acc_on
        for k, leg in enumerate(robots.LEGS):
            if leg in stance and not on[k]:
                on[k] = True  # a foot in stance from the segment's start
                self._acc[k] = 0.0
        n = d.ncon
        if n == 0:
            return
        con = d.contact
        kern = self._kernels
        if kern is not None:
            grew = self._grew
            if kern.slide(
                con.geom, con.pos, self._leg_lookup, on, d.cvel, d.subtree_com, self._foot_body,
                self._foot_root, dt, self._acc, self._slip, grew,
            ):  # fmt: skip
                for k in np.flatnonzero(grew).tolist():
                    self.slip_at[robots.LEGS[k]] = {"t": round(t_plan, 4), "step": self.steps_done}
            return
        g = con.geom[:n]
        legs = self._leg_lookup[g]
        which = np.where(legs[:, 0] >= 0, legs[:, 0], legs[:, 1])
        keep = which >= 0
        if not keep.any():
            return
        which = which[keep]
        pts = con.pos[:n][keep]
        sel = on[which]
        if not sel.any():
            return
        which, pts = which[sel], pts[sel]
        if len(which) > 1 and len(np.unique(which)) < len(which):  # a foot with two contacts
            last = {int(w): i for i, w in enumerate(which)}
            rows = np.array(sorted(last.values()))
            which, pts = which[rows], pts[rows]
        cv = d.cvel[self._foot_body[which]]
        r = pts - d.subtree_com[self._foot_root[which]]
        w = cv[:, :3]
        vx = cv[:, 3] + w[:, 1] * r[:, 2] - w[:, 2] * r[:, 1]
        vy = cv[:, 4] + w[:, 2] * r[:, 0] - w[:, 0] * r[:, 2]
        acc = self._acc
        acc[which, 0] += dt * vx
        acc[which, 1] += dt * vy
        s = np.hypot(acc[which, 0], acc[which, 1])
        more = s > self._slip[which]
        if more.any():
            for k, sk in zip(which[more].tolist(), s[more].tolist(), strict=True):
                self._slip[k] = sk
                self.slip_at[robots.LEGS[k]] = {"t": round(t_plan, 4), "step": self.steps_done}

    def _contact_points(self) -> dict[int, FloatArray]:
        """Foot geom -> contact position (world, m; a foot's last contact)."""
        d = self.sim.data
        out: dict[int, FloatArray] = {}
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            foot = g1 if g1 in self._leg_of else g2 if g2 in self._leg_of else None
            if foot is not None:
                out[foot] = np.array(c.pos)
        return out

    def _fell(self, q: FloatArray, rot: FloatArray, sample: Any, t_plan: float) -> bool:
        e = q[:3] - sample.base_p
        err = math.sqrt(float(e @ e))
        if err > self.base_err_max:
            self.base_err_max = err
            self.base_err_at = {"t": round(max(t_plan, 0.0), 4), "step": self.steps_done}
        att = math.degrees(_angle(rot.T @ sample.base_R))
        if att > self.att_err_max:
            self.att_err_max = att
        feet_z = (
            float(sample.feet_pva[0, :, 2].min())
            if sample.feet_pva is not None
            else min(float(p[2]) for p in sample.feet_p.values())
        )
        return (q[2] - feet_z) < FALL_HEIGHT_FRACTION * self.height0 or att > FALL_TILT_DEG


def _angle(rot: FloatArray) -> float:
    """The rotation angle of ``rot`` (rad), accurate near zero (atan2 of sin and cos)."""
    s = 0.5 * math.sqrt(
        (rot[2, 1] - rot[1, 2]) ** 2 + (rot[0, 2] - rot[2, 0]) ** 2 + (rot[1, 0] - rot[0, 1]) ** 2
    )
    c = 0.5 * (rot[0, 0] + rot[1, 1] + rot[2, 2] - 1.0)
    return math.atan2(s, c)


def _base_q(ref: Reference, t: float) -> FloatArray:
    import pinocchio as pin

    s = ref.sample(t)
    quat = pin.Quaternion(s.base_R)
    quat.normalize()
    return np.concatenate([s.base_p, [quat.x, quat.y, quat.z, quat.w]])


def _pd_torques(robot: Any, sim: MujocoRobot, q: FloatArray, v: FloatArray, s: Any) -> FloatArray:
    """Joint PD around the plan plus gravity compensation of the legs (the baseline)."""
    import pinocchio as pin

    kp, kd = (5.0, 0.2) if robot.mass < 5 else (60.0, 2.0)
    g = pin.computeGeneralizedGravity(robot.model, robot.data, q)[6:]
    tau = g + kp * (s.joints - q[7:]) + kd * (s.joints_v - v[6:])
    return np.asarray(np.clip(tau, -sim.effort, sim.effort))


def progress_bar(total: int, show: bool, name: str) -> Any:
    """A tqdm bar of ``total`` control steps (or None when ``show`` is False)."""
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"simulating {name}", unit="step", leave=False)
