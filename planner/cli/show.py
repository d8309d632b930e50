"""``crawlstance show``: the stance scene (or a plan) in a live meshcat server on 127.0.0.1."""

from __future__ import annotations

import argparse

from planner.cli.args import edges_list
from planner.cli.scene import add_scene_arguments, build_frame
from stability.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "show",
        help="show a stance scene or a plan in a local meshcat server (127.0.0.1 only)",
        description="Start a meshcat server that listens on 127.0.0.1 only, draw the scene, "
        "print the URL and wait; the server stops when the command ends (Ctrl-C included).",
    )
    add_scene_arguments(p, robot_required=False)
    p.add_argument("--plan", default=None, help="show this plan JSON instead of a stance")
    p.add_argument("--seconds", type=float, default=None, help="stop after this many seconds")
    p.add_argument("--open", action="store_true", help="open the URL in a web browser")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from planner.replay.live import show_live

    edges = edges_list(args.edges)
    if args.seconds is not None and not args.seconds >= 0:
        raise InputError(f"--seconds: must be >= 0, got {args.seconds}")
    if args.plan:
        from planner.plan import load_plan
        from planner.replay.plan_frames import check_plan, frames_from_plan

        plan = load_plan(args.plan)
        check_plan(plan)
        robot_name, terrain, frames = plan.robot, plan.terrain, frames_from_plan(plan)
        from planner.replay.overlays import plan_marks

        marks = plan_marks(plan)
    else:
        if not args.robot:
            raise InputError("--robot: required unless --plan is given")
        robot, terrain, frame = build_frame(args)
        robot_name, frames = robot.source, [frame]
        marks = None
    show_live(
        robot_name, terrain, frames, polyhedral_edges=edges, color_by=args.color_by,
        seconds=args.seconds, open_browser=args.open, announce=lambda s: print(s, flush=True),
        marks=marks,
    )  # fmt: skip
    return 0
