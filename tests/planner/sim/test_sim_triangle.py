"""The support-triangle comparison, whole robot: on a 22 degree cross slope whose downhill half
is slippery (mu 0.2 < tan 22 deg = 0.40), the plan made with the support triangle as its region
slips or falls when a1 executes it in MuJoCo, while crawlstance's plan on the same terrain
walks within the bounds. The terrain is the planner-level comparison's
(``tests/planner/crawl/test_crawl_triangle.py``). a1, not solo12: solo12's uphill hind hip
(HL_HFE) saturates its 2.7 N m motor in the first shift of crawlstance's plan although every
frame has cone forces with its own acceleration (worst margin +0.007 of the load): a torque
limit the regions do not model (the actuation issue), whereas a1 uses 24 % of its torques."""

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
@pytest.mark.xfail(
    strict=True,
    reason="measured (a1, timed shifts and swings): crawlstance's plan falls at t=0.67 s in its "
    "first shift, its downhill feet (mu 0.2) sliding 14.1 and 14.5 mm. Every frame of the plan "
    "has forces inside the full cones with its own acceleration (worst margin 0.011 of the "
    "load, |a| <= 0.80 m/s^2), not inside the controller's pyramid inscribed in 0.8 mu. With "
    "that pyramid at the full mu (16 edges) it walks all 12 steps (base 0.6 cm, landings 1 mm) "
    "but the uphill feet slide: LF 15.3 mm (step 3), LH 16.6 mm (step 11), and the LF thigh and "
    "shin touch the slope (step 4; with the planner's leg collisions on: LF 26.6 mm at step 5, "
    "LH 17.0 mm): forces at the cone's edge, the plan has no friction reserve. The "
    "support-triangle plan falls at t=0.13 s (RF, RH slide 15 mm).",
)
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
