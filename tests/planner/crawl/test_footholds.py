"""Foothold search: steep, slippery, edge and unreachable spots are rejected; the survivors are
checked against the terrain's own geometry (stone edges, friction patches, slope)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.crawl.footholds import FootholdOptions, search_footholds
from planner.terrain import terrain_from_spec

HEADING = np.array([1.0, 0.0])


def _always(p, n):
    return True


def test_flat_ground_gives_the_nominal_point_first():
    t = terrain_from_spec("flat")
    res = search_footholds(t, np.array([0.3, 0.1]), HEADING, 0.016, 0.32, _always)
    np.testing.assert_allclose(res.candidates[0].position, [0.3, 0.1, 0.0], atol=1e-12)
    assert sum(res.rejected.values()) == 0


@settings(max_examples=20, deadline=None)
@given(x=st.floats(0.5, 1.5), y=st.floats(-0.5, 0.5))
def test_stones_candidates_stay_off_the_edges(x, y):
    t = terrain_from_spec("stones:size=0.12,gap=0.06,start=0.4")
    opt = FootholdOptions()
    res = search_footholds(t, np.array([x, y]), HEADING, 0.016, 0.32, _always, opt)
    for c in res.candidates:
        # Independent geometry: at least the foot radius + 12 mm from every height jump,
        # checked by sampling the height on a disc (a jump inside it changes the height).
        a = np.linspace(0, 2 * np.pi, 36, endpoint=False)
        for r in (0.01, 0.02, 0.027):
            h = t.height(c.position[0] + r * np.cos(a), c.position[1] + r * np.sin(a))
            assert np.max(np.abs(h - c.position[2])) < 1e-9


def test_steep_and_slippery_spots_are_rejected():
    steep = terrain_from_spec("slope:angle=40")
    res = search_footholds(steep, np.array([0.3, 0.0]), HEADING, 0.02, 0.4, _always)
    assert not res.candidates and res.rejected["steep"] == res.considered
    slippery = terrain_from_spec("flat:mu=0.6,patch=0.2,-1,0.4,1,0.05")
    res = search_footholds(slippery, np.array([0.3, 0.0]), HEADING, 0.02, 0.4, _always)
    assert res.rejected["slippery"] > 0
    for c in res.candidates:
        assert c.mu >= 0.15 and not (0.2 <= c.position[0] <= 0.4)
    assert "slippery" in res.describe_rejections()


def test_unreachable_spots_are_rejected_by_the_callback():
    t = terrain_from_spec("flat")

    def near(p, n):
        return bool(np.linalg.norm(p[:2] - [0.25, 0.0]) < 0.02)

    res = search_footholds(t, np.array([0.3, 0.0]), HEADING, 0.02, 0.4, near)
    assert res.candidates and res.rejected["unreachable"] > 0
    for c in res.candidates:
        assert np.linalg.norm(c.position[:2] - [0.25, 0.0]) < 0.02


def test_slope_candidates_lie_on_the_surface_with_its_normal():
    t = terrain_from_spec("slope:angle=15")
    res = search_footholds(t, np.array([0.3, 0.1]), HEADING, 0.02, 0.4, _always)
    n = np.array([-np.sin(np.radians(15)), 0, np.cos(np.radians(15))])
    for c in res.candidates:
        assert abs(c.position[2] - np.tan(np.radians(15)) * c.position[0]) < 1e-12
        np.testing.assert_allclose(c.normal, n, atol=1e-12)


@pytest.mark.parametrize("mu", [0.6, 11.0, 12.0, 100.0, 1e6])
def test_high_friction_never_makes_flat_ground_steep(mu):
    """The steep test used 90 - atan(mu) - 5 degrees, negative past mu 11.43: flat ground with
    mu=12 had '49 spots, 49 steep'. Flat ground tilts 0 degrees: no spot is steep."""
    t = terrain_from_spec(f"flat:mu={mu!r}")
    res = search_footholds(t, np.array([0.3, 0.0]), HEADING, 0.02, 0.4, _always)
    assert res.rejected["steep"] == 0
    assert res.candidates and np.allclose(res.candidates[0].position, [0.3, 0.0, 0.0])


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(0.0, 34.0), mu=st.floats(0.2, 1e6), factor=st.floats(1.0, 1e4))
def test_more_friction_never_rejects_more_spots(angle, mu, factor):
    """Monotone in friction: a spot accepted with mu is accepted with any larger mu (the
    closed form: the only friction-dependent rejection is 'slippery', mu < min_friction)."""
    lo = terrain_from_spec(f"slope:angle={angle!r},mu={mu!r}")
    hi = terrain_from_spec(f"slope:angle={angle!r},mu={min(mu * factor, 1e6)!r}")
    a = search_footholds(lo, np.array([0.3, 0.0]), HEADING, 0.02, 0.4, _always)
    b = search_footholds(hi, np.array([0.3, 0.0]), HEADING, 0.02, 0.4, _always)
    assert b.rejected["steep"] <= a.rejected["steep"]
    assert len(b.candidates) >= len(a.candidates)
    assert a.rejected["steep"] == 0  # every spot tilts `angle` < max_tilt = 35 degrees
