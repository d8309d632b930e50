"""Route, footholds, blocks and keep-out areas in replays and scenes: the objects exist where the
plan and the terrain put them (positions recomputed from the plan dict and the terrain's own
height function)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from replay_support import WavyTerrain, decode_commands, plan_dict, walk_frames

import robots
from planner.plan import load_plan
from planner.replay import plan_marks, replay_plan_html, write_html
from planner.replay.overlays import KEEPOUT, LIFT

ROUTE = [[0.0, 0.0, 0.0], [0.03, 0.01, 5.0], [0.06, 0.0, 0.0]]


class ObstacleTerrain(WavyTerrain):
    """The stand-in terrain with the attributes obstacle terrains carry."""

    def __init__(self):
        super().__init__(amplitude=0.01)
        self.blocks = [(0.25, -0.05, 0.35, 0.05, 0.12)]
        self.keepouts = [(-0.3, 0.15, -0.2, 0.25)]


def _objects(cmds):
    return {c["path"]: c for c in cmds if c["type"] == "set_object"}


def _vertices(cmd):
    arr = cmd["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    raw = arr.data if hasattr(arr, "data") else arr
    return np.frombuffer(raw, dtype=np.float32).reshape(-1, 3).astype(float)


def _material(cmd):
    return cmd["object"]["materials"][0]


@pytest.fixture(scope="module")
def frames():
    return walk_frames(robots.load("solo12"), n=6)


def test_plan_replay_draws_the_route_and_the_footholds(frames, tmp_path):
    plan = {**plan_dict(frames), "route": ROUTE}
    plan["steps"] = [{"leg": "RH", "foothold": [0.2, -0.15, 0.0]}]
    cmds = decode_commands(replay_plan_html(plan, tmp_path / "r.html"))
    objs = _objects(cmds)
    route = _vertices(objs["/meshcat/crawlstance/route"])
    # The tube follows the polyline (xy within its radius) just above flat ground.
    xy = np.array(ROUTE)[:, :2]
    radius = float(np.ptp(route[:, 2])) / 2
    assert 0 < radius < 0.01

    def dist(p):
        best = np.inf
        for a, b in itertools.pairwise(xy):
            u = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
            best = min(best, float(np.linalg.norm(p - (a + u * (b - a)))))
        return best

    assert max(dist(p) for p in route[:, :2]) <= radius + 1e-5
    assert route[:, 2].min() == pytest.approx(LIFT, abs=1e-5)
    # One disc per planned foothold: the first frame's contacts and the step's foothold.
    feet = {c.name: c.position for c in frames[0].contacts}
    for leg, p in feet.items():
        v = _vertices(objs[f"/meshcat/crawlstance/footholds/{leg}"])
        assert np.linalg.norm(v[:, :2] - p[:2], axis=1).min() < 0.03
    rh = _vertices(objs["/meshcat/crawlstance/footholds/RH"])
    assert np.linalg.norm(rh[:, :2] - [0.2, -0.15], axis=1).min() < 0.03
    assert len(rh) == 2 * 28  # two discs (a 14-gon prism each)


def test_route_in_the_plan_extra_field_is_read_too(frames):
    plan = load_plan({**plan_dict(frames), "extra": {"route": ROUTE}})
    assert np.allclose(plan_marks(plan).route, np.array(ROUTE)[:, :2])
    with pytest.raises(ValueError, match="route"):
        plan_marks(load_plan({**plan_dict(frames), "route": [[0.0, "a"]]}))


def test_scene_draws_blocks_and_keepouts_as_translucent_red(frames, tmp_path):
    terrain = ObstacleTerrain()
    out = write_html("solo12", terrain, frames[:1], tmp_path / "s.html")
    objs = _objects(decode_commands(out))
    block = objs["/meshcat/crawlstance/blocks/b0"]
    v = _vertices(block)
    assert np.allclose([v[:, 0].min(), v[:, 0].max()], [0.25, 0.35], atol=1e-6)
    assert np.allclose([v[:, 1].min(), v[:, 1].max()], [-0.05, 0.05], atol=1e-6)
    assert v[:, 2].max() == pytest.approx(0.12 + 0.002, abs=1e-6)
    # From the ground beside the block (the terrain's own height there) up.
    assert v[:, 2].min() <= float(terrain.height(0.3, -0.08)) + 1e-6
    keep = objs["/meshcat/crawlstance/keepouts/k0"]
    kv = _vertices(keep)
    assert kv[:, 0].min() >= -0.3 - 1e-6 and kv[:, 0].max() <= -0.2 + 1e-6
    assert kv[:, 1].min() >= 0.15 - 1e-6 and kv[:, 1].max() <= 0.25 + 1e-6
    assert np.allclose(kv[:, 2], terrain.height(kv[:, 0], kv[:, 1]) + LIFT, atol=1e-5)
    for cmd in (block, keep):
        mat = _material(cmd)
        assert mat["color"] == KEEPOUT and mat["transparent"] and 0 < mat["opacity"] < 1


def test_terrains_without_obstacles_draw_none(frames, tmp_path):
    out = write_html("solo12", WavyTerrain(), frames[:1], tmp_path / "n.html")
    paths = set(_objects(decode_commands(out)))
    assert not any("/blocks/" in p or "/keepouts/" in p or p.endswith("/route") for p in paths)
