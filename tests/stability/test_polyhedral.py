"""Polyhedral (inscribed) and outer (circumscribed) regions against independent truths.

Truths used here, none of them the code under test:
- closed forms: the support triangle on flat ground and on one inclined plane (docs/math.md §8);
- an independent exact projection: enumerate every 4-column basis of the pyramid polytope,
  keep the feasible ones and take the hull of their CoM images (built from ``equilibrium.py``'s
  H and L and generators made here from ``Contact.frame()``, not from ``pyramid.py``);
- an independent LP feasibility test (scipy HiGHS) of region vertices and of points outside;
- the public stances' reference exact-cone areas (an independent SOCP refinement).
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from stability import Contact, feasible_region
from stability import polyhedral as P
from stability.cones import generators, halfspace_rows
from stability.equilibrium import com_matrix, equilibrium_matrix
from stability.geometry import hausdorff, polygon_area, signed_distance

STANCES = sorted((Path(__file__).resolve().parents[2] / "examples" / "stances").glob("*.json"))
B = np.array([0.0, 0.0, 1.0, 0.0])


# ------------------------------------------------------------------ independent oracles


def oracle_matrices(contacts, edges, outer=False):
    """``A = H W`` and ``C = L W`` built from equilibrium.py and Contact.frame() only."""
    mu_scale = 1.0 / math.cos(math.pi / edges) if outer else 1.0
    th = 2 * np.pi * np.arange(edges) / edges
    blocks = []
    for c in contacts:
        local = np.vstack(
            (c.mu * mu_scale * np.cos(th), c.mu * mu_scale * np.sin(th), np.ones(edges))
        )
        blocks.append(c.frame() @ local)
    k = len(contacts)
    W = np.zeros((3 * k, k * edges))
    for i, g in enumerate(blocks):
        W[3 * i : 3 * i + 3, i * edges : (i + 1) * edges] = g
    p = np.array([c.position for c in contacts])
    return equilibrium_matrix(p) @ W, com_matrix(p) @ W


def enumerate_region(contacts, edges, outer=False):
    """Exact projection by brute force: every basis, feasible ones only, hull of the images."""
    A, C = oracle_matrices(contacts, edges, outer)
    m = A.shape[1]
    combos = np.array(list(itertools.combinations(range(m), 4)))
    AB = A[:, combos].transpose(1, 0, 2)
    det = np.linalg.det(AB)
    ok = np.abs(det) > 1e-10
    lam = np.linalg.solve(AB[ok], np.broadcast_to(B, (int(ok.sum()), 4))[..., None])[..., 0]
    feas = np.all(lam >= -1e-11, axis=1)
    CB = C[:, combos[ok][feas]].transpose(1, 0, 2)
    pts = np.einsum("kij,kj->ki", CB, lam[feas])
    if len(pts) == 0:
        return pts
    span = np.ptp(pts, axis=0).max()
    size = max(np.ptp([c.position[:2] for c in contacts], axis=0).max(), 1e-9)
    if span <= 1e-9 * size:
        return pts[:1]
    centred = pts - pts.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[1] <= 1e-9 * size * math.sqrt(len(pts)):  # a segment
        d = centred @ np.linalg.svd(centred)[2][0]
        return pts[[int(d.argmin()), int(d.argmax())]]
    return pts[ConvexHull(pts).vertices]


def lp_infeasibility(A, b):
    """L1 distance of ``A lam = b`` from feasibility over ``lam >= 0`` (scipy HiGHS, with slacks
    so the LP is always feasible; the solution is checked, not trusted)."""
    r, m = A.shape
    M = np.hstack((A, np.eye(r), -np.eye(r)))
    cost = np.concatenate((np.zeros(m), np.ones(2 * r)))
    tight = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
    res = linprog(cost, A_eq=M, b_eq=b, bounds=(0, None), method="highs", options=tight)
    assert res.status == 0, res.message
    assert res.x.min() >= -1e-9 and np.abs(M @ res.x - b).max() <= 1e-9
    return float(res.fun)


def lp_feasible(contacts, xy, edges, outer=False):
    """Is the CoM ``xy`` feasible with the pyramids? (independent LP, oracle matrices)."""
    A, C = oracle_matrices(contacts, edges, outer)
    return lp_infeasibility(np.vstack((A, C)), np.concatenate((B, xy))) <= 1e-9


def stance_size(contacts):
    return float(np.ptp([c.position[:2] for c in contacts], axis=0).max())


def close(region_vertices, ref_vertices, size, tol=1e-9):
    return hausdorff(region_vertices, ref_vertices) <= tol * size


# ------------------------------------------------------------------ random stances


def _normal(tilt, azimuth):
    return np.array(
        [math.sin(tilt) * math.cos(azimuth), math.sin(tilt) * math.sin(azimuth), math.cos(tilt)]
    )


@st.composite
def uneven_stances(draw, k=3, max_tilt=0.8):
    """k contacts around a rough circle (non-collinear), heights +-0.3 m, tilts < max_tilt."""
    contacts = []
    radius = draw(st.floats(0.2, 1.5))
    for i in range(k):
        ang = 2 * math.pi * i / k + draw(st.floats(-0.4, 0.4))
        r = radius * draw(st.floats(0.6, 1.0))
        z = draw(st.floats(-0.3, 0.3))
        n = _normal(draw(st.floats(0.0, max_tilt)), draw(st.floats(0, 2 * math.pi)))
        mu = draw(st.floats(0.15, 1.2))
        contacts.append(Contact([r * math.cos(ang), r * math.sin(ang), z], n, mu))
    return contacts


def _upward(contacts, edges, outer=False):
    """Every pyramid generator points up (then the polytope is bounded and enumerable)."""
    scale = 1.0 / math.cos(math.pi / edges) if outer else 1.0
    mus = [c.mu * scale for c in contacts]
    pairs = zip(contacts, mus, strict=True)
    return all(c.normal[2] > m / math.sqrt(1 + m * m) + 1e-3 for c, m in pairs)


def in_cone(contact, force, edges, outer=False):
    """Is ``force`` a nonnegative combination of the oracle's generators? (HiGHS)"""
    A, _ = oracle_matrices([contact], edges, outer)
    W = np.linalg.lstsq(equilibrium_matrix(contact.position[None])[:3], A[:3], rcond=None)[0]
    return lp_infeasibility(W, force) <= 1e-9


