"""The compiled closed-form leg IK (robots/ik_kernels.py) against the Python closed form it
mirrors (``LegChain.closed_form_raw`` through ``CrawlKinematics.leg_ik_python``): the same
numbers, bit for bit, compiled and interpreted (``py_func``), on reachable and unreachable
feet; and the reachable ones against Pinocchio's forward kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.crawl.kinematics import CrawlKinematics, ik_kernels

LEGS = robots.LEGS


@pytest.mark.parametrize("name", robots.KNOWN)
def test_kernel_matches_python_and_pinocchio(name: str) -> None:
    kern = ik_kernels()
    if kern is None:
        pytest.skip("numba is off or missing: only the Python path answers")
    robot = robots.load(name)
    kin = CrawlKinematics(robot)
    if any(not robot.chains[leg].closed_form for leg in LEGS):
        pytest.skip(f"{name} has a leg without the closed form")
    rng = np.random.default_rng(7)
    lo, hi = robot.joint_limits
    data = pin.Data(kin.model)
    for trial in range(40):
        # a random configuration inside the limits: its feet are reachable targets
        joints = rng.uniform(np.maximum(lo, -np.pi) + 1e-3, np.minimum(hi, np.pi) - 1e-3)
        rpy = rng.uniform(-0.3, 0.3, 3)
        q_true = robot.q_from_base(rng.uniform(-0.3, 0.3, 3), rpy, joints)
        pin.framesForwardKinematics(kin.model, data, q_true)
        feet = {leg: np.array(data.oMf[kin.centre_ids[leg]].translation) for leg in LEGS}
        # seeds: near the solution (its branches) and anywhere (other branches, limits)
        q_seed = q_true.copy()
        q_seed[7:] += rng.normal(0.0, 0.05 if trial % 2 else 1.0, len(joints))
        legs = tuple(rng.permutation(LEGS)[: 1 + trial % 4])
        targets = {leg: feet[leg] for leg in legs}
        far = {leg: feet[leg] + rng.normal(0.0, 0.3, 3) for leg in legs}  # mostly unreachable
        for tg in (targets, far):
            pts = np.array([tg[leg] for leg in legs])
            params = np.array([robot.chains[leg].closed_form_params() for leg in legs])
            qidx = np.array([robot.chains[leg].q_index for leg in legs], dtype=np.int64)
            compiled = kern.legs_ik(q_seed, pts, params, qidx)
            interpreted = kern.legs_ik.py_func(q_seed, pts, params, qidx)
            python = kin.leg_ik_python(q_seed, tg)
            np.testing.assert_array_equal(compiled, python)
            np.testing.assert_array_equal(interpreted, python)
        # near seeds keep the true branch: Pinocchio puts every foot back on its target (to
        # 1e-9 m: the knee's arccosine near a straight leg turns rounding into 1e-12 m)
        if trial % 2:
            out = kin._leg_ik(q_seed, targets)
            pin.framesForwardKinematics(kin.model, data, out)
            for leg in legs:
                got = np.array(data.oMf[kin.centre_ids[leg]].translation)
                np.testing.assert_allclose(got, targets[leg], rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["solo12", "anymal", "go2"])
def test_measured_kernel_matches_pinocchio(name: str) -> None:
    """``legs_ik_measured`` (the closed form's own forward kinematics) against Pinocchio's
    placement of the solved feet: the same residuals to rounding, reachable or not; the same
    angles as ``legs_ik``; compiled and interpreted bit for bit."""
    kern = ik_kernels()
    if kern is None:
        pytest.skip("numba is off or missing: only the Python path answers")
    robot = robots.load(name)
    kin = CrawlKinematics(robot)
    rng = np.random.default_rng(11)
    data = pin.Data(kin.model)
    q0 = robot.q_standing.copy()
    pin.framesForwardKinematics(kin.model, data, q0)
    feet = {leg: np.array(data.oMf[kin.centre_ids[leg]].translation) for leg in LEGS}
    for trial in range(40):
        q = q0.copy()
        q[:3] += rng.normal(0.0, 0.03, 3)
        legs = tuple(rng.permutation(LEGS)[: 1 + trial % 4])
        spread = 0.02 if trial % 2 else 0.3  # mostly reachable, mostly not
        pts = np.array([feet[leg] + rng.normal(0.0, spread, 3) for leg in legs])
        params = np.array([robot.chains[leg].closed_form_params() for leg in legs])
        qidx = np.array([robot.chains[leg].q_index for leg in legs], dtype=np.int64)
        out, res, err = kern.legs_ik_measured(q, pts, params, qidx)
        out_i, res_i, err_i = kern.legs_ik_measured.py_func(q, pts, params, qidx)
        np.testing.assert_array_equal(out, kern.legs_ik(q, pts, params, qidx))
        np.testing.assert_array_equal(out, out_i)
        np.testing.assert_array_equal(res, res_i)
        np.testing.assert_array_equal(err, err_i)
        pin.framesForwardKinematics(kin.model, data, out)
        for k, leg in enumerate(legs):
            reached = np.array(data.oMf[kin.centre_ids[leg]].translation)
            np.testing.assert_allclose(res[k], pts[k] - reached, rtol=0, atol=1e-12)
            assert abs(err[k] - np.linalg.norm(pts[k] - reached)) < 1e-12
