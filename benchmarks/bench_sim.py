"""Whole-robot simulation speed: real-time factor per robot and solver, before against after.

For each robot the first ``--seconds`` of a 1 m flat-ground crawl plan are executed in MuJoCo
(``planner.sim.execute.simulate_plan``, the whole-body QP controller) with OSQP and with
quadprog, by two code trees in one run: this one ("after") and ``--baseline`` ("before", a git
revision exported to a temporary directory), each in its own worker process, one after the
other. The real-time factor is simulated seconds over the worker's **process CPU seconds** of
the whole ``simulate_plan`` call (model build, reference tabulation, control loop; the numba
kernels are compiled by a warm-up run first), so that other processes on a shared machine do not
distort it; ``ms/step`` is the CPU time per 1 ms control step. Tracking columns (slip, base
error, landing error, QP failures) show that the speed did not cost control. Prints a markdown
table.

    .venv/bin/python benchmarks/bench_sim.py [--robots a1,solo12] [--seconds 3] [--baseline REV]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
#: The "before" tree: the controller and loop before the loop's bookkeeping was batched.
BASELINE = "689c57c"
ROBOTS = ("a1", "solo12", "go2", "anymal", "hyq")
SOLVERS = ("osqp", "quadprog")


def _export(rev: str) -> Path:
    """The tree of ``rev`` in a temporary directory."""
    tmp = Path(tempfile.mkdtemp(prefix="bench-sim-"))
    blob = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev, "planner", "robots", "stability", "benchmarks"],
        check=True,
        capture_output=True,
    ).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(tmp, filter="data")
    return tmp


def worker(plan_files: list[str]) -> None:
    """Run every plan and solver in this process's tree; one JSON line each on stdout."""
    from planner.sim.execute import simulate_plan
    from stability.io import read_json

    warm = False
    for path in plan_files:
        plan = read_json(path, "plan")
        if not warm:  # compile the kernels outside the measurement
            for solver in SOLVERS:
                simulate_plan({**plan, "frames": plan["frames"][:8]}, solver=solver, settle=0.05)
            warm = True
        for solver in SOLVERS:
            cpu0 = time.process_time()
            rep = simulate_plan(plan, solver=solver)
            cpu = time.process_time() - cpu0
            steps = round(rep.sim_seconds / 1e-3)
            row = {
                "robot": plan["robot"],
                "solver": solver,
                "rtf": rep.sim_seconds / cpu,
                "ms": 1e3 * cpu / steps,
                "slip": max(rep.max_slip_mm.values()),
                "base": 100 * rep.base_error_max_m,
                "land": 100 * rep.landing_error_max_m,
                "fails": rep.qp_failures,
                "fell": rep.fell,
            }
            print(json.dumps(row), flush=True)


def _plans(robot_names: list[str], seconds: float) -> list[str]:
    """The first ``seconds`` of each robot's 1 m flat plan, as JSON files (planned once, by
    this tree, so that both trees execute the same plans)."""
    import robots
    from planner.crawl import CrawlOptions, CrawlPlanner
    from planner.terrain import terrain_from_spec

    tmp = Path(tempfile.mkdtemp(prefix="bench-sim-plans-"))
    files = []
    for name in robot_names:
        planner = CrawlPlanner(robots.load(name), terrain_from_spec("flat"), CrawlOptions())
        plan = planner.plan(start=(0.0, 0.0), goal=(1.0, 0.0)).to_dict()
        plan["frames"] = [f for f in plan["frames"] if f["t"] <= seconds]
        path = tmp / f"{name}.json"
        path.write_text(json.dumps(plan))
        files.append(str(path))
    return files


def _run_tree(tree: Path, plan_files: list[str]) -> list[dict[str, Any]]:
    env = dict(os.environ, PYTHONPATH=str(tree), CRAWLSTANCE_NUMBA="sync")
    # This file's worker, run in ``tree`` (its PYTHONPATH) with this file's code.
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", *plan_files]
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--robots", default=",".join(ROBOTS))
    p.add_argument("--seconds", type=float, default=3.0, help="the plan's first seconds")
    p.add_argument("--baseline", default=BASELINE, help="git revision of the 'before' tree")
    p.add_argument("--no-old", action="store_true", help="only this tree")
    p.add_argument("--worker", nargs="+", default=None, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.worker is not None:
        worker(args.worker)
        return 0
    names = args.robots.split(",")
    plan_files = _plans(names, args.seconds)
    trees = [("after", ROOT)]
    if not args.no_old:
        trees.insert(0, (f"before ({args.baseline})", _export(args.baseline)))
    rows = {label: _run_tree(tree, plan_files) for label, tree in trees}
    print(
        "| robot | solver | version | RTF (CPU) | ms/step | slip mm | base cm | landing cm "
        "| QP failures | fell |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        for solver in SOLVERS:
            for label, _ in trees:
                for r in rows[label]:
                    if r["robot"] == name and r["solver"] == solver:
                        print(
                            f"| {name} | {solver} | {label} | {r['rtf']:.2f} | {r['ms']:.2f} "
                            f"| {r['slip']:.1f} | {r['base']:.2f} | {r['land']:.2f} "
                            f"| {r['fails']} | {r['fell']} |"
                        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
