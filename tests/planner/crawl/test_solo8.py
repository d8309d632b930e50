"""solo8 crawls: its legs have no abduction joint, so each foot stays in its leg's sagittal plane
and the CoM shifts only along the body axis. Plans on flat ground, a 10 degree slope and a
4 cm step reach the goal; every frame is checked independently (frame_checks.py), and every
foot, from q alone with Pinocchio, stays in its leg's plane in the base frame."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from frame_checks import check_frames

import robots
from planner.crawl import CrawlPlanner
from planner.crawl.kinematics import CrawlKinematics
from planner.terrain import terrain_from_spec

TERRAINS = {
    "flat": "flat",
    "up10": "slope:angle=10",
    "step4cm": "stairs:rise=0.04,run=0.3,start=0.3,steps=1",
}


def _feet_in_base(robot, q: np.ndarray) -> dict[str, np.ndarray]:
    """Foot sphere centres in the base frame, from q with Pinocchio (independent of the
    planner's kinematics)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    base = pin.XYZQUATToSE3(q[:7])
    out = {}
    for leg, fid in robot.foot_frame_ids.items():
        m = data.oMf[fid]
        world = m.rotation @ np.asarray(robot.foot_offset[leg]) + m.translation
        out[leg] = base.rotation.T @ (world - base.translation)
    return out


def test_solo8_legs_are_planar_and_the_others_are_not():
    """The sagittal plane is read from the joint axes: solo8's two parallel pitch joints, not
    solo12's abduction-pitch-pitch chain."""
    kin8 = CrawlKinematics(robots.load("solo8"))
    assert kin8.planar and all(kin8.plane_axis[leg] is not None for leg in robots.LEGS)
    for leg in robots.LEGS:
        axes = np.asarray(robots.load("solo8").chains[leg].axes)
        for a in axes:
            assert np.linalg.norm(np.cross(a, kin8.plane_axis[leg])) < 1e-9
    kin12 = CrawlKinematics(robots.load("solo12"))
    assert not kin12.planar


@pytest.mark.parametrize("name", TERRAINS)
def test_solo8_crawls_and_every_frame_holds(name):
    robot = robots.load("solo8")
    terrain = terrain_from_spec(TERRAINS[name])
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.5, 0.0])
    assert plan.status == "reached", plan.reason
    assert {s.leg for s in plan.steps} == set(robots.LEGS)
    report = check_frames(plan, robot, terrain, every=2)
    assert report.ok, report.violations[:5]
    assert report.min_margin >= plan.margin - 1e-9
    # Sagittal legs: the lateral coordinate of every foot in the base frame never changes
    # (the planes are those of the standing robot), swing feet included.
    lateral0 = {leg: v[1] for leg, v in _feet_in_base(robot, robot.q_standing).items()}
    worst = 0.0
    for fr in plan.frames:
        feet = _feet_in_base(robot, np.asarray(fr.q))
        worst = max(worst, *(abs(feet[leg][1] - lateral0[leg]) for leg in robots.LEGS))
    assert worst < 1e-6
    # It walked: the feet moved forward by about the distance asked for.
    first = {c.leg: c.position for c in plan.frames[0].contacts}
    last = {c.leg: c.position for c in plan.frames[-1].contacts}
    moved = np.mean([last[leg][0] - first[leg][0] for leg in robots.LEGS])
    assert moved > 0.5 - plan.extra["planner"]["stride"]
