"""FeasibleRegion and polygon helpers against closed forms and brute force."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from stability import FeasibleRegion
from stability import geometry as pg

SQUARE = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])


def square_margin(p):
    """Signed distance to the 2 x 1 rectangle, written out by hand."""
    x, y = p[:, 0], p[:, 1]
    inside = (x >= 0) & (x <= 2) & (y >= 0) & (y <= 1)
    d_in = np.minimum.reduce([x, 2 - x, y, 1 - y])
    dx = np.maximum.reduce([-x, np.zeros_like(x), x - 2])
    dy = np.maximum.reduce([-y, np.zeros_like(y), y - 1])
    return np.where(inside, d_in, -np.hypot(dx, dy))


def test_contains_and_margin_on_a_rectangle():
    r = FeasibleRegion(SQUARE, "test")
    p = np.random.default_rng(0).uniform(-1, 3, size=(5000, 2))
    np.testing.assert_allclose(r.margin(p), square_margin(p), atol=1e-12)
    np.testing.assert_array_equal(r.contains(p), square_margin(p) >= 0)
    assert r.contains([1.0, 0.5]) and not r.contains([3.0, 0.5])
    assert r.contains([2.05, 0.5], tol=0.1)
    assert r.area == pytest.approx(2.0)


def test_inscribed_circle_of_a_triangle_is_the_incircle():
    a, b, c = np.array([0.0, 0.0]), np.array([0.5, 0.05]), np.array([0.15, 0.45])
    la, lb, lc = np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)
    centre = (la * a + lb * b + lc * c) / (la + lb + lc)
    area = 0.5 * abs((b - a)[0] * (c - a)[1] - (b - a)[1] * (c - a)[0])
    r = FeasibleRegion(np.array([a, b, c]), "test")
    got_c, got_r = r.inscribed_circle()
    np.testing.assert_allclose(got_c, centre, atol=1e-9)
    assert got_r == pytest.approx(2 * area / (la + lb + lc), abs=1e-9)


def test_shrunk_rectangle():
    s = FeasibleRegion(SQUARE, "test").shrunk(0.25)
    want = [(0.25, 0.25), (0.25, 0.75), (1.75, 0.25), (1.75, 0.75)]
    np.testing.assert_allclose(sorted(map(tuple, s.vertices)), want)
    assert FeasibleRegion(SQUARE, "test").shrunk(0.6).is_empty
    with pytest.raises(ValueError, match="margin"):
        FeasibleRegion(SQUARE, "test").shrunk(-1)


def test_degenerate_regions():
    empty = FeasibleRegion(np.zeros((0, 2)), "exact")
    assert empty.is_empty and empty.area == 0
    assert not empty.contains([0, 0])
    assert empty.margin(np.zeros((3, 2))).tolist() == [-np.inf] * 3
    with pytest.raises(ValueError, match="empty"):
        empty.inscribed_circle()
    seg = FeasibleRegion(np.array([[0.0, 0.0], [1.0, 0.0]]), "exact")
    assert seg.contains([0.5, 0.0]) and not seg.contains([0.5, 0.1])
    assert seg.margin([0.5, 0.1]) == pytest.approx(-0.1)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 60), seed=st.integers(0, 10**6))
def test_hull_and_area_match_qhull(n, seed):
    pts = np.random.default_rng(seed).normal(size=(n, 2))
    h = pg.convex_hull(pts)
    ref = ConvexHull(pts)
    assert pg.polygon_area(h) == pytest.approx(ref.volume, rel=1e-12)
    assert set(map(tuple, h)) == set(map(tuple, pts[ref.vertices]))


def test_hausdorff_nested_closed_form():
    inner = SQUARE * 0.5 + [0.5, 0.25]  # 1 x 0.5 rectangle centred in the 2 x 1 one
    assert pg.hausdorff_nested(inner, SQUARE) == pytest.approx(np.hypot(0.5, 0.25))
    assert pg.hausdorff(SQUARE, inner) == pytest.approx(np.hypot(0.5, 0.25))


def test_json_round_trip(tmp_path):
    r = FeasibleRegion(SQUARE, "exact-socp", tolerance=1e-5, seconds=0.01)
    d = json.loads(r.to_json())
    assert d == {"method": "exact-socp", "empty": False, "vertices": SQUARE.tolist(),
                 "area": 2.0, "tolerance": 1e-05, "seconds": 0.01}  # fmt: skip
    back = FeasibleRegion.from_json(r.to_json())
    np.testing.assert_array_equal(back.vertices, r.vertices)
    assert (back.method, back.tolerance) == ("exact-socp", 1e-5)
    path = tmp_path / "r.json"
    path.write_text(r.to_json())
    assert FeasibleRegion.from_json(path).area == 2.0
    poly = FeasibleRegion(SQUARE, "polyhedral", edges=8)
    assert FeasibleRegion.from_json(poly.to_json()).edges == 8
    e = FeasibleRegion.from_json(FeasibleRegion(np.zeros((0, 2)), "exact").to_json())
    assert e.is_empty


@pytest.mark.parametrize(
    "d,field",
    [
        ([], "JSON object"),
        ({"vertices": []}, "method"),
        ({"method": "exact"}, "vertices"),
        ({"method": "exact", "vertices": [[0, 0], [1]]}, "vertices"),
        ({"method": "exact", "vertices": [[0, np.nan], [1, 0], [0, 1]]}, "vertices"),
        ({"method": "exact", "vertices": [[0, 0], [0, 1], [1, 0]]}, "counter-clockwise"),
        ({"method": "exact", "vertices": [], "empty": False}, "empty"),
        ({"method": "exact", "vertices": [[0, 0]], "empty": True}, "empty"),
        ({"method": "exact", "vertices": [[0, 0]], "tolerance": -1}, "tolerance"),
    ],
)
def test_bad_region_dicts_name_the_field(d, field):
    with pytest.raises(ValueError, match=field):
        FeasibleRegion.from_dict(d)


def test_contains_and_margin_check_the_shape_and_tol():
    """Before: an (N, 3) array gave 3N values, tol=nan gave False, [] an IndexError and
    shrunk(nan) a scipy message."""
    from stability import InputError

    r = FeasibleRegion(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), "exact")
    assert r.contains(np.array([[0.5, 0.5], [2.0, 2.0]])).tolist() == [True, False]
    assert r.contains([0.5, 0.5]) and r.margin([0.5, 0.5]) == pytest.approx(0.5)
    assert r.contains(np.zeros((0, 2))).shape == (0,)
    for bad in (np.zeros((4, 3)), [], [1.0, 2.0, 3.0], [[1.0]], [["a", "b"]], [True, False]):
        with pytest.raises(InputError, match="points"):
            r.contains(bad)
        with pytest.raises(InputError, match="points"):
            r.margin(bad)
    for tol in (float("nan"), float("inf"), -1e-3, None, "0.1"):
        with pytest.raises(InputError, match="tol"):
            r.contains([0.5, 0.5], tol=tol)
    for m in (float("nan"), -0.1, None):
        with pytest.raises(InputError, match="margin"):
            r.shrunk(m)


def test_region_json_is_read_strictly():
    from stability import InputError

    ok = {"method": "exact", "vertices": [[0, 0], [1, 0], [0, 1]], "tolerance": 1e-4}
    assert FeasibleRegion.from_dict(ok).area == pytest.approx(0.5)
    for field, value in (
        ("vertices", [["0", "0"], [1, 0], [0, 1]]),
        ("tolerance", "1e-4"),
        ("tolerance", True),
        ("empty", "no"),
        ("edges", 8.5),
    ):
        with pytest.raises(InputError, match=field):
            FeasibleRegion.from_dict({**ok, field: value})
    with pytest.raises(InputError, match="NaN"):
        FeasibleRegion.from_json('{"method": "exact", "vertices": [[NaN, 0]]}')
