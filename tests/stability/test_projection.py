"""The generic incremental projection (stability/projection.py) on sets with closed-form support
functions: ellipses, polygons, segments."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stability.projection import distance_to_polygon, halfplane_polygon, project


def ellipse_oracle(a, b, angle, centre, slack=0.0):
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    Q = R @ np.diag([a * a, b * b]) @ R.T  # support h(d) = sqrt(d^T Q d), argmax Q d / h

    def oracle(D):
        h = np.sqrt(np.einsum("mi,ij,mj->m", D, Q, D))
        return centre + (D @ Q) / h[:, None], h + D @ centre + slack

    return oracle


def ellipse_hausdorff_bound(inner, a, b, angle, centre):
    """Largest distance from dense ellipse boundary samples to the inner polygon."""
    t = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    pts = centre + (np.column_stack((a * np.cos(t), b * np.sin(t))) @ R.T)
    return float(np.max(distance_to_polygon(inner, pts)[0]))


@settings(max_examples=20, deadline=None)
@given(
    a=st.floats(0.01, 2.0),
    ratio=st.floats(0.02, 1.0),
    angle=st.floats(0, np.pi),
    cx=st.floats(-5, 5),
    tol=st.sampled_from([1e-3, 1e-4, 1e-5]),
)
def test_ellipse_is_certified(a, ratio, angle, cx, tol):
    b = a * ratio
    centre = np.array([cx, -0.5 * cx])
    proj = project(ellipse_oracle(a, b, angle, centre), tol)
    assert proj.gap <= tol
    # inner inside the ellipse, outer around it, true distance within the certificate
    c, s = np.cos(angle), np.sin(angle)
    local = (proj.inner - centre) @ np.array([[c, -s], [s, c]])
    assert np.all((local[:, 0] / a) ** 2 + (local[:, 1] / b) ** 2 <= 1 + 1e-9)
    assert ellipse_hausdorff_bound(proj.inner, a, b, angle, centre) <= proj.gap + 1e-9
    t = np.linspace(0, 2 * np.pi, 500)
    boundary = centre + np.column_stack((a * np.cos(t), b * np.sin(t))) @ np.array(
        [[c, s], [-s, c]]
    )
    assert np.all(distance_to_polygon(proj.outer, boundary)[0] <= 1e-9)


def test_polygon_is_recovered_exactly():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0]])

    def oracle(D):
        idx = np.argmax(D @ square.T, axis=1)
        pts = square[idx]
        return pts, np.einsum("ij,ij->i", D, pts)

    proj = project(oracle, 1e-9)
    assert proj.gap <= 1e-9
    assert sorted(map(tuple, np.round(proj.inner, 12))) == sorted(map(tuple, square))


def test_loose_bounds_are_reported_not_hidden():
    proj = project(ellipse_oracle(1.0, 0.5, 0.3, np.zeros(2), slack=1e-2), 1e-4, max_rounds=8)
    assert proj.gap >= 1e-2 - 1e-12  # the oracle's own slack cannot be certified away


def test_segment_set():
    a, b = np.array([0.0, 0.0]), np.array([1.0, 0.5])

    def oracle(D):
        pa, pb = D @ a, D @ b
        pts = np.where((pa >= pb)[:, None], a, b)
        return pts, np.maximum(pa, pb)

    proj = project(oracle, 1e-6)
    assert proj.gap <= 1e-6
    assert len(proj.inner) == 2


def test_halfplane_polygon_square():
    dirs = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [np.sqrt(0.5)] * 2])
    bounds = np.array([1.0, 1.0, 1.0, 1.0, 10.0])  # the diagonal one is redundant
    inner = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    poly = halfplane_polygon(dirs, bounds, inner)
    assert sorted(map(tuple, np.round(poly, 12))) == [(-1, -1), (-1, 1), (1, -1), (1, 1)]


def test_distance_to_polygon_brute_force():
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 2 * np.pi, 300))
    poly = np.column_stack((np.cos(t), 0.5 * np.sin(t)))
    pts = np.vstack((rng.uniform(-2, 2, size=(300, 2)), poly * rng.uniform(1.0, 1.03, (300, 1))))
    d, closest = distance_to_polygon(poly, pts)
    # exact distance to the boundary: every edge segment, written out here
    w = np.roll(poly, -1, axis=0)
    ab = w - poly
    tt = np.clip(np.einsum("pni,ni->pn", pts[:, None] - poly[None], ab) / np.sum(ab**2, 1), 0, 1)
    near = poly[None] + tt[..., None] * ab[None]
    truth = np.min(np.linalg.norm(pts[:, None] - near, axis=2), axis=1)
    cross = ab[None, :, 0] * (pts[:, None, 1] - poly[None, :, 1]) - ab[None, :, 1] * (
        pts[:, None, 0] - poly[None, :, 0]
    )
    really_outside = np.any(cross < 0, axis=1)
    outside = d > 0
    np.testing.assert_array_equal(outside, really_outside)
    # The windowed search may only over-estimate (so the certificate stays valid) and is exact
    # for points close to the polygon, which is where the projection's outer vertices lie.
    assert np.all(d[outside] >= truth[outside] - 1e-12)
    close = outside & (truth < 0.05)
    assert close.sum() > 100
    np.testing.assert_allclose(d[close], truth[close], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pts - closest, axis=1), d, atol=1e-12)


def test_bad_arguments():
    with pytest.raises(ValueError, match="tolerance"):
        project(ellipse_oracle(1, 1, 0, np.zeros(2)), 0.0)
    with pytest.raises(ValueError, match="initial"):
        project(ellipse_oracle(1, 1, 0, np.zeros(2)), 1e-3, initial=2)
