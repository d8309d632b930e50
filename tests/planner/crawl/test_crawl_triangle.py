"""On a cross slope whose downhill half is slippery, the support triangle is the wrong region:
a plan made with it puts the CoM outside the true (exact) feasible region, and MuJoCo lets
that stance slide, while crawlstance's plan keeps every frame inside with the margin."""

from __future__ import annotations

import numpy as np
import pytest
from frame_checks import check_frames

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.stance_check import stance_stands
from planner.terrain import terrain_from_spec
from stability import Contact, feasible_region

# 22 deg cross slope rising to the left (+y); mu 0.2 on the downhill half (tan 22 deg = 0.40):
# there the cones do not hold the vertical force.
SPEC = "slope:angle=22,direction=90,mu=0.8,patch=-1,-1,3,0,0.2"


@pytest.fixture(scope="module")
def setting():
    return robots.load("solo12"), terrain_from_spec(SPEC)


def test_support_triangle_plan_leaves_the_true_region(setting):
    robot, terrain = setting
    naive = CrawlPlanner(robot, terrain, CrawlOptions(region_method="support-triangle"))
    plan = naive.plan([0.0, 0.0], [0.3, 0.0])
    worst, worst_frame = np.inf, None
    seen = set()
    for fr in plan.frames:
        if fr.phase != "swing":
            continue
        # the naive planner believed this frame had its margin in the triangle
        assert fr.margin >= plan.margin - 1e-9
        key = tuple(tuple(c.position) for c in fr.contacts)
        if key in seen:
            continue
        seen.add(key)
        cs = [Contact(c.position, c.normal, c.mu) for c in fr.contacts]
        # The true region lies within the tolerance (1 mm) of this polygon.
        reg = feasible_region(cs, "exact", tolerance=1e-3)
        m = float(reg.margin(np.asarray(fr.com[:2])))
        if m < worst:
            worst, worst_frame = m, (cs, fr)
        if worst < -0.011:
            break
    assert worst < -0.011, worst  # more than 1 cm outside the true region
    cs, fr = worst_frame
    assert not stance_stands(cs, fr.com, robot.mass).stood  # and physics agrees: it slides


def test_crawlstance_plan_stays_inside_with_the_margin(setting):
    robot, terrain = setting
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.3, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:5]
    assert report.min_margin >= plan.margin - 1e-9
