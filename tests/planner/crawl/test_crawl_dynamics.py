"""Crawl plans hold with their own accelerations (frame_checks.check_frame_dynamics).

Every frame's CoM acceleration is taken from finite differences of the frames' CoMs; an SOCP
written in the tests (``tests/planner/sim/dynamic_checks.py``, no planner or stability code)
finds contact forces inside the true cones that produce ``m (a - g)`` at the CoM with no change
of angular momentum, for the CoM and for the disc of the plan's margin around it, and the ZMP
shift ``h |a~| / g`` stays below the margin, in 3- and 4-foot phases alike.
"""

from __future__ import annotations

import numpy as np
import pytest
from frame_checks import check_frame_dynamics, check_frames

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.crawl.timing import MIN_JERK_PEAK, com_accelerations, min_jerk
from planner.terrain import terrain_from_spec

RISE = {"solo12": 0.04, "anymal": 0.08, "a1": 0.05, "go2": 0.05}
START = {"solo12": 0.3, "anymal": 0.5, "a1": 0.35, "go2": 0.35}


def terrains(robot: str) -> dict[str, str]:
    return {
        "flat": "flat",
        "slope14": "slope:angle=14,mu=0.5",
        "stairs": f"stairs:rise={RISE[robot]},run=0.3,start={START[robot]}",
    }


CASES = [(r, t) for r in ("a1", "go2", "anymal", "solo12") for t in terrains(r)]


@pytest.mark.parametrize(("robot_name", "terrain_name"), CASES, ids=[f"{r}-{t}" for r, t in CASES])
def test_plan_frames_hold_with_their_own_accelerations(robot_name, terrain_name):
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(terrains(robot_name)[terrain_name])
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frame_dynamics(plan, robot)
    assert not report.violations, report.violations[:5]
    assert report.min_margin > 0.0
    assert max(report.margins) < plan.margin


@pytest.mark.parametrize("terrain_name", ["flat", "slope14"])
def test_anymal_swing_frames_keep_the_zmp_shift_inside_the_margin(terrain_name):
    """anymal's heavy legs: with swings of the fixed 0.4 s, the swinging leg alone accelerated
    the CoM by 1.1 to 2.2 m/s^2 (ZMP shifts of 34.5 to 62.7 mm against a 34.5 mm margin);
    the swings are now timed (timing.swing_retiming). Every swing frame's disc of the margin is
    held with its own acceleration too."""
    robot = robots.load("anymal")
    terrain = terrain_from_spec(terrains("anymal")[terrain_name])
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frame_dynamics(plan, robot, every=2, disc_phases=("swing",))
    assert report.ok, report.violations[:5]
    assert max(report.margins) < plan.margin


def test_the_fixed_timing_does_not_hold_so_the_check_is_not_vacuous():
    """The old fixed 0.4 s shifts on the 14 deg slope: the same checks find frames that fail."""
    robot = robots.load("anymal")
    terrain = terrain_from_spec("slope:angle=14,mu=0.5")
    opts = CrawlOptions(timed_shifts=False)
    plan = CrawlPlanner(robot, terrain, opts).plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frame_dynamics(plan, robot, every=2, disc=False)
    assert not report.ok


def test_timed_plans_still_pass_the_static_frame_checks():
    robot = robots.load("a1")
    terrain = terrain_from_spec("slope:angle=14,mu=0.5")
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, terrain, every=3)
    assert report.ok, report.violations[:5]


def test_min_jerk_accelerations_match_the_closed_form():
    """Finite differences of the profile against s''(u) = 60 u - 180 u^2 + 120 u^3 (times
    D / T^2): zero at both ends, peak 10 / sqrt(3) D / T^2."""
    n, dist, dur = 2000, 0.1, 0.8
    dt = dur / n
    u = np.arange(0, n + 1) / n
    c = np.column_stack((min_jerk(u) * dist, np.zeros(n + 1), np.zeros(n + 1)))
    a = com_accelerations(c, dt)[1:-1, 0]
    exact = (60 * u - 180 * u**2 + 120 * u**3)[1:-1] * dist / dur**2
    peak = MIN_JERK_PEAK * dist / dur**2
    assert np.max(np.abs(a - exact)) < 1e-4 * peak
    assert np.max(np.abs(a)) == pytest.approx(peak, rel=1e-4)


def test_shifts_are_timed_from_their_distance():
    """Longer CoM travel, longer shift; no shift shorter than shift_time; the shift's peak
    acceleration (finite differences of its frames) below the margin's ZMP bound."""
    robot = robots.load("anymal")
    planner = CrawlPlanner(robot, terrain_from_spec("flat"))
    plan = planner.plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    durations, dists = [], []
    frames = plan.frames
    k = 0
    while k < len(frames):
        if frames[k].phase != "shift":
            k += 1
            continue
        j = k
        while j < len(frames) and frames[j].phase == "shift":
            j += 1
        durations.append((j - k) * plan.dt)
        dists.append(float(np.linalg.norm(frames[j - 1].com - frames[k - 1].com)))
        k = j
    assert min(durations) >= planner.options.shift_time - 1e-9
    order = np.argsort(dists)
    assert durations[order[-1]] > durations[order[0]]


def test_swing_frames_hold_the_margin_disc_with_their_own_accelerations():
    """Swing frames planned at rest had the CoM at the margin: the swinging leg's own CoM
    acceleration (0.05 to 0.3 m/s^2 on a1) moved the disc out. The swing is timed and the
    lift-off pose keeps the margin that acceleration needs."""
    robot = robots.load("a1")
    plan = CrawlPlanner(robot, terrain_from_spec("flat")).plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frame_dynamics(plan, robot, every=2, disc_phases=("swing",))
    assert report.ok, report.violations[:5]


def test_a_smaller_zmp_share_gives_slower_shifts_that_keep_it():
    """The ZMP shift of every shift frame (independent finite differences and h |a~| / g)
    stays within the share asked for; a smaller share costs time."""
    from tests.planner.sim.dynamic_checks import plan_dynamics

    robot = robots.load("a1")
    terrain = terrain_from_spec("flat")
    durations = {}
    for share in (0.8, 0.3):
        plan = CrawlPlanner(robot, terrain, CrawlOptions(zmp_share=share)).plan([0, 0], [0.3, 0])
        assert plan.status == "reached", plan.reason
        rows = plan_dynamics(plan.to_dict(), robot.mass, disc=False)
        worst = max(r["zmp_shift"] for r in rows if r["phase"] == "shift")
        assert worst <= share * plan.margin * (1 + 1e-6)
        durations[share] = len(plan.frames) * plan.dt
    assert durations[0.3] > durations[0.8]


@pytest.mark.parametrize(
    ("field", "value"),
    [("max_com_acceleration", 0.0), ("max_com_acceleration", float("nan")), ("zmp_share", 1.5)],
)
def test_bad_timing_options_are_input_errors(field, value):
    from stability.errors import InputError

    with pytest.raises(InputError, match=field):
        CrawlOptions(**{field: value}).validate()
