"""The terrain suite's plans executed open loop by the whole robot in MuJoCo (and in closed loop
with the planner, once ``CrawlPlanner.state_from`` exists).

One test function per robot and terrain, so ``pytest -n`` spreads them. Truth: the simulation;
bounds (issue "plans that walk"): no fall, stance slip < 5 mm, base < 2 cm and 3 deg, every
landing within 2 cm; a failure also lists the joints at their torque limits and any shin or
foot core that hit the terrain.
Each simulated trajectory's stance feet are re-checked from q with Pinocchio.
"""

from __future__ import annotations

import numpy as np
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

#: Measured failures (open loop, 0.6 m plans), to be fixed where the fault is: none now. The
#: nine listed before (20 degree slopes up and down and the slippery band for solo12, anymal,
#: a1 and go2: slips of 5.1 to 11.5 mm on main's plans; a1 down stairs: its shins on the
#: edges, gone since the planner checks leg collisions) were MuJoCo's soft-contact creep at
#: 0.24 to 0.8 of the cone, not friction or torque: with impratio 100 and noslip
#: (planner/sim/mujoco_model.py) the same plans slip 1.0 to 2.0 mm (docs/simulation.md
#: "Contact creep"). An entry here is a strict xfail with its measured numbers.
#: The full matrix (CRAWLSTANCE_FULL_SUITES=1) after that fix, run once: 36 of 40 walk; these
#: four failed (the make-test sample does not draw them), all fixed since:
#: - a1 on the slippery band (RH slid 9.4 mm: its foothold 6 mm from the band's edge, its
#:   contact rolled onto mu 0.18) walks since footholds take the lowest friction within the
#:   edge radius and the controller the plan's (slip 1.0 mm; docs/simulation.md "a1 on the
#:   slippery band").
#: - go2's three (stones: LF slid 5.6 mm at a touchdown; 20 deg down: RF 5.04 mm into the
#:   slope; stairs up: LH 5.3 mm into a tread, from q) were the controller's: its posture term
#:   had no acceleration feed-forward and braked the swings, and a lifting leg was held in
#:   stance one frame into its swing (docs/simulation.md "go2 on stones, 20 degrees down and
#:   stairs up"); fixed, they walk (slip 1.4, 1.9, 0.8 mm).
KNOWN_FAILURES: dict[tuple[str, str], str] = {}

CASES = [
    pytest.param(
        r,
        t,
        marks=[pytest.mark.slow]
        + (
            [pytest.mark.xfail(reason=KNOWN_FAILURES[(r, t)], strict=True)]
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
#: walked far longer than its plan: slips of 13.5 (a1 stones) to 37.2 mm (anymal rough6).
#: go2 on the slippery band slipped 6.1 to 7.7 mm as its open-loop plan did: MuJoCo's creep
#: (docs/simulation.md "Contact creep"), fixed in the contact model.
CLOSED_FAILURES: dict[tuple[str, str], str] = {}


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
    # The body ends within the planner's own goal tolerance (what "reached" means for an x, y
    # goal). Not compared with where the open-loop plan ends: on stones each replan picks its
    # own goal stance among the stone spots (a1: the open-loop walk ends at (0.586, 0.011), the
    # closed loop at (0.625, -0.039), on the other side of the goal (0.6, 0)).
    q_end = report.trajectory[-1]["q"]
    off = float(np.hypot(q_end[0] - GOAL[0], q_end[1] - GOAL[1]))
    assert off <= planner.goal_tolerance, (q_end[:2], off, planner.goal_tolerance)
