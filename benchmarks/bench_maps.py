"""Walks over height maps like the public perceptive-locomotion maps of issue #12: a step,
hurdles, gaps and stepping stones as grey-scale-style height maps at 4 cm cells, built here
(no copy of those PNGs), for solo12, anymal, a1 and go2; 16 walks of 1.2 m.

Run:  .venv/bin/python benchmarks/bench_maps.py [--robots a1,go2] [--maps step,gaps]
      [--budget 120] [--json out.json] [--table a.json b.json ...]
Prints a markdown table (benchmarks/maps.md): robot x map -> status, steps, CPU ms per step
(median), for failures the step it stopped at and the reason's first 100 characters; every
reached plan is checked frame by frame independently (tests/planner/crawl/frame_checks.py).

Maps are built for a reference leg of ``REF_LEG`` m (a1's) and scaled per robot by
``s = leg length / REF_LEG`` (the planner's hip-to-foot length, leg straight): the step's
rise, the hurdles' height, width and spacing, the trenches' widths and spacing and the stones'
sides and gaps; lengths are then rounded to whole 4 cm cells (at least one). The trenches'
and stone gaps' depth (0.30 m) is not scaled: it only has to be deeper than a foot may
reach down (the search's gap depth is 0.25 leg lengths, 0.14 m for anymal). Each map starts
``LEAD`` m ahead of the standing robot's front feet, on flat ground.

Each walk: ``CrawlPlanner(robot, terrain, CrawlOptions(cpu_budget=...)).plan((0, 0), (1.2, 0))``
with the planner's defaults otherwise (leg collisions, timed shifts); a CPU interval timer
(SIGPROF) also stops a single step that runs over the budget by more than ``GRACE`` s.
CPU time is ``time.process_time`` (robust to a shared machine).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")

ROOT = Path(__file__).resolve().parents[1]
if not any(Path(x or ".").resolve() == ROOT for x in sys.path):  # PYTHONPATH may name another tree
    try:
        import planner  # noqa: F401
    except ImportError:
        sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "planner" / "crawl"))

from _timing import StepClock  # noqa: E402
from frame_checks import check_frames  # noqa: E402

import robots  # noqa: E402
from planner.crawl import CrawlOptions, CrawlPlanner  # noqa: E402
from planner.crawl.kinematics import CrawlKinematics  # noqa: E402
from planner.terrain import terrain_from_spec  # noqa: E402

ROBOTS = ("solo12", "anymal", "a1", "go2")
MAPS = ("step", "hurdles", "gaps", "stones")
RES = 0.04  #: m, map cells
REF_LEG = 0.40  #: m, the leg length the map sizes below are given for (a1's)
GOAL = (1.2, 0.0)  #: m, the walk's goal (start at the origin)
LEAD = 0.10  #: m, flat ground between the standing front feet and the map's first feature
X_RANGE = (-0.8, 2.6)  #: m, map extent
Y_RANGE = (-0.8, 0.8)
STEP_RISE = 0.10  #: m
HURDLE = (0.08, 0.06, 0.40, 3)  #: width, height, spacing (m), count
TRENCHES = ((0.08, 0.10, 0.12), 0.40, 0.30)  #: widths, spacing, depth (m)
STONES = (0.18, 0.07, 0.30, 5)  #: side, gap, depth (m), rows of stones along the path
GRACE = 30.0  #: s CPU beyond the budget before the interval timer stops a step


def cells(length: float) -> int:
    """``length`` (m) in whole cells, at least one."""
    return max(1, int(np.rint(length / RES)))


def build_map(kind: str, scale: float, x0: float) -> tuple[np.ndarray, np.ndarray, str]:
    """Heights (ny, nx) at 4 cm cells, the x of the cell centres and a description of the
    feature's scaled sizes. The first feature's rim lies at the cell border nearest ``x0``."""
    xs = X_RANGE[0] + RES * np.arange(round((X_RANGE[1] - X_RANGE[0]) / RES) + 1)
    ys = Y_RANGE[0] + RES * np.arange(round((Y_RANGE[1] - Y_RANGE[0]) / RES) + 1)
    i0 = int(np.ceil((x0 - xs[0]) / RES))  # first cell of the feature
    ix = np.arange(len(xs))
    row = np.zeros(len(xs))
    if kind == "step":
        rise = STEP_RISE * scale
        row[ix >= i0] = rise
        what = f"rise {100 * rise:.1f} cm"
    elif kind == "hurdles":
        width, height, spacing, count = HURDLE
        w, p, h = cells(width * scale), cells(spacing * scale), height * scale
        for k in range(count):
            row[(ix >= i0 + k * p) & (ix < i0 + k * p + w)] = h
        what = f"{count} bars {4 * w} cm wide, {100 * h:.1f} cm tall, {4 * p} cm apart"
    elif kind == "gaps":
        widths, spacing, depth = TRENCHES
        p = cells(spacing * scale)
        ws = [cells(w * scale) for w in widths]
        for k, w in enumerate(ws):
            row[(ix >= i0 + k * p) & (ix < i0 + k * p + w)] = -depth
        what = f"{len(ws)} trenches {'/'.join(str(4 * w) for w in ws)} cm wide, {4 * p} cm apart"
    elif kind == "stones":
        side, gap, depth, rows = STONES
        a, g = cells(side * scale), cells(gap * scale)
        iy = np.arange(len(ys))
        j0 = int(np.rint(-ys[0] / RES)) - a // 2  # a row of stones about y = 0
        grid_x, grid_y = np.meshgrid(ix, iy)
        field = (grid_x >= i0) & (grid_x < i0 + rows * (a + g))
        on = ((grid_x - i0) % (a + g) < a) & ((grid_y - j0) % (a + g) < a)
        heights = np.where(field & ~on, -depth, 0.0)
        what = f"{rows} rows of stones {4 * a} cm square, {4 * g} cm gaps"
        return heights, xs, what + f", from x={xs[i0] - RES / 2:.2f}"
    else:
        raise ValueError(f"map kind: {kind!r}")
    return np.tile(row, (len(ys), 1)), xs, what + f", from x={xs[i0] - RES / 2:.2f}"


class _OverBudget(Exception):
    pass


def _stop(_signum, _frame):
    raise _OverBudget


def walk(robot_name: str, kind: str, budget: float, folder: Path) -> dict:
    """Plan one walk on ``kind``'s map for ``robot_name``; its row of the table."""
    robot = robots.load(robot_name)
    kin = CrawlKinematics(robot)
    scale = kin.leg_length / REF_LEG
    front = max(p[0] for p in kin.centres(robot.q_standing, tuple(robot.chains)).values())
    heights, xs, what = build_map(kind, scale, float(front) + LEAD)
    path = folder / f"{robot_name}_{kind}.npz"
    np.savez(path, heights=heights, resolution=RES, origin=[xs[0], Y_RANGE[0]])
    terrain = terrain_from_spec(f"heightmap:path={path}")
    planner = CrawlPlanner(robot, terrain, CrawlOptions(cpu_budget=budget))
    clock = StepClock()
    planner.options.progress = clock
    row = {"robot": robot_name, "map": kind, "scale": scale, "what": what}
    old = signal.signal(signal.SIGPROF, _stop)
    signal.setitimer(signal.ITIMER_PROF, budget + GRACE)
    clock.start()
    try:
        plan = planner.plan((0.0, 0.0), GOAL)
    except _OverBudget:
        row.update(
            status="stopped", steps=len(clock.steps), reason=f"over {budget + GRACE:.0f} s CPU"
        )
        plan = None
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, old)
    row["cpu_total"] = clock.total
    row["cpu"] = clock.steps
    if plan is not None:
        row.update(status=plan.status, steps=len(plan.steps), reason=plan.reason or "")
        row["x_end"] = float(np.mean([f.com[0] for f in plan.frames[-1:]])) if plan.frames else 0
        stats = plan.extra.get("stats", {})
        # the body (base) from the goal pose (m, deg) and the feet's centre from theirs (m)
        row["pose_error"] = stats.get("goal_position_error")
        row["yaw_error_deg"] = stats.get("goal_yaw_error_deg")
        row["feet_error"] = stats.get("distance_to_goal")
        if plan.status == "reached":
            c1 = time.process_time()
            report = check_frames(plan, robot, terrain, every=3)
            row["check_cpu"] = time.process_time() - c1
            row["check"] = "ok" if report.ok else f"{len(report.violations)} violations"
            if not report.ok:
                row["reason"] = "; ".join(report.violations[:2])
    return row


