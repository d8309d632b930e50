"""``crawlstance region ... --plot out.png --curves``: the paper's critical-curve plots.

Registers itself on ``planner.cli.region``'s plot hooks: ``--curves`` (with ``--plot``) writes
``out-P.png``, ``out-curves.png`` and ``out-polyhedral.png`` next to the plot
(``planner.plots.critical``). Needs three upward, non-collinear contacts.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any


def add_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--curves",
        action="store_true",
        help="with --plot: also write the critical-curve plots (3 contacts): "
        "OUT-P.png, OUT-curves.png, OUT-polyhedral.png",
    )


def write_curves(args: argparse.Namespace, contacts: list[Any]) -> list[Callable[[Any], None]]:
    """Plot hook: writes the curve PNGs as a side effect and adds no overlay to the main plot."""
    if not getattr(args, "curves", False):
        return []
    from planner.plots.critical import write_curve_plots

    try:
        paths = write_curve_plots(contacts, args.plot)
    except OSError as exc:
        raise ValueError(f"--curves: cannot write next to {args.plot}: {exc.strerror}") from None
    print("critical-curve plots written to " + ", ".join(map(str, paths)), file=sys.stderr)
    return []


def install() -> None:
    from planner.cli import region as cli_region

    if add_flag not in cli_region.PLOT_FLAGS:
        cli_region.PLOT_FLAGS.append(add_flag)
        cli_region.PLOT_OVERLAYS.append(write_curves)
