"""Leg IK: round trips through Pinocchio's forward kinematics, unreachable targets reported,
joint limits respected, reachable() consistent with leg_ik."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import robots

LEGS = robots.LEGS
LEG_CONDITION = 10.0  #: largest leg-Jacobian condition number on a DLS test's path


def well_conditioned(robot: robots.Robot, q_a: np.ndarray, q_b: np.ndarray) -> bool:
    """Every leg's position Jacobian (Pinocchio-independent chain, base frame) has condition
    number at most ``LEG_CONDITION`` at six points of the segment from ``q_a`` to ``q_b``."""
    for leg in LEGS:
        chain = robot.chains[leg]
        idx = robot.leg_joint_indices[leg]
        for s in np.linspace(0.0, 1.0, 6):
            q = (1.0 - s) * q_a[idx] + s * q_b[idx]
            sv = np.linalg.svd(chain.fk_jacobian(q)[1], compute_uv=False)
            if sv[-1] * LEG_CONDITION < sv[0]:
                return False
    return True


ALL = robots.KNOWN + robots.WITH_ARMS


def random_pose(
    robot: robots.Robot, rng: np.random.Generator, tilt: float = 0.3, margin: float = 1e-6
):
    """A random configuration at least ``margin`` (rad) inside the limits, random base pose."""
    lo, hi = robot.joint_limits
    joints = rng.uniform(np.maximum(lo, -np.pi) + margin, np.minimum(hi, np.pi) - margin)
    p = rng.uniform(-0.5, 0.5, 3)
    rpy = rng.uniform(-tilt, tilt, 3)
    return p, rpy, robot.q_from_base(p, rpy, joints)


def random_normals(rng: np.random.Generator) -> dict[str, np.ndarray]:
    out = {}
    for leg in LEGS:
        n = np.array([*rng.uniform(-0.5, 0.5, 2), 1.0])
        out[leg] = n / np.linalg.norm(n)
    return out


def pinocchio_contact(robot: robots.Robot, q: np.ndarray, leg: str, n: np.ndarray) -> np.ndarray:
    """Contact point from Pinocchio's frame placement, the catalog's sphere, and n."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    m = data.oMf[robot.model.getFrameId(robot.foot_frame_names[leg])]
    centre = m.rotation @ np.array(robot.spec.foot_offset) + m.translation
    return centre - robot.spec.foot_radius * n


@pytest.mark.parametrize("method", ["closed-form", "dls"])
@pytest.mark.parametrize("name", ALL)
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
@example(seed=2060)
@example(seed=2254)
def test_ik_round_trip(name: str, method: str, seed: int) -> None:
    robot = robots.load(name)
    rng = np.random.default_rng(seed)
    # DLS is a local method: its claim is convergence from within 0.15 rad of a solution that
    # is itself 0.15 rad inside the limits (so the start is inside too), along a path on which
    # each leg stays away from its singular configurations (every leg Jacobian's condition
    # number at most LEG_CONDITION on the segment from the start to the solution). Near a
    # singularity two IK branches meet and a start across it belongs to the other branch: seed
    # 2060, anymal_kinova's LF knee at 0.045 rad (straight: singular) started at -0.076 and
    # converged to the mirror branch, whose hip is past its limit; seed 2254 (a later
    # draw), anymal_c's LH foot near its HAA boundary, the same with the two hip branches.
    while True:
        p, rpy, q_true = random_pose(robot, rng, margin=1e-6 if method == "closed-form" else 0.15)
        normals = random_normals(rng)
        q_init = None
        if method == "closed-form":
            break
        q_init = q_true.copy()
        q_init[7:] += rng.uniform(-0.15, 0.15, robot.nq - 7)
        if well_conditioned(robot, q_init, q_true):
            break
    targets = {leg: pinocchio_contact(robot, q_true, leg, normals[leg]) for leg in LEGS}
    res = robot.leg_ik(p, rpy, targets, normals=normals, q_init=q_init, method=method)
    assert res.success, res.message
    lo, hi = robot.joint_limits
    assert np.all(res.q[7:] >= lo - 1e-12) and np.all(res.q[7:] <= hi + 1e-12)
    np.testing.assert_allclose(res.q[:7], q_true[:7], atol=1e-12)
    for leg in LEGS:
        reached = pinocchio_contact(robot, res.q, leg, normals[leg])
        assert np.linalg.norm(reached - targets[leg]) <= 1e-6, (leg, reached, targets[leg])
        assert res.errors[leg] <= 1e-6
        assert robot.reachable(leg, p, rpy, targets[leg], normal=normals[leg])


