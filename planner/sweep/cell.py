"""One sweep cell, run in a worker: the plan, its independent frame check, the simulation.

``run_cell`` is the one function both backends run (docs/sweep.md, "Backends"); it returns the
cell's table row (``planner.sweep.table.COLUMNS``) and never raises for what a cell can do
wrong: a planner failure is a ``failed`` row, any exception an ``error`` row with its message.
``prepare`` loads a worker's robots and warms the compiled kernels once per process.
"""

from __future__ import annotations

import math
import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from planner.sweep.spec import Cell

#: The kernels workers use (the compiled ones, compiled in the worker when the cache is cold),
#: so that every worker and both backends compute the same numbers.
NUMBA_MODE = "sync"

_prepared: set[str] = set()


@dataclass(frozen=True)
class CellOptions:
    """What every cell of a run shares: ``plans`` (a directory for per-cell plan JSON files,
    or None) and ``simulate`` (None: each cell's own flag)."""

    plans: str | None = None
    simulate: bool | None = None


def prepare(robot_names: tuple[str, ...] = (), ignore_interrupt: bool = False) -> None:
    """Make this process ready for cells: the numba mode, the robots loaded, every kernel a
    plan uses warmed by one region of each method (once per process; idempotent).
    ``ignore_interrupt``: the worker ignores Ctrl-C (its parent stops it)."""
    if ignore_interrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("CRAWLSTANCE_NUMBA", NUMBA_MODE)
    import robots

    todo = [r for r in robot_names if r not in _prepared]
    for name in todo:
        robots.load(name)
        _prepared.add(name)
    if "kernels" not in _prepared:
        from stability import Contact, feasible_region

        up = (0.0, 0.0, 1.0)
        feet = [Contact(p, up, 0.6) for p in ((0.3, 0.2, 0.0), (-0.3, 0.2, 0.0), (0.0, -0.3, 0.0))]
        for method in ("exact", "polyhedral"):
            feasible_region(feet, method)
        _prepared.add("kernels")


def init_worker(robot_names: tuple[str, ...]) -> None:
    """A local worker's initializer: ``prepare``, Ctrl-C ignored. It never raises (a raising
    initializer breaks the pool): what fails here fails again in the cell, as its error row."""
    try:
        prepare(robot_names, ignore_interrupt=True)
    except Exception:
        pass


def run_cell(cell: Cell, options: CellOptions = CellOptions()) -> dict[str, Any]:
    """Plan the cell, check the plan's frames, simulate it when asked: its table row."""
    t0, c0 = time.perf_counter(), time.process_time()
    row = input_row(cell)
    try:
        _inject(cell.fault)
        prepare((cell.robot,))
        row.update(_plan_and_check(cell, options))
    except Exception as exc:  # a cell's own error is its row, the sweep goes on
        row.update(status="error", error=f"{type(exc).__name__}: {exc}"[:1000])
    row["seconds"] = time.perf_counter() - t0
    row["cpu_seconds"] = time.process_time() - c0
    return row


def error_row(cell: Cell, message: str, seconds: float) -> dict[str, Any]:
    """The row of a cell that did not return (it timed out or killed its worker)."""
    row = input_row(cell)
    row.update(status="error", error=message, seconds=seconds)
    return row


def input_row(cell: Cell) -> dict[str, Any]:
    """The input columns of a cell's row (the result columns unset)."""
    goal = list(cell.goal) + [math.nan] * (3 - len(cell.goal))
    start = list(cell.start) + [math.nan] * (3 - len(cell.start))
    row: dict[str, Any] = {
        "index": cell.index,
        "cell_id": cell.id,
        "robot": cell.robot,
        "terrain": cell.terrain,
        "template": cell.template,
        "sample": cell.sample,
        "seed": cell.seed,
        "friction": cell.friction,
        "goal_x": goal[0],
        "goal_y": goal[1],
        "goal_yaw_deg": None if math.isnan(goal[2]) else goal[2],
        "start_x": start[0],
        "start_y": start[1],
        "start_yaw_deg": None if math.isnan(start[2]) else start[2],
        "margin": cell.margin,
        "region_method": cell.region_method,
        "route": cell.route,
        "max_steps": cell.max_steps,
        "fault": cell.fault,
    }
    row.update({f"param:{k}": v for k, v in cell.params.items()})
    return row