# ------------------------------------------------------------------ closed forms


@settings(max_examples=40, deadline=None)
@given(
    pts=st.lists(
        st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=3, max_size=3, unique=True
    ),
    mu=st.floats(1e-3, 3.0),
    edges=st.integers(3, 40),
    outer=st.booleans(),
)
def test_flat_ground_is_the_support_triangle(pts, mu, edges, outer):
    xy = np.array(pts)
    u, v = xy[1] - xy[0], xy[2] - xy[0]
    area2 = abs(u[0] * v[1] - u[1] * v[0])
    size = np.ptp(xy, axis=0).max()
    if area2 < 1e-2 * size**2:
        return  # nearly collinear: covered by the collinear-input test
    cs = [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in xy]
    r = P.polyhedral_region(cs, edges, outer)
    assert len(r.vertices) == 3
    assert close(r.vertices, xy, size)
    assert polygon_area(r.vertices) > 0  # counter-clockwise


@settings(max_examples=30, deadline=None)
@given(
    slope=st.floats(0.0, 0.9),
    azimuth=st.floats(0, 2 * math.pi),
    edges=st.integers(3, 32),
    extra=st.floats(1.05, 3.0),
    outer=st.booleans(),
)
def test_one_inclined_plane_is_the_triangle(slope, azimuth, edges, extra, outer):
    n = _normal(slope, azimuth)
    # The vertical must lie inside every pyramid: inscribed pyramids hold a cone of mu cos(pi/n).
    mu = extra * math.tan(slope) / math.cos(math.pi / edges) + 1e-3
    xy = np.array([[0.0, 0.0], [0.6, 0.1], [0.2, 0.5]])
    z = -(xy @ n[:2]) / n[2]  # on the plane n . p = 0
    cs = [Contact([x, y, zz], n, mu) for (x, y), zz in zip(xy, z, strict=True)]
    r = P.polyhedral_region(cs, edges, outer)
    assert close(r.vertices, xy, 0.6)


# ------------------------------------------------------------------ independent projection