@pytest.mark.parametrize("name", ALL)
def test_unreachable_target_reported(name: str) -> None:
    """A foot target far below the hip: not reached, the miss measured, q within limits."""
    robot = robots.load(name)
    p = robot.q_standing[:3].copy()
    targets = robot.contact_points(robot.q_standing)
    far = targets["LF"] - np.array([0.0, 0.0, 2.0 * p[2]])  # the hip is at about p_z
    targets["LF"] = far
    res = robot.leg_ik(p, [0, 0, 0], targets)
    assert not res.success
    assert "LF" in res.message
    assert set(res.errors) == set(LEGS)
    assert res.errors["RF"] <= 1e-6 and res.errors["LH"] <= 1e-6
    # The reported miss is the distance from the returned configuration (Pinocchio FK) ...
    reached = pinocchio_contact(robot, res.q, "LF", np.array([0, 0, 1.0]))
    assert np.linalg.norm(reached - far) == pytest.approx(res.errors["LF"], abs=1e-9)
    # ... at least the distance from the target to the farthest the leg can get.
    hip = robot.chains["LF"].origins[0] + p
    leg_reach = max(
        np.linalg.norm(
            pinocchio_contact(
                robot, robot.q_from_base(p, [0, 0, 0], j), "LF", np.array([0, 0, 1.0])
            )
            - hip
        )
        for j in _joint_samples(robot, 300)
    )
    assert res.errors["LF"] >= np.linalg.norm(far - hip) - leg_reach - 0.02
    lo, hi = robot.joint_limits
    assert np.all(res.q[7:] >= lo - 1e-12) and np.all(res.q[7:] <= hi + 1e-12)
    assert not robot.reachable("LF", p, [0, 0, 0], far)


def _joint_samples(robot: robots.Robot, n: int):
    rng = np.random.default_rng(0)
    lo, hi = robot.joint_limits
    for _ in range(n):
        yield rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))


@pytest.mark.parametrize("name", ["a1", "hyq", "solo12"])
def test_target_beyond_joint_limits_is_not_returned(name: str) -> None:
    """A target made by forward kinematics with the HAA joint beyond its limit."""
    robot = robots.load(name)
    lo, hi = robot.joint_limits
    i_haa = robot.leg_joint_indices["LF"][0] - 7
    joints = robot.q_standing[7:].copy()
    joints[i_haa] = hi[i_haa] + 0.4
    q_bad = robot.q_from_base(robot.q_standing[:3], [0, 0, 0], joints)
    targets = {"LF": pinocchio_contact(robot, q_bad, "LF", np.array([0, 0, 1.0]))}
    res = robot.leg_ik(robot.q_standing[:3], [0, 0, 0], targets)
    assert not res.success
    assert res.errors["LF"] > 1e-4
    assert "LF" in res.limit_violations
    assert res.limit_violations["LF"][robot.joint_names[i_haa]] == pytest.approx(0.4, abs=1e-6)
    assert np.all(res.q[7:] >= lo - 1e-12) and np.all(res.q[7:] <= hi + 1e-12)
    assert not robot.reachable("LF", robot.q_standing[:3], [0, 0, 0], targets["LF"])


@pytest.mark.parametrize("name", ALL)
def test_reachable_agrees_with_ik(name: str) -> None:
    robot = robots.load(name)
    rng = np.random.default_rng(7)
    base = robot.q_standing[:3]
    centre = robot.contact_points(robot.q_standing)
    agree = 0
    for _ in range(60):
        leg = LEGS[rng.integers(4)]
        noise = rng.normal(0, 0.12, 3)
        if robot.chains[leg].n == 2:
            noise[1] = 0.0  # Solo 8's legs move in their sagittal plane only
        target = centre[leg] + noise
        r = robot.reachable(leg, base, [0, 0, 0], target)
        ik = robot.leg_ik(base, [0, 0, 0], {leg: target})
        assert r == ik.success, (leg, target, ik.message)
        agree += r
    assert 0 < agree < 60  # both kinds of targets were tried


def test_solo8_cannot_reach_sideways() -> None:
    """Solo 8 has no HAA: a target off the leg's plane is unreachable by exactly the offset."""
    robot = robots.load("solo8")
    targets = robot.contact_points(robot.q_standing)
    target = targets["LF"] + np.array([0.0, 0.03, 0.0])
    res = robot.leg_ik(robot.q_standing[:3], [0, 0, 0], {"LF": target})
    assert not res.success
    assert res.errors["LF"] == pytest.approx(0.03, abs=1e-6)
