"""A swing whose leg IK would flip to its other knee branch is refused as such: a sweep cell
(solo12, seeded 5 cm rough ground, a 0.1 m goal) whose RF swing flipped between two samples
3 mm apart (HFE -1.45 -> 0.69 rad) and failed on the CoM acceleration the jump implied."""

from __future__ import annotations

import numpy as np
from frame_checks import check_frames

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.crawl.motion import MAX_JOINT_STEP, joint_jump
from planner.terrain import terrain_from_spec


def test_joint_jump_compares_joints_only() -> None:
    a = np.zeros(19)
    b = a.copy()
    b[:7] = 5.0  # the base moves: not a joint
    b[12] = -0.3
    assert joint_jump(a, b) == 0.3


def test_a_knee_flip_is_named_and_no_emitted_frame_jumps() -> None:
    robot = robots.load("solo12")
    terrain = terrain_from_spec("rough:seed=4252,amplitude=0.0498039")
    plan = CrawlPlanner(robot, terrain, CrawlOptions(max_backtracks=0)).plan((0.0, 0.0), (0.1, 0.0))
    texts = [f["text"] for f in plan.extra.get("failures", [])]
    assert plan.status == "failed" and texts, plan.reason
    assert any("flip its leg's IK branch" in t for t in texts), texts
    assert not any("CoM acceleration" in t for t in texts), texts
    # What was planned before the stop holds frame by frame (joint speeds included).
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:3]
    qs = np.array([f.q for f in plan.frames])
    assert np.max(np.abs(np.diff(qs[:, 7:], axis=0))) <= MAX_JOINT_STEP
