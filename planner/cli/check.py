"""``crawlstance check``: can this robot posture stand still on this terrain?

    crawlstance check --robot NAME --terrain SPEC (--q FILE | --standing [--base x,y[,z[,r,p,y]]])
                      [--stance LF,RF,LH] [--method exact|polyhedral|outer] [--payload M@X,Y,Z]
                      [--no-actuation] [--json]

Prints the posture report (or its JSON): the frictional region and, unless ``--no-actuation``,
the actuation-aware one (each stance leg's torque limits at q), the CoM's margin in each, the
torque use per joint and the limit that binds. Exit status 0 when the posture is feasible
(inside both), 1 when not, 2 on a user error.
"""

from __future__ import annotations

import argparse

from planner.cli.args import (
    add_payload_argument,
    floats,
    legs,
    load_robot,
    load_terrain,
    read_q,
)
from stability.errors import InputError
from stability.feasible_region import METHODS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="check whether a robot posture can stand still on a terrain",
        description="Project the feet onto the terrain, build the stance's frictional contacts, "
        "its feasible CoM region (frictional, and with the legs' torque limits at q unless "
        "--no-actuation) and the whole-body CoM, and report the margins, the contact forces, "
        "the torque use per joint, the binding limit and every violation. Exit status 0: "
        "feasible, 1: infeasible, 2: bad input.",
    )
    p.add_argument(
        "--robot",
        required=True,
        help="robot name (e.g. solo12; see robots.KNOWN) or a robot description .toml",
    )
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
        "--method", choices=METHODS, default="exact",
        help="feasible region method (default exact)",
    )  # fmt: skip
    add_payload_argument(p)
    p.add_argument(
        "--no-actuation",
        action="store_true",
        help="skip the actuation-aware region (the torque limits at q; on by default)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from planner.posture import check_posture, standing_on

    if args.base is not None and not args.standing:
        raise InputError("--base goes with --standing (a --q file holds its own base pose)")
    robot = load_robot(args.robot, payload_text=args.payload)
    terrain = load_terrain(args.terrain)
    if args.q:
        q = read_q(args.q, robot.nq)
    else:
        base = None if args.base is None else floats(args.base, "--base", (2, 3, 6))
        q = standing_on(robot, terrain, base)
    report = check_posture(
        robot,
        q,
        terrain,
        stance=legs(args.stance),
        method=args.method,
        actuation=not args.no_actuation,
    )
    print(report.to_json() if args.json else report)
    return 0 if report.feasible else 1
