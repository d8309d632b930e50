"""The foothold search's and ranking's fast paths against the code they replace: the compiled
roughness against its numpy reference, the plain-float stance rotation against the numpy one,
the batched friction rings against the terrain sampled ring point by ring point, the region
cache's key and centroid margin against a fresh computation (bit for bit where the arithmetic
is the same, operation by operation)."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from planner.crawl.collisions import LegCollisions
from planner.crawl.footholds import (
    FootholdOptions,
    ring_cells,
    roughness_numpy,
    search_footholds,
    spot_roughness,
)
from planner.crawl.ranking import LazyList
from planner.crawl.regions import RegionCache, centroid_margin
from planner.crawl.targets import same_target, stance_rotation, stance_rotation_numpy
from planner.terrain import terrain_from_spec
from stability import Contact, feasible_region
from stability.geometry import convex_hull, largest_inscribed_circle, signed_distance

HEADING = np.array([1.0, 0.0])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), edge_r=st.floats(0.012, 0.05), step=st.floats(0.004, 0.02))
def test_compiled_roughness_is_the_numpy_reference_bit_for_bit(seed, edge_r, step):
    rng = np.random.default_rng(seed)
    cells = ring_cells(edge_r, step)
    pad = int(np.abs(cells).max()) + 1
    heights = rng.normal(scale=0.01, size=(2 * pad + 20, 2 * pad + 20))
    heights[rng.random(heights.shape) < 0.03] = np.nan  # unknown ground
    heights[rng.random(heights.shape) < 0.01] = np.inf
    m = 60
    ii = rng.integers(pad, pad + 20, m)
    jj = rng.integers(pad, pad + 20, m)
    dx0, dy0 = rng.uniform(-0.5 * step, 0.5 * step, (2, m))
    h = rng.normal(scale=0.01, size=m)
    n = rng.normal(size=(m, 3))
    n[:, 2] = np.abs(n[:, 2]) + 0.3
    n /= np.linalg.norm(n, axis=1)[:, None]
    want = roughness_numpy(heights, ii, jj, cells, dx0, dy0, step, h, n, edge_r)
    got = spot_roughness(heights, ii, jj, cells, dx0, dy0, step, h, n, edge_r)
    for a, b in zip(want, got, strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def test_search_is_the_same_with_numba_off(monkeypatch):
    t = terrain_from_spec("rough:seed=3,amplitude=0.04,flat=0.0")
    args = (t, np.array([0.4, 0.05]), HEADING, 0.016, 0.32, lambda p, n: True, FootholdOptions())
    on = search_footholds(*args)
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "off")
    off = search_footholds(*args)
    assert on.rejected == off.rejected and len(on.candidates) == len(off.candidates) > 0
    for a, b in zip(on.candidates, off.candidates, strict=True):
        assert np.array_equal(a.position, b.position) and a.cost == b.cost
        assert a.roughness == b.roughness


def test_friction_is_the_lowest_on_the_rings_sampled_one_by_one():
    """A spot's friction is the lowest of its own and of the two rings (8 points at half the
    edge radius, 16 at it), here sampled one ring point at a time beside a slippery patch."""
    t = terrain_from_spec("flat:mu=0.6,patch=0.3,-1,0.5,1,0.3")
    opt = FootholdOptions(rerank=200)
    res = search_footholds(t, np.array([0.29, 0.0]), HEADING, 0.016, 0.32, lambda p, n: True, opt)
    edge_r = 0.016 + 0.012
    assert len(res.candidates) > 40
    seen = set()
    for c in res.candidates:
        x, y = float(c.position[0]), float(c.position[1])
        mu = float(t.friction(x, y))
        for r, k in ((0.5 * edge_r, 8), (edge_r, 16)):
            for i in range(k):
                a = 2.0 * math.pi * i / k
                mu = min(mu, float(t.friction(x + r * math.cos(a), y + r * math.sin(a))))
        assert c.mu == mu
        seen.add(mu)
    assert seen == {0.3, 0.6}  # both sides of the patch's rim among the candidates
    uniform = terrain_from_spec("rough:seed=3,amplitude=0.04,flat=0.3,mu=0.7")
    res = search_footholds(uniform, np.array([0.5, 0.0]), HEADING, 0.016, 0.32,
                           lambda p, n: True, opt)  # fmt: skip
    assert res.candidates and all(c.mu == 0.7 for c in res.candidates)


@settings(max_examples=200, deadline=None)
@given(
    yaw=st.floats(-7.0, 7.0),
    nx=st.floats(-0.7, 0.7),
    ny=st.floats(-0.7, 0.7),
    unit=st.booleans(),
)
def test_plain_float_stance_rotation_is_numpys_bit_for_bit(yaw, nx, ny, unit):
    n = np.array([nx, ny, 1.0])
    if unit:
        n /= np.linalg.norm(n)
    got = stance_rotation(yaw, n)
    assert np.array_equal(got, stance_rotation_numpy(yaw, n))
    if unit:
        np.testing.assert_allclose(got.T @ got, np.eye(3), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    a=st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    d=st.tuples(st.floats(-1e-4, 1e-4), st.floats(-1e-4, 1e-4)),
    scale=st.sampled_from([0.0, 1e-10, 1e-9, 1e-8, 1e-5, 1.0]),
)
def test_same_target_is_allclose(a, d, scale):
    target = np.array([a[0] + scale * d[0] * 1e4, a[1] + scale * d[1] * 1e4])
    assert same_target(a, target) == bool(np.allclose(a, target, atol=1e-9))


def test_region_cache_finds_a_stance_by_value_and_summarises_it_as_afresh():
    cache = RegionCache("polyhedral", 0.02, 8, 1e-3, 5.0)
    pts = [(0.0, 0.0, 0.0), (0.4, 0.05, 0.02), (0.1, 0.35, -0.01)]
    normals = [(0.1, 0.0, 1.0), (0.0, -0.1, 1.0), (0.0, 0.0, 1.0)]
    first = [Contact(p, n, 0.6) for p, n in zip(pts, normals, strict=True)]
    again = [Contact(p, n, 0.6) for p, n in zip(pts, normals, strict=True)]
    reg = cache.region(first)
    assert cache.region(again) is reg and cache.region(first) is reg and cache.count == 1
    fresh = feasible_region(first, "polyhedral", edges=8)
    np.testing.assert_array_equal(reg.region.vertices, fresh.vertices)
    v = fresh.vertices
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    c = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (3.0 * cross.sum())
    np.testing.assert_allclose(reg.centre, c, atol=1e-12)
    assert reg.radius == float(fresh.margin(reg.centre))
    _, r = largest_inscribed_circle(v)
    assert reg.radius <= r + 1e-12
    moved = [Contact((0.0, 0.0, 1e-6), normals[0], 0.6), *again[1:]]
    assert cache.region(moved) is not reg and cache.count == 2


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), k=st.integers(3, 7), spread=st.floats(0.01, 0.5))
def test_plain_float_centroid_margin_is_numpys_bit_for_bit(seed, k, spread):
    rng = np.random.default_rng(seed)
    v = convex_hull(rng.normal(size=(k, 2)) * spread + rng.normal(size=2))
    if len(v) < 3:
        return
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    c = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * (cross.sum() / 2))
    got = centroid_margin(v)
    assert got is not None
    assert got[0] == tuple(c.tolist())
    assert got[1] == float(signed_distance(v, c.reshape(1, 2))[0])


def test_lazy_list_makes_only_the_items_asked_for():
    made: list[int] = []

    def items():
        for i in range(6):
            made.append(i)
            yield i

    lazy = LazyList(items())
    assert lazy[0] == 0 and made == [0]
    head = lazy[:3]
    assert bool(head) and made == [0]
    assert list(head) == [0, 1, 2] and made == [0, 1, 2]
    assert lazy[-1] == 5 and len(lazy) == 6 and list(lazy) == list(range(6))
    assert list(lazy[1:5:2]) == [1, 3]
    assert not LazyList(iter(()))


def _walk_states(name: str, spec: str, steps: int):
    from planner.crawl import CrawlOptions, CrawlPlanner

    planner = CrawlPlanner(robots.load(name), terrain_from_spec(spec), CrawlOptions())
    state = planner.initial_state([0.0, 0.0], [0.8, 0.0])
    for _ in range(steps):
        yield planner, state
        step = planner.next_step(state)
        assert step is not None
        state = planner.apply(state, step)


@pytest.mark.parametrize("spec", ["flat", "stones:size=0.15,gap=0.05,start=0.3"])
def test_lazy_rerank_is_the_sorted_order_of_every_candidates_score(spec):
    """``rerank`` against its definition: every head candidate scored with the planner's own
    ``future_radius`` and stably sorted, the tail after them; with the cheap costs as found
    and with them flattened into near-ties (so that the look-ahead decides)."""
    opt = FootholdOptions()
    for planner, state in _walk_states("solo12", spec, 6):
        lags = planner.remaining_legs(state)
        targets, heads = planner.route_targets.targets(state)
        for leg in lags:
            reach = planner.kin.step_reach(leg, state.q, *planner.kin.base(state.q))
            found = search_footholds(planner.terrain, targets[leg], heads[leg],
                                     planner.kin.radius[leg], planner.kin.leg_length, reach,
                                     opt).candidates  # fmt: skip
            if len(found) < 5:
                continue
            for flatten in (False, True):
                cands = [dataclasses.replace(fh, terms={}, contacts={}) for fh in found]
                if flatten:
                    for i, fh in enumerate(cands):
                        fh.cost = 0.1 + 1e-3 * (i // 2)  # ties in pairs
                got = planner._rerank(state, leg, cands)
                head, tail = cands[: opt.rerank], cands[opt.rerank :]
                scored = []
                for fh in head:
                    c = Contact(fh.position, fh.normal, fh.mu, name=leg)
                    r = planner.future_radius(state, leg, c)
                    future = min(r, 3 * planner.margin) if r > -math.inf else -1.0
                    s = fh.cost - opt.w_margin * future / planner.margin
                    scored.append((s + (100.0 if future <= planner.margin else 0.0), fh))
                want = [fh for _, fh in sorted(scored, key=lambda t: t[0])] + tail
                assert [id(fh) for fh in got] == [id(fh) for fh in want]


def test_lazy_clear_tries_is_the_eager_order():
    """``clear_tries`` (lazy) against the eager rule written out with ``clear_first``: the
    clear tries, then the clear ones of the first widened search that has some, then the
    rest; a1's hind foot around a 5 cm rim behind it (its shin trails), so that some
    candidates hit and the widened searches are asked for."""
    from planner.crawl.kinematics import CrawlKinematics
    from planner.crawl.stance_ahead import EDGE_WIDENINGS, clear_first, clear_tries

    robot = robots.load("a1")
    kin = CrawlKinematics(robot)
    q = robot.q_standing.copy()
    foot = kin.centres(q, ("LH",))["LH"]
    base, rot = kin.base(q)
    rim = float(foot[0]) - 0.03
    t = terrain_from_spec(f"stairs:rise=0.05,run=5,start={-rim:.4f},direction=180")
    lc = LegCollisions(robot, t)
    up = np.array([0.0, 0.0, 1.0])

    def spots(xs):
        out = []
        for dx in xs:
            p = foot + np.array([dx, 0.0, 0.0])
            p[2] = float(t.height(p[0], p[1]))
            out.append(SimpleNamespace(position=p, normal=up))
        return out

    # (beyond the rim, dx <= -0.04, the shin stays clear; before it, it crosses it later)
    tries = spots([0.0, -0.1, 0.02, -0.12, 0.04])
    widened = {e: spots([-0.06, -0.08]) for e in EDGE_WIDENINGS}
    widened[EDGE_WIDENINGS[0]] = spots([0.06, 0.08, 0.1])  # none clear: widen again
    widened[EDGE_WIDENINGS[1]] = spots([0.06, -0.06, 0.08, -0.08, 0.1, -0.14])
    asked: list[float] = []

    def research(extra):
        asked.append(extra)
        return widened[extra]

    args = (kin, lc, q, "LH")
    order, n = clear_first(*args, [(f.position, f.normal) for f in tries], base, rot, up[:2], 0.16)
    want = [tries[i] for i in order]
    assert 0 < n < len(tries)  # some hit: the widened searches count
    for extra in EDGE_WIDENINGS:
        more = widened[extra][: len(tries)]
        o2, n2 = clear_first(*args, [(f.position, f.normal) for f in more], base, rot, up[:2],
                             0.16)  # fmt: skip
        if n2:
            want = want[:n] + [more[i] for i in o2[:n2]] + want[n:]
            break
    got = clear_tries(*args, tries, base, rot, up[:2], 0.16, research)
    assert got[0] is want[0] and not asked  # the first clear try asks for no search
    assert [id(f) for f in got] == [id(f) for f in want]
    assert asked == list(EDGE_WIDENINGS[:2])
