"""``python -m planner.warm`` (the set-up's compile step for the planner's kernels): it plans
its three short walks (stairs, rough ground, a height map) to the goal and leaves the compiled
kernels loadable."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_planner_warm_runs_its_walks_and_exits_zero() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "planner.warm"], cwd=ROOT, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr
    ready = [line for line in out.stdout.splitlines() if line.startswith("ready: ")]
    assert len(ready) == 3 and all(": reached, " in line for line in ready), out.stdout
    from planner.crawl.kinematics import ik_kernels

    assert ik_kernels() is not None  # the compiled IK loads in this process too
