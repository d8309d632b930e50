"""Every script in examples/ runs as a new user would run it (plan_crawl.py: tests/planner)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str, *args: str) -> str:
    res = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script), *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_stance_regions(tmp_path):
    out = _run("stance_regions.py", "--out", str(tmp_path))
    # The stance is public stance ii: its reference exact area (independent SOCP) is 0.0295962.
    area = float(out.split("area ")[1].split(" m^2")[0])
    assert abs(area - 0.0295962) <= 0.0295962 * 2e-3
    assert "triangle centroid: feasible False" in out  # the triangle is the wrong answer here
    assert (tmp_path / "regions.png").stat().st_size > 10_000


def test_check_standing(tmp_path):
    out = _run("check_standing.py", "--out", str(tmp_path))
    assert ": FEASIBLE" in out and "with RH lifted: feasible" in out
    html = (tmp_path / "scene.html").read_text()
    assert "<script" in html and "http://" not in html.split("<script", 1)[0]
    assert np.isfinite(float(out.split("margin ")[1].split(" mm")[0]))