def _pose(p: tuple[float, ...]) -> tuple[float, ...]:
    """A spec pose (yaw in degrees) as the planner takes it (yaw in radians)."""
    return (p[0], p[1]) if len(p) == 2 else (p[0], p[1], math.radians(p[2]))


def _plan(cell: Cell, robot: Any, terrain: Any) -> Any:
    """The plan, made as ``crawlstance plan`` makes it (``--route``)."""
    from planner.crawl import CrawlOptions, CrawlPlanner

    kwargs: dict[str, Any] = {"margin": cell.margin, "region_method": cell.region_method}
    if cell.max_steps is not None:
        kwargs["max_steps"] = cell.max_steps
    opts = CrawlOptions(**kwargs)
    start, goal = _pose(cell.start), _pose(cell.goal)
    if cell.route == "auto":
        from planner.crawl.navigate import plan_route, straight_is_clear

        if not straight_is_clear(robot, terrain, start, goal):
            return plan_route(robot, terrain, start, goal, opts)
    return CrawlPlanner(robot, terrain, opts).plan(start, goal)


def _plan_and_check(cell: Cell, options: CellOptions) -> dict[str, Any]:
    import robots
    from planner.crawl import PlanningFailure
    from planner.sweep.verify import verify_plan
    from planner.terrain import terrain_from_spec

    robot = robots.load(cell.robot)
    terrain = terrain_from_spec(cell.terrain)
    try:
        plan = _plan(cell, robot, terrain)
    except PlanningFailure as exc:
        return {"status": "failed", "reason": exc.reason, "steps": 0, "frames": 0}
    stats = plan.extra.get("stats", {})
    median = stats.get("step_seconds_median")
    out: dict[str, Any] = {
        "status": plan.status,
        "reason": plan.reason,
        "steps": len(plan.steps),
        "frames": len(plan.frames),
        "margin_used": float(plan.margin),
        "min_margin": min((float(f.margin) for f in plan.frames), default=None),
        "ms_per_step": None if median is None else 1000.0 * float(median),
        "plan_seconds": stats.get("seconds"),
    }
    if plan.frames:
        check = verify_plan(plan, robot, terrain)
        out.update(
            verified=check.ok,
            verify_min_margin=check.min_margin if np.isfinite(check.min_margin) else None,
            verify_violations=len(check.violations),
            verify_first=check.violations[0] if check.violations else None,
            verify_seconds=check.seconds,
        )
    if options.plans is not None:
        path = Path(options.plans) / f"{cell.id}.json"
        plan.save(path)
        out["plan_file"] = str(Path("plans") / path.name)
    simulate = cell.simulate if options.simulate is None else options.simulate
    if simulate and plan.frames:
        out.update(_simulate(plan))
    return out


def _simulate(plan: Any) -> dict[str, Any]:
    from planner.sim.execute import simulate_plan

    report = simulate_plan(plan.to_dict(), progress=False)
    slips = [float(v) for v in report.max_slip_mm.values()]
    return {
        "simulated": True,
        "sim_fell": bool(report.fell),
        "sim_max_slip_mm": max(slips, default=0.0),
        "sim_seconds": float(report.wall_seconds),
    }


def _inject(fault: str) -> None:
    """A testing aid (docs/sweep.md, "Faults"): the failure a cell was asked to have."""
    if fault == "raise":
        raise RuntimeError("injected fault: the cell raised")
    if fault == "hang":
        while True:
            time.sleep(3600)
    if fault == "exit":
        os._exit(3)
    if fault == "segfault":
        import ctypes

        ctypes.string_at(0)
