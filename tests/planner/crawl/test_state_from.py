"""The measured-state entry: a robot measured mid-walk, its landed feet perturbed, continues
to the goal; every frame checked independently (frame_checks.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from frame_checks import check_frames

import robots
from planner.crawl import CrawlPlanner, state_from
from planner.terrain import terrain_from_spec
from stability.errors import InputError

LEGS = robots.LEGS


def _perturbed_q(robot, terrain, q, rng, shift=0.02, yaw=5 * math.pi / 180):
    """A configuration whose feet are the landed feet of ``q`` moved by up to ``shift`` m each
    and the whole stance (with the base) turned by up to ``yaw`` about its centre; rebuilt with
    the robot's own leg IK (robots.Robot.leg_ik), feet on the terrain."""
    feet = robot.contact_points(q)
    centre = np.mean([feet[leg][:2] for leg in LEGS], axis=0)
    a = rng.uniform(-yaw, yaw)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    targets, normals = {}, {}
    for leg in LEGS:
        d = rng.uniform(-1.0, 1.0, 2)
        d *= rng.uniform(0.0, shift) / max(np.linalg.norm(d), 1e-9)
        xy = centre + rot @ (feet[leg][:2] - centre) + d
        c = terrain.contact(xy[0], xy[1])
        targets[leg], normals[leg] = c.position, c.normal
    pos, rpy = robot.base_pose(q)
    pos = pos.copy()
    pos[:2] = centre + rot @ (pos[:2] - centre)
    rpy = np.array([rpy[0], rpy[1], rpy[2] + a])
    ik = robot.leg_ik(pos, rpy, targets, normals, q_init=q)
    assert ik.success, ik.message
    return ik.q, targets


@pytest.mark.parametrize(("robot_name", "spec"), [("solo12", "flat"), ("a1", "slope:angle=10")])
def test_a_perturbed_measured_state_still_reaches_the_goal(robot_name, spec):
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(spec)
    planner = CrawlPlanner(robot, terrain)
    goal = (0.45, 0.05, 10 * math.pi / 180)
    state = planner.initial_state((0.0, 0.0, 0.0), goal)
    for _ in range(5):
        state = planner.apply(state, planner.next_step(state))
    rng = np.random.default_rng(7)
    q_meas, feet = _perturbed_q(robot, terrain, state.q, rng)
    measured = planner.state_from(q_meas, list(LEGS), goal)
    for leg in LEGS:  # the state stands where the feet were measured
        assert measured.contacts[leg].position == pytest.approx(feet[leg], abs=1e-6)
    plan = planner.plan(measured, None)
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:5]
    first = robot.contact_points(
        plan.frames[0].q, {leg: feet_n(terrain, feet[leg]) for leg in LEGS}
    )
    for leg in LEGS:
        assert first[leg] == pytest.approx(feet[leg], abs=1e-4)


def feet_n(terrain, p):
    return np.asarray(terrain.normal(p[0], p[1]), dtype=float).reshape(3)


def test_state_from_contacts_and_the_module_function_agree():
    robot = robots.load("solo12")
    terrain = terrain_from_spec("flat")
    planner = CrawlPlanner(robot, terrain)
    q = robot.q_standing
    contacts = {leg: terrain.contact(*robot.contact_points(q)[leg][:2]) for leg in LEGS}
    a = planner.state_from(q, contacts, (0.3, 0.0))
    b = state_from(planner, q, LEGS, (0.3, 0.0))
    for leg in LEGS:
        assert a.contacts[leg].position == pytest.approx(b.contacts[leg].position, abs=1e-9)
    step = planner.next_step(a)
    assert step is not None


def test_state_from_refuses_a_lifted_foot_and_a_foot_in_the_air():
    robot = robots.load("solo12")
    planner = CrawlPlanner(robot, terrain_from_spec("flat"))
    q = robot.q_standing
    with pytest.raises(InputError, match="four feet"):
        planner.state_from(q, ["LF", "RF", "LH"], (0.3, 0.0))
    with pytest.raises(InputError, match="unknown legs"):
        planner.state_from(q, ["LF", "RF", "LH", "XX"], (0.3, 0.0))
    high = q.copy()
    high[2] += 0.1
    with pytest.raises(InputError, match="off the terrain"):
        planner.state_from(high, LEGS, (0.3, 0.0))
    with pytest.raises(ValueError):
        planner.state_from(q[:-1], LEGS, (0.3, 0.0))


def test_a_state_built_by_hand_walks_straight_along_its_heading():
    """A CrawlState made with the old positional fields only (no route): the planner walks it
    straight from its start to its goal, facing along its heading; the first step equals the
    one from the initial state of the same walk."""
    from planner.crawl import CrawlState

    robot = robots.load("solo12")
    planner = CrawlPlanner(robot, terrain_from_spec("flat"))
    ref = planner.initial_state((0.0, 0.0), (0.3, 0.0))
    hand = CrawlState(ref.q, dict(ref.contacts), ref.safe_set, 0, np.zeros(2),
                      np.array([0.3, 0.0]), np.array([1.0, 0.0]))  # fmt: skip
    assert planner.remaining_legs(hand) == pytest.approx(planner.remaining_legs(ref))
    a, b = planner.next_step(hand), planner.next_step(ref)
    assert a.leg == b.leg and a.foothold == pytest.approx(b.foothold, abs=1e-9)
