"""The ``crawlstance`` command line.

Each sub-command lives in its own module of ``planner.cli`` exposing ``register(subparsers)``;
they are imported explicitly below (a missing one is an error), and heavy libraries are imported
only inside the command that runs. Errors a user can fix
(:class:`stability.errors.CrawlstanceError` and :class:`robots.errors.RobotError`: bad files,
bad specs, bad values) print one line on stderr and exit with status 2; anything else is a bug
in crawlstance: its traceback is printed with a line asking for a report, exit status 1.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

from planner.cli import (
    check,
    demo,
    plan,
    region,
    regions_dataset,
    replay,
    scene,
    show,
    simulate,
    sweep,
)
from planner.cli.args import numeric_argv
from robots.errors import RobotError
from stability.errors import CrawlstanceError

#: The sub-commands in the order ``crawlstance --help`` lists them.
COMMANDS = (demo, region, check, scene, show, plan, replay, simulate, sweep, regions_dataset)

BUG = "this is a bug in crawlstance, please report it (with the command and the traceback above)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="crawlstance",
        description="Feasible CoM regions and quasistatic crawl plans for quadrupeds.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(numeric_argv(sys.argv[1:] if argv is None else argv))
    try:
        return int(args.func(args) or 0)
    except (CrawlstanceError, RobotError) as exc:
        print(f"crawlstance {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"crawlstance {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception:
        traceback.print_exc()
        print(f"crawlstance {args.command}: {BUG}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
