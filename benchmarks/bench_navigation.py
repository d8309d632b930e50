"""Navigation benchmark: every robot on every course of ``planner.crawl.courses``, planned over a
body route (``planner.crawl.navigate.plan_route``), side by side with the fixed-heading planner
(``CrawlPlanner.plan(start, goal)``, the straight route) on the courses without obstacles.

Columns: the result and steps; ms per step (median and p90 of each step's wall time, and the
mean CPU ms per step: the walk's CPU time less the route search's, over its steps); the route
search's CPU time (traversability grid included); the route length against the shortest
8-connected path on the same traversability grid over the cells that hold a disc of half the
footprint's width (``bench_route.shortest_grid_path``; ratio); and the fixed-heading planner's
result, steps and CPU ms per step where it applies.

Run:  .venv/bin/python benchmarks/bench_navigation.py [--robots a1,go2] [--courses u-turn,slalom]
Prints a markdown table. Wall times are meaningful only on an idle machine; CPU times are not
inflated by a shared machine's load.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

# Time the compiled paths: wait for the kernels to compile rather than timing the numpy
# fallbacks that answer meanwhile (the first run after an install or a kernel change).
os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_route import shortest_grid_path  # noqa: E402

import robots  # noqa: E402
from planner.crawl import CrawlPlanner  # noqa: E402
from planner.crawl.courses import COURSE_NAMES, COURSE_ROBOTS, courses_for  # noqa: E402
from planner.crawl.navigate import Navigator  # noqa: E402
from planner.terrain import terrain_from_spec  # noqa: E402


def _result(plan) -> str:
    if plan.status == "reached":
        return "reached"
    reason = plan.reason or "failed"
    return "failed: " + (reason if len(reason) <= 90 else reason[:87] + "...")


def run_course(robot, course) -> str:
    """One markdown row for ``robot`` on ``course``."""
    terrain = terrain_from_spec(course.spec)
    nav = Navigator(robot, terrain)
    c0 = time.process_time()
    plan = nav.plan(course.start, course.goal)
    cpu = time.process_time() - c0
    stats = plan.extra.get("stats", {})
    route_s = float(stats.get("route_seconds") or 0.0)
    steps = len(plan.steps)
    wall = np.array([s.seconds for s in plan.steps]) * 1000.0
    med = f"{np.median(wall):.0f}" if steps else "-"
    p90 = f"{np.percentile(wall, 90):.0f}" if steps else "-"
    cpu_step = f"{(cpu - route_s) / steps * 1000:.0f}" if steps else "-"
    ratio = "-"
    if plan.extra.get("routes"):
        first = nav.route(
            np.array([*course.start]), np.asarray(course.goal, dtype=float)
        )  # the same search again, for its grid
        ref = shortest_grid_path(first.grid, course.start, course.goal, nav.footprint[1] / 2)
        if np.isfinite(ref) and ref > 0:
            ratio = f"{first.length:.2f} / {ref:.2f} = {first.length / ref:.3f}"
    fixed = "-"
    if not course.obstacles and course.reachable:
        planner = CrawlPlanner(robot, terrain)
        c1 = time.process_time()
        straight = planner.plan(course.start, course.goal)
        c_fixed = time.process_time() - c1
        n = len(straight.steps)
        per = f", {c_fixed / n * 1000:.0f} ms/step" if n else ""
        fixed = f"{_result(straight)}, {n} steps{per}"
    return (
        f"| {robot.name} | {course.name} | {_result(plan)} | {steps} | {med} | {p90} | "
        f"{cpu_step} | {route_s:.2f} | {ratio} | {stats.get('reroutes', 0)} | {fixed} |"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default=",".join(COURSE_ROBOTS), help="comma-separated names")
    p.add_argument("--courses", default=",".join(COURSE_NAMES), help="comma-separated names")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    from tqdm import tqdm

    names = [c for c in args.courses.split(",") if c]
    cases = [(r, c) for r in args.robots.split(",") if r for c in names]
    rows = []
    warm: set[str] = set()
    for robot_name, course_name in tqdm(cases, disable=args.quiet, file=sys.stderr):
        robot = robots.load(robot_name)
        if robot_name not in warm:  # first-call costs (kernels, caches) out of the numbers
            CrawlPlanner(robot, terrain_from_spec("flat")).plan((0.0, 0.0), (0.2, 0.0))
            warm.add(robot_name)
        rows.append(run_course(robot, courses_for(robot)[course_name]))
    print(
        "| robot | course | route planner | steps | ms/step p50 (wall) | p90 (wall) | "
        "CPU ms/step | route CPU s | route m / shortest m | re-routes | fixed heading |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
