"""The closed loop's glue without MuJoCo: a replan waits for every foot to be down.

A stand-in runner reports a foot in contact only after a given number of holds; the loop must
hold the step's last planned configuration (every foot planned down) in 0.04 s pieces until
all four are down, at most ``WAIT_MAX`` s, and advance the plan time by what it held.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest

import robots
from planner.sim.closed_loop import WAIT_MAX, WAIT_PIECE, wait_for_feet


class _Model:
    class opt:
        timestep = 1e-3


class _Sim:
    model = _Model()


class _Runner:
    def __init__(self, down_after: int) -> None:
        self.robot = robots.load("a1")
        self.sim = _Sim()
        self.fell = False
        self.waits = 0
        self.t_end = 0.0
        self.down_after = down_after
        self.segments: list[tuple[Any, float]] = []

    def measured_contacts(self) -> dict[str, np.ndarray]:
        legs = robots.LEGS if len(self.segments) >= self.down_after else robots.LEGS[:3]
        return {leg: np.zeros(3) for leg in legs}

    def run_segment(self, ref: Any, t0: float) -> bool:
        self.segments.append((ref, t0))
        return True


@pytest.mark.parametrize("down_after", [0, 1, 3, 100])
def test_a_replan_waits_until_every_foot_is_down(down_after: int) -> None:
    runner = _Runner(down_after)
    q_hold = np.array(runner.robot.q_standing, dtype=float)
    down = wait_for_feet(runner, q_hold, 2.0, 0.04)
    limit = round(WAIT_MAX / WAIT_PIECE)
    expected = min(down_after, limit)
    assert runner.waits == len(runner.segments) == expected
    assert len(down) == (4 if down_after <= limit else 3)
    for i, (ref, t0) in enumerate(runner.segments):
        assert t0 == pytest.approx(2.0 + i * WAIT_PIECE)
        assert ref.duration == pytest.approx(WAIT_PIECE)
        s = ref.sample(0.5 * ref.duration)
        assert set(s.stance) == set(robots.LEGS)
        np.testing.assert_allclose(s.joints, q_hold[7:], atol=1e-12)
        np.testing.assert_allclose(s.base_p, q_hold[:3], atol=1e-12)
    assert runner.t_end == pytest.approx(2.0 + expected * WAIT_PIECE)


def test_a_step_starts_where_the_previous_reference_ended() -> None:
    """With ``q_prev``, the segment's first frame is ``q_prev``, its shift ends on the planner's
    last shift frame, and the offset between them shrinks monotonically (independent: the
    distance of each frame to the planner's own frame, recomputed here)."""
    from types import SimpleNamespace

    from planner.sim.closed_loop import step_frames
    from robots.rotations import exp_so3, log_so3, quat_xyzw_to_matrix

    robot = robots.load("a1")
    q0 = np.array(robot.q_standing, dtype=float)
    shift = []
    for i in range(1, 9):
        q = q0.copy()
        q[0] += 0.01 * i
        shift.append(q)
    q_prev = q0.copy()
    q_prev[:3] += [0.004, -0.003, 0.002]
    q_prev[7:] += 0.01
    rot = exp_so3(np.array([0.0, 0.02, 0.01]))
    w = np.sqrt(1.0 + np.trace(rot)) / 2.0
    q_prev[3:7] = [(rot[2, 1] - rot[1, 2]) / (4 * w), (rot[0, 2] - rot[2, 0]) / (4 * w),
                   (rot[1, 0] - rot[0, 1]) / (4 * w), w]  # fmt: skip
    step = SimpleNamespace(leg="LF", shift_q=shift, swing_q=[shift[-1], shift[-1]])
    frames = step_frames(q0, step, list(robots.LEGS), 0.04, q_prev, q0)
    np.testing.assert_allclose(frames[0]["q"], q_prev, atol=1e-12)
    np.testing.assert_allclose(frames[len(shift)]["q"], shift[-1], atol=1e-12)
    gaps = []
    for f, q in zip(frames[1 : len(shift) + 1], shift, strict=True):
        fq = np.asarray(f["q"])
        r = quat_xyzw_to_matrix(fq[3:7]) @ quat_xyzw_to_matrix(q[3:7]).T
        gaps.append(np.linalg.norm(fq[:3] - q[:3]) + np.linalg.norm(log_so3(r)))
    assert all(a >= b - 1e-12 for a, b in itertools.pairwise(gaps))
    plain = step_frames(q0, step, list(robots.LEGS), 0.04)  # without q_prev: from q_now
    np.testing.assert_allclose(plain[0]["q"], q0, atol=0)


def test_a_measured_state_continues_the_walk_in_the_crawl_order() -> None:
    """From measured states (here the planner's own post-step configurations, fed back through
    ``state_from`` as a simulator would), the carried-over states choose the legs of the
    open-loop plan, in its order (the independent reference: ``CrawlPlanner.plan``)."""
    from planner.crawl import CrawlPlanner
    from planner.sim.closed_loop import carry_over
    from planner.terrain import terrain_from_spec

    robot = robots.load("a1")
    planner = CrawlPlanner(robot, terrain_from_spec("flat"))
    goal = (0.3, 0.0)
    legs = [s.leg for s in planner.plan([0.0, 0.0], goal).steps][:6]
    state = planner.initial_state([0.0, 0.0], goal)
    previous = None
    got = []
    for _ in legs:
        if previous is not None:
            after = planner.apply(*previous)
            measured = planner.state_from(after.q, list(robots.LEGS), goal)
            state = carry_over(planner, measured, *previous)
            assert state.step_index == after.step_index
            np.testing.assert_allclose(state.q, measured.q)
        step = planner.next_step(state)
        assert step is not None
        got.append(step.leg)
        previous = (state, step)
    assert got == legs
