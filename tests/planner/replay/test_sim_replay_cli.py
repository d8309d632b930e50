"""`crawlstance simulate PLAN --html` end to end with a real (short) MuJoCo run: the page
holds the simulated robot, the translucent planned one and the timeline, recomputed from the
report's trajectory (no browser: embedded commands)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from replay_support import animation_clips, decode_commands, peer_placements, pose_errors

import robots
from planner.cli import main
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.replay.keyframes import ANGLE_TOLERANCE_DEG, POSITION_TOLERANCE
from planner.terrain import terrain_from_spec

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def short_plan(tmp_path_factory):
    """The first 0.4 s (one body shift) of a solo12 plan on flat ground."""
    robot = robots.load("solo12")
    plan = CrawlPlanner(robot, terrain_from_spec("flat"), CrawlOptions(max_steps=1)).plan(
        (0.0, 0.0), (0.3, 0.0)
    )
    d = plan.to_dict()
    d["frames"] = d["frames"][:11]
    d["steps"] = []
    path = tmp_path_factory.mktemp("plan") / "plan.json"
    path.write_text(json.dumps(d))
    return path, d


def test_simulate_writes_the_replay_of_the_run(short_plan, tmp_path, capsys):
    plan_path, plan = short_plan
    html, report_path = tmp_path / "sim.html", tmp_path / "report.json"
    args = ["simulate", str(plan_path), "--html", str(html), "--json", str(report_path)]
    code = main([*args, "--settle", "0.1", "--no-progress"])
    report = json.loads(report_path.read_text())
    assert code == (1 if report["fell"] else 0)
    assert "replay:" in capsys.readouterr().out
    assert html.stat().st_size <= 5e6
    clips = animation_clips(decode_commands(html))
    traj = report["trajectory"]
    times = np.array([e["t"] for e in traj])
    # The solid robot is the simulated one: its parts follow the report's q.
    sim = peer_placements("solo12", [e["q"] for e in traj])
    err_p, err_deg = pose_errors(clips, "/meshcat/crawlstance/robot", times, sim)
    assert err_p <= POSITION_TOLERANCE + 1e-6 and err_deg <= ANGLE_TOLERANCE_DEG + 1e-4
    # The translucent one is the plan.
    ft = np.array([f["t"] for f in plan["frames"]])
    planned = peer_placements("solo12", [f["q"] for f in plan["frames"]])
    err_p, err_deg = pose_errors(clips, "/meshcat/crawlstance/planned", ft, planned)
    assert err_p <= POSITION_TOLERANCE + 1e-6 and err_deg <= ANGLE_TOLERANCE_DEG + 1e-4
    # The timeline's base error: |simulated - planned base| at each sample (plan linearly
    # interpolated), recomputed here.
    text = html.read_text(encoding="utf-8")
    m = re.search(r'id="crawlstance-chart-data" type="application/json">(.*?)</script>', text)
    assert m
    chart = json.loads(m.group(1).replace("<\\/", "</"))
    base = next(s for s in chart["series"] if s["label"] == "base error")["values"]
    fq = np.array([f["q"] for f in plan["frames"]])
    want = [
        1e3
        * np.linalg.norm(np.array(e["q"][:3]) - [np.interp(e["t"], ft, fq[:, k]) for k in range(3)])
        for e in traj
    ]
    assert np.abs(np.array(base) - want).max() <= 0.006
