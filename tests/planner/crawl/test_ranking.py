"""The foothold search's and ranking's fast paths against the code they replace: the compiled
roughness against its numpy reference, the plain-float stance rotation against the numpy one,
the batched friction rings against the terrain sampled ring point by ring point, the region
cache's key and centroid margin against a fresh computation (bit for bit where the arithmetic
is the same, operation by operation)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.crawl.footholds import (
    FootholdOptions,
    ring_cells,
    roughness_numpy,
    search_footholds,
    spot_roughness,
)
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
