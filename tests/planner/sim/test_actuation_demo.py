"""The actuation-aware planner where it matters, in the whole-robot MuJoCo simulation (torque
motors clamped to the documented limits: solo12's 2.7 N m): solo12 with a 3 kg payload walking
0.5 m up a 20 degree slope (docs/planner.md, "Actuation-aware regions"). The frictional plan
("auto") saturates joints in its first swing and falls; the actuation-aware plan walks the whole
way (its controller still touches the limits in transients: the plan's static torques are at
most 0.85 of the limits, tests/planner/crawl/test_actuation_plan.py).
"""

from __future__ import annotations

import pytest

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.execute import simulate_plan
from planner.terrain.spec import terrain_from_spec

PAYLOAD = (3.0, (0.0, 0.0, 0.05))
SLOPE = "slope:angle=20"
GOAL = (0.5, 0.0)


def _plan(method: str) -> dict:
    robot = robots.load("solo12", payload=PAYLOAD)
    planner = CrawlPlanner(robot, terrain_from_spec(SLOPE), CrawlOptions(region_method=method))
    return planner.plan((0.0, 0.0), GOAL).to_dict()


@pytest.mark.slow
def test_frictional_plan_saturates_and_actuation_plan_walks() -> None:
    frictional_plan, actuation_plan = _plan("auto"), _plan("actuation")
    assert frictional_plan["status"] == "reached"  # the plan reaches; the motors cannot follow
    assert actuation_plan["status"] == "reached", actuation_plan.get("reason")
    frictional = simulate_plan(frictional_plan)
    assert frictional.saturated, frictional.summary()
    assert frictional.fell, frictional.summary()
    actuated = simulate_plan(actuation_plan)
    assert not actuated.fell, actuated.summary()
    # it walked the plan: the base ends where the plan ends (measured 0.2 cm)
    assert actuated.base_error_final_m < 0.05, actuated.summary()
