"""``LegCollisions.check_many`` through the compiled kernel (``planner.crawl.collision_kernels``)
against its numpy path (``CRAWLSTANCE_NUMBA=off``, the reference) on random poses sunk into
every packed terrain kind (a height map with steps, a trench and unknown cells too), with
blocks and keep-outs, stance feet and the swing-leg selection: the same reports (worst
clearance, capsule, what it is against, point, every capsule's clearance) bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner.crawl.collisions import LegCollisions
from planner.terrain import terrain_from_spec

OBSTACLES = "block=-0.1,-0.3,0.05,0.3,0.12,block=0.15,-0.05,0.3,0.05,0.2,keepout=0.2,0.1,0.4,0.3"
SPECS = [
    "flat",
    "slope:angle=12",
    "stairs:rise=0.08,run=0.2,start=-0.1",
    "gaps:width=0.1,spacing=0.3,start=-0.2",
    "stones:size=0.15,gap=0.05,start=-0.2,jitter=0.02",
    "rough:seed=4,amplitude=0.06",
    f"flat:{OBSTACLES}",
    f"stairs:rise=0.05,run=0.25,start=0.05,{OBSTACLES}",
]


def _poses(robot, rng, n):
    lower, upper = robot.joint_limits
    qs = []
    for _ in range(n):
        q = robot.q_standing.copy()
        q[:2] += rng.uniform(-0.15, 0.15, 2)
        q[2] *= rng.uniform(0.6, 1.1)
        q[7:] = np.clip(q[7:] + rng.normal(0, 0.3, len(q) - 7), lower, upper)
        qs.append(q)
    return qs


def _same_reports(robot, terrain, rng, monkeypatch):
    calls = [((), None, None), (("LF", "RH"), None, None), (("RF",), ("RF",), False)]
    lc = LegCollisions(robot, terrain)
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "sync")
    assert lc._kernels() is not None
    qs = _poses(robot, rng, 8)
    for stance, legs, base in calls:
        monkeypatch.setenv("CRAWLSTANCE_NUMBA", "sync")
        fast = lc.check_many(qs, stance, legs, base)
        monkeypatch.setenv("CRAWLSTANCE_NUMBA", "off")
        assert lc._kernels() is None
        ref = lc.check_many(qs, stance, legs, base)
        for a, b in zip(fast, ref, strict=True):
            assert list(a.clearances) == list(b.clearances)
            got = np.array([a.clearance, *a.clearances.values()])
            want = np.array([b.clearance, *b.clearances.values()])
            np.testing.assert_array_equal(got, want)
            assert (a.capsule, a.against) == (b.capsule, b.against)
            np.testing.assert_array_equal(a.point, b.point)
            assert a.ok == b.ok


@pytest.mark.parametrize("name", ["solo12", "anymal"])
def test_compiled_clearances_equal_the_numpy_path(name, monkeypatch):
    robot = robots.load(name)
    rng = np.random.default_rng(3)
    for spec in SPECS:
        _same_reports(robot, terrain_from_spec(spec), rng, monkeypatch)


@pytest.mark.parametrize("name", ["solo12", "anymal"])
def test_compiled_clearances_on_a_height_map(name, tmp_path, monkeypatch):
    xs = -0.6 + 0.04 * np.arange(31)
    ys = -0.5 + 0.04 * np.arange(26)
    h = np.where(xs > 0.1, 0.08, 0.0)[None, :] + np.zeros((len(ys), 1))
    h[:, (xs > -0.2) & (xs < -0.1)] = -0.3
    h[3:6, 10:14] = np.nan
    path = tmp_path / "m.npz"
    np.savez(path, heights=h, resolution=0.04, origin=[xs[0], ys[0]])
    rng = np.random.default_rng(8)
    for extra in ("", f",{OBSTACLES}"):
        terrain = terrain_from_spec(f"heightmap:path={path}{extra}")
        _same_reports(robots.load(name), terrain, rng, monkeypatch)
