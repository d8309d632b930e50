"""The conic exact method (stability/socp.py) against closed forms and an independent conic
formulation (tests/stability/conic_reference.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conic_reference import conic_support, polygon_support
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from stances_strategies import (
    in_triangle,
    support_triangle_hausdorff,
    tilted_normal,
    triangles,
    uneven_stances,
)

from stability import Contact, load_stance
from stability.socp import socp_region

DIRS = np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 90, endpoint=False)])


def check_against_reference(contacts, region, dirs=DIRS):
    """Inner polygon inside the true region, true region within region.tolerance of it, and
    the outer polygon around the true region: support values from the independent solver."""
    for d in dirs:
        h_true = conic_support(contacts, d)
        h_in = polygon_support(region.vertices, d)
        h_out = polygon_support(region.outer_vertices, d)
        assert h_in <= h_true + 1e-8, (d, h_in, h_true)
        assert h_true - h_in <= region.tolerance + 1e-8, (d, h_true - h_in, region.tolerance)
        assert h_out >= h_true - 1e-8, (d, h_out, h_true)


@settings(max_examples=25, deadline=None)
@given(tri=triangles(), mu=st.floats(0.05, 2.0), tol=st.sampled_from([1e-4, 1e-5, 1e-6]))
def test_flat_ground_is_the_support_triangle(tri, mu, tol):
    cs = [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in tri]
    r = socp_region(cs, tol)
    assert r.tolerance <= tol
    assert np.all(in_triangle(r.vertices, tri, 1e-9))
    assert support_triangle_hausdorff(r.vertices, tri) <= r.tolerance + 1e-9


@settings(max_examples=20, deadline=None)
@given(
    tri=triangles(),
    slope=st.floats(0.0, 0.9),
    azimuth=st.floats(0.0, 2 * np.pi),
    extra=st.floats(1.05, 3.0),
)
def test_one_inclined_plane_is_the_triangle(tri, slope, azimuth, extra):
    n = tilted_normal(slope, azimuth)
    mu = extra * np.tan(slope) + 1e-3
    # z on the plane through the origin with normal n: n . p = 0.
    cs = [Contact([x, y, -(n[0] * x + n[1] * y) / n[2]], n, mu) for x, y in tri]
    r = socp_region(cs, 1e-5)
    assert np.all(in_triangle(r.vertices, tri, 1e-9))
    assert support_triangle_hausdorff(r.vertices, tri) <= r.tolerance + 1e-8


@settings(max_examples=15, deadline=None)
@given(cs=uneven_stances())
def test_random_uneven_stances_match_independent_conic_solver(cs):
    r = socp_region(cs, 1e-4)
    if r.is_empty:
        assert conic_support(cs, [1.0, 0.0]) == -np.inf
        return
    assert r.tolerance <= 1e-4
    check_against_reference(cs, r, DIRS[::3])


@settings(max_examples=8, deadline=None)
@given(cs=uneven_stances(k=4))
def test_four_contacts_match_independent_conic_solver(cs):
    r = socp_region(cs, 1e-4)
    if r.is_empty:
        assert conic_support(cs, [1.0, 0.0]) == -np.inf
        return
    check_against_reference(cs, r, DIRS[::3])


@pytest.mark.parametrize("tol", [1e-4, 1e-6])
def test_curved_public_stance_certificate(tol, public_stance_path):
    cs = load_stance(public_stance_path)
    r = socp_region(cs, tol)
    assert 0 < r.tolerance <= tol
    check_against_reference(cs, r, DIRS[::2])


@pytest.fixture(params=["ii_uneven_mu0.2", "vi_quadruped"])
def public_stance_path(request):
    return Path(__file__).resolve().parents[2] / "examples" / "stances" / f"{request.param}.json"


def test_one_contact_is_a_point_or_empty():
    # Vertical inside the cone iff the normal's tilt is at most atan(mu).
    for tilt, mu in [(0.0, 0.1), (0.3, 0.4), (0.5, 0.5), (0.6, 0.5)]:
        c = Contact([0.3, -0.2, 0.1], tilted_normal(tilt, 1.0), mu)
        r = socp_region([c])
        if tilt <= np.arctan(mu):
            np.testing.assert_allclose(r.vertices, [[0.3, -0.2]])
        else:
            assert r.is_empty


def two_contact_segment(c1, c2):
    """docs/math.md §7 by an LP of its own in (beta, g): f_1 = g h + beta e,
    f_2 = -g h + (1 - beta) e, both in their (in-plane) cones; s = (1-beta) L + (z2-z1) g."""
    d = c2.position[:2] - c1.position[:2]
    L = np.linalg.norm(d)
    h3 = np.array([d[0] / L, d[1] / L, 0.0])
    e = np.array([0.0, 0.0, 1.0])

    def holds_vertical(c):
        return np.arccos(np.clip(c.normal[2], -1, 1)) <= np.arctan(c.mu)

    cons = []
    for c, sign in ((c1, 1.0), (c2, -1.0)):
        # Forces in the plane span(h, e); the cone (mu n.f >= |f - (n.f) n|) restricted there:
        # sample the in-plane cone by its boundary rays a in [a-, a+], with f = b (a h + e).
        q = np.array([h3, e]) @ (np.eye(3) - (1 + c.mu**2) * np.outer(c.normal, c.normal))
        Q = q @ np.array([h3, e]).T
        disc = Q[0, 1] ** 2 - Q[0, 0] * Q[1, 1]
        if disc < 0:
            # The plane meets this cone only at 0: the other contact carries the weight alone.
            other = c2 if c is c1 else c1
            if holds_vertical(other):
                return other.position[:2], other.position[:2]
            return None
        roots = np.sort(np.roots([Q[0, 0], 2 * Q[0, 1], Q[1, 1]]).real)
        cons.append((sign, roots))
    (_, (a1m, a1p)), (_, (a2m, a2p)) = cons
    # Variables (beta, g): a1m beta <= g <= a1p beta; -a2p (1-beta) <= g <= -a2m (1-beta)
    A = [[a1m, -1], [-a1p, 1], [a2p, -1], [-a2m, 1]]
    b = [0, 0, a2p, -a2m]
    dz = c2.position[2] - c1.position[2]
    out = []
    for sgn in (1.0, -1.0):
        res = linprog(
            c=sgn * np.array([-L, dz]),
            A_ub=A,
            b_ub=b,
            bounds=[(0, 1), (None, None)],
            method="highs",
        )
        if res.status == 2:
            return None
        out.append(sgn * (res.fun) + L)
    lo, hi = sorted(out)
    return c1.position[:2] + lo * d / L, c1.position[:2] + hi * d / L


@settings(max_examples=20, deadline=None)
@given(cs=uneven_stances(k=3, tilt_factor=0.7))
def test_two_contacts_give_the_closed_form_segment(cs):
    c1, c2 = cs[0], cs[1]
    r = socp_region([c1, c2], 1e-5)
    ref = two_contact_segment(c1, c2)
    if ref is None:
        assert r.is_empty
        return
    a, b = ref
    if np.linalg.norm(b - a) < 1e-6:
        assert len(r.vertices) >= 1
        assert np.min(np.linalg.norm(r.vertices - a, axis=1)) <= 1e-5 + 1e-6
        return
    assert len(r.vertices) == 2
    got = r.vertices[np.argsort(r.vertices @ (b - a))]
    np.testing.assert_allclose(got, [a, b], atol=r.tolerance + 1e-8)


def test_low_friction_on_steep_terrain_is_empty():
    # All normals tilted 35 deg towards +x, mu = 0.3 < tan 35: every cone lies in x > 0.
    n = tilted_normal(np.radians(35), 0.0)
    cs = [Contact(p, n, 0.3) for p in ([0, 0, 0], [0.5, 0.05, 0.1], [0.1, 0.4, 0.2])]
    assert socp_region(cs).is_empty
    assert conic_support(cs, [1.0, 0.0]) == -np.inf


def test_collinear_and_coincident_contacts_are_rejected():
    flat = [0, 0, 1]
    with pytest.raises(ValueError, match="collinear"):
        socp_region([Contact([x, 2 * x, 0], flat, 0.5) for x in (0.0, 0.3, 0.7)])
    with pytest.raises(ValueError, match="coincide"):
        socp_region([Contact([0.1, 0.1, z], flat, 0.5) for z in (0.0, 0.3, 0.7)])


def test_unbounded_region_names_the_contacts():
    # Two walls facing each other with cones reaching below the horizontal: squeezing forces
    # balance any torque.
    cs = [
        Contact([0, 0, 0], [1, 0, 0.3], 0.5, name="LF"),
        Contact([1, 0, 0], [-1, 0, 0.3], 0.5, name="RF"),
        Contact([0.5, 1, 0], [0, 0, 1], 0.5, name="LH"),
    ]
    with pytest.raises(ValueError, match=r"unbounded.*LF.*RF"):
        socp_region(cs)
    assert conic_support(cs, [0.0, 1.0]) == np.inf


def test_cone_below_horizontal_but_bounded_region_is_certified():
    cs = [
        Contact([0, 0, 0], [1, 0, 0.5], 0.6),
        Contact([1, 0, 0], [0, 0, 1], 0.5),
        Contact([0.5, 1, 0], [0, 0, 1], 0.5),
    ]
    assert not cs[0].is_upward
    r = socp_region(cs, 1e-4)
    check_against_reference(cs, r, DIRS[::3])


def test_bad_tolerance():
    cs = [Contact([x, y, 0], [0, 0, 1], 0.5) for x, y in ((0, 0), (1, 0), (0, 1))]
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="tolerance"):
            socp_region(cs, bad)


@pytest.mark.parametrize("name", ["ii_uneven_mu0.2", "vi_quadruped", "i_flat"])
def test_barrier_oracle_is_certified_too(name, monkeypatch):
    import stability.socp as socp

    monkeypatch.setattr(socp, "ORACLE", "barrier")
    path = Path(__file__).resolve().parents[2] / "examples" / "stances" / f"{name}.json"
    cs = load_stance(path)
    r = socp.socp_region(cs, 1e-4)
    assert r.tolerance <= 1e-4
    check_against_reference(cs, r, DIRS[::2])


def test_barrier_oracle_on_a_bounded_region_with_a_cone_below_horizontal(monkeypatch):
    import stability.socp as socp

    monkeypatch.setattr(socp, "ORACLE", "barrier")
    cs = [
        Contact([0, 0, 0], [1, 0, 0.5], 0.6),
        Contact([1, 0, 0], [0, 0, 1], 0.5),
        Contact([0.5, 1, 0], [0, 0, 1], 0.5),
    ]
    r = socp.socp_region(cs, 1e-4)
    check_against_reference(cs, r, DIRS[::3])
