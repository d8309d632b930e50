"""``crawlstance region ... --plot out.png --curves``: the paper's critical-curve plots.

``--curves`` (with ``--plot``) writes ``out-P.png``, ``out-curves.png`` and
``out-polyhedral.png`` next to the plot (``planner.plots.critical``). Needs three upward,
non-collinear contacts. Used by ``planner.cli.region`` only (it imports nothing from there).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from stability.errors import InputError


def add_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--curves",
        action="store_true",
        help="with --plot: also write the critical-curve plots (3 contacts): "
        "OUT-P.png, OUT-curves.png, OUT-polyhedral.png",
    )


def curve_paths(plot: str | Path) -> list[Path]:
    """The three files ``--curves`` writes next to ``plot``."""
    from planner.plots.critical import curve_plot_paths

    return curve_plot_paths(plot)


def write_curves(contacts: list[Any], plot: str | Path) -> list[Path]:
    """Write the curve PNGs next to ``plot``; returns their paths."""
    from planner.plots.critical import write_curve_plots

    try:
        paths = write_curve_plots(contacts, plot)
    except OSError as exc:
        raise InputError(f"--curves: cannot write next to {plot}: {exc.strerror}") from None
    print("critical-curve plots written to " + ", ".join(map(str, paths)), file=sys.stderr)
    return paths