@settings(max_examples=40, deadline=None)
@given(cs=uneven_stances(), edges=st.integers(3, 6), outer=st.booleans())
def test_matches_vertex_enumeration_three_contacts(cs, edges, outer):
    if not _upward(cs, edges, outer):
        return
    ref = enumerate_region(cs, edges, outer)
    r = P.polyhedral_region(cs, edges, outer)
    assert r.is_empty == (len(ref) == 0)
    if len(ref):
        assert close(r.vertices, ref, stance_size(cs))


@settings(max_examples=25, deadline=None)
@given(cs=uneven_stances(k=4, max_tilt=0.6), edges=st.integers(3, 4))
def test_matches_vertex_enumeration_four_contacts(cs, edges):
    if not _upward(cs, edges):
        return
    ref = enumerate_region(cs, edges)
    r = P.polyhedral_region(cs, edges)
    assert r.is_empty == (len(ref) == 0)
    if len(ref):
        assert close(r.vertices, ref, stance_size(cs))


@settings(max_examples=25, deadline=None)
@given(cs=uneven_stances(k=2, max_tilt=0.7), edges=st.integers(3, 8))
def test_two_contacts_give_a_segment_point_or_empty(cs, edges):
    if not _upward(cs, edges):
        return
    ref = enumerate_region(cs, edges)
    r = P.polyhedral_region(cs, edges)
    assert len(r.vertices) <= 2
    assert r.is_empty == (len(ref) == 0)
    if len(ref):
        assert close(r.vertices, ref, stance_size(cs))
        # On the line through the two feet's horizontal projections (docs/math.md §4).
        a, b = cs[0].position[:2], cs[1].position[:2]
        h = (b - a) / np.linalg.norm(b - a)
        off = (r.vertices - a) @ np.array([-h[1], h[0]])
        assert np.all(np.abs(off) <= 1e-9 * stance_size(cs))


@settings(max_examples=15, deadline=None)
@given(cs=uneven_stances(), edges=st.integers(3, 5))
def test_fallback_matches_vertex_enumeration(cs, edges):
    if not _upward(cs, edges):
        return
    ref = enumerate_region(cs, edges)
    r = P.polyhedral_region(cs, edges, fast=False)
    assert r.is_empty == (len(ref) == 0)
    if len(ref):
        assert close(r.vertices, ref, stance_size(cs), tol=1e-7)


# ------------------------------------------------------------------ LP feasibility, nesting


@settings(max_examples=25, deadline=None)
@given(cs=uneven_stances(), edges=st.sampled_from([4, 8, 16]))
def test_vertices_feasible_and_outside_infeasible(cs, edges):
    if not _upward(cs, edges):
        return
    r = P.polyhedral_region(cs, edges)
    size = stance_size(cs)
    if r.is_empty:
        # Empty: no CoM anywhere is feasible (an LP without the CoM rows).
        A, _ = oracle_matrices(cs, edges)
        assert lp_infeasibility(A, B) > 1e-9
        return
    for v in r.vertices:
        assert lp_feasible(cs, v, edges)
    if len(r.vertices) >= 3:
        w = np.roll(r.vertices, -1, axis=0)
        e = w - r.vertices
        nrm = np.column_stack((e[:, 1], -e[:, 0])) / np.linalg.norm(e, axis=1)[:, None]
        for mid, n in zip(0.5 * (r.vertices + w), nrm, strict=True):
            assert not lp_feasible(cs, mid + 1e-5 * size * n, edges)
            assert lp_feasible(cs, mid - 1e-5 * size * n, edges) or r.area < 1e-8 * size**2


@settings(max_examples=30, deadline=None)
@given(cs=uneven_stances(), edges=st.sampled_from([3, 4, 6, 8, 12, 16]))
def test_inscribed_inside_outer_and_nested_in_edges(cs, edges):
    if not _upward(cs, 2 * edges):
        return
    inner = P.polyhedral_region(cs, edges)
    finer = P.polyhedral_region(cs, 2 * edges)  # its generators include the coarser ones
    size = stance_size(cs)
    if not inner.is_empty:
        assert np.all(signed_distance(finer.vertices, inner.vertices) >= -1e-9 * size)
    if _upward(cs, edges, outer=True) and not inner.is_empty:
        outer = P.polyhedral_region(cs, edges, outer=True)
        assert np.all(signed_distance(outer.vertices, inner.vertices) >= -1e-9 * size)


