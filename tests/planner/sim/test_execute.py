"""Crawl plans executed by the whole robot in MuJoCo (legs, torque-limited motors, real contacts).

The truth is the physics simulation itself: the robot must not fall, its stance feet must not
slide, its base must follow the plan and each swing foot must land where the plan put it.
Bounds (issue "plans that walk"): slip < 5 mm, base < 2 cm and 3 deg, landings within 2 cm.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import robots

pytest.importorskip("mujoco")
pytest.importorskip("osqp")

from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.execute import simulate_plan
from planner.terrain import terrain_from_spec

_PLANS: dict[str, Any] = {}


def _flat_plan(name: str) -> Any:
    if name not in _PLANS:
        planner = CrawlPlanner(robots.load(name), terrain_from_spec("flat"), CrawlOptions())
        _PLANS[name] = planner.plan(start=(0.0, 0.0), goal=(1.0, 0.0))
    return _PLANS[name]


SLIP_MM = 5.0
BASE_M = 0.02
ATTITUDE_DEG = 3.0
LANDING_M = 0.02

#: robots the planner cannot crawl with (none: solo8's sagittal legs crawl since the planner
#: keeps each foot in its leg's plane; its simulated walk passed, it was a strict xfail)
PLANNER_CANNOT_CRAWL: set[str] = set()


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        pytest.param(
            n,
            marks=pytest.mark.xfail(
                reason="the planner cannot crawl with sagittal-only legs yet", strict=True
            ),
        )
        if n in PLANNER_CANNOT_CRAWL
        else n
        for n in robots.KNOWN
    ],
)
def test_a_one_metre_flat_plan_walks(name: str) -> None:
    robot = robots.load(name)
    plan = _flat_plan(name)
    assert plan.status == "reached", plan.reason
    report = simulate_plan(plan.to_dict())
    assert not report.fell, report.summary()
    assert max(report.max_slip_mm.values()) < SLIP_MM, report.summary()
    assert report.base_error_max_m < BASE_M, report.summary()
    assert report.attitude_error_max_deg < ATTITUDE_DEG, report.summary()
    assert len(report.landing_errors_m) >= len(plan.steps) - 1
    assert report.landing_error_max_m < LANDING_M, report.summary()
    # The recorded trajectory is the simulated robot's, at the plan's frame rate.
    assert len(report.trajectory) >= len(plan.frames) - 1
    assert all(len(s["q"]) == robot.nq for s in report.trajectory)


@pytest.mark.parametrize("name", ["solo12", "anymal", "a1", "go2"])
def test_flat_plan_frames_hold_with_their_own_accelerations(name: str) -> None:
    """Forces inside the cones that produce m (a - g) at the CoM with no angular-momentum change
    exist at every frame (a its finite-difference CoM acceleration; independent SOCP)."""
    from tests.planner.sim.dynamic_checks import com_accelerations, dynamic_margin

    plan = _flat_plan(name).to_dict()
    frames = plan["frames"]
    mass = robots.load(name).mass
    t = np.array([f["t"] for f in frames])
    com = np.array([f["com"] for f in frames])
    acc = com_accelerations(t, com)
    margins = [dynamic_margin(f["contacts"], com[i], acc[i], mass) for i, f in enumerate(frames)]
    worst = int(np.argmin(margins))
    assert margins[worst] > 0.0, f"frame {worst} (t={t[worst]:.2f} s) cannot hold its acceleration"
