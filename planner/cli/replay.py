"""``crawlstance replay``: a plan JSON (docs/CONTRACTS.md) as an animated self-contained HTML."""

from __future__ import annotations

import argparse
from typing import Any

from planner.cli.args import Outputs, add_payload_argument, edges_list, payload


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
    add_payload_argument(
        p, " (default: the one the plan records; give it for a plan written without one)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from planner.replay.html import replay_plan_html

    html = Outputs([args.plan]).add("--html", args.html)
    edges = edges_list(args.edges)
    plan = plan_with_payload(args.plan, args.payload)
    path = replay_plan_html(plan, html, polyhedral_edges=edges, color_by=args.color_by)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0


def plan_with_payload(path: str, payload_text: str | None) -> Any:
    """The plan at ``path`` (validated), its payload replaced by ``--payload`` when given."""
    from planner.plan import load_plan

    plan = load_plan(path)
    if payload_text is not None:
        plan.payload = payload(payload_text)
    return plan
