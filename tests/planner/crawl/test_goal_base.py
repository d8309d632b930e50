"""A goal given without a yaw (issue #12): the walk ends with the body (the base) within
``POSITION_TOL`` = 0.05 m of (X, Y), or the plan says how far it stopped and why.

The base is read from the last frame's ``q`` by Pinocchio (the root joint's placement), not
from the planner's statistics; every reached plan is checked frame by frame
(``frame_checks.check_frames``). The walks: those that ended 3.0-6.2 cm off when an X,Y goal
was judged by the feet's centre alone (anymal on flat, up a 20 deg slope, over the issue-12
hurdles height map; measured 2026-12-18 on the branch this changed: 3.0, 5.6, 6.2 cm), and
other robots and terrains (solo12 down 20 deg 1.9 cm, a1 standing on stones 3.1 cm)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from frame_checks import check_frames

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.crawl.final_stand import farthest_foot
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.outcome import GoalMiss, judge
from planner.crawl.start import standing_pose_at
from planner.terrain import terrain_from_spec
from stability import feasible_region
from stability.geometry import signed_distance

TOL = 0.05  #: m, issue #12's goal criterion for the body
RES = 0.04  #: m, the height map's cells (the issue's maps)


def base_xy(robot, q: np.ndarray) -> np.ndarray:
    """World xy of the base (the root joint's placement) at ``q``, by Pinocchio."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    return np.asarray(data.oMi[1].translation)[:2]


def hurdles_map(path, robot) -> None:
    """``benchmarks/bench_maps.py``'s hurdles map for ``robot`` (sizes for a 0.40 m leg scaled
    by its leg length, whole 4 cm cells): 3 bars 8 cm wide, 6 cm tall, 40 cm apart, the first
    10 cm ahead of the standing front feet."""
    kin = CrawlKinematics(robot)
    s = kin.leg_length / 0.40
    front = max(p[0] for p in kin.centres(robot.q_standing, tuple(robot.chains)).values())
    xs = -0.8 + RES * np.arange(round(3.4 / RES) + 1)
    ys = -0.8 + RES * np.arange(round(1.6 / RES) + 1)
    i0 = int(np.ceil((float(front) + 0.10 - xs[0]) / RES))
    w, p = max(1, int(np.rint(0.08 * s / RES))), max(1, int(np.rint(0.40 * s / RES)))
    ix = np.arange(len(xs))
    row = np.zeros(len(xs))
    for k in range(3):
        row[(ix >= i0 + k * p) & (ix < i0 + k * p + w)] = 0.06 * s
    np.savez(path, heights=np.tile(row, (len(ys), 1)), resolution=RES, origin=[xs[0], ys[0]])


WALKS = [
    ("anymal", "flat", (0.4, 0.0)),
    ("anymal", "slope:angle=20", (0.4, 0.0)),
    ("solo12", "slope:angle=20,direction=180", (0.4, 0.0)),
    ("a1", "stones:size=0.18,gap=0.05,start=-0.5", (0.4, 0.0)),
    ("go2", "rough:seed=2,amplitude=0.04,flat=0.3", (0.35, 0.1)),
]


@pytest.mark.parametrize(
    ("robot_name", "spec", "goal"), WALKS, ids=[f"{r}-{s.split(':')[0]}" for r, s, _ in WALKS]
)
def test_an_xy_goal_ends_with_the_base_on_it(robot_name, spec, goal):
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(spec)
    plan = CrawlPlanner(robot, terrain).plan((0.0, 0.0), goal)
    assert plan.status == "reached", plan.reason
    err = float(np.linalg.norm(base_xy(robot, plan.frames[-1].q) - np.asarray(goal)))
    assert err <= TOL, f"base {err:.3f} m from the goal"
    report = check_frames(plan, robot, terrain, every=3)
    assert report.ok, report.violations[:5]


def test_anymal_ends_on_the_goal_after_the_hurdles_map(tmp_path):
    """The walk of ``bench_maps.py`` whose base ended 6.2 cm from (1.2, 0) (feet criterion)."""
    robot = robots.load("anymal")
    path = tmp_path / "hurdles.npz"
    hurdles_map(path, robot)
    terrain = terrain_from_spec(f"heightmap:path={path}")
    goal = (1.2, 0.0)
    plan = CrawlPlanner(robot, terrain, CrawlOptions(cpu_budget=120)).plan((0.0, 0.0), goal)
    assert plan.status == "reached", plan.reason
    err = float(np.linalg.norm(base_xy(robot, plan.frames[-1].q) - np.asarray(goal)))
    assert err <= TOL, f"base {err:.3f} m from the goal"
    report = check_frames(plan, robot, terrain, every=3)
    assert report.ok, report.violations[:5]


def test_a_stance_that_cannot_carry_the_base_to_the_goal_says_how_far_and_why():
    """The final stand over a stance 0.25 m short of an X,Y goal (a1 standing at the start):
    the base moves as far as the CoM may go, the CoM (Pinocchio) stays inside the exact
    4-contact region with the margin, and the walk's verdict names the distance (the base
    from the last q, Pinocchio), the tolerance and the constraint that held it back."""
    robot = robots.load("a1")
    terrain = terrain_from_spec("flat")
    planner = CrawlPlanner(robot, terrain)
    goal = np.array([0.25, 0.0])
    state = planner.initial_state((0.0, 0.0), goal)
    before = float(np.linalg.norm(base_xy(robot, state.q) - goal))
    rot = planner.nominal.rotation(state.contacts, yaw=0.0)
    stand = standing_pose_at(planner, state.q, state.contacts, rot, goal, "final stand")
    after = float(np.linalg.norm(base_xy(robot, stand.q) - goal))
    assert after == pytest.approx(stand.base_error, abs=1e-9)
    assert TOL < after < before - 0.02, (before, after)  # moved, not there
    data = robot.model.createData()
    com = np.asarray(pin.centerOfMass(robot.model, data, stand.q, False))
    region = feasible_region(list(state.contacts.values()), "exact")
    depth = float(signed_distance(region.vertices, com[None, :2])[0])
    assert depth >= planner.margin - 1e-6, (depth, planner.margin)
    assert stand.limit is not None and "safe set" in stand.limit, stand.limit

    plan = planner.plan((0.0, 0.0), (0.2, 0.0))  # a real plan to judge the stance on
    plan.status, plan.reason = "failed", None
    state.q = stand.q
    pos_err, yaw_err = planner.pose_error(state)
    why = GoalMiss(stand.limit, farthest_foot(planner, state))
    judge(plan, state, planner.goal_tolerance, planner.distance_to_goal(state), pos_err,
          yaw_err, why)  # fmt: skip
    assert plan.status == "failed"
    assert plan.reason is not None
    assert plan.reason.startswith(f"stopped with the base {after:.3f} m from the goal"), plan.reason
    assert "tolerance 0.05 m" in plan.reason and "4-foot safe set" in plan.reason, plan.reason
    assert "m from its goal-stance spot" in plan.reason, plan.reason
