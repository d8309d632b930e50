"""Leg force polytopes against Pinocchio's RNEA with the foot force applied at the contact point.

The truth: ``pin.rnea(model, data, q, 0, 0, fext)`` with ``fext[joint]`` the force the ground
applies to the foot at the contact point, expressed in the joint's local frame as Pinocchio
requires: its leg rows are the joint torques that hold that force (static equilibrium). The
polytope must say "within the limits" exactly when those torques are within the limits.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots import LEGS, RobotError, leg_force_limits

NAMES = ("solo12", "anymal", "a1", "go2", "hyq")


def _random_q(robot: robots.Robot, rng: np.random.Generator) -> np.ndarray:
    """Standing with the joints moved up to 0.3 rad and the base tilted up to 0.3 rad."""
    lo, hi = robot.joint_limits
    joints = np.clip(robot.q_standing[7:] + rng.uniform(-0.3, 0.3, robot.nq - 7), lo, hi)
    return robot.q_from_base(rng.uniform(-0.2, 0.2, 3), rng.uniform(-0.3, 0.3, 3), joints)


_DATA: dict[str, pin.Data] = {}


def _rnea_leg_torques(
    robot: robots.Robot, q: np.ndarray, leg: str, f: np.ndarray, point: np.ndarray
) -> np.ndarray:
    model = robot.model
    data = _DATA.setdefault(robot.name, model.createData())
    pin.forwardKinematics(model, data, q)
    jid = int(model.frames[robot.foot_frame_ids[leg]].parentJoint)
    oMi = data.oMi[jid]
    f_local = oMi.rotation.T @ f
    p_local = oMi.actInv(point)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[jid] = pin.Force(f_local, np.cross(p_local, f_local))
    zero = np.zeros(model.nv)
    tau = pin.rnea(model, data, q, zero, zero, pin.StdVec_Force(fext))
    return np.asarray(tau)[robot.chains[leg].v_index]


@pytest.mark.parametrize("name", NAMES)
def test_polytope_matches_rnea(name: str) -> None:
    robot = robots.load(name)
    rng = np.random.default_rng(15)
    weight = robot.mass * 9.81
    inside = outside = 0
    for trial in range(4):
        q = _random_q(robot, rng)
        normal = None if trial % 2 == 0 else np.array([0.2, -0.1, 1.0]) / np.sqrt(1.05)
        for leg in LEGS:
            lim = leg_force_limits(robot, q, leg, normal=normal)
            point = robot.contact_points(q, None if normal is None else {leg: normal})[leg]
            np.testing.assert_allclose(lim.point, point, rtol=0, atol=1e-12)
            assert lim.A.shape == (2 * len(lim.joints), 3)
            tau_max = robot.effort_limits[np.array(robot.chains[leg].v_index) - 6]
            np.testing.assert_array_equal(lim.tau_max, tau_max)
            g = _rnea_leg_torques(robot, q, leg, np.zeros(3), point)
            np.testing.assert_allclose(lim.gravity_torque, g, rtol=0, atol=1e-9)
            for _ in range(25):
                d = rng.normal(size=3)
                f = rng.uniform(0.0, 1.5) * weight * d / np.linalg.norm(d)
                tau = _rnea_leg_torques(robot, q, leg, f, point)
                np.testing.assert_allclose(lim.torques(f), tau, rtol=0, atol=1e-9)
                slack = tau_max - np.abs(tau)
                if np.min(np.abs(slack)) < 1e-7:
                    continue  # on the boundary: either answer is right
                truth = bool(np.all(slack >= 0))
                assert bool(np.all(lim.A @ f <= lim.b)) == truth, (name, leg, f, tau, tau_max)
                inside += truth
                outside += not truth
    assert inside >= 20 and outside >= 20, (inside, outside)


def test_effort_scale_and_documented_limits() -> None:
    solo = robots.load("solo12")
    np.testing.assert_array_equal(solo.effort_limits, np.full(12, 2.7))
    a1 = robots.load("a1")
    np.testing.assert_array_equal(a1.effort_limits, np.asarray(a1.model.effortLimit[6:]))
    q = solo.q_standing
    full = leg_force_limits(solo, q, "LF")
    half = leg_force_limits(solo, q, "LF", effort_scale=0.5)
    np.testing.assert_array_equal(half.tau_max, 0.5 * full.tau_max)
    # a standing quarter of the weight on the foot uses a fraction of the knee's limit
    f = np.array([0.0, 0.0, solo.mass * 9.81 / 4])
    assert full.contains(f)
    assert np.all(full.usage(f) < 1.0)
    for bad in (0.0, -1.0, float("nan"), "x"):
        with pytest.raises(RobotError, match="effort_scale"):
            leg_force_limits(solo, q, "LF", effort_scale=bad)  # type: ignore[arg-type]
    with pytest.raises(RobotError, match="leg"):
        leg_force_limits(solo, q, "XX")
    both = solo.force_limits(q, ("LF", "RH"))
    assert set(both) == {"LF", "RH"}
    np.testing.assert_array_equal(both["RH"].b, leg_force_limits(solo, q, "RH").b)


def test_unknown_effort_names_the_joints() -> None:
    solo = robots.load("solo12")
    spec = solo.spec
    import dataclasses

    from robots.efforts import joint_efforts, missing_efforts

    bare = dataclasses.replace(spec, efforts={})
    efforts = joint_efforts(bare, solo.model)
    assert np.all(np.isnan(efforts))  # the URDF's 1000 N m are placeholders
    with pytest.raises(RobotError, match="FL_HAA"):
        missing_efforts("solo12", solo.joint_names, efforts)
