"""Physics as an independent truth: the plan's tightest three-foot stances, replayed in MuJoCo
(planner.sim.stance_check: a rigid body with the robot's mass at the planned CoM on three small
spheres
resting on terrain patches with the planned normals and friction), stand still; the same stances
with the CoM moved 2 cm outside the exact feasible region fall.

MuJoCo's contacts are soft: a stance whose forces need nearly all of their friction can creep.
The plans keep the CoM at least the margin (about 2 cm here) inside the region, so their stances
never need all of it; the outside cases are 2 cm beyond the region's boundary (the exact
polygon is within 1e-4 m of the true region), far more than the checker's 2 mm displacement
tolerance allows a soft contact to explain.
"""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner.crawl.planner import CrawlPlanner
from planner.sim.stance_check import stance_stands
from planner.terrain import terrain_from_spec
from stability import Contact, feasible_region

CASES = {
    "solo12-lowmu": ("solo12", "slope:angle=12,mu=0.8,patch=0.15,-1,0.4,1,0.18"),
    "a1-up20": ("a1", "slope:angle=20"),
}


def _tightest_stances(plan, k=3):
    """The k swing frames with the smallest CoM margin, one per distinct stance."""
    best: dict[tuple, object] = {}
    for fr in plan.frames:
        if fr.phase != "swing":
            continue
        key = tuple(tuple(np.round(c.position, 6)) for c in fr.contacts)
        if key not in best or fr.margin < best[key].margin:
            best[key] = fr
    return sorted(best.values(), key=lambda f: f.margin)[:k]


def _nearest_boundary(vertices, p):
    v = np.asarray(vertices)
    best, best_d = None, np.inf
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
        q = a + t * (b - a)
        d = np.linalg.norm(q - p)
        if d < best_d:
            best, best_d = q, d
    return best


@pytest.fixture(scope="module", params=sorted(CASES))
def tight(request):
    robot_name, spec = CASES[request.param]
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(spec)
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.35, 0.0])
    assert plan.status == "reached", plan.reason
    return robot, _tightest_stances(plan)


def test_tightest_planned_stances_stand_still(tight):
    robot, frames = tight
    assert len(frames) == 3
    for fr in frames:
        contacts = [Contact(c.position, c.normal, c.mu, c.leg) for c in fr.contacts]
        res = stance_stands(contacts, fr.com, robot.mass)
        assert res.stood, (fr.t, fr.margin, res)


def test_com_outside_the_region_falls(tight):
    robot, frames = tight
    for fr in frames:
        contacts = [Contact(c.position, c.normal, c.mu, c.leg) for c in fr.contacts]
        region = feasible_region(contacts, "exact")
        com = np.asarray(fr.com)
        edge = _nearest_boundary(region.vertices, com[:2])
        out = edge + 0.02 * (edge - com[:2]) / np.linalg.norm(edge - com[:2])
        assert region.margin(out) < -0.019
        res = stance_stands(contacts, np.array([out[0], out[1], com[2]]), robot.mass)
        assert not res.stood, (fr.t, res)
