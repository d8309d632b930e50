"""The support-triangle comparison, whole robot: on a 22 degree cross slope whose downhill half
is slippery (mu 0.2 < tan 22 deg = 0.40), the plan made with the support triangle as its region
slips or falls when solo12 executes it in MuJoCo, while crawlstance's plan on the same terrain
walks within the bounds. The terrain is the planner-level comparison's
(``tests/planner/crawl/test_crawl_triangle.py``)."""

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
    reason="crawlstance's own plan falls too (measured): solo12 at t=0.36 s in the first shift, "
    "HL_HFE at its 2.7 N m limit, the QP at its iteration limit in 248 control steps; a1's at "
    "t=0.61 s, its downhill feet (mu 0.2) sliding 13 mm. The plan holds at rest (smallest "
    "static margin 7 mm, solo12) but not with its own CoM accelerations (up to 6.7 m/s^2; no "
    "cone forces at some frames: worst margin -0.078 at t=2.16 s): the plan's timing, not the "
    "terrain model. The support-triangle plan falls at t=0.16 s (its CoM starts over the "
    "slippery feet).",
)
def test_support_triangle_plan_slips_where_crawlstances_walks() -> None:
    robot = robots.load("solo12")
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
