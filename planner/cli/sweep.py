"""``crawlstance sweep``: many plans over a spec's grid or sample, into one Parquet table.

The spec format, the table's columns, the backends, resume and fault handling: docs/sweep.md.
"""

from __future__ import annotations

import argparse

from stability.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="plan over a grid or a random sample of robots, terrains, goals, margins and "
        "region methods; one Parquet table (and summary PNGs)",
        description="Expand SPEC.toml into cells, plan each (as `crawlstance plan`), check every "
        "plan's frames independently and optionally simulate it; write one row per cell to "
        "DIR/results.parquet as results arrive. A re-run with the same spec and DIR skips the "
        "cells already done. Spec format and columns: docs/sweep.md.",
    )
    p.add_argument("spec", help="the sweep spec (TOML)")
    p.add_argument("--out", required=True, help="the sweep directory (created; reused to resume)")
    p.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: every core)"
    )
    p.add_argument(
        "--ray",
        nargs="?",
        const="auto",
        default=None,
        metavar="ADDRESS",
        help="run on Ray: 'auto' (the running cluster, else a local one) or a cluster address",
    )
    p.add_argument(
        "--timeout", type=float, default=None, help="seconds per cell (default: the spec's, 600)"
    )
    p.add_argument("--plans", action="store_true", help="also write each cell's plan JSON")
    p.add_argument(
        "--simulate",
        action="store_true",
        default=None,
        help="run every plan in the whole-robot simulation (default: the spec's `simulate`)",
    )
    p.add_argument("--no-summary", action="store_true", help="do not write the summary PNGs")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from planner.sweep import load_spec, read_results, run_sweep

    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: expected a positive integer, got {args.workers}")
    if args.timeout is not None and not args.timeout > 0:
        raise InputError(f"--timeout: expected a positive number of seconds, got {args.timeout}")
    spec = load_spec(args.spec)
    result = run_sweep(
        spec,
        args.out,
        workers=args.workers,
        ray=args.ray,
        timeout=args.timeout,
        plans=args.plans,
        simulate=args.simulate,
        progress=not args.quiet,
    )
    table = read_results(args.out) if result.cells else None
    reached = 0 if table is None else table.column("status").to_pylist().count("reached")
    print(
        f"sweep: {result.cells} cells ({result.skipped} already done, {result.ran} run now in "
        f"{result.seconds:.1f} s): {reached} reached, {result.failed} failed, "
        f"{result.errors} errors"
    )
    print(f"table: {result.table}")
    if table is not None and not args.no_summary:
        from pathlib import Path

        from planner.sweep.summary import write_summary

        pngs = write_summary(table, Path(args.out) / "summary")
        if pngs:
            print(f"summary: {len(pngs)} PNGs in {Path(args.out) / 'summary'}")
    return 0