def test_public_stances_fast_path_and_reference_areas():
    for path in STANCES:
        d = json.loads(path.read_text())
        cs = [Contact(c["position"], c["normal"], c["mu"]) for c in d["contacts"]]
        ref = d["reference"]["exact_area_m2"]
        gaps = []
        for n in (8, 16, 32):
            before = dict(P.STATS)
            inner = P.polyhedral_region(cs, n)
            outer = P.polyhedral_region(cs, n, outer=True)
            assert P.STATS["fast"] == before["fast"] + 2, path.name  # contour tracking, certified
            assert inner.area <= ref * (1 + 2e-6), (path.name, n)
            assert outer.area >= ref * (1 - 2e-6), (path.name, n)
            gaps.append((ref - inner.area, outer.area - ref))
        if gaps[0][0] > 1e-6 * ref:  # curved region: the gaps shrink like 1/n^2
            for (gi0, go0), (gi1, go1) in itertools.pairwise(gaps):
                assert gi1 < 0.45 * gi0 and go1 < 0.45 * go0, (path.name, gaps)
        else:  # a support-triangle stance: every pyramid gives the triangle
            assert all(abs(g) <= 2e-6 * ref for pair in gaps for g in pair), (path.name, gaps)


# ------------------------------------------------------------------ k = 1, empty, bad inputs


def test_one_contact_point_or_empty():
    holds = Contact([0.3, -0.2, 0.1], _normal(0.2, 1.0), 0.5)  # tan(0.2) < 0.5
    r = P.polyhedral_region([holds], 8)
    assert np.allclose(r.vertices, [[0.3, -0.2]])
    slips = Contact([0.3, -0.2, 0.1], _normal(0.7, 1.0), 0.5)  # tan(0.7) > 0.5
    assert P.polyhedral_region([slips], 8).is_empty
    # Near the friction limit the pyramid's shape decides: compare with an LP on generators.
    e = np.array([0.0, 0.0, 1.0])
    for az in np.linspace(0, 2 * math.pi, 13):
        c = Contact([0, 0, 0], _normal(0.56, az), 0.5)  # tan(0.56) = 0.63: 0.5 < . < 0.707
        for outer in (False, True):
            r = P.polyhedral_region([c], 4, outer)
            assert r.is_empty == (not in_cone(c, e, 4, outer))


def test_low_friction_steep_terrain_is_empty():
    tilt = math.radians(40)
    cs = [  # every normal tilted +x: nothing balances the horizontal pushes with mu = 0.2
        Contact([0, 0, 0], _normal(tilt, 0.0), 0.2),
        Contact([0.5, 0.05, 0.1], _normal(tilt, 0.1), 0.2),
        Contact([0.15, 0.45, 0.0], _normal(tilt, -0.1), 0.2),
    ]
    A, _ = oracle_matrices(cs, 8)
    assert lp_infeasibility(A, B) > 1e-3
    for outer in (False, True):
        assert P.polyhedral_region(cs, 8, outer).is_empty
        assert feasible_region(cs, "outer" if outer else "polyhedral", edges=8).is_empty


def test_downward_normal_accepted_when_bounded():
    cs = [
        Contact([0, 0, 0], [0, 0, 1], 0.3),
        Contact([0.6, 0.0, 0.0], [0, 0, 1], 0.3),
        Contact([0.3, 0.5, 0.2], _normal(math.radians(96), math.pi / 2), 0.05),  # n_z < 0
    ]
    assert cs[2].normal[2] < 0
    ref = enumerate_region(cs, 6)
    r = P.polyhedral_region(cs, 6)
    assert len(ref) and close(r.vertices, ref, 0.6)


def test_unbounded_projection_raises():
    cs = [  # two opposing walls at different heights can squeeze without limit
        Contact([0, 0, 0.0], [1, 0, 0], 1.0, name="left"),
        Contact([0.5, 0, 0.3], [-1, 0, 0], 1.0, name="right"),
        Contact([0.2, 0.4, 0.0], [0, 0, 1], 0.5, name="floor"),
    ]
    with pytest.raises(ValueError, match="unbounded"):
        P.polyhedral_region(cs, 8)
    with pytest.raises(ValueError, match="unbounded"):
        P.polyhedral_region(cs, 8, fast=False)


