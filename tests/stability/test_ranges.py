"""The numerical range of the region methods (issue 11): stances scaled by 1e-6 to 1e6, moved
away from the origin, with friction from 1e-3 to 1e6, either give the region of the scaled
stance or a clear refusal, never a different region.

Truth: the same stance at unit scale near the origin, checked against the independent conic
formulation of tests/stability/conic_reference.py (support values), and closed forms (flat
ground: the support polygon for every friction)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stability import Contact, InputError, OutOfRangeError, feasible_region, is_feasible
from tests.stability.conic_reference import conic_support, polygon_support
from tests.stability.stances_strategies import tilted_normal, triangles

UNIT = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]


def _flat(xy, mu, z=0.0):
    return [Contact([x, y, z], [0, 0, 1], mu) for x, y in xy]


def _moved(cs, scale, offset):
    off = np.array([offset[0], offset[1], offset[2]])
    return [Contact(c.position * scale + off, c.normal, c.mu, c.name) for c in cs]


def _hausdorff(a, b):
    from stability.geometry import hausdorff

    return hausdorff(np.asarray(a), np.asarray(b))


@st.composite
def stances(draw):
    """Upward three-contact stances with one friction 10^U[-3, 6] (tilts below 0.9 of the
    upward limit, heights +-0.3 m), about 0.5 m across near the origin."""
    xy = draw(triangles())
    mu = 10.0 ** draw(st.floats(-3.0, 6.0))
    out = []
    for i in range(3):
        limit = np.pi / 2 - np.arctan(mu)
        tilt = draw(st.floats(0.0, 0.9)) * limit
        az = draw(st.floats(0.0, 2 * np.pi))
        z = draw(st.floats(-0.3, 0.3))
        out.append(Contact([xy[i, 0], xy[i, 1], z], tilted_normal(tilt, az), mu, name=f"c{i}"))
    return out


def _region_or_refusal(cs, **kw):
    try:
        return feasible_region(cs, **kw)
    except OutOfRangeError as exc:
        return exc
    except InputError as exc:  # a clear answer too (e.g. "the region is unbounded")
        return exc


@settings(max_examples=25, deadline=None)
@given(
    cs=stances(),
    log_scale=st.floats(-6.0, 6.0),
    offset=st.tuples(*[st.floats(-10.0, 10.0)] * 3),
    method=st.sampled_from(["exact", "polyhedral"]),
)
def test_scaled_stances_give_the_scaled_region_or_a_clear_refusal(cs, log_scale, offset, method):
    s = 10.0**log_scale
    tol = 1e-4
    ref = _region_or_refusal(cs, method=method, tolerance=tol)
    got = _region_or_refusal(_moved(cs, s, np.array(offset) * s), method=method, tolerance=tol * s)
    if isinstance(got, Exception):
        # refused: then the unscaled stance is refused for the same reason (the range is
        # relative to the stance), never answered with something else
        assert isinstance(ref, Exception), (got, ref)
        assert type(got) is type(ref), (got, ref)
        return
    assert not isinstance(ref, Exception), ref
    assert got.is_empty == ref.is_empty
    if ref.is_empty:
        return
    back = (got.vertices - np.array(offset[:2]) * s) / s
    # each lies inside the true region and within `tol` of it (0 for the polyhedral projection)
    allowed = 2.5 * tol if method == "exact" else 1e-7
    assert _hausdorff(back, ref.vertices) <= allowed
    if method == "exact":
        # the unit-scale answer against the independent conic formulation
        for a in np.linspace(0.0, 2 * np.pi, 5, endpoint=False):
            d = np.array([np.cos(a), np.sin(a)])
            h = conic_support(cs, d)
            assert np.isfinite(h)
            assert h - ref.tolerance - 1e-6 <= polygon_support(ref.vertices, d) <= h + 1e-6


@settings(max_examples=25, deadline=None)
@given(
    xy=triangles(),
    log_mu=st.floats(-3.0, 12.0),
    log_scale=st.floats(-6.0, 6.0),
    z=st.floats(-5.0, 5.0),
    method=st.sampled_from(["exact", "polyhedral", "outer"]),
)
def test_flat_ground_is_the_support_triangle_for_every_friction_and_scale(
    xy, log_mu, log_scale, z, method
):
    s = 10.0**log_scale
    tri = xy * s + 3.0 * s
    cs = _flat(tri, 10.0**log_mu, z * s)
    r = feasible_region(cs, method=method, tolerance=1e-5 * s)
    assert _hausdorff(r.vertices, tri) <= 1e-5 * s  # closed form: the support triangle
    centroid = tri.mean(axis=0)
    assert r.contains(centroid)
    assert is_feasible(cs, centroid)
    assert not is_feasible(cs, centroid + 2.0 * (tri[0] - centroid))


@pytest.mark.parametrize("mu", [1e9, 1e12, 1e300])
def test_flat_unit_square_at_huge_friction_is_the_square(mu):
    """Before: area 0.5 at mu = 1e9 and empty at 1e12 for the exact method, 0.75 for the
    polyhedral one at 1e12."""
    for method in ("exact", "polyhedral", "outer"):
        r = feasible_region(_flat(UNIT, mu), method=method)
        assert abs(r.area - 1.0) <= 4 * 1e-4, (method, r.area)
        assert _hausdorff(r.vertices, UNIT) <= 1e-4


def test_flat_unit_triangle_at_mu_1e9_is_the_triangle_and_agrees_with_is_feasible():
    """Before: an empty exact region while is_feasible said True at the centroid."""
    tri = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
    cs = _flat(tri, 1e9)
    r = feasible_region(cs)
    assert abs(r.area - 0.5) <= 1e-3
    centroid = np.array([1 / 3, 1 / 3])
    assert r.contains(centroid) and is_feasible(cs, centroid)


def test_huge_friction_off_flat_ground_is_refused_naming_mu():
    """Before: stance ii said "unbounded" for mu 2 to 1e6 and "empty" at 1e12."""
    from stability import load_stance
    from tests.conftest import stance_files

    path = next(p for p in stance_files() if p.stem == "ii_uneven_mu0.2")
    cs = [Contact(c.position, c.normal, 1e12) for c in load_stance(path)]
    with pytest.raises(OutOfRangeError, match=r"mu: 1e\+12"):
        feasible_region(cs)
    with pytest.raises(OutOfRangeError, match="mu"):
        is_feasible(cs, [0.2, 0.15])
    cs2 = [Contact(c.position, c.normal, 2.0) for c in load_stance(path)]
    with pytest.raises(InputError, match="unbounded"):
        feasible_region(cs2)


@pytest.mark.parametrize("scale", [1e-6, 1e6, 1e9, 1e12])
def test_stance_ii_scaled_keeps_its_area(scale):
    """Before: stance ii scaled by 1e12 gave an empty region."""
    import json

    from stability import load_stance
    from tests.conftest import stance_files

    path = next(p for p in stance_files() if p.stem == "ii_uneven_mu0.2")
    ref = json.loads(path.read_text())["reference"]["exact_area_m2"]
    cs = [Contact(c.position * scale, c.normal, c.mu) for c in load_stance(path)]
    r = feasible_region(cs, tolerance=1e-5 * scale)
    assert not r.is_empty
    assert abs(r.area / scale**2 - ref) <= 2e-3 * ref
    inside = r.inscribed_circle()[0]
    assert is_feasible(cs, inside)


def test_out_of_range_values_are_refused_naming_them():
    with pytest.raises(OutOfRangeError, match=r"position\[0\]"):
        feasible_region(_flat([(0.0, 0.0), (1e13, 0.0), (0.0, 1e13)], 0.5))
    tiny_far = _flat([(1e9, 1e9), (1e9 + 1e-3, 1e9), (1e9, 1e9 + 1e-3)], 0.5)
    with pytest.raises(OutOfRangeError, match="stance size"):
        feasible_region(tiny_far)
    with pytest.raises(OutOfRangeError, match="tolerance"):
        feasible_region(_flat(UNIT, 0.5), tolerance=1e-9)
    tilted = [Contact([x, y, 0.1 * x], [0.1, 0, 1], 1e-6) for x, y in UNIT]
    with pytest.raises(OutOfRangeError, match="mu"):
        feasible_region(tilted)
