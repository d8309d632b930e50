"""The support-triangle comparison, whole robot: on a 22 degree cross slope whose downhill half
is slippery (mu 0.2 < tan 22 deg = 0.40), the plan made with the support triangle as its region
slips or falls when a1 executes it in MuJoCo, while crawlstance's plan on the same terrain
walks within the bounds. The terrain is the planner-level comparison's
(``tests/planner/crawl/test_crawl_triangle.py``). a1, not solo12: solo12's uphill hind hip
(HL_HFE) saturates its 2.7 N m motor in the first shift of crawlstance's plan although every
frame has cone forces with its own acceleration (worst margin +0.007 of the load): a torque
limit the regions do not model (the actuation issue), whereas a1 uses 24 % of its torques.

Measured (docs/simulation.md, "The support-triangle comparison"): crawlstance's plan walks all
12 steps, slip 2.4 mm, base 0.7 cm, landings 1 mm, its mu 0.2 feet at 0.95 of their cone (the
controller's pyramid) for their whole stance; the support-triangle plan falls at t = 0.22 s, its
downhill feet sliding 16 mm. Before (a strict xfail): the controller's pyramid held 0.739 mu,
less than the plan relies on on the slippery feet, and the plan fell at 0.67 s; with the full
cone it walked but those feet slid 7.4 mm at 1.00 of their cone (with MuJoCo's creep, fixed
since, the uphill feet slid 15 to 17 mm too)."""

from __future__ import annotations

import pytest

import robots

pytest.importorskip("mujoco")
pytest.importorskip("osqp")

from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.execute import simulate_plan
from planner.terrain import terrain_from_spec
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
