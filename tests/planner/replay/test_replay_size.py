"""A 30-step plan's replays (planned and simulated) stay at most 5 MB, and the key-framed
animation still shows every frame: the written keys, interpolated as the viewer does (linear
positions, slerp rotations; here scipy's Slerp), reproduce every robot part's placement at
every original frame time within 0.5 mm and 0.2 degrees. The truth is recomputed from q with
example-robot-data's own visual model through Pinocchio's updateGeometryPlacements."""

from __future__ import annotations

import numpy as np
import pytest
from replay_support import (
    animation_clips,
    decode_commands,
    linear_at,
    peer_placements,
    pose_errors,
    track_keys,
)

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.replay import replay_plan_html, replay_simulation_html
from planner.replay.keyframes import ANGLE_TOLERANCE_DEG, POSITION_TOLERANCE
from planner.terrain import terrain_from_spec

MAX_BYTES = 5_000_000
STEPS = 30
TERRAIN = "rough:seed=3,amplitude=0.04,wavelength=0.5,flat=0.25"  # the demo's
#: float32 in the page: 1e-7 m at a metre, about 1e-5 degrees.
FLOAT32_M, FLOAT32_DEG = 1e-6, 1e-4


@pytest.fixture(scope="module")
def plan30():
    robot = robots.load("solo12")
    planner = CrawlPlanner(robot, terrain_from_spec(TERRAIN), CrawlOptions(max_steps=STEPS))
    plan = planner.plan((0.0, 0.0), (3.0, 0.0))
    assert len(plan.steps) == STEPS, (plan.status, plan.reason)
    return plan


def test_plan_replay_of_30_steps_is_small_and_shows_every_frame(plan30, tmp_path):
    path = replay_plan_html(plan30, tmp_path / "plan.html")
    size = path.stat().st_size
    assert size <= MAX_BYTES, f"{size / 1e6:.2f} MB"
    clips = animation_clips(decode_commands(path))
    times = np.array([f.t for f in plan30.frames])
    want = peer_placements("solo12", [f.q for f in plan30.frames])
    err_p, err_deg = pose_errors(clips, "/meshcat/crawlstance/robot", times, want)
    assert err_p <= POSITION_TOLERANCE + FLOAT32_M, f"{err_p * 1e3:.3f} mm"
    assert err_deg <= ANGLE_TOLERANCE_DEG + FLOAT32_DEG, f"{err_deg:.3f} deg"
    # The CoM marker: the robot's CoM at each frame's q (Pinocchio, through robots).
    robot = robots.load("solo12")
    kt, kv = track_keys(clips["/meshcat/crawlstance/com"], "position")
    com = np.array([robot.com(f.q) for f in plan30.frames])
    assert np.linalg.norm(linear_at(kt, kv, times) - com, axis=1).max() <= (
        POSITION_TOLERANCE + FLOAT32_M
    )
    # Key-framing is what made it small: far fewer keys than frames for the robot.
    base = next(p for p in clips if p.startswith("/meshcat/crawlstance/robot/"))
    assert len(track_keys(clips[base], "position")[0]) < 0.8 * len(times)


def _noisy_trajectory(plan, seed=0):
    """A simulated run as hard to compress as any: every sample off the plan by 1 mm of base
    position, 0.5 degrees of base attitude and 0.5 degrees per joint (above the key-frame
    tolerances, so no key can be dropped). Returns the report dict and the perturbations."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    traj, dp, dang = [], [], []
    for f in plan.frames:
        q = np.array(f.q, dtype=float)
        d = rng.normal(size=3)
        d *= 1e-3 / np.linalg.norm(d)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = Rotation.from_rotvec(np.radians(0.5) * axis)
        q[:3] += d
        q[3:7] = (R * Rotation.from_quat(q[3:7])).as_quat()
        q[7:] += np.radians(0.5) * rng.choice([-1.0, 1.0], size=q.size - 7)
        traj.append({"t": f.t, "q": q.tolist(), "stance": [c.leg for c in f.contacts]})
        dp.append(1e3 * np.linalg.norm(d))
        dang.append(0.5)
    return {"trajectory": traj}, np.array(dp), np.array(dang)


def test_simulated_replay_of_30_steps_is_small_in_the_worst_case(plan30, tmp_path):
    report, base_mm, att_deg = _noisy_trajectory(plan30)
    path = replay_simulation_html(plan30, report, tmp_path / "sim.html")
    size = path.stat().st_size
    assert size <= MAX_BYTES, f"{size / 1e6:.2f} MB"
    cmds = decode_commands(path)
    clips = animation_clips(cmds)
    times = np.array([e["t"] for e in report["trajectory"]])
    # The simulated robot: every sample reproduced (nothing dropped: every key is needed).
    sim = peer_placements("solo12", [e["q"] for e in report["trajectory"]])
    err_p, err_deg = pose_errors(clips, "/meshcat/crawlstance/robot", times, sim)
    assert err_p <= POSITION_TOLERANCE + FLOAT32_M and err_deg <= ANGLE_TOLERANCE_DEG + FLOAT32_DEG
    # The translucent planned robot: the plan's frames.
    planned = peer_placements("solo12", [f.q for f in plan30.frames])
    err_p, err_deg = pose_errors(clips, "/meshcat/crawlstance/planned", times, planned)
    assert err_p <= POSITION_TOLERANCE + FLOAT32_M and err_deg <= ANGLE_TOLERANCE_DEG + FLOAT32_DEG
    # The page's timeline: the base and attitude errors are the perturbations put in.
    chart = _chart_data(path)
    series = {s["label"]: np.array(s["values"]) for s in chart["series"]}
    assert np.allclose(chart["t"], times, atol=1e-3)
    assert np.abs(series["base error"] - base_mm).max() <= 0.01
    assert np.abs(series["attitude error"] - att_deg).max() <= 0.002


def _chart_data(path):
    import json
    import re

    text = path.read_text(encoding="utf-8")
    m = re.search(r'<script id="crawlstance-chart-data" type="application/json">(.*?)</script>',
                  text, re.S)  # fmt: skip
    assert m, "no chart in the page"
    return json.loads(m.group(1).replace("<\\/", "</"))