def heightmap_cost(names: list[str], folder: Path) -> None:
    """CPU ms per step (median) of the 1.2 m walk on ``flat`` and on an all-zero height map
    at 4 cm cells, alternately twice in this process: what a height map alone costs."""
    heights, xs, _ = build_map("step", 0.0, 0.0)  # a rise of 0: flat
    path = folder / "zero.npz"
    np.savez(path, heights=heights, resolution=RES, origin=[xs[0], Y_RANGE[0]])
    print("| robot | terrain | status | steps | CPU ms / step (median) |\n|---|---|---|---|---|")
    for name in names:
        for spec in ("flat", f"heightmap:path={path}") * 2:
            planner = CrawlPlanner(robots.load(name), terrain_from_spec(spec), CrawlOptions())
            clock = StepClock()
            planner.options.progress = clock
            clock.start()
            plan = planner.plan((0.0, 0.0), GOAL)
            kind = spec.split(":")[0]
            med = 1000 * statistics.median(clock.steps)
            print(f"| {name} | {kind} | {plan.status} | {len(plan.steps)} | {med:.1f} |")


def table(rows: list[dict]) -> str:
    """The markdown table of ``rows``."""
    out = [
        "| robot | map (scaled) | status | steps | CPU ms / step (median) | walk CPU s "
        "| frame check | stopped at step: reason (first 100 characters) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        med = f"{1000 * statistics.median(r['cpu']):.1f}" if r["cpu"] else "-"
        why = "" if r["status"] == "reached" and r.get("check") == "ok" else r.get("reason", "")
        if why:
            why = f"after {r['steps']} steps: {why[:100]}".replace("|", "/")
        out.append(
            f"| {r['robot']} (s={r['scale']:.2f}) | {r['map']}: {r['what']} | {r['status']} "
            f"| {r['steps']} | {med} | {r['cpu_total']:.1f} | {r.get('check', '-')} | {why} |"
        )
    reached = sum(r["status"] == "reached" and r.get("check") == "ok" for r in rows)
    allcpu = [c for r in rows for c in r["cpu"]]
    med = f"{1000 * statistics.median(allcpu):.1f}" if allcpu else "-"
    out.append(f"\n{reached} of {len(rows)} walks reached the goal and passed the frame checks; ")
    out[-1] += f"median CPU ms per step over all {len(allcpu)} steps: {med}."
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default=",".join(ROBOTS))
    ap.add_argument("--maps", default=",".join(MAPS))
    ap.add_argument("--budget", type=float, default=120.0, help="CPU s per walk")
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--table", nargs="+", help="print the table of these JSON files only")
    ap.add_argument(
        "--heightmap-cost", action="store_true", help="flat against an all-zero height map only"
    )
    args = ap.parse_args()
    if args.heightmap_cost:
        with tempfile.TemporaryDirectory() as folder:
            heightmap_cost(args.robots.split(","), Path(folder))
        return
    if args.table:
        rows = [r for p in args.table for r in json.loads(Path(p).read_text())]
        print(table(rows))
        return
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name in args.robots.split(","):
            for kind in args.maps.split(","):
                row = walk(name, kind, args.budget, Path(folder))
                rows.append(row)
                print(
                    f"{name} {kind}: {row['status']} {row['steps']} steps, "
                    f"{row['cpu_total']:.1f} s CPU {row.get('check', '')} "
                    f"{row.get('reason', '')[:100]}",
                    file=sys.stderr,
                    flush=True,
                )
                if args.json:
                    Path(args.json).write_text(json.dumps(rows, indent=1))
    print(table(rows))


if __name__ == "__main__":
    main()
