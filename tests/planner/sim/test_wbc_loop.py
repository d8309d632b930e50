"""The simulation loop's bookkeeping against independent recomputations.

The slip integral (``Runner._slide``: compiled, and its numpy path) against MuJoCo's own
``mj_objectVelocity`` of each foot geom at its contact point, step by step, on a short stretch of
a plan (lift-offs and touchdowns included); the base attitude error against the norm of
``log_so3``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.execute import Runner, _angle, plan_area
from planner.sim.mujoco_model import build_mujoco
from planner.sim.reference import Reference
from planner.sim.terrain_model import terrain_hook
from planner.terrain import terrain_from_spec
from robots.rotations import exp_so3, log_so3

mujoco = pytest.importorskip("mujoco")


def _runner(kernels: bool) -> tuple[Runner, Reference]:
    robot = robots.load("a1")
    terrain = terrain_from_spec("slope:angle=10")
    plan = CrawlPlanner(robot, terrain, CrawlOptions()).plan(start=(0.0, 0.0), goal=(0.3, 0.0))
    frames = [f for f in plan.to_dict()["frames"] if f["t"] <= 1.6]
    area = plan_area(frames, np.array([0.3, 0.0]))
    sim = build_mujoco(robot, floor=False, spec_hook=terrain_hook(robot, terrain, area))
    runner = Runner(sim, terrain, "wbc", 0.04, solver="quadprog")
    if not kernels:
        runner._kernels = None
    ref = Reference(robot, frames)
    runner.start(ref)
    return runner, ref


def test_slip_integral_equals_mujoco_object_velocities() -> None:
    fast, ref = _runner(True)
    slow, _ = _runner(False)
    # Independent: integrate mj_objectVelocity at each contact point, as a reference loop.
    expected = np.zeros(4)
    acc = np.zeros((4, 2))
    d, m = fast.sim.data, fast.sim.model
    feet = [fast.sim.foot_geoms[leg] for leg in robots.LEGS]

    prev: list[tuple[str, ...]] = [()]

    def observe(self: Runner, dt: float, stance: tuple[str, ...], t_plan: float) -> None:
        Runner._slide(self, dt, stance, t_plan)
        for k, leg in enumerate(robots.LEGS):
            if leg in stance and leg not in prev[0]:  # a new stance: a new integral
                acc[k] = 0.0
        prev[0] = stance
        for k, leg in enumerate(robots.LEGS):
            pts = [
                np.array(d.contact[i].pos)
                for i in range(d.ncon)
                if feet[k] in (int(d.contact[i].geom1), int(d.contact[i].geom2))
            ]
            if not pts or leg not in stance:
                continue
            vel = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, feet[k], vel, 0)
            v_pt = vel[3:] + np.cross(vel[:3], pts[-1] - d.geom_xpos[feet[k]])
            acc[k] += dt * v_pt[:2]
            expected[k] = max(expected[k], float(np.hypot(*acc[k])))

    fast._slide = observe.__get__(fast)  # type: ignore[method-assign]
    fast.run_segment(ref, 0.0, 0.1)
    slow.run_segment(ref, 0.0, 0.1)
    got = np.array([fast.report().max_slip_mm[leg] for leg in robots.LEGS]) * 1e-3
    numpy_path = np.array([slow.report().max_slip_mm[leg] for leg in robots.LEGS]) * 1e-3
    assert len(fast.landings) >= 1  # a swing and its touchdown happened
    assert np.all(expected > 0)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(numpy_path, expected, rtol=1e-9, atol=1e-12)


def test_attitude_angle_equals_log_norm() -> None:
    rng = np.random.default_rng(3)
    for scale in (1e-9, 1e-4, 0.3, 3.0):
        phi = rng.standard_normal(3)
        phi *= scale / np.linalg.norm(phi)
        rot = exp_so3(phi)
        assert math.isclose(_angle(rot), float(np.linalg.norm(log_so3(rot))), rel_tol=1e-7)
