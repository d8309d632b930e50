"""``crawlstance simulate``: execute a plan on the whole robot in MuJoCo and report how it went."""

from __future__ import annotations

import argparse
import json
from typing import Any

from planner.cli.args import Outputs, add_payload_argument


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="execute a plan on the whole robot in MuJoCo (whole-body controller)",
        description="Run a crawl plan (a settle phase, then the plan's timeline) on the robot's "
        "MuJoCo model: legs, torque-limited motors, real contacts. Reports falls, stance-foot "
        "slip, base tracking, landing errors, torque use and the real-time factor.",
    )
    p.add_argument("plan", help="plan JSON written by `crawlstance plan`")
    p.add_argument("--json", dest="json_out", help="write the report (and trajectory) here")
    p.add_argument(
        "--html",
        default=None,
        help="write the simulated run's replay here (the simulated robot over the translucent "
        "planned one, with a timeline of tracking error and stance slip)",
    )
    p.add_argument("--controller", choices=("wbc", "pd"), default="wbc")
    p.add_argument(
        "--solver",
        choices=("auto", "osqp", "quadprog"),
        default="auto",
        help="the controller's QP solver (auto: quadprog when installed, else OSQP)",
    )
    p.add_argument("--settle", type=float, default=0.5, help="seconds held before the plan")
    p.add_argument(
        "--closed-loop",
        action="store_true",
        help="replan every step from the simulated robot's measured state (configuration and "
        "where the feet touch) instead of replaying the plan's timeline",
    )
    add_payload_argument(
        p, " (default: the one the plan records; another one simulates the plan carrying it)"
    )
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from planner.cli.replay import plan_with_payload
    from planner.sim.execute import simulate_plan

    outputs = Outputs([args.plan])
    json_out = outputs.add("--json", args.json_out) if args.json_out else None
    html_out = outputs.add("--html", args.html) if args.html else None
    plan = plan_with_payload(args.plan, args.payload)
    planner = _planner_of(plan) if args.closed_loop else None
    report = simulate_plan(
        plan.to_dict(),
        controller=args.controller,
        solver=args.solver,
        settle=args.settle,
        progress=not args.no_progress,
        closed_loop=args.closed_loop,
        planner=planner,
    )
    print(report.summary())
    if json_out is not None:
        json_out.write_text(json.dumps(report.to_dict()))
        print(f"report: {json_out}")
    if html_out is not None:
        from planner.replay.sim_replay import replay_simulation_html

        path = replay_simulation_html(plan, report, html_out)
        print(f"replay: {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 1 if report.fell else 0


def _planner_of(plan: Any) -> object:
    """The planner that made ``plan``: its robot (with its payload), terrain, margin and region
    method (the closed loop replans with it)."""
    from planner.crawl import CrawlOptions, CrawlPlanner
    from planner.plan import plan_robot
    from planner.terrain import terrain_from_spec

    method = (plan.extra.get("planner") or {}).get("region_method", "auto")
    options = CrawlOptions(margin=plan.margin, region_method=str(method))
    return CrawlPlanner(plan_robot(plan), terrain_from_spec(plan.terrain), options)
