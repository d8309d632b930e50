"""Plan a quasistatic crawl for solo12 over rough terrain, step by step, then as a whole walk.

Run:  .venv/bin/python examples/plan_crawl.py [--out out/example]
Writes plan.json (and replay.html unless --no-html) and prints each step the planner chose.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.terrain import terrain_from_spec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/example")
    ap.add_argument("--no-html", action="store_true")
    args = ap.parse_args()

    robot = robots.load("solo12")
    terrain = terrain_from_spec("rough:seed=3,amplitude=0.03,flat=0.25")
    planner = CrawlPlanner(robot, terrain, CrawlOptions())  # margin: the per-robot default
    print(f"{robot.name}: margin {planner.margin:.3f} m, stride {planner.stride:.3f} m")

    # Step by step, as another locomotion stack would call it.
    state = planner.initial_state(start=(0.0, 0.0), goal=(0.5, 0.0))
    for _ in range(4):
        step = planner.next_step(state)
        if step is None:  # the walk is done
            break
        x, y, z = step.foothold
        print(
            f"  lift {step.leg}: foothold ({x:.3f}, {y:.3f}, {z:.3f}) m, CoM margin "
            f"{step.lift_off_margin:.3f} m at lift-off, {step.min_swing_margin:.3f} m during "
            f"the swing, planned in {1000 * step.seconds:.1f} ms"
        )
        state = planner.apply(state, step)

    # The whole walk: a Plan with frames at a fixed time step.
    plan = planner.plan(start=(0.0, 0.0), goal=(0.5, 0.0))
    out = Path(args.out)
    path = plan.save(out / "plan.json")
    print(f"{plan.status}: {len(plan.steps)} steps, {len(plan.frames)} frames -> {path}")
    if plan.reason:
        print(f"reason: {plan.reason}")
    if not args.no_html:
        from planner.replay.html import replay_plan_html

        print(f"replay: {replay_plan_html(plan, out / 'replay.html')}")


if __name__ == "__main__":
    main()
