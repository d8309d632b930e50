"""Two cells of the 10,000-cell sweep (benchmarks/sweep_10k.md: 0.1 m crawls on seeded rough
ground, route auto) that failed because the greedy leg order left RF behind: it stayed on its
start foothold while the other legs stepped, until its one long step could not hold (solo12: a
knee-branch flip; a1: leg collisions, and a foot put back onto its own foothold looped the walk
past the sweep's 600 s limit). The walk now goes back to the latest stance where RF lagged
less and steps it first there (``CrawlOptions.backtrack_lag``); both reach, and every frame of
the plans holds by the independent frame check. The a1 cell no longer leaves RF behind: the
body shift that put RH's shin 1.6 mm into the ground is solved again with the body moved off
it (``planner.crawl.step.solve_step``'s pose retry), and the walk reaches in 6 steps with no
step undone; it is still checked frame by frame and for collisions."""

from __future__ import annotations

from frame_checks import assert_no_collisions, check_frames

import robots
from planner.crawl import CrawlOptions
from planner.crawl.navigate import plan_route
from planner.terrain import terrain_from_spec


def _walk(robot_name: str, terrain_spec: str):
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(terrain_spec)
    # the CPU budget turns a runaway into a failed plan rather than a hung test
    plan = plan_route(robot, terrain, (0.0, 0.0), (0.1, 0.0), CrawlOptions(cpu_budget=60.0))
    return robot, terrain, plan


def _check(robot, terrain, plan, left_behind: bool = True) -> None:
    assert plan.status == "reached", plan.reason
    if left_behind:
        legs = [s.leg for s in plan.steps]
        assert legs.count("RF") == 2, legs  # the leg left behind makes two shorter steps
        jumps = plan.extra["backtracks"]["jumps"]
        assert [j["leg"] for j in jumps] == ["RF"], jumps
    assert plan.extra["budget"]["exhausted"] is None
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:3]


def test_solo12_whose_rf_was_left_behind_reaches():
    _check(*_walk("solo12", "rough:seed=735,amplitude=0.0447542"))


def test_the_a1_cell_that_ran_past_600_s_reaches_in_a_few_seconds():
    robot, terrain, plan = _walk("a1", "rough:seed=298,amplitude=0.0476954")
    _check(robot, terrain, plan, left_behind=False)
    assert_no_collisions(robot, terrain, plan, every=2)  # its steps had failed on collisions
    # the walk plans a dozen steps, not the hundreds the loop made (measured: 12)
    assert plan.extra["budget"]["step_plans"] <= 20
