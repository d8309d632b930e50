"""The edge-at-a-time ``contains`` / ``margin`` of polygon.py (rewritten for speed on 100k points)
against brute force: distances to every edge segment and a crossing-number point test."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from stability.geometry import contains, signed_distance


def brute(vertices: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = vertices
    b = np.roll(vertices, -1, axis=0)
    dist = np.full(len(pts), np.inf)
    inside = np.zeros(len(pts), dtype=bool)
    for (ax, ay), (bx, by) in zip(a, b, strict=True):
        ex, ey = bx - ax, by - ay
        t = np.clip(((pts[:, 0] - ax) * ex + (pts[:, 1] - ay) * ey) / (ex * ex + ey * ey), 0, 1)
        dist = np.minimum(dist, np.hypot(pts[:, 0] - ax - t * ex, pts[:, 1] - ay - t * ey))
        crosses = (ay > pts[:, 1]) != (by > pts[:, 1])
        xint = ax + (pts[:, 1] - ay) * ex / np.where(ey == 0, 1.0, ey)
        inside ^= crosses & (pts[:, 0] < xint)
    return inside, dist


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(3, 40), scale=st.floats(1e-3, 1e3))
def test_contains_and_margin_match_brute_force(seed, n, scale):
    rng = np.random.default_rng(seed)
    cloud = rng.normal(size=(n, 2)) * scale + rng.normal(size=2) * scale
    v = cloud[ConvexHull(cloud).vertices]  # counter-clockwise
    pts = rng.normal(size=(3000, 2)) * 1.5 * scale + v.mean(axis=0)
    inside, dist = brute(v, pts)
    far = dist > 1e-9 * scale  # the crossing-number test is ambiguous on the boundary
    assert np.array_equal(contains(v, pts)[far], inside[far])
    m = signed_distance(v, pts)
    assert np.allclose(np.abs(m), dist, rtol=1e-9, atol=1e-12 * scale)
    assert np.array_equal((m > 0)[far], inside[far])
