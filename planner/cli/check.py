"""``crawlstance check``: can this robot posture stand still on this terrain?

    crawlstance check --robot NAME --terrain SPEC (--q FILE | --standing [--base x,y[,z[,r,p,y]]])
                      [--stance LF,RF,LH] [--method exact|polyhedral|outer] [--json]

Prints the posture report (or its JSON); exit status 0 when the posture is feasible, 1 when
not, 2 on a user error.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="check whether a robot posture can stand still on a terrain",
        description="Project the feet onto the terrain, build the stance's frictional contacts, "
        "its feasible CoM region and the whole-body CoM, and report the margin, the contact "
        "forces and every violation. Exit status 0: feasible, 1: infeasible, 2: bad input.",
    )
    p.add_argument("--robot", required=True, help="robot name, e.g. solo12 (see robots.KNOWN)")
    p.add_argument(
        "--terrain", default="flat", help="terrain spec, e.g. 'rough:seed=3,amplitude=0.05'"
    )
    pose = p.add_mutually_exclusive_group(required=True)
    pose.add_argument(
        "--q",
        metavar="FILE",
        help="configuration file: .json (a list of nq numbers, or an object with 'q') or .npy",
    )
    pose.add_argument(
        "--standing",
        action="store_true",
        help="the standing posture with every foot put on the terrain by leg IK",
    )
    p.add_argument(
        "--base",
        default=None,
        help="with --standing: base x,y or x,y,z or x,y,z,roll,pitch,yaw (m, rad); "
        "z defaults to the standing height above the feet",
    )
    p.add_argument("--stance", default=None, help="legs in contact, e.g. LF,RF,LH (default: "
                   "every foot within 5 mm of the ground)")  # fmt: skip
    p.add_argument(
        "--method", choices=("exact", "polyhedral", "outer"), default="exact",
        help="feasible region method (default exact)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)


def read_q(path: str, nq: int) -> np.ndarray:
    """A configuration from a .json or .npy file; ``ValueError`` naming the problem."""
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"--q: no such file {path!r}")
    if file.suffix == ".npy":
        try:
            q = np.load(file, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ValueError(f"--q {path}: not a numpy file: {exc}") from None
    else:
        try:
            data = json.loads(file.read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(f"--q {path}: not valid JSON: {exc.msg} (line {exc.lineno})") from None
        if isinstance(data, dict):
            if "q" not in data:
                raise ValueError(f"--q {path}: the JSON object has no field 'q'")
            data = data["q"]
        try:
            q = np.asarray(data, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"--q {path}: 'q' must be a list of numbers") from None
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.size != nq:
        raise ValueError(f"--q {path}: expected {nq} numbers for this robot, got {q.size}")
    return q


def _floats(text: str, what: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{what}: numbers must be finite, got {text!r}")
    return vals


def run(args: argparse.Namespace) -> int:
    import robots
    from planner.posture import check_posture, standing_on
    from planner.terrain.base import terrain_from_spec

    if args.robot not in robots.KNOWN:
        raise ValueError(f"--robot: unknown robot {args.robot!r}; known: {', '.join(robots.KNOWN)}")
    robot = robots.load(args.robot)
    terrain = terrain_from_spec(args.terrain)
    if args.base is not None and not args.standing:
        raise ValueError("--base goes with --standing (a --q file holds its own base pose)")
    if args.q:
        q = read_q(args.q, robot.nq)
    else:
        base = None
        if args.base is not None:
            base = _floats(args.base, "--base")
            if len(base) not in (2, 3, 6):
                raise ValueError(f"--base: expected 2, 3 or 6 numbers, got {len(base)}")
        q = standing_on(robot, terrain, base)
    stance = None
    if args.stance is not None:
        stance = [s.strip().upper() for s in args.stance.split(",") if s.strip()]
        if not stance:
            raise ValueError("--stance: give legs like LF,RF,LH")
    report = check_posture(robot, q, terrain, stance=stance, method=args.method)
    print(report.to_json() if args.json else report)
    return 0 if report.feasible else 1
