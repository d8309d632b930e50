"""``crawlstance region``: the feasible CoM region of a stance file.

    crawlstance region STANCE.json [--method exact|polyhedral|outer] [--edges N]
                       [--tolerance T] [--json] [--plot out.png [--curves]]

``--json`` prints exactly the region JSON (docs/CONTRACTS.md) on stdout; otherwise a short
summary. ``--plot`` writes a PNG at exactly the path given (exact region, inscribed pyramids with
4, 8 and 16 edges, contacts, largest inscribed circle); ``--curves`` adds the paper's
critical-curve plots next to it (``planner.cli.region_curves``). Bad files or values: one line on
stderr, exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from planner.cli import region_curves
from planner.cli.args import Outputs
from stability.errors import InputError
from stability.feasible_region import EXACT_ALGORITHMS, METHODS
from stability.io import read_text


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "region",
        help="feasible CoM region of a stance file (JSON)",
        description="Compute the set of horizontal CoM positions at which the stance's "
        "frictional contacts hold the robot still against gravity.",
    )
    p.add_argument("stance", metavar="STANCE.json", help="stance file (docs/CONTRACTS.md)")
    p.add_argument("--method", default="exact", help=f"{', '.join(METHODS)} (default exact)")
    p.add_argument("--edges", default="8", help="pyramid sides for polyhedral/outer (>= 3)")
    p.add_argument(
        "--tolerance", default="1e-4", help="exact method: certified distance bound in m (>= 1e-6)"
    )
    p.add_argument(
        "--exact-algorithm",
        default="auto",
        choices=EXACT_ALGORITHMS,
        help="exact method: auto (the paper's critical curves where they apply, else socp), "
        "critical (the paper's method only) or socp (conic)",
    )
    p.add_argument("--json", action="store_true", help="print the region JSON on stdout")
    p.add_argument("--plot", metavar="OUT.png", default=None, help="write a PNG plot here")
    region_curves.add_flag(p)
    p.set_defaults(func=run)


def parse_edges(text: str) -> int:
    """``--edges``: an integer >= 3."""
    try:
        value = int(text)
    except (TypeError, ValueError):
        raise InputError(f"--edges must be an integer >= 3, got {text!r}") from None
    if value < 3:
        raise InputError(f"--edges must be an integer >= 3, got {text!r}")
    return value


def parse_tolerance(text: str) -> float:
    """``--tolerance``: metres, finite and >= 1e-6."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise InputError(f"--tolerance must be a number of metres >= 1e-6, got {text!r}") from None
    if not math.isfinite(value) or value < 1e-6:
        raise InputError(f"--tolerance must be a number of metres >= 1e-6, got {text!r}")
    return value


def run(args: argparse.Namespace) -> int:
    from stability import feasible_region, load_stance

    if args.method not in METHODS:
        raise InputError(f"--method must be one of {', '.join(METHODS)}, got {args.method!r}")
    edges = parse_edges(args.edges)
    tolerance = parse_tolerance(args.tolerance)
    outputs = Outputs([args.stance])
    if args.plot:
        outputs.add("--plot", args.plot)
    if args.curves:
        if not args.plot:
            raise InputError("--curves goes with --plot (the curve plots are written next to it)")
        for path in region_curves.curve_paths(args.plot):
            outputs.add("--curves", path)
    read_text(args.stance, "stance")  # names the file when it is unreadable or not UTF-8
    contacts = load_stance(args.stance)
    region = feasible_region(
        contacts,
        args.method,
        edges=edges,
        tolerance=tolerance,
        exact_algorithm=args.exact_algorithm,
    )
    if args.plot:
        _plot(args, contacts, region, tolerance)
    if args.json:
        print(region.to_json())
    else:
        print(summary(args.stance, contacts, region))
        if args.plot:
            print(f"plot written to {args.plot}")
    sys.stdout.flush()
    return 0


def _plot(args: argparse.Namespace, contacts: list[Any], region: Any, tolerance: float) -> None:
    from planner.plots.regions import plot_regions
    from stability import feasible_region

    exact = region
    if args.method != "exact":
        exact = feasible_region(
            contacts, method="exact", tolerance=tolerance, exact_algorithm=args.exact_algorithm
        )
    try:
        plot_regions(
            contacts,
            exact,
            args.plot,
            extra=None if args.method == "exact" else region,
            title=f"{Path(args.stance).stem}: {len(contacts)} contacts",
        )
    except OSError as exc:
        raise InputError(f"--plot: cannot write {args.plot}: {exc.strerror}") from None
    if args.curves:
        region_curves.write_curves(contacts, args.plot)


def summary(stance: str, contacts: list[Any], region: Any) -> str:
    """A few human-readable lines about a region."""
    lines = [f"stance {stance}: {len(contacts)} contacts"]
    what = f"region ({region.method}" + (f", {region.edges} edges" if region.edges else "") + ")"
    if region.is_empty:
        lines.append(f"{what}: empty: no CoM position can be held ({region.seconds * 1e3:.1f} ms)")
        return "\n".join(lines)
    n = len(region.vertices)
    kind = {1: "a point", 2: "a segment"}.get(n, f"{n} vertices")
    tol = f", tolerance {region.tolerance:.1e} m" if region.tolerance else ""
    lines.append(f"{what}: {kind}, area {region.area:.6f} m^2{tol}, {region.seconds * 1e3:.1f} ms")
    if n >= 3:
        c, r = region.inscribed_circle()
        lines.append(
            f"largest inscribed circle: centre ({c[0]:.4f}, {c[1]:.4f}) m, radius {r:.4f} m"
        )
    else:
        pts = ", ".join(f"({x:.4f}, {y:.4f})" for x, y in region.vertices)
        lines.append(f"vertices: {pts} m")
    return "\n".join(lines)
