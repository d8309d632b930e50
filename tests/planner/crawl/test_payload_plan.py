"""A robot carrying a payload plans on flat ground, and every frame checks out for the payload
robot: the CoM recomputed from q with Pinocchio on the payload model (frame_checks.py) equals
the frame's and is inside the exact region with the plan's margin. The plan JSON keeps the
payload, so ``plan_robot`` rebuilds the same robot."""

from __future__ import annotations

import numpy as np
import pytest
from frame_checks import check_frames

import robots
from planner.cli.plan import plan_with_progress
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.plan import Plan, plan_robot
from planner.replay.plan_frames import check_plan
from planner.terrain import terrain_from_spec
from stability.errors import InputError

PAYLOAD = (1.0, (0.06, 0.02, 0.05))  # kg, m in the base frame: 40 % of solo12's mass


def test_solo12_with_a_payload_plans_half_a_metre() -> None:
    robot = robots.load("solo12", payload=PAYLOAD)
    plain = robots.load("solo12")
    terrain = terrain_from_spec("flat")
    plan = plan_with_progress(robot, terrain, (0.0, 0.0), (0.5, 0.0), CrawlOptions(), quiet=True)
    assert plan.status == "reached", plan.reason
    assert plan.payload == PAYLOAD
    report = check_frames(plan, robot, terrain, every=4)
    assert report.ok, report.violations[:5]
    # the frames hold the payload robot's CoM, not the plain robot's
    q = np.asarray(plan.frames[len(plan.frames) // 2].q)
    assert np.linalg.norm(plain.com(q) - robot.com(q)) > 0.005
    again = Plan.from_dict(plan.to_dict())
    assert again.payload == PAYLOAD
    assert plan_robot(again) is robot
    legacy = plan.to_dict()
    del legacy["payload"]
    assert Plan.from_dict(legacy).payload is None
    assert plan_robot(Plan.from_dict(legacy)) is plain
    # replay's consistency check rebuilds the payload robot from the JSON; without the
    # payload the frames' CoMs contradict the plain robot
    check_plan(again)
    with pytest.raises(InputError, match="com"):
        check_plan(Plan.from_dict(legacy))


def test_the_library_planner_records_the_payload_too() -> None:
    robot = robots.load("solo12", payload=PAYLOAD)
    plan = CrawlPlanner(robot, terrain_from_spec("flat"), CrawlOptions()).plan((0, 0), (0.01, 0))
    assert plan.payload == PAYLOAD
