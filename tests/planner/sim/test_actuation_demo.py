"""The actuation-aware planner where it matters, in the whole-robot MuJoCo simulation (torque
motors clamped to the documented limits: solo12's 2.7 N m): solo12 with a 3 kg payload on a
20 degree slope (docs/planner.md, "Actuation-aware regions"). The frictional plan ("auto")
saturates joints and falls; the actuation-aware plan walks. Both plans are short (the first
steps of the walk: the frictional one fails in its first swing).
"""

from __future__ import annotations

import pytest

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.execute import simulate_plan
from planner.terrain.spec import terrain_from_spec

PAYLOAD = (3.0, (0.0, 0.0, 0.05))
SLOPE = "slope:angle=20"
GOAL = (0.06, 0.0)


def _plan(method: str) -> dict:
    robot = robots.load("solo12", payload=PAYLOAD)
    planner = CrawlPlanner(robot, terrain_from_spec(SLOPE), CrawlOptions(region_method=method))
    return planner.plan((0.0, 0.0), GOAL).to_dict()


@pytest.mark.slow
def test_frictional_plan_saturates_and_actuation_plan_walks() -> None:
    frictional = simulate_plan(_plan("auto"))
    assert frictional.saturated, frictional.summary()
    assert frictional.fell, frictional.summary()
    actuated = simulate_plan(_plan("actuation"))
    assert not actuated.fell, actuated.summary()
