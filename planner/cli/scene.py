"""``crawlstance scene``: a stance scene (robot, terrain, cones, forces, feasible prism) as HTML."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

from planner.cli.args import (
    Outputs,
    add_payload_argument,
    edges_list,
    floats,
    load_robot,
    load_terrain,
    read_q,
    spec_files,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scene",
        help="write a stance scene as a self-contained HTML file",
        description="Draw a robot standing on a terrain with its contacts, friction cones, "
        "force witness, feasible prism and CoM into one HTML file that opens from file://.",
    )
    add_scene_arguments(p)
    p.add_argument("--html", required=True, help="output HTML file")
    p.set_defaults(func=run)


def add_scene_arguments(p: argparse.ArgumentParser, robot_required: bool = True) -> None:
    p.add_argument(
        "--robot",
        required=robot_required,
        help="robot name (see robots.KNOWN) or a robot description .toml",
    )
    p.add_argument(
        "--terrain", default="flat", help="terrain spec, e.g. rough:seed=3,amplitude=0.05"
    )
    pose = p.add_mutually_exclusive_group()
    pose.add_argument(
        "--standing", action="store_true", help="standing pose on the terrain (default)"
    )
    pose.add_argument(
        "--q", metavar="FILE", help="configuration: JSON list / {'q': [...]} or numbers"
    )
    p.add_argument("--stance", default=None, help="legs in contact, e.g. LF,RF,LH (default: all)")
    p.add_argument("--at", default="0,0", help="base x,y in metres for --standing (default 0,0)")
    p.add_argument(
        "--edges", default="8", help="polyhedral outlines, comma-separated pyramid sizes"
    )
    p.add_argument("--color-by", choices=("height", "friction"), default="height")
    add_payload_argument(p)


def build_frame(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """(robot, terrain, the scene's ``ReplayFrame``) of the scene flags."""
    from planner.replay.stance import stance_frame, standing_q

    robot = load_robot(args.robot, payload_text=args.payload)
    terrain = load_terrain(args.terrain)
    if args.q:
        q = read_q(args.q, robot.nq)
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            q = standing_q(robot, terrain, floats(args.at, "--at", (2,)))
        for w in caught:
            print(f"crawlstance {args.command}: warning: {w.message}", file=sys.stderr)
    stance = [s.strip() for s in args.stance.split(",") if s.strip()] if args.stance else None
    return robot, terrain, stance_frame(robot, terrain, q, stance)


def scene_inputs(args: argparse.Namespace) -> list[str | Path]:
    """The files the scene flags read (a --q file, a heightmap)."""
    return [*([args.q] if args.q else []), *spec_files(args.terrain)]


def run(args: argparse.Namespace) -> int:
    from planner.replay.html import write_html

    html = Outputs(scene_inputs(args)).add("--html", args.html)
    edges = edges_list(args.edges)
    robot, terrain, frame = build_frame(args)
    path = write_html(
        robot.source, terrain, [frame], html, polyhedral_edges=edges,
        color_by=args.color_by,
    )  # fmt: skip
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0
