"""A sagittal leg's swing (solo8: no abduction) stays in the leg's plane when the body is
rolled: the plane is taken from Pinocchio here (the hip joint's world axis through the foot
sphere's centre), and every swing sample is reached by the leg's IK, checked with Pinocchio's
forward kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.swing import swing_trajectory

ROLL = np.deg2rad(4.0)  #: rad, the body's roll
PITCH = np.deg2rad(-3.0)  #: rad, and pitch


def _rot(roll: float, pitch: float) -> np.ndarray:
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    return ry @ rx


@pytest.mark.parametrize("leg", ["LF", "RH"])
def test_a_rolled_sagittal_leg_swings_in_its_plane(leg):
    robot = robots.load("solo8")
    model, data = robot.model, robot.model.createData()
    q = np.array(robot.q_standing, dtype=float)
    q[3:7] = pin.Quaternion(_rot(ROLL, PITCH)).coeffs()  # x y z w
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    fid = robot.foot_frame_ids[leg]
    centre = data.oMf[fid].act(robot.foot_offset[leg])
    hip = model.getJointId(robot.leg_joint_names[leg][0])
    nu = np.asarray(data.oMi[hip].rotation)[:, 1]  # JointModelRY: the joint's y axis
    off = float(nu @ centre)
    r = robot.foot_radius[leg]
    ahead = np.cross(nu, [0.0, 0.0, 1.0])
    ahead /= np.linalg.norm(ahead)
    ahead *= np.sign(ahead[0])
    ground = float(centre[2]) - r
    up = np.array([0.0, 0.0, 1.0])
    a = centre - r * up
    b = centre + 0.08 * ahead - r * up
    flat = lambda x, y: np.full(np.shape(x), ground)  # noqa: E731

    kin = CrawlKinematics(robot)
    swing = swing_trajectory(a, up, b, up, flat, r, 0.04, frame_samples=10,
                             plane=kin.leg_plane(q, leg))  # fmt: skip
    np.testing.assert_allclose(swing.centers[[0, -1]], [a + r * up, b + r * up], atol=1e-12)
    assert np.max(np.abs(swing.centers @ nu - off)) < 1e-9
    assert swing.apex - r - ground >= 0.04 - 1e-12
    worst = 0.0
    for c in swing.centers:
        sol = kin.solve_feet(q, {leg: c})
        pin.forwardKinematics(model, data, sol.q)
        pin.updateFramePlacements(model, data)
        worst = max(worst, float(np.linalg.norm(data.oMf[fid].act(robot.foot_offset[leg]) - c)))
    assert worst < 1e-6, f"a swing sample {worst * 1000:.3f} mm out of the leg's reach"
    # The fault this guards against: straight up leaves the plane by dz sin(roll).
    straight = swing_trajectory(a, up, b, up, flat, r, 0.04, frame_samples=10)
    leave = np.max(np.abs(straight.centers @ nu - off))
    assert leave > 0.5 * (straight.apex - centre[2]) * np.sin(ROLL)
