"""``crawlstance replay``: a plan JSON (docs/CONTRACTS.md) as an animated self-contained HTML."""

from __future__ import annotations

import argparse

from planner.cli.args import Outputs, edges_list


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="write a plan's animated replay as a self-contained HTML file",
        description="Animate a crawl plan (robot, contacts, cones, force witness, feasible "
        "prisms, CoM) in one HTML file that opens from file:// with a play control.",
    )
    p.add_argument("plan", help="plan JSON written by `crawlstance plan`")
    p.add_argument("--html", required=True, help="output HTML file")
    p.add_argument(
        "--edges", default="8", help="polyhedral outlines, comma-separated pyramid sizes"
    )
    p.add_argument("--color-by", choices=("height", "friction"), default="height")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from planner.replay.html import replay_plan_html

    html = Outputs([args.plan]).add("--html", args.html)
    edges = edges_list(args.edges)
    path = replay_plan_html(args.plan, html, polyhedral_edges=edges, color_by=args.color_by)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0
