"""The compiled whole-body evaluation of held feet (``robots.ik_kernels.held_samples`` through
``CrawlKinematics.held_kernel``) against what it replaces, recomputed from q with Pinocchio:
the closed-form IK bit for bit (``leg_ik_python``), the CoM equal to ``pin.centerOfMass`` at
the solved q, and the foot errors, ``A = dCoM/ddv`` and the leg maps equal to
``solve_feet_linearised`` (Pinocchio's Jacobians) to rounding."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from planner.crawl.kinematics import CrawlKinematics
from robots import LEGS

NAMES = ("solo12", "anymal", "anymal_c", "a1", "go2", "hyq")
_KIN: dict[str, CrawlKinematics] = {}


def _kin(name: str) -> CrawlKinematics:
    if name not in _KIN:
        _KIN[name] = CrawlKinematics(robots.load(name))
    return _KIN[name]


def _problem(kin: CrawlKinematics, rng: np.random.Generator):
    """A random base pose, per sample a seed, a random subset of legs (random order) and
    targets near reachable feet (some a little out of reach)."""
    q = kin.q_standing.copy()
    q[:3] += rng.normal(0.0, 0.04, 3)
    quat = np.array([0.0, 0.0, 0.0, 1.0]) + rng.normal(0.0, 0.1, 4)
    q[3:7] = quat / np.linalg.norm(quat)
    n_s = int(rng.integers(1, 5))
    seeds = np.array([q + np.r_[np.zeros(7), rng.normal(0.0, 0.2, kin.nq - 7)]
                      for _ in range(n_s)])  # fmt: skip
    q_feet = kin.q_standing.copy()
    q_feet[7:] += rng.normal(0.0, 0.2, kin.nq - 7)
    centres = kin.centres(q_feet)
    sets = [list(rng.permutation(LEGS)[: int(rng.integers(0, 5))]) for _ in range(n_s)]
    legs = np.full((n_s, 4), -1, dtype=np.int64)
    feet = np.zeros((n_s, 4, 3))
    for s, names in enumerate(sets):
        for k, leg in enumerate(names):
            legs[s, k] = LEGS.index(leg)
            feet[s, k] = centres[leg] + rng.normal(0.0, 0.01, 3)
    return q, seeds, sets, legs, feet


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_held_samples_match_pinocchio(name: str, seed: int) -> None:
    kin = _kin(name)
    held = kin.held_kernel()
    if held is None:
        pytest.skip("numba is off or missing: the legwise path answers")
    rng = np.random.default_rng(seed)
    q, seeds, sets, legs, feet = _problem(kin, rng)
    qs, com, amat, maps, errs = held.samples(q, seeds, legs, feet)
    data = pin.Data(kin.model)
    for s, names in enumerate(sets):
        qq = seeds[s].copy()
        qq[:7] = q[:7]
        targets = {leg: feet[s, k] for k, leg in enumerate(names)}
        # the IK: the closed form's own arithmetic, bit for bit
        assert np.array_equal(qs[s], kin.leg_ik_python(qq, targets))
        # the CoM: Pinocchio's at the same q (1e-12 m)
        want_com = pin.centerOfMass(kin.model, data, qs[s], False)
        np.testing.assert_allclose(com[s], want_com, rtol=0.0, atol=1e-12)
        sol, c_ref, a_ref, maps_ref, _ = kin.solve_feet_linearised(qq, targets)
        np.testing.assert_allclose(c_ref, want_com, rtol=0.0, atol=1e-12)
        for k, leg in enumerate(names):
            assert errs[s, k] == pytest.approx(sol.errors[leg], abs=1e-12)
        # A and the maps solve the damped normal equations (J'J + 1e-8 I) M = -J' J_base:
        # rounding grows with their condition number (random legs come near straight)
        cond = 1.0
        pin.computeJointJacobians(kin.model, data, qs[s])
        pin.updateFramePlacements(kin.model, data)
        for leg in names:
            j = pin.getFrameJacobian(kin.model, data, kin.centre_ids[leg], pin.LOCAL_WORLD_ALIGNED)
            jl = j[:3, kin.v_index[leg]]
            cond = max(cond, float(np.linalg.cond(jl.T @ jl + 1e-8 * np.eye(3))))
        tol = 1e-14 * cond
        for k, leg in enumerate(names):
            scale = max(1.0, float(np.abs(maps_ref[leg]).max()))
            np.testing.assert_allclose(maps[s, k], maps_ref[leg], rtol=0.0, atol=tol * scale)
        np.testing.assert_allclose(amat[s], a_ref, rtol=0.0, atol=max(1e-13, tol))
