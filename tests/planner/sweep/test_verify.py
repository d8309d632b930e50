"""The sweep's frame verifier against a plan and deliberately corrupted copies of it."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sweep import verify_plan
from planner.terrain import terrain_from_spec


@pytest.fixture(scope="module")
def planned():
    robot = robots.load("solo12")
    terrain = terrain_from_spec("rough:seed=1,amplitude=0.02")
    plan = CrawlPlanner(robot, terrain, CrawlOptions()).plan((0.0, 0.0), (0.1, 0.0))
    assert plan.status == "reached" and len(plan.frames) > 20
    return robot, terrain, plan


def _mid_swing(plan):
    return next(i for i, f in enumerate(plan.frames) if f.phase == "swing" and i > 10)


def test_a_plan_passes_with_its_own_margins(planned):
    robot, terrain, plan = planned
    check = verify_plan(plan, robot, terrain)
    assert check.ok, check.violations[:3]
    assert check.frames == len(plan.frames)
    # the exact regions' margins are lower bounds of the truth: at least what was promised,
    # and the planner's own smallest margin is not above them by more than the tolerance
    assert check.min_margin >= plan.margin - 1e-9
    assert min(f.margin for f in plan.frames) <= check.min_margin + 1e-4


def test_a_bent_stance_leg_is_flagged(planned):
    robot, terrain, plan = planned
    bad = copy.deepcopy(plan)
    i = _mid_swing(bad)
    leg = bad.frames[i].stance[0]
    j = int(robot.leg_joint_indices[leg][1])  # the knee or hip pitch: an index of q
    bad.frames[i].q = np.array(bad.frames[i].q, dtype=float)
    bad.frames[i].q[j] += 0.05
    text = " ".join(verify_plan(bad, robot, terrain).violations)
    assert f"frame {i}" in text and "from its contact" in text and "CoM" in text


def test_a_moved_com_a_claimed_margin_and_a_joint_past_its_limit_are_flagged(planned):
    robot, terrain, plan = planned
    bad = copy.deepcopy(plan)
    i = _mid_swing(bad)
    bad.frames[i].com = np.asarray(bad.frames[i].com, dtype=float) + np.array([0.001, 0.0, 0.0])
    found = verify_plan(bad, robot, terrain).violations
    assert any(f"frame {i}" in v and "Pinocchio" in v for v in found)
    # promising more margin than the plan keeps: the exact regions say no
    found = verify_plan(plan, robot, terrain, margin=0.2).violations
    assert any("CoM margin" in v and "< promised 0.20000" in v for v in found)
    bad = copy.deepcopy(plan)
    lower, _ = robot.joint_limits
    bad.frames[3].q = np.array(bad.frames[3].q, dtype=float)
    bad.frames[3].q[7] = lower[0] - 0.1
    found = verify_plan(bad, robot, terrain).violations
    assert any("frame 3" in v and "beyond its limit" in v for v in found)


def test_a_contact_changed_in_one_frame_is_flagged_there_only(planned):
    # the check computes the terrain, the contacts and the regions once per contact point and
    # stance: a contact that repeats over many frames, altered in one, must still be caught in
    # that frame (and in none of the others)
    robot, terrain, plan = planned
    bad = copy.deepcopy(plan)
    i = _mid_swing(bad)
    c = bad.frames[i].contacts[0]
    assert sum(
        any(np.array_equal(d.position, c.position) for d in f.contacts) for f in bad.frames
    ) > 10  # fmt: skip
    c.position = np.asarray(c.position, dtype=float) + np.array([0.0, 0.0, 0.001])
    found = verify_plan(bad, robot, terrain).violations
    off = [v for v in found if "off the terrain" in v]
    assert len(off) == 1 and off[0].startswith(f"frame {i} ") and "+1.00e-03 m" in off[0]
