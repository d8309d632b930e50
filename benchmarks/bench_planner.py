"""Crawl-planner benchmark: planning time per step, 1 m walk time, success rate and smallest
CoM margin over the terrain suite, per robot; and the region methods side by side.

Run:  .venv/bin/python benchmarks/bench_planner.py [--quick] [--check]
Prints markdown tables (the numbers quoted in docs/planner.md). ``--check`` also recomputes
the smallest margin of every frame in the exact region (tests/planner/crawl/frame_checks.py).
Timings are wall-clock medians on this machine; the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

# Time the compiled paths: wait for the kernels to compile rather than timing the numpy
# fallbacks that answer meanwhile (the first run after an install or a kernel change).
os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "planner" / "crawl"))

from _timing import StepClock  # noqa: E402

import robots  # noqa: E402
from planner.crawl import CrawlOptions, CrawlPlanner  # noqa: E402
from planner.terrain import terrain_from_spec  # noqa: E402

RISE = {"solo12": 0.04, "anymal": 0.08, "a1": 0.05}
STONE = {"solo12": (0.15, 0.05), "anymal": (0.25, 0.07), "a1": (0.18, 0.05)}
START = {"solo12": 0.3, "anymal": 0.5, "a1": 0.35}


def suite(robot: str) -> dict[str, str]:
    size, gap = STONE[robot]
    return {
        "flat": "flat",
        "slope +10": "slope:angle=10",
        "slope -10": "slope:angle=10,direction=180",
        "slope +20": "slope:angle=20",
        "slope -20": "slope:angle=20,direction=180",
        "stairs": f"stairs:rise={RISE[robot]},run=0.3,start={START[robot]}",
        "stones": f"stones:size={size},gap={gap},start={START[robot]}",
        "rough 3 cm": "rough:seed=1,amplitude=0.03,flat=0.3",
        "rough 6 cm": "rough:seed=2,amplitude=0.06,flat=0.3",
        "low-mu patch": "slope:angle=12,mu=0.8,patch=0.15,-1,0.4,1,0.18",
    }


def run_plan(robot, spec, goal, method="auto", check=False):
    """Plan a walk; per-step wall and CPU times (CPU: this process only, robust to a shared
    machine), total wall time, and optionally the independent margin recheck."""
    terrain = terrain_from_spec(spec)
    planner = CrawlPlanner(robot, terrain, CrawlOptions(region_method=method))
    clock = StepClock()
    planner.options.progress = clock
    t0 = time.perf_counter()
    clock.start()
    plan = planner.plan((0.0, 0.0), goal)
    seconds = time.perf_counter() - t0
    cpu, cpu_total = clock.steps, clock.total
    steps = [s.seconds for s in plan.steps]
    checked = None
    if check:
        from frame_checks import check_frames

        rep = check_frames(plan, robot, terrain, every=2)
        checked = rep.min_margin if rep.ok else float("nan")
    return plan, seconds, steps, checked, cpu, cpu_total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one robot, fewer terrains")
    ap.add_argument("--check", action="store_true", help="recompute margins in exact regions")
    args = ap.parse_args()
    names = ("solo12",) if args.quick else ("solo12", "anymal", "a1")

    # Warm up imports and caches (solvers load lazily).
    run_plan(robots.load("solo12"), "flat", (0.2, 0.0))

    print("## Speed: solo12, rough terrain (rough:seed=3,amplitude=0.04), 1 m walk\n")
    print(
        "| region method | median ms / step (wall) | median ms / step (CPU) | p90 ms / step "
        "(wall) | 1 m walk (s, wall) | 1 m walk (s, CPU) | steps | status |"
    )
    print("|---|---|---|---|---|---|---|---|")
    solo = robots.load("solo12")
    for method in ("auto", "polyhedral", "exact"):
        plan, sec, steps, _, cpu, cpu_total = run_plan(
            solo, "rough:seed=3,amplitude=0.04,flat=0.3", (1.0, 0.0), method
        )
        med = 1000 * statistics.median(steps) if steps else float("nan")
        p90 = 1000 * float(np.percentile(steps, 90)) if steps else float("nan")
        cmed = 1000 * statistics.median(cpu) if cpu else float("nan")
        print(
            f"| {method} | {med:.1f} | {cmed:.1f} | {p90:.1f} | {sec:.2f} | {cpu_total:.2f} "
            f"| {len(steps)} | {plan.status} |"
        )

    print("\n## Terrain suite (0.6 m walks, region method auto)\n")
    header = (
        "| robot | terrain | status | steps | median ms / step (wall) | median ms / step (CPU) "
        "| min margin (m) |"
    )
    if args.check:
        header += " min margin, exact recheck (m) |"
    print(header)
    print("|---" * (header.count("|") - 1) + "|")
    summary = []
    for name in names:
        robot = robots.load(name)
        ok = 0
        margins = []
        all_steps = []
        all_cpu: list[float] = []
        terrains = suite(name)
        if args.quick:
            terrains = dict(list(terrains.items())[::3])
        for tname, spec in terrains.items():
            plan, sec, steps, checked, cpu, _ = run_plan(robot, spec, (0.6, 0.0), check=args.check)
            all_cpu += cpu
            cmed = 1000 * statistics.median(cpu) if cpu else float("nan")
            ok += plan.status == "reached"
            mm = min((f.margin for f in plan.frames), default=float("nan"))
            margins.append(mm)
            all_steps += steps
            med = 1000 * statistics.median(steps) if steps else float("nan")
            row = (
                f"| {name} | {tname} | {plan.status} | {len(steps)} | {med:.1f} | {cmed:.1f} "
                f"| {mm:.4f} |"
            )
            if args.check:
                row += f" {checked:.4f} |"
            print(row)
        summary.append((name, ok, len(terrains), min(margins), robot, all_steps, all_cpu))
    print("\n## Per robot\n")
    print(
        "| robot | margin option (m) | success | min CoM margin (m) | median ms / step (wall) "
        "| median ms / step (CPU) |"
    )
    print("|---|---|---|---|---|---|")
    for name, ok, n, mm, robot, steps, cpu in summary:
        margin = CrawlPlanner(robot, terrain_from_spec("flat")).margin
        med = 1000 * statistics.median(steps) if steps else float("nan")
        cmed = 1000 * statistics.median(cpu) if cpu else float("nan")
        print(f"| {name} | {margin:.4f} | {ok}/{n} | {mm:.4f} | {med:.1f} | {cmed:.1f} |")


if __name__ == "__main__":
    main()