@pytest.mark.parametrize("edges", [2, 0, -3, 2.5, 8.0, "8", True, None])
def test_bad_edges(edges):
    cs = [Contact([0, 0, 0], [0, 0, 1], 0.5), Contact([1, 0, 0], [0, 0, 1], 0.5)]
    with pytest.raises(ValueError, match="edges"):
        P.polyhedral_region(cs, edges)
    with pytest.raises(ValueError, match="edges"):
        generators(cs, edges)


@pytest.mark.parametrize(
    "xy", [[(0, 0), (0.5, 0.5), (1, 1)], [(0, 0), (0, 0), (0, 0)], [(0.2, 0.1)] * 2]
)
def test_collinear_or_coincident_contacts(xy):
    cs = [Contact([x, y, 0.1 * i], [0, 0, 1], 0.5) for i, (x, y) in enumerate(xy)]
    with pytest.raises(ValueError, match=r"collinear|coincide"):
        P.polyhedral_region(cs, 8)


def test_generators_lie_on_the_cone_and_rows_hold_them():
    c = Contact([0.1, 0.2, 0.3], _normal(0.5, 2.0), 0.7)
    for outer in (False, True):
        g = generators([c], 7, outer)[0]
        mu = 0.7 / math.cos(math.pi / 7) if outer else 0.7
        fn = c.normal @ g
        tang = np.linalg.norm(g - np.outer(c.normal, fn), axis=0)
        assert np.allclose(fn, 1.0) and np.allclose(tang, mu * fn)
        rows = halfspace_rows(c, 7, outer)
        assert np.all(rows @ g <= 1e-12)  # generators on or inside every face
        # each generator lies on exactly two faces
        assert np.all((np.abs(rows @ g) <= 1e-12).sum(axis=0) == 2)
    # Circumscribed faces are tangent to the cone: the cone's axis-circle touches each face.
    rows = halfspace_rows(c, 7, outer=True)
    R = c.frame()
    for j in range(7):
        ang = 2 * math.pi * (j + 0.5) / 7
        f = R @ np.array([0.7 * math.cos(ang), 0.7 * math.sin(ang), 1.0])
        assert abs(rows[j] @ f) <= 1e-12


@settings(max_examples=50, deadline=None)
@given(
    pts=st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=3, max_size=5),
    squash=st.sampled_from([1.0, 1e-4, 1e-8, 1e-10, 0.0]),
)
def test_collinearity_pretest_never_skips_a_rejection(pts, squash):
    from stability.contact import check_not_collinear

    xy = np.array(pts) * np.array([1.0, squash])
    p = np.column_stack((xy, np.zeros(len(xy))))
    cs = [Contact(q, [0, 0, 1], 0.5) for q in p]
    if P._clearly_not_collinear(p):
        check_not_collinear(cs)  # must not raise


@pytest.mark.parametrize("edges", [4, 8])
@pytest.mark.parametrize("outer", [False, True])
def test_regression_near_duplicate_support_points(edges, outer):
    # Found by test_methods: support points 1e-12 apart at a corner once made the vertex
    # clean-up drop a true vertex (outer area 0.029 instead of 0.085).
    cs = [
        Contact([-0.5, 0, 0], _normal(1e-12, 1.0), 1.0),
        Contact([0, 0.5, 0], _normal(0.5, 0.0), 0.5),
        Contact([0, 0, 0.25], _normal(1.0, 0.0), 0.25),
    ]
    ref = enumerate_region(cs, edges, outer)
    r = P.polyhedral_region(cs, edges, outer)
    assert close(r.vertices, ref, 0.5)
    assert abs(r.area - polygon_area(ref)) <= 1e-9


def test_regression_fallback_converges_on_tiny_offsets():
    # 1e-7 m offsets make the fast path's certificate fail; HiGHS round-off once kept the
    # incremental projection adding points forever.
    cs = [
        Contact([0, 0, 0], _normal(0.5, 0.0), 0.5),
        Contact([0.5, 1e-7, 0], [0, 0, 1], 1.0),
        Contact([0, -0.375, 0], [0, 0, 1], 1.0),
    ]
    for outer in (False, True):
        ref = enumerate_region(cs, 4, outer)
        r = P.polyhedral_region(cs, 4, outer, fast=False)
        assert close(r.vertices, ref, 0.5, tol=1e-7)
    r16 = P.polyhedral_region(cs, 16, outer=True)
    assert len(r16.vertices) >= 3
