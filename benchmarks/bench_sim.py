"""Whole-robot simulation speed: real-time factor per robot and controller, old against new.

For each robot a 1 m flat-ground crawl plan is executed in MuJoCo (``planner.sim.execute``) under:
the whole-body QP controller with OSQP and with quadprog (the current ``planner.sim.wbc``), the
first version of that controller (``--baseline`` commit: its ``wbc.py``, ``qp.py`` and
``reference.py`` loaded from git, side by side in this process) with both solvers, and the
joint-PD baseline. The real-time factor is simulated seconds over **process CPU seconds** of
the whole run (reference tabulation, model build, control loop), so that other processes on a
shared machine do not distort it; ``ms/step`` is the CPU time per 1 ms control step. Tracking
columns (slip, base error, landing error, QP failures) show that the speed did not cost control.
Prints a markdown table.

    .venv/bin/python benchmarks/bench_sim.py [--robots a1,solo12] [--seconds 4] [--baseline REV]
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
#: The commit whose controller is the "old" column: the first world-frame QP (dense, 30
#: variables with every foot's force, 54 rows, matrices built in numpy each step).
BASELINE = "5cfcad3"
ROBOTS = ("a1", "solo12", "go2", "anymal", "hyq")


def _old_modules(rev: str) -> tuple[ModuleType, ModuleType]:
    """The baseline's ``wbc`` and ``reference`` modules, loaded from git under private names."""
    tmp = Path(tempfile.mkdtemp(prefix="bench-sim-"))
    mods: dict[str, ModuleType] = {}
    for name in ("qp", "reference", "wbc"):
        src = subprocess.run(
            ["git", "-C", str(ROOT), "show", f"{rev}:planner/sim/{name}.py"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        src = src.replace("from planner.sim.qp import", "from _bench_old_qp import")
        src = src.replace("from planner.sim.reference import", "from _bench_old_reference import")
        path = tmp / f"_bench_old_{name}.py"
        path.write_text(src)
        spec = importlib.util.spec_from_file_location(f"_bench_old_{name}", path)
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = mod
        spec.loader.exec_module(mod)
        mods[name] = mod
    return mods["wbc"], mods["reference"]


def _run(plan: dict[str, Any], controller: str, solver: str, old: Any) -> dict[str, Any]:
    import planner.sim.execute as ex

    saved = ex.WholeBodyController, ex.Reference
    if old is not None:
        ex.WholeBodyController, ex.Reference = old[0].WholeBodyController, old[1].Reference
    try:
        cpu0 = time.process_time()
        rep = ex.simulate_plan(plan, controller=controller, solver=solver)
        cpu = time.process_time() - cpu0
    finally:
        ex.WholeBodyController, ex.Reference = saved
    steps = round(rep.sim_seconds / 1e-3)
    return {
        "rtf": rep.sim_seconds / cpu,
        "ms": 1e3 * cpu / steps,
        "slip": max(rep.max_slip_mm.values()),
        "base": 100 * rep.base_error_max_m,
        "land": 100 * rep.landing_error_max_m,
        "fails": rep.qp_failures,
        "fell": rep.fell,
    }


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--robots", default=",".join(ROBOTS))
    p.add_argument("--seconds", type=float, default=None, help="only the plan's first seconds")
    p.add_argument("--baseline", default=BASELINE, help="git revision of the old controller")
    p.add_argument("--no-old", action="store_true", help="skip the baseline controller")
    args = p.parse_args()

    import robots
    from planner.crawl import CrawlOptions, CrawlPlanner
    from planner.terrain import terrain_from_spec

    old = None if args.no_old else _old_modules(args.baseline)
    configs: list[tuple[str, str, str, Any]] = [
        ("new", "wbc", "quadprog", None),
        ("new", "wbc", "osqp", None),
    ]
    if old is not None:
        configs += [("old", "wbc", "quadprog", old), ("old", "wbc", "osqp", old)]
    configs.append(("-", "pd", "osqp", None))
    print(
        "| robot | controller | version | solver | RTF (CPU) | ms/step | slip mm | base cm "
        "| landing cm | QP failures | fell |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.robots.split(","):
        planner = CrawlPlanner(robots.load(name), terrain_from_spec("flat"), CrawlOptions())
        plan = planner.plan(start=(0.0, 0.0), goal=(1.0, 0.0)).to_dict()
        if args.seconds is not None:
            plan["frames"] = [f for f in plan["frames"] if f["t"] <= args.seconds]
        for version, controller, solver, mods in configs:
            r = _run(plan, controller, solver, mods)
            print(
                f"| {name} | {controller} | {version} | {solver if controller == 'wbc' else '-'} "
                f"| {r['rtf']:.2f} | {r['ms']:.2f} | {r['slip']:.1f} | {r['base']:.2f} "
                f"| {r['land']:.2f} | {r['fails']} | {r['fell']} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
