"""``crawlstance simulate``: execute a plan on the whole robot in MuJoCo and report how it went."""

from __future__ import annotations

import argparse
import json

from planner.cli.args import Outputs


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
    p.add_argument("--solver", choices=("osqp", "quadprog"), default="osqp")
    p.add_argument("--settle", type=float, default=0.5, help="seconds held before the plan")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from planner.sim.execute import simulate_plan

    outputs = Outputs([args.plan])
    json_out = outputs.add("--json", args.json_out) if args.json_out else None
    html_out = outputs.add("--html", args.html) if args.html else None
    report = simulate_plan(
        args.plan,
        controller=args.controller,
        solver=args.solver,
        settle=args.settle,
        progress=not args.no_progress,
    )
    print(report.summary())
    if json_out is not None:
        json_out.write_text(json.dumps(report.to_dict()))
        print(f"report: {json_out}")
    if html_out is not None:
        from planner.replay.sim_replay import replay_simulation_html

        path = replay_simulation_html(args.plan, report, html_out)
        print(f"replay: {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 1 if report.fell else 0
