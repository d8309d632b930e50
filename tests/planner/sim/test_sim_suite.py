"""The terrain suite's plans executed open loop by the whole robot in MuJoCo (and in closed loop
with the planner, once ``CrawlPlanner.state_from`` exists).

One test function per robot and terrain, so ``pytest -n`` spreads them. Truth: the simulation;
bounds (issue "plans that walk"): no fall, stance slip < 5 mm, base < 2 cm and 3 deg, every
landing within 2 cm; a failure also lists the joints at their torque limits and any shin or
foot core that hit the terrain.
Each simulated trajectory's stance feet are re-checked from q with Pinocchio.
"""

from __future__ import annotations

import pytest

import robots

pytest.importorskip("mujoco")
pytest.importorskip("osqp")

from planner.crawl import CrawlPlanner
from planner.sim.execute import simulate_plan
from planner.sim.terrain_model import CORE_CLEARANCE
from planner.terrain import terrain_from_spec
from tests.planner.sim.sim_suite import (
    GOAL,
    ROBOTS,
    TERRAINS,
    diagnostics,
    failures,
    stance_gaps,
    suite,
)
from tests.sampling import matrix_sample

#: Measured failures (open loop, 0.6 m plans), to be fixed where the fault is. With untimed
#: shifts the 20 degree uphill plans fell behind (CoM accelerations of 2.9 to 4.7 m/s^2 beyond
#: the cones); with timed shifts they walk within the base and landing bounds and fail on slip
#: with knees or hips at their torque limits: the fault moved from the timing to the torques.
_UP20 = "torques (timed shifts: forces exist at every frame); "
_MAIN = " (measured on timed shifts, before swings were timed)"
KNOWN_FAILURES = {
    ("solo12", "up20"): _UP20 + "walks, base 0.7 cm, landings 1 mm, but slips 7.0 mm, HL_KFE at "
    "its 2.7 N m limit" + _MAIN,
    ("anymal", "up20"): "first measurement, untimed shifts: base 9.5 cm behind, slip 5.4 mm",
    ("a1", "up20"): _UP20 + "walks, base 0.8 cm, landings 1 mm, but slips 8.5 mm, "
    "RL_calf_joint at its limit" + _MAIN,
    ("solo12", "lowmu"): "walks, base 1.0 cm, landings 1 mm, but slips 6.2 mm, HR_KFE at 98 % "
    "of its 2.7 N m, 43 QPs solved with torque limits relaxed" + _MAIN,
    ("a1", "stairs-down"): "walks, slip 1.9 mm, landings 4 mm, but attitude 6.8 deg and the "
    "LF and RH shins on the stair edges" + _MAIN,
    ("go2", "lowmu"): "walks, base 0.6 cm, landings 1 mm, but slips 8.3 mm, RL_thigh_joint at "
    "its limit" + _MAIN,
    ("a1", "down20"): "walks, base 0.8 cm, landings 2 mm, but slips 5.2 mm (bound 5), "
    "RL_calf_joint at 57 %" + _MAIN,
    ("anymal", "down20"): "walks, base 1.3 cm, landings 4 mm, but slips 6.6 mm (bound 5), "
    "LF_KFE at 66 %" + _MAIN,
    ("go2", "up20"): _UP20 + "walks, base 0.7 cm, landings 1 mm, but slips 10.9 mm, "
    "RL_thigh_joint at its limit" + _MAIN,
}

#: Measured on main's plans (timed shifts, swings at the fixed 0.4 s); the swings are timed now
#: (planner/crawl/timing.py), which changes every plan: not strict until measured again on
#: these plans (an XPASS is listed in the test summary).
CASES = [
    pytest.param(
        r,
        t,
        marks=[pytest.mark.slow]
        + (
            [pytest.mark.xfail(reason=KNOWN_FAILURES[(r, t)], strict=False)]
            if (r, t) in KNOWN_FAILURES
            else []
        ),
        id=f"{r}-{t}",
    )
    for r, t in matrix_sample(ROBOTS, TERRAINS, 3)
]


def _check(robot, terrain, report, steps: int) -> None:
    bad = failures(report, steps)
    assert not bad, f"{report.summary()}\n" + "\n".join(bad + diagnostics(report))
    for s in report.trajectory:  # the stance MuJoCo reports holds from q alone
        gaps = stance_gaps(robot, terrain, s["q"])
        for leg in s["stance"]:
            assert gaps[leg] > -CORE_CLEARANCE, (s["t"], leg, gaps[leg])


@pytest.mark.parametrize(("robot_name", "terrain_name"), CASES)
def test_suite_plan_walks_open_loop(robot_name: str, terrain_name: str) -> None:
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(suite(robot_name)[terrain_name])
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], GOAL)
    assert plan.status == "reached", plan.reason
    report = simulate_plan(plan.to_dict())
    _check(robot, terrain, report, len(plan.steps))


CLOSED = [("solo12", "stairs-up"), ("anymal", "rough6"), ("a1", "stones"), ("go2", "lowmu")]
#: Closed loop, measured after the glue fixes of planner/sim/closed_loop.py (the walk's
#: bookkeeping carried over, a continuous reference at the seams, waiting for a foot to be
#: down; docs/simulation.md). Before them every run chose its legs out of the crawl order and
#: walked far longer than its plan: slips of 13.5 (a1 stones) to 37.2 mm (anymal rough6), and
#: go2's foot not down at a replan (step 8). a1 on stones and solo12 on stairs up now walk
#: within the bounds, and anymal on 6 cm rough ground (5.2 mm before the last merges, within
#: 5 mm on the merged plans: its strict xfail passed in a fresh-clone run); go2 on
#: the slippery band walks all 17 steps but fails as its open-loop plan does (the plan's: thighs
#: at their torque limits on the mu 0.18 band of a 12 degree slope).
CLOSED_FAILURES = {
    ("go2", "lowmu"): "as open loop (the plan's): slips 6.1 to 7.7 mm (LH step 3, RH step 5, "
    "LF step 12, RF step 14), RL_thigh_joint at its torque limit; base 0.7 cm, landings 0.1 cm, "
    "17 steps replanned, none waited for",
}


@pytest.mark.slow
@pytest.mark.parametrize(
    ("robot_name", "terrain_name"),
    [
        pytest.param(r, t, marks=[pytest.mark.xfail(reason=CLOSED_FAILURES[(r, t)], strict=True)])
        if (r, t) in CLOSED_FAILURES
        else (r, t)
        for r, t in CLOSED
    ],
    ids=[f"{r}-{t}" for r, t in CLOSED],
)
def test_suite_plan_walks_in_closed_loop(robot_name: str, terrain_name: str) -> None:
    """Each step replanned from the simulated robot's measured state reaches the goal."""
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(suite(robot_name)[terrain_name])
    planner = CrawlPlanner(robot, terrain)
    plan = planner.plan([0.0, 0.0], GOAL)
    assert plan.status == "reached", plan.reason
    report = simulate_plan(plan.to_dict(), closed_loop=True, planner=CrawlPlanner(robot, terrain))
    assert report.replan_failure is None, report.replan_failure
    assert report.replans >= len(plan.steps) // 2
    _check(robot, terrain, report, report.replans)
    q_end = report.trajectory[-1]["q"]
    goal_base = plan.frames[-1].q  # where the open-loop plan ends
    assert abs(q_end[0] - goal_base[0]) < 0.05 and abs(q_end[1] - goal_base[1]) < 0.05, q_end[:2]
