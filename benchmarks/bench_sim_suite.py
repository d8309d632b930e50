"""Whole-robot simulation of the terrain suite: per robot and terrain, does the 0.6 m plan walk in
MuJoCo, and how well (slip, base tracking, landings, torque, real-time factor).

Run:  .venv/bin/python benchmarks/bench_sim_suite.py [--robots a1,go2] [--terrains up10,stones]
      [--cases a1:stones,go2:lowmu] [--jobs N] [--out table.md] [--json results.jsonl]
Prints a markdown table (the one README.md quotes) and, under it, each failure with its step and
foot or joint (tests/planner/sim/sim_suite.py says what fails). The real-time factor is simulated
seconds per CPU second of the simulating process (the machine may be shared; wall time would
mostly measure the other processes).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import robots  # noqa: E402
from planner.crawl import CrawlPlanner  # noqa: E402
from planner.terrain import terrain_from_spec  # noqa: E402
from tests.planner.sim.sim_suite import (  # noqa: E402
    GOAL,
    ROBOTS,
    TERRAINS,
    diagnostics,
    failures,
    suite,
)


def run_case(robot_name: str, terrain_name: str) -> dict[str, Any]:
    """Plan and simulate one case; a JSON-able row (no trajectory)."""
    from planner.sim.execute import simulate_plan

    spec = suite(robot_name)[terrain_name]
    robot = robots.load(robot_name)
    row: dict[str, Any] = {"robot": robot_name, "terrain": terrain_name, "spec": spec}
    plan = CrawlPlanner(robot, terrain_from_spec(spec)).plan([0.0, 0.0], GOAL)
    row.update(status=plan.status, reason=plan.reason, steps=len(plan.steps))
    if plan.status != "reached":
        return row
    c0 = time.process_time()
    report = simulate_plan(plan.to_dict())
    cpu = time.process_time() - c0
    d = report.to_dict()
    d.pop("trajectory")
    row.update(d)
    row["cpu_seconds"] = cpu
    row["rtf_cpu"] = report.sim_seconds / cpu if cpu > 0 else float("inf")
    row["failures"] = failures(report, len(plan.steps))
    row["diagnostics"] = diagnostics(report)
    row["summary"] = report.summary()
    return row


def table(rows: list[dict[str, Any]]) -> str:
    head = (
        "| robot | terrain | walks | max slip (mm) | base error max (cm) | attitude max (deg) "
        "| landing error max (mm) | worst torque / limit | RTF (CPU) |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        if r.get("status") != "reached":
            lines.append(
                f"| {r['robot']} | {r['terrain']} | plan failed: {r.get('reason')} |||||||"
            )
            continue
        worst = max(r["torque_use_max"].items(), key=lambda kv: kv[1])
        ok = "yes" if not r["failures"] else ("fell" if r["fell"] else "no")
        lines.append(
            f"| {r['robot']} | {r['terrain']} | {ok} | {max(r['max_slip_mm'].values()):.1f} | "
            f"{100 * r['base_error_max_m']:.1f} | {r['attitude_error_max_deg']:.1f} | "
            f"{1000 * r['landing_error_max_m']:.1f} | {100 * worst[1]:.0f} % ({worst[0]}) | "
            f"{r['rtf_cpu']:.2f} |"
        )
    return head + "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default=",".join(ROBOTS))
    ap.add_argument("--terrains", default=",".join(TERRAINS))
    ap.add_argument("--cases", help="robot:terrain,... instead of --robots x --terrains")
    ap.add_argument("--jobs", type=int, default=1, help="processes (one case each)")
    ap.add_argument("--out", help="also write the markdown here")
    ap.add_argument("--json", dest="json_out", help="append each row here as JSON lines")
    args = ap.parse_args()
    cases = [(r, t) for t in args.terrains.split(",") for r in args.robots.split(",")]
    if args.cases:
        cases = [(c.split(":")[0], c.split(":")[1]) for c in args.cases.split(",")]
    rows: list[dict[str, Any]] = []
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(run_case, r, t) for r, t in cases]
        for fut in as_completed(futures):
            row = fut.result()
            rows.append(row)
            print(f"{row['robot']} {row['terrain']}: {row.get('summary', row.get('reason'))}")
            if args.json_out:
                with open(args.json_out, "a", encoding="utf-8") as fh:
                    fh.write(json.dumps(row) + "\n")
    order = {c: i for i, c in enumerate(cases)}
    rows.sort(key=lambda r: order[(r["robot"], r["terrain"])])
    text = table(rows)
    bad = [r for r in rows if r.get("failures")]
    if bad:
        text += "\nFailures:\n\n" + "".join(
            f"- {r['robot']} {r['terrain']}: {'; '.join(r['failures'] + r['diagnostics'])}\n"
            for r in bad
        )
    cpu = sum(r.get("cpu_seconds", 0.0) for r in rows)
    text += f"\nTotal simulation CPU time: {cpu:.0f} s for {len(rows)} cases.\n"
    print("\n" + text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
