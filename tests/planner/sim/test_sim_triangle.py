"""The support-triangle comparison, whole robot: on a 22 degree cross slope whose downhill half
is slippery (mu 0.2 < tan 22 deg = 0.40), the plan made with the support triangle as its region
slips or falls when a1 executes it in MuJoCo, while crawlstance's plan on the same terrain
walks within the bounds. The terrain is the planner-level comparison's
(``tests/planner/crawl/test_crawl_triangle.py``). a1, not solo12: solo12's uphill hind hip
(HL_HFE) saturates its 2.7 N m motor in the first shift of crawlstance's plan although every
frame has cone forces with its own acceleration (worst margin +0.007 of the load): a torque
limit the regions do not model (the actuation issue), whereas a1 uses 24 % of its torques.

Measured (docs/simulation.md, "The support-triangle comparison"): crawlstance's plan walks all
12 steps (11 since the planner changes of 2026-12-18), slip 2.4 mm, base 0.7 cm, landings 1 mm,
its mu 0.2 feet at 0.95 of their cone (the
controller's pyramid) for their whole stance; the support-triangle plan falls at t = 0.22 s, its
downhill feet sliding 16 mm. Before (a strict xfail): the controller's pyramid held 0.739 mu,
less than the plan relies on on the slippery feet, and the plan fell at 0.67 s; with the full
cone it walked but those feet slid 7.4 mm at 1.00 of their cone (with MuJoCo's creep, fixed
since, the uphill feet slid 15 to 17 mm too)."""

from __future__ import annotations

import numpy as np
import pytest

import robots

pytest.importorskip("mujoco")
pytest.importorskip("osqp")

from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.execute import simulate_plan
from planner.terrain import terrain_from_spec
from tests.planner.crawl.frame_checks import check_frames
from tests.planner.sim.sim_suite import SLIP_MM, diagnostics, failures

SPEC = "slope:angle=22,direction=90,mu=0.8,patch=-1,-1,3,0,0.2"
GOAL = (0.3, 0.0)


@pytest.mark.slow
def test_support_triangle_plan_slips_where_crawlstances_walks() -> None:
    robot = robots.load("a1")
    terrain = terrain_from_spec(SPEC)
    ours = CrawlPlanner(robot, terrain).plan([0.0, 0.0], GOAL)
    naive = CrawlPlanner(robot, terrain, CrawlOptions(region_method="support-triangle")).plan(
        [0.0, 0.0], GOAL
    )
    assert ours.status == "reached", ours.reason
    assert len(naive.frames) > 0
    walked = simulate_plan(ours.to_dict())
    bad = failures(walked, len(ours.steps))
    assert not bad, f"crawlstance's plan: {walked.summary()}\n" + "\n".join(
        bad + diagnostics(walked)
    )
    slid = simulate_plan(naive.to_dict())
    assert slid.fell or max(slid.max_slip_mm.values()) >= SLIP_MM, (
        f"the support-triangle plan walked: {slid.summary()}"
    )


def test_the_walk_ends_with_the_base_on_the_goal() -> None:
    """The 4-foot safe set of a stance on this slope lies uphill of the feet: a goal stance
    placed around the goal pose kept the base 0.086 m beside the goal (the CoM at the safe set's
    edge); the goal stance moves by that miss and the feet step there once more."""
    robot = robots.load("a1")
    plan = CrawlPlanner(robot, terrain_from_spec(SPEC)).plan([0.0, 0.0], GOAL)
    assert plan.status == "reached", plan.reason
    base = np.asarray(plan.frames[-1].q)[:2]  # the root joint's position, world frame
    assert np.linalg.norm(base - np.asarray(GOAL)) <= 0.05
    report = check_frames(plan, robot, terrain_from_spec(SPEC), every=3)
    assert report.ok, report.violations[:3]
