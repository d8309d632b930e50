"""``crawlstance demo``: the README's first command. Plans a crawl for solo12 across a built-in
rough terrain and writes the plan JSON and its HTML replay."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from planner.cli.args import Outputs, load_robot, load_terrain, spec_files
from planner.cli.plan import crawl_options, plan_with_progress, summary, write_replay
from stability.errors import InputError

DEMO_ROBOT = "solo12"
DEMO_TERRAIN = "rough:seed=3,amplitude=0.04,wavelength=0.5,flat=0.25"
DEMO_GOAL = (0.8, 0.0)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="plan a solo12 crawl over rough terrain and write the plan and its replay",
        description=f"Plan a crawl for {DEMO_ROBOT} across '{DEMO_TERRAIN}' to "
        f"{DEMO_GOAL[0]:g},{DEMO_GOAL[1]:g} and write plan.json and replay.html in OUT.",
    )
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo)")
    p.add_argument("--robot", default=DEMO_ROBOT, help=f"robot (default {DEMO_ROBOT})")
    p.add_argument("--terrain", default=DEMO_TERRAIN, help="terrain spec")
    p.add_argument("--no-html", action="store_true", help="skip the HTML replay")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: is a file; give a directory")
    outputs = Outputs(spec_files(args.terrain))
    plan_path = outputs.add("--out", out / "plan.json")
    html = None if args.no_html else outputs.add("--out", out / "replay.html")
    robot = load_robot(args.robot)
    terrain = load_terrain(args.terrain)
    t0 = time.perf_counter()
    options = crawl_options(None)
    plan = plan_with_progress(robot, terrain, (0.0, 0.0), DEMO_GOAL, options, quiet=args.quiet)
    seconds = time.perf_counter() - t0
    print(summary(plan, plan.save(plan_path), seconds))
    if html is not None and plan.frames:
        from planner.replay.html import replay_plan_html

        path = replay_plan_html(plan, html)
        print(f"replay: {path} (open it in a browser: the crawl plays with its CoM and regions)")
    elif html is not None:
        write_replay(plan, html)
    return 0 if plan.status == "reached" else 1
