"""Swing arcs: ends on the footholds, clearance over obstacles checked against the terrain
height sampled densely here (not with the module's own sampler)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.crawl.swing import swing_trajectory
from planner.terrain import terrain_from_spec


def _dense_gap(terrain, centres, radius):
    """Smallest gap between the foot spheres and the terrain on a fine polar grid."""
    r = np.linspace(0, radius, 9)
    a = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    rr, aa = np.meshgrid(r, a)
    off = np.column_stack(((rr * np.cos(aa)).ravel(), (rr * np.sin(aa)).ravel()))
    depth = np.sqrt(np.maximum(radius**2 - (off**2).sum(axis=1), 0))
    gaps = []
    for c in centres:
        pts = c[:2] + off
        gaps.append(np.min(c[2] - depth - terrain.height(pts[:, 0], pts[:, 1])))
    return np.array(gaps)


def _contact(t, x, y):
    c = t.contact(x, y)
    return c.position, c.normal


def test_step_up_a_stair_clears_the_riser():
    t = terrain_from_spec("stairs:rise=0.06,run=0.3,start=0.1")
    a, na = _contact(t, 0.0, 0.0)
    b, nb = _contact(t, 0.2, 0.0)
    sw = swing_trajectory(a, na, b, nb, t.height, 0.016, clearance=0.04, samples=41)
    # Ends: the sphere rests on the footholds.
    np.testing.assert_allclose(sw.centers[0], a + 0.016 * na, atol=1e-12)
    np.testing.assert_allclose(sw.centers[-1], b + 0.016 * nb, atol=1e-12)
    gaps = _dense_gap(t, sw.centers, 0.016)
    assert gaps.min() > -1e-6
    # Over the riser (x in 0.08..0.12) the foot has at least half the clearance.
    over = np.abs(sw.centers[:, 0] - 0.1) < 0.02
    assert over.any() and gaps[over].min() >= 0.02 - 1e-9
    assert sw.apex >= 0.06 + 0.04


def test_frame_samples_are_included():
    t = terrain_from_spec("flat")
    a, na = _contact(t, 0, 0)
    b, nb = _contact(t, 0.1, 0.0)
    sw = swing_trajectory(a, na, b, nb, t.height, 0.02, samples=21, frame_samples=7)
    np.testing.assert_allclose(sw.s[sw.frame_index], np.arange(8) / 7, atol=1e-12)


def test_bad_arguments():
    t = terrain_from_spec("flat")
    with pytest.raises(ValueError, match="samples"):
        swing_trajectory(np.zeros(3), [0, 0, 1], np.ones(3), [0, 0, 1], t.height, 0.01, samples=3)
    with pytest.raises(ValueError, match="clearance"):
        swing_trajectory(np.zeros(3), [0, 0, 1], np.ones(3), [0, 0, 1], t.height, 0.01, -1.0)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 50),
    amp=st.floats(0.0, 0.06),
    x0=st.floats(-0.3, 0.3),
    y0=st.floats(-0.3, 0.3),
    dx=st.floats(0.02, 0.2),
    dy=st.floats(-0.05, 0.05),
    radius=st.floats(0.0, 0.03),
)
def test_random_rough_swings_never_touch_the_terrain(seed, amp, x0, y0, dx, dy, radius):
    t = terrain_from_spec(f"rough:seed={seed},amplitude={amp}")
    a, na = _contact(t, x0, y0)
    b, nb = _contact(t, x0 + dx, y0 + dy)
    sw = swing_trajectory(a, na, b, nb, t.height, radius, clearance=0.03, samples=31)
    gaps = _dense_gap(t, sw.centers[1:-1], max(radius, 1e-6))
    # A sphere resting on curved ground touches it: allow the sampling tolerance only.
    assert gaps.min() > -2e-4
