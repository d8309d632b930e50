"""The compiled swing loop (``planner.crawl.motion_kernels.swing_samples``) against the Python
loop it replaces (``motion.swing_configs`` with the kernel path switched off: one
``CrawlKinematics.solve_feet`` per sample, the reference) on random arcs of every leg, some
reaching beyond the leg or turning it past its limits: the same configurations and CoMs bit
for bit, and the same reason where the swing fails."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner.crawl import motion
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.swing import SwingTrajectory
from robots import LEGS


def _arc(start: np.ndarray, end: np.ndarray, apex: float, n: int) -> SwingTrajectory:
    s = np.linspace(0.0, 1.0, n)
    centers = start + s[:, None] * (end - start)
    centers[:, 2] += apex * np.sin(np.pi * s)
    return SwingTrajectory(s, centers, centers, apex, apex, 0.02, np.arange(0, n, 3))


@pytest.mark.parametrize("name", ["solo12", "anymal", "a1"])
def test_compiled_swing_loop_equals_the_python_loop(name, monkeypatch):
    robot = robots.load(name)
    kin = CrawlKinematics(robot)
    rng = np.random.default_rng(2)
    q0 = robot.q_standing.copy()
    centres = kin.centres(q0)
    failures = 0
    for k in range(24):
        leg = LEGS[k % 4]
        start = centres[leg]
        reach = 0.08 if k % 3 else 0.6  # every third arc leaves the leg's reach
        end = start + np.array([*rng.uniform(-reach, reach, 2), rng.uniform(-0.05, 0.05)])
        swing = _arc(start, end, rng.uniform(0.02, 0.2), 25)
        assert motion._swing_samples(kin, q0, leg, swing) is not None
        fast = motion.swing_configs(kin, q0, leg, swing)
        with monkeypatch.context() as m:
            m.setattr(motion, "_swing_samples", lambda *a: None)
            ref = motion.swing_configs(kin, q0, leg, swing)
        assert fast[2] == ref[2]
        failures += ref[2] is not None
        assert len(fast[0]) == len(ref[0])
        for a, b in zip(fast[0], ref[0], strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(fast[1], ref[1])
    assert 0 < failures < 24


@pytest.mark.parametrize("name", ["solo12", "anymal"])
def test_compiled_shift_equals_the_python_loop(name, monkeypatch):
    """``motion._shift_samples`` (every sample's IK in one ``motion_kernels.shift_samples``
    call) against its sample-by-sample loop, on random base moves and turns, some beyond the
    legs' reach: the same configurations and CoMs bit for bit, or the same failure."""
    from planner.crawl.kinematics import quat_from_rotation
    from planner.crawl.state import PlanningFailure
    from robots.rotations import exp_so3

    robot = robots.load(name)
    kin = CrawlKinematics(robot)
    rng = np.random.default_rng(4)
    q0 = robot.q_standing.copy()
    centres = kin.centres(q0)
    profile = motion.min_jerk(np.arange(1, 16) / 15)
    outcomes = []
    for k in range(16):
        reach = 0.05 if k % 4 else 0.4
        q1 = q0.copy()
        q1[:3] += rng.uniform(-reach, reach, 3) * np.array([1.0, 1.0, 0.3])
        q1[3:7] = quat_from_rotation(exp_so3(rng.uniform(-0.15, 0.15, 3)))
        sol = kin.solve_feet(q1, centres)
        q1 = sol.q

        def run(q1=q1):
            try:
                return motion._shift_samples(kin, q0, q1, centres, profile)
            except PlanningFailure as exc:
                return str(exc)

        fast = run()
        with monkeypatch.context() as m:
            m.setattr(motion, "_shift_samples_compiled", lambda *a: None)
            ref = run()
        outcomes.append(isinstance(ref, str))
        if isinstance(ref, str):
            assert fast == ref
            continue
        assert len(fast[0]) == len(ref[0])
        for a, b in zip(fast[0], ref[0], strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(fast[1], ref[1])
    assert any(outcomes) and not all(outcomes)
