"""The standing pose rises while a leg's link is inside the terrain: on a1 rough ground whose
bump behind the hind feet met the RH thigh at the start (18.4 mm inside at the nominal body
height), the start's thighs clear the terrain by an independent dense check and the walk
reaches."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import robots
from planner.crawl import CrawlPlanner
from planner.terrain import terrain_from_spec
from robots.collision import robot_capsules

SPEC = "rough:seed=6077,amplitude=0.0482711"


def _thigh_clearance(robot: robots.Robot, terrain, q: np.ndarray) -> float:
    """Smallest clearance (m) of the thigh capsules over the height field: spheres 1 mm apart
    along each capsule, the terrain on a 1 mm grid under each sphere (Pinocchio FK)."""
    caps = robot_capsules(robot)
    a, b = caps.world(robot, q)
    g = np.arange(-0.03, 0.0301, 0.001)
    gx, gy = np.meshgrid(g, g)
    worst = np.inf
    for i, cap in enumerate(caps.capsules):
        if cap.part != "thigh":
            continue
        r = float(caps.radius[i])
        n = max(2, int(np.linalg.norm(b[i] - a[i]) / 0.001) + 1)
        for t in np.linspace(0.0, 1.0, n):
            c = a[i] * (1 - t) + b[i] * t
            inside = gx**2 + gy**2 <= r * r
            dx, dy = gx[inside], gy[inside]
            h = np.asarray(terrain.height(c[0] + dx, c[1] + dy), dtype=float).reshape(-1)
            bottom = c[2] - np.sqrt(np.maximum(r * r - dx**2 - dy**2, 0.0))
            worst = min(worst, float(np.min(bottom - h)))
    return worst


def test_start_rises_over_a_bump_under_the_thigh() -> None:
    robot = robots.load("a1")
    terrain = terrain_from_spec(SPEC)
    planner = CrawlPlanner(robot, terrain)
    state = planner.initial_state((0.0, 0.0), (0.1, 0.0))
    assert _thigh_clearance(robot, terrain, state.q) >= 0.0
    plan = planner.plan((0.0, 0.0), (0.1, 0.0))
    assert plan.status == "reached", plan.reason


def test_a_start_no_lift_clears_is_refused_naming_the_link() -> None:
    """A post 0.25 m tall around a1's RH knee (behind the hind foot, away from every foothold):
    the knee stays inside it even 0.3 leg lengths higher (twice the rim lift's cap of 0.15),
    so the start is refused at once, naming the link, instead of failing at step 1."""
    robot = robots.load("a1")
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, robot.q_standing)
    knee = data.oMi[model.getJointId("RR_calf_joint")].translation
    foot = robot.foot_frames_positions(robot.q_standing)["RH"]
    x0, x1, y0, y1, top = knee[0] - 0.03, knee[0] + 0.03, knee[1] - 0.03, knee[1] + 0.03, 0.25
    assert x1 < foot[0] - 0.1  # the post is well behind the foot: no foothold is on its rim
    assert knee[2] + 0.3 * 0.4 < top  # a1's leg is ~0.4 m: no allowed lift clears the post
    terrain = terrain_from_spec(f"flat:block={x0:.4f},{y0:.4f},{x1:.4f},{y1:.4f},{top}")
    plan = CrawlPlanner(robot, terrain).plan((0.0, 0.0), (0.3, 0.0))
    assert plan.status == "failed"
    assert plan.reason.startswith("start: standing there, the RH "), plan.reason
    assert "no body lift" in plan.reason, plan.reason
