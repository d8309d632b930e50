"""Crawl-step speed: CPU ms per step (median, p90) per robot and terrain, and a fingerprint of
each plan (its footholds) so that two code versions can be compared on the same walks.

Run:  .venv/bin/python benchmarks/bench_step_speed.py [--robots solo12,a1] [--terrains flat]
      [--json out.json] [--profile out.prof]
``--compare A.json B.json`` prints the two runs side by side (and whether the plans agree).
CPU time (``time.process_time``) per step: each step's planning, its frames and the state
update (the planner's progress callback fires once a step), robust to a shared machine.
"""

from __future__ import annotations

import argparse
import hashlib
import json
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
if not any(Path(x or ".").resolve() == ROOT for x in sys.path):  # PYTHONPATH may name another tree
    try:
        import planner  # noqa: F401
    except ImportError:
        sys.path.insert(0, str(ROOT))

from _timing import StepClock  # noqa: E402

import robots  # noqa: E402
from planner.crawl import CrawlOptions, CrawlPlanner  # noqa: E402
from planner.terrain import terrain_from_spec  # noqa: E402

ROBOTS = ("solo12", "anymal", "a1", "go2")
RISE = {"solo12": 0.04, "anymal": 0.08, "a1": 0.05, "go2": 0.05}
STONE = {"solo12": (0.15, 0.05), "anymal": (0.25, 0.07), "a1": (0.18, 0.05), "go2": (0.18, 0.05)}
START = {"solo12": 0.3, "anymal": 0.5, "a1": 0.35, "go2": 0.35}


def terrains(robot: str) -> dict[str, str]:
    """The benchmark terrains of ``robot`` (name -> spec)."""
    size, gap = STONE[robot]
    return {
        "flat": "flat",
        "slope +12": "slope:angle=12",
        "slope -10": "slope:angle=10,direction=180",
        "cross 14": "slope:angle=14,direction=90",
        "stairs": f"stairs:rise={RISE[robot]},run=0.3,start={START[robot]}",
        "rough 4 cm": "rough:seed=3,amplitude=0.04,flat=0.3",
        "stones": f"stones:size={size},gap={gap},start={START[robot]}",
    }


def run(robot_name: str, spec: str, goal: tuple[float, float]) -> dict:
    """Plan one walk; CPU seconds per step and the plan's fingerprint."""
    robot = robots.load(robot_name)
    planner = CrawlPlanner(robot, terrain_from_spec(spec), CrawlOptions())
    clock = StepClock()
    planner.options.progress = clock
    clock.start()
    plan = planner.plan((0.0, 0.0), goal)
    cpu, total = clock.steps, clock.total
    feet = np.round(np.array([s.foothold for s in plan.steps]).reshape(-1), 4)
    qs = np.round(np.array([f.q for f in plan.frames]).reshape(-1), 4)
    return {
        "robot": robot_name,
        "spec": spec,
        "status": plan.status,
        "steps": len(plan.steps),
        "frames": len(plan.frames),
        "cpu": cpu,
        "total": total,
        "feet": hashlib.sha1((feet + 0.0).tobytes()).hexdigest()[:10],
        "frames_hash": hashlib.sha1((qs + 0.0).tobytes()).hexdigest()[:10],
        "legs": "".join(s.leg[0] + s.leg[1] for s in plan.steps),
        "min_margin": min((f.margin for f in plan.frames), default=float("nan")),
        "footholds": [list(map(float, s.foothold)) for s in plan.steps],
    }


def stats(cpu: list[float]) -> tuple[float, float]:
    """Median and p90 (ms)."""
    if not cpu:
        return float("nan"), float("nan")
    return 1000 * statistics.median(cpu), 1000 * float(np.percentile(cpu, 90))


def compare(a_path: str, b_path: str) -> None:
    """Two runs side by side."""
    a = {(r["robot"], r["spec"]): r for r in json.loads(Path(a_path).read_text())}
    b = {(r["robot"], r["spec"]): r for r in json.loads(Path(b_path).read_text())}
    print(
        "| robot | terrain | status A/B | steps A/B | median ms A | median ms B | p90 ms A "
        "| p90 ms B | same footholds | same frames |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    all_a: list[float] = []
    all_b: list[float] = []
    for key, ra in a.items():
        rb = b.get(key)
        if rb is None:
            continue
        ma, pa = stats(ra["cpu"])
        mb, pb = stats(rb["cpu"])
        all_a += ra["cpu"]
        all_b += rb["cpu"]
        print(
            f"| {key[0]} | {ra.get('name', key[1])} | {ra['status']}/{rb['status']} | "
            f"{ra['steps']}/{rb['steps']} | {ma:.1f} | {mb:.1f} | {pa:.1f} | {pb:.1f} | "
            f"{ra['feet'] == rb['feet']} | {ra['frames_hash'] == rb['frames_hash']} |"
        )
    ma, pa = stats(all_a)
    mb, pb = stats(all_b)
    print(f"| all | all | | | {ma:.1f} | {mb:.1f} | {pa:.1f} | {pb:.1f} | | |")
    if all_a and all_b:
        print(
            f"\nsteps {len(all_a)}/{len(all_b)}: median B/A {mb / ma:.2f}, p90 B/A {pb / pa:.2f}, "
            f"total CPU {sum(all_a):.1f} -> {sum(all_b):.1f} s ({sum(all_b) / sum(all_a):.2f})"
        )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default=",".join(ROBOTS))
    p.add_argument("--terrains", default="", help="comma-separated names (default all)")
    p.add_argument("--goal", type=float, default=0.8, help="m ahead")
    p.add_argument("--json", default="", help="write the runs here")
    p.add_argument("--profile", default="", help="write a cProfile of the walks here")
    p.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two --json files")
    args = p.parse_args(argv)
    if args.compare:
        compare(*args.compare)
        return 0
    names = [r for r in args.robots.split(",") if r]
    wanted = [t for t in args.terrains.split(",") if t]
    for name in names:  # first-call costs (kernels, caches) out of the numbers
        run(name, "flat", (0.2, 0.0))
    prof = None
    if args.profile:
        import cProfile

        prof = cProfile.Profile(time.process_time)
    rows = []
    for name in names:
        for tname, spec in terrains(name).items():
            if wanted and tname not in wanted:
                continue
            if prof is not None:
                prof.enable()
            r = run(name, spec, (args.goal, 0.0))
            if prof is not None:
                prof.disable()
            r["name"] = tname
            rows.append(r)
            med, p90 = stats(r["cpu"])
            print(
                f"| {name} | {tname} | {r['status']} | {r['steps']} | {med:.1f} | {p90:.1f} "
                f"| {r['feet']} | {r['frames_hash']} |",
                flush=True,
            )
    allc = [c for r in rows for c in r["cpu"]]
    med, p90 = stats(allc)
    print(f"| all | all | | {sum(r['steps'] for r in rows)} | {med:.1f} | {p90:.1f} | | |")
    if args.json:
        Path(args.json).write_text(json.dumps(rows))
    if prof is not None:
        prof.dump_stats(args.profile)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
