"""The crawl step's faster paths against the per-call computations they replace: the leg IK on
plain floats (``CrawlKinematics._leg_ik``) against the array expressions and the chains'
``solve_closed_form``, the stacked damped solve against ``np.linalg.solve``, the look-ahead
clearances of many candidates in one collision call (``clearances_ahead``) against each pose
checked alone, and the per-name clearances of many configurations against ``per_name``."""

from __future__ import annotations

import math

import numpy as np
import pytest

import robots
from planner.crawl.collisions import LegCollisions
from planner.crawl.kinematics import CrawlKinematics, _stacked_solve
from planner.crawl.stance_ahead import clearances_ahead
from planner.terrain import terrain_from_spec
from robots import LEGS
from robots.rotations import quat_xyzw_to_matrix


def _random_q(kin: CrawlKinematics, rng: np.random.Generator) -> np.ndarray:
    q = kin.q_standing.copy()
    q[:3] += rng.normal(0.0, 0.05, 3)
    quat = np.array([0.0, 0.0, 0.0, 1.0]) + rng.normal(0.0, 0.1, 4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] += rng.normal(0.0, 0.3, len(q) - 7)
    return q


@pytest.mark.parametrize("name", ["solo12", "anymal", "a1"])
def test_leg_ik_matches_the_array_expressions(name: str) -> None:
    """``_leg_ik`` gives bit for bit what ``rot.T @ (target - p)`` and ``solve_closed_form``
    give, on random base poses, references and targets (reachable and not)."""
    kin = CrawlKinematics(robots.load(name))
    rng = np.random.default_rng(7)
    for _ in range(60):
        q = _random_q(kin, rng)
        feet = kin.centres(_random_q(kin, rng))
        targets = {leg: feet[leg] + rng.normal(0.0, 0.08, 3) for leg in LEGS[: rng.integers(1, 5)]}
        got = kin._leg_ik(q, targets)
        want = np.array(q)
        rot = quat_xyzw_to_matrix(q[3:7])
        for leg, t in targets.items():
            qi = kin.q_index[leg]
            want[qi] = kin.chains[leg].solve_closed_form(rot.T @ (t - q[:3]), want[qi])
        assert np.array_equal(got, want)
        # and the measured errors are Pinocchio's distances
        sol = kin.solve_feet(q, targets)
        reached = kin.centres(sol.q)
        for leg, t in targets.items():
            assert sol.errors[leg] == pytest.approx(np.linalg.norm(t - reached[leg]), abs=1e-12)


def test_stacked_solve_is_numpys() -> None:
    rng = np.random.default_rng(3)
    for k in (1, 2, 3, 4):
        a = rng.normal(size=(k, 3, 3))
        a = a @ np.swapaxes(a, 1, 2) + 1e-8 * np.eye(3)
        b = rng.normal(size=(k, 3, 6))
        assert np.array_equal(_stacked_solve(a, b), np.linalg.solve(a, b))
    with pytest.raises(np.linalg.LinAlgError):
        _stacked_solve(np.zeros((1, 3, 3)), np.ones((1, 3, 6)))


def test_clearances_ahead_match_each_pose_checked_alone() -> None:
    """Candidates on and near stair rims (some clear, some hit, some out of reach): the
    worst clearance over the look-ahead poses, each pose solved and checked on its own."""
    robot = robots.load("a1")
    kin = CrawlKinematics(robot)
    terrain = terrain_from_spec("stairs:rise=0.05,run=0.3,start=0.35")
    col = LegCollisions(robot, terrain)
    q = kin.q_standing.copy()
    leg = "LF"
    rot = quat_xyzw_to_matrix(q[3:7])
    base = q[:3] + np.array([0.45, 0.0, 0.03])
    shifts = [a * 0.1 * np.array([1.0, 0.0]) for a in (-0.5, 0.0, 0.5, 1.0)]
    hip = base + rot @ kin.hip[leg]
    centres = []
    for x in np.linspace(0.30, 0.42, 13):  # across the first rim (x = 0.35)
        z = float(terrain.height(np.array([x]), np.array([hip[1]]))[0])
        centres.append(np.array([x, hip[1], z + kin.radius[leg]]))
    centres.append(hip + np.array([0.0, 0.0, -5.0]))  # out of reach: inf
    got = clearances_ahead(kin, col, q, leg, centres, base, rot, shifts)
    want = []
    for c in centres:
        worst = math.inf
        for s in shifts:
            p = base.copy()
            p[:2] += s
            sol = kin.solve_feet(kin.with_base(q, p, rot), {leg: c})
            if sol.worst <= 1e-4:
                worst = min(worst, col.check(sol.q, (leg,), legs=(leg,), base=False).clearance)
        want.append(worst)
    assert got == want
    assert math.isinf(got[-1]) and min(got) < 0.0 < max(g for g in got if math.isfinite(g))


@pytest.mark.parametrize("name", ["a1", "solo12"])
def test_per_name_rows_match_per_name(name: str) -> None:
    robot = robots.load(name)
    col = LegCollisions(robot, terrain_from_spec("flat"))
    rng = np.random.default_rng(5)
    for legs in (frozenset(LEGS), frozenset({"LF"})):
        for base in (True, False):
            sel = col._selection(legs, base)
            values = rng.normal(size=(7, len(sel.names)))
            rows = sel.per_name_rows(values)
            for k in range(len(values)):
                assert dict(zip(sel.unique, rows[k], strict=True)) == sel.per_name(values[k])


def test_repeated_configurations_are_checked_once_with_the_same_reports() -> None:
    """A list holding one array several times (a shift's rest frames) gets the reports of
    distinct copies of it."""
    robot = robots.load("solo12")
    kin = CrawlKinematics(robot)
    col = LegCollisions(robot, terrain_from_spec("stairs:rise=0.04,run=0.3,start=0.1"))
    rng = np.random.default_rng(11)
    a, b = _random_q(kin, rng), _random_q(kin, rng)
    same = col.check_many([a, a, b, a], LEGS)
    copies = col.check_many([a.copy(), a.copy(), b.copy(), a.copy()], LEGS)
    for x, y in zip(same, copies, strict=True):
        assert (x.clearance, x.capsule, x.against, x.clearances) == (
            y.clearance, y.capsule, y.against, y.clearances,
        )  # fmt: skip
        assert np.array_equal(x.point, y.point)


@pytest.mark.parametrize("name", ["solo12", "anymal"])
def test_joint_excess_is_the_array_expression(name: str) -> None:
    """``joint_excess`` on plain floats against ``max(0, np.maximum(lower - qj, qj -
    upper).max())`` bit for bit, within and beyond the limits and with a NaN angle."""
    kin = CrawlKinematics(robots.load(name))
    rng = np.random.default_rng(13)
    for trial in range(300):
        q = _random_q(kin, rng)
        q[7:] = rng.uniform(kin.lower - 0.3, kin.upper + 0.3)
        if trial % 50 == 0:
            q[7 + trial % (len(q) - 7)] = np.nan
        qj = q[7:]
        want = max(0.0, float(np.maximum(kin.lower - qj, qj - kin.upper).max()))
        assert kin.joint_excess(q) == want
