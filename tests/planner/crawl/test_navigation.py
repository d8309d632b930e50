"""Turning, walking sideways and backwards, goal poses: every frame checked independently
(frame_checks.py: CoM from q with Pinocchio, exact region recomputed, feet fixed, joint limits)
and the final body pose read from the last frame's q with Pinocchio."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest
from frame_checks import check_frames

import robots
from planner.crawl import CrawlPlanner
from planner.terrain import terrain_from_spec

TERRAINS = {"flat": "flat", "up10": "slope:angle=10"}
DEG = math.pi / 180.0
#: name -> (start, goal, the yaw the body must end with (rad))
COURSES = {
    "u-turn": ((0.0, 0.0, 0.0), (-0.5, 0.0), math.pi),  # goal behind, xy only: face it
    "turn-in-place-90": ((0.0, 0.0, 0.0), (0.0, 0.0, 90 * DEG), 90 * DEG),
    "sideways-0.3": ((0.0, 0.0, 0.0), (0.0, 0.3, 0.0), 0.0),
    "backwards-0.4": ((0.0, 0.0, 0.0), (-0.4, 0.0, 0.0), 0.0),
    "goal-pose": ((0.0, 0.0, 0.0), (0.45, -0.2, -40 * DEG), -40 * DEG),
}
CASES = [(r, t, c) for r in ("solo12", "a1") for t in TERRAINS for c in COURSES]


def _base_pose(q: np.ndarray) -> tuple[np.ndarray, float]:
    """Base xy and yaw of q (Pinocchio's quaternion, x y z w)."""
    rot = pin.Quaternion(np.asarray(q[3:7], dtype=float)).toRotationMatrix()
    return np.asarray(q[:2], dtype=float), math.atan2(rot[1, 0], rot[0, 0])


def _angle(a: float) -> float:
    return abs((a + math.pi) % (2 * math.pi) - math.pi)


@pytest.mark.parametrize(("robot_name", "terrain_name", "course"), CASES,
                         ids=[f"{r}-{t}-{c}" for r, t, c in CASES])  # fmt: skip
def test_courses_reach_the_goal_pose_and_every_frame_holds(robot_name, terrain_name, course):
    start, goal, yaw_end = COURSES[course]
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(TERRAINS[terrain_name])
    plan = CrawlPlanner(robot, terrain).plan(start, goal)
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:5]
    assert report.min_margin >= plan.margin - 1e-9
    xy, yaw = _base_pose(plan.frames[-1].q)
    assert float(np.linalg.norm(xy - np.asarray(goal[:2]))) <= 0.05
    assert _angle(yaw - yaw_end) <= 5 * DEG
    yaws = [_base_pose(f.q)[1] for f in plan.frames]
    if course in ("sideways-0.3", "backwards-0.4"):
        # the shorter way: the body does not turn around
        assert max(_angle(y) for y in yaws) < 10 * DEG
    if course == "turn-in-place-90":
        # it turns where it stands: the body sways over each tripod, by less than a quarter of
        # the distance between its front and hind feet
        feet = {c.leg: np.asarray(c.position[:2]) for c in plan.frames[0].contacts}
        length = float(np.linalg.norm(feet["LF"] - feet["LH"]))
        base = np.array([f.q[:2] for f in plan.frames])
        assert float(np.max(np.linalg.norm(base - base[0], axis=1))) < 0.25 * length
    assert plan.goal_yaw == (None if len(goal) == 2 else pytest.approx(goal[2]))
    assert plan.extra["route"][0][:2] == pytest.approx(list(start[:2]))


def _distance_to_polyline(p: np.ndarray, pts: np.ndarray) -> float:
    best = np.inf
    for a, b in itertools.pairwise(pts):
        d = b - a
        t = 0.0 if d @ d == 0 else float(np.clip((p - a) @ d / (d @ d), 0.0, 1.0))
        best = min(best, float(np.linalg.norm(a + t * d - p)))
    return best


def test_following_a_given_route_around_a_corner():
    """A route of poses (as a route search returns them: (N, 3), yaw wrapped): the body walks
    along it (every frame's base near the polyline) and ends at its last pose."""
    from planner.crawl import Route

    robot = robots.load("solo12")
    terrain = terrain_from_spec("flat")
    poses = np.array(
        [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.3, 0.0, math.pi / 2], [0.3, 0.3, math.pi / 2]]
    )
    plan = CrawlPlanner(robot, terrain).plan((0.0, 0.0, 0.0), (0.3, 0.3, math.pi / 2),
                                             route=Route.from_poses(poses))  # fmt: skip
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:5]
    far = max(_distance_to_polyline(np.asarray(f.q[:2]), poses[:, :2]) for f in plan.frames)
    assert far < 0.06, far
    near_corner = min(float(np.linalg.norm(np.asarray(f.q[:2]) - [0.3, 0.0])) for f in plan.frames)
    assert near_corner < 0.05
    assert np.asarray(plan.extra["route"]) == pytest.approx(poses)
