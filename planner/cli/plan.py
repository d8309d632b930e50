"""``crawlstance plan``: plan a quasistatic crawl and write the plan JSON (and its replay)."""

from __future__ import annotations

import argparse
import sys


def _goal(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    return x, y


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a quasistatic crawl to a goal and write the plan JSON",
        description="Plan a crawl (one leg at a time, the whole-body CoM kept inside the "
        "feasible region of the three stance feet with a margin) from START to GOAL.",
    )
    p.add_argument("--robot", required=True, help="robot name (e.g. solo12, anymal, a1)")
    p.add_argument("--terrain", default="flat", help="terrain spec, e.g. 'rough:amplitude=0.03'")
    p.add_argument("--goal", required=True, type=_goal, help="goal X,Y (m)")
    p.add_argument("--start", default=(0.0, 0.0), type=_goal, help="start X,Y (m), default 0,0")
    p.add_argument("--margin", type=float, default=None, help="CoM margin (m); default per robot")
    p.add_argument(
        "--region",
        default="auto",
        choices=("auto", "exact", "polyhedral", "support-triangle"),
        help="region the CoM is kept in (support-triangle is unsafe: comparisons only)",
    )
    p.add_argument("--out", required=True, help="plan JSON to write")
    p.add_argument("--html", default=None, help="also write the replay HTML here")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import robots
    from planner.terrain.base import terrain_from_spec

    robot = robots.load(args.robot)
    terrain = terrain_from_spec(args.terrain)
    plan = plan_with_progress(
        robot, terrain, args.start, args.goal, args.margin, args.region, quiet=args.quiet
    )
    path = plan.save(args.out)
    print(summary(plan, path))
    if args.html:
        from planner.replay.html import replay_plan_html

        html = replay_plan_html(plan, args.html)
        print(f"replay: {html}")
    return 0 if plan.status == "reached" else 1


def plan_with_progress(robot, terrain, start, goal, margin, region="auto", quiet=False, **options):  # type: ignore[no-untyped-def]
    """Run the planner with a tqdm bar over the distance to the goal."""
    from tqdm import tqdm

    from planner.crawl.planner import CrawlOptions, CrawlPlanner

    bar = tqdm(total=100, unit="%", desc="planning", disable=quiet, file=sys.stderr,
               bar_format="{desc}: {percentage:3.0f}%|{bar}|{postfix}")  # fmt: skip

    def progress(steps: int, fraction: float) -> None:
        bar.n = round(100 * fraction)
        bar.set_postfix_str(f"{steps} steps")
        bar.refresh()

    opts = CrawlOptions(margin=margin, region_method=region, progress=progress, **options)
    try:
        plan = CrawlPlanner(robot, terrain, opts).plan(start, goal)
    finally:
        bar.close()
    return plan


def summary(plan, path) -> str:  # type: ignore[no-untyped-def]
    """A few lines about a plan."""
    stats = plan.extra.get("stats", {})
    med = stats.get("step_seconds_median")
    lines = [
        f"plan: {path}",
        f"  {plan.robot} on {plan.terrain}: {plan.status}"
        + (f" ({plan.reason})" if plan.reason else ""),
        f"  {len(plan.steps)} steps, {len(plan.frames)} frames at dt={plan.dt:g} s "
        f"({len(plan.frames) * plan.dt:.1f} s of motion), margin {plan.margin:.3f} m, "
        f"smallest CoM margin {min((f.margin for f in plan.frames), default=float('nan')):.3f} m",
        f"  planned in {stats.get('seconds', float('nan')):.2f} s"
        + (f" (median {1000 * med:.1f} ms per step)" if med else ""),
    ]
    return "\n".join(lines)
