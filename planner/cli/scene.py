"""``crawlstance scene``: a stance scene (robot, terrain, cones, forces, feasible prism) as HTML."""

from __future__ import annotations

import argparse
import sys
import warnings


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
    p.add_argument("--robot", required=robot_required, help="robot name (see robots.KNOWN)")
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


def build_frame(args: argparse.Namespace):
    import robots
    from planner.replay.stance import read_q, stance_frame, standing_q
    from planner.terrain.base import terrain_from_spec

    if args.robot not in robots.KNOWN:
        raise ValueError(
            f"--robot: unknown robot {args.robot!r} (known: {', '.join(robots.KNOWN)})"
        )
    robot = robots.load(args.robot)
    terrain = terrain_from_spec(args.terrain)
    if args.q:
        q = read_q(args.q, robot.nq)
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            q = standing_q(robot, terrain, _floats(args.at, "--at", 2))
        for w in caught:
            print(f"crawlstance {args.command}: warning: {w.message}", file=sys.stderr)
    stance = [s.strip() for s in args.stance.split(",") if s.strip()] if args.stance else None
    return robot, terrain, stance_frame(robot, terrain, q, stance)


def edges_of(text: str) -> tuple[int, ...]:
    try:
        out = tuple(int(e) for e in text.split(",") if e.strip())
    except ValueError:
        raise ValueError(f"--edges: expected integers like 8 or 4,8,16, got {text!r}") from None
    if any(e < 3 for e in out):
        raise ValueError(f"--edges: pyramid sizes must be >= 3, got {text!r}")
    return out


def _floats(text: str, flag: str, n: int) -> list[float]:
    try:
        out = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{flag}: expected {n} comma-separated numbers, got {text!r}") from None
    if len(out) != n:
        raise ValueError(f"{flag}: expected {n} comma-separated numbers, got {text!r}")
    return out


def run(args: argparse.Namespace) -> int:
    from planner.replay.html import write_html

    robot, terrain, frame = build_frame(args)
    path = write_html(
        robot.name, terrain, [frame], args.html, polyhedral_edges=edges_of(args.edges),
        color_by=args.color_by,
    )  # fmt: skip
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0
