"""``crawlstance plan``: plan a quasistatic crawl and write the plan JSON (and its replay).

The output files are checked before planning (writable, not a directory, not one of the inputs,
not each other). A plan that fails before its first frame is written with ``status: "failed"``
and its reason, and gets no replay.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from planner.cli.args import (
    Outputs,
    add_payload_argument,
    floats,
    load_robot,
    load_terrain,
    pose,
    spec_files,
)
from planner.crawl.options import REGION_METHODS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a quasistatic crawl to a goal and write the plan JSON",
        description="Plan a crawl (one leg at a time, the whole-body CoM kept inside the "
        "feasible region of the three stance feet with a margin) from START to GOAL, "
        "turning, walking sideways or backwards along a body route between the two poses "
        "(yaw in degrees, world frame, z up; --route).",
    )
    p.add_argument(
        "--robot",
        required=True,
        help="robot name (e.g. solo12, anymal, a1) or a robot description .toml",
    )
    p.add_argument("--terrain", default="flat", help="terrain spec, e.g. 'rough:amplitude=0.03'")
    p.add_argument(
        "--goal",
        required=True,
        type=pose,
        help="goal X,Y (m) or X,Y,YAW (m, m, degrees), e.g. -0.4,0 or 1.5,0.4,90; without a "
        "yaw the robot ends facing along its walk",
    )
    p.add_argument(
        "--start",
        default=(0.0, 0.0),
        type=pose,
        help="start X,Y or X,Y,YAW (m, m, degrees), default 0,0 (facing the goal)",
    )
    p.add_argument("--margin", default=None, help="CoM margin (m); default per robot")
    p.add_argument(
        "--region",
        default="auto",
        choices=REGION_METHODS,
        help=(
            "region the CoM is kept in (actuation: with the legs' torque limits; "
            "support-triangle is unsafe: comparisons only)"
        ),
    )
    p.add_argument(
        "--route",
        default="auto",
        choices=("auto", "straight"),
        help="auto (default): search a body route around blocks, keep-outs, unknown ground and "
        "what the straight line cannot cross (when the terrain has any); straight: walk the "
        "straight line between the poses",
    )
    add_payload_argument(p, " (recorded in the plan JSON)")
    p.add_argument("--out", required=True, help="plan JSON to write")
    p.add_argument("--html", default=None, help="also write the replay HTML here")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    outputs = Outputs(spec_files(args.terrain))
    out = outputs.add("--out", args.out)
    html = None if args.html is None else outputs.add("--html", args.html)
    margin = None if args.margin is None else floats(args.margin, "--margin", (1,))[0]
    robot = load_robot(args.robot, payload_text=args.payload)
    terrain = load_terrain(args.terrain)
    t0 = time.perf_counter()
    options = crawl_options(margin, args.region)
    plan = plan_with_progress(
        robot, terrain, args.start, args.goal, options, quiet=args.quiet, route=args.route
    )
    seconds = time.perf_counter() - t0
    path = plan.save(out)
    print(summary(plan, path, seconds))
    if html is not None:
        write_replay(plan, html)
    return 0 if plan.status == "reached" else 1


def write_replay(plan: Any, html: Any) -> None:
    """The plan's HTML replay, or a line saying why there is none (a plan without frames)."""
    if not plan.frames:
        print(f"replay: not written ({html}): the plan has no frames to show", file=sys.stderr)
        return
    from planner.replay.html import replay_plan_html

    print(f"replay: {replay_plan_html(plan, html)}")


def crawl_options(margin: float | None, region: str = "auto") -> Any:
    """The planner's options for the command's flags."""
    from planner.crawl import CrawlOptions

    return CrawlOptions(margin=margin, region_method=region)


def plan_with_progress(
    robot: Any,
    terrain: Any,
    start: Any,
    goal: Any,
    options: Any,
    quiet: bool = False,
    route: str = "straight",
) -> Any:
    """Run the planner (``options``: a ``CrawlOptions``) with a tqdm bar over the distance to
    the goal. ``route``: "straight" (the straight route) or "auto" (a searched body route,
    ``planner.crawl.navigate``, unless ``straight_is_clear``)."""
    import dataclasses

    from tqdm import tqdm

    from planner.crawl import CrawlPlanner

    bar = tqdm(total=100, unit="%", desc="planning", disable=quiet, file=sys.stderr,
               bar_format="{desc}: {percentage:3.0f}%|{bar}|{postfix}")  # fmt: skip

    def progress(steps: int, fraction: float) -> None:
        bar.n = round(100 * fraction)
        bar.set_postfix_str(f"{steps} steps")
        bar.refresh()

    opts = dataclasses.replace(options, progress=progress)
    try:
        if route == "auto":
            from planner.crawl.navigate import plan_route, straight_is_clear

            if not straight_is_clear(robot, terrain, start, goal):
                routed = plan_route(robot, terrain, start, goal, opts)
                routed.payload = robot.payload
                return routed
        plan = CrawlPlanner(robot, terrain, opts).plan(start, goal)
    finally:
        bar.close()
    plan.payload = robot.payload
    return plan


def summary(plan: Any, path: Any, seconds: float | None = None) -> str:
    """A few lines about a plan (``seconds``: wall time when the plan's stats do not say)."""
    stats = plan.extra.get("stats", {})
    seconds = stats.get("seconds", seconds)
    med = stats.get("step_seconds_median")
    lines = [
        f"plan: {path}",
        f"  {plan.robot} on {plan.terrain}: {plan.status}"
        + (f" ({plan.reason})" if plan.reason else ""),
    ]
    if plan.frames:
        smallest = min(f.margin for f in plan.frames)
        lines.append(
            f"  {len(plan.steps)} steps, {len(plan.frames)} frames at dt={plan.dt:g} s "
            f"({len(plan.frames) * plan.dt:.1f} s of motion), margin {plan.margin:.3f} m, "
            f"smallest CoM margin {smallest:.3f} m"
        )
    else:
        lines.append(
            f"  no frames: the plan failed before its first step, margin {plan.margin:.3f} m"
        )
    err, yaw_err = stats.get("goal_position_error"), stats.get("goal_yaw_error_deg")
    if err is not None and yaw_err is not None and plan.frames:
        lines.append(f"  the body ends {err:.3f} m and {yaw_err:.1f} deg from the goal pose")
    if seconds is not None:
        per_step = f" (median {1000 * med:.1f} ms per step)" if med else ""
        lines.append(f"  planned in {seconds:.2f} s{per_step}")
    return "\n".join(lines)
