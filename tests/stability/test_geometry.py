"""The one convex hull against qhull (scipy), on point sets whose x coincide up to the last bit."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from stability.geometry import convex_hull, polygon_area, signed_distance


def _check(points: np.ndarray) -> None:
    hull = convex_hull(points)
    ref = ConvexHull(points)
    assert abs(polygon_area(hull) - ref.volume) <= 1e-12 * max(ref.volume, 1.0)
    assert signed_distance(hull, points).min() >= -1e-12  # every point inside or on it
    edges = np.roll(hull, -1, axis=0) - hull
    turns = (
        edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, 0)[:, 0]
    )
    assert turns.min() > 0.0  # counter-clockwise and strictly convex


def test_corners_of_a_vertical_edge_whose_x_differ_in_the_last_bit() -> None:
    # The planner's safe sets of solo12 on the slippery band (the case that found the bug: the
    # chain dropped the corner (0.5753, 0.1496) and returned a non-convex polygon).
    pts = np.array(
        [
            [0.24512591306705503, 0.1496104732081454],
            [0.5752999999999999, -0.1275142167336476],
            [0.5752999999999999, 0.1496104732081454],
            [0.23373368912135598, 0.1496104732081454],
            [0.24477570522828895, -0.14961047320814544],
            [0.5753, -0.14961047320814544],
        ]
    )
    _check(pts)


def test_random_sets_with_near_vertical_edges() -> None:
    rng = np.random.default_rng(1)
    for _ in range(2000):
        n = int(rng.integers(3, 12))
        pts = rng.uniform(-1.0, 1.0, (n, 2))
        same = rng.integers(0, n, size=max(2, n // 2))
        pts[same, 0] = pts[same[0], 0] + rng.choice([0.0, 1e-16, -1e-16, 2.2e-16], size=len(same))
        if ConvexHull(pts).volume < 1e-6:
            continue
        _check(pts)
