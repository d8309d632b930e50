"""Cross-method properties on random uneven stances: pyramids against the conic exact method,
everything against an independent conic feasibility solve (conic_reference.py)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conic_reference import conic_feasible
from hypothesis import example, given, settings
from hypothesis import strategies as st
from stances_strategies import (
    in_triangle,
    support_triangle_hausdorff,
    tilted_normal,
    triangles,
    uneven_stances,
)

from stability import Contact, feasible_region, force_witness, is_feasible
from stability.socp import socp_region

try:
    from stability.polyhedral import polyhedral_region  # noqa: F401

    HAVE_POLY = True
except ImportError:  # pragma: no cover - only while polyhedral.py is not on main
    HAVE_POLY = False
needs_poly = pytest.mark.skipif(not HAVE_POLY, reason="stability/polyhedral.py not available")

EDGES = st.sampled_from([4, 8, 16])


def inside(a_vertices, b, tol):
    """Every vertex of polygon a lies within tol of region b (convex: vertices suffice)."""
    v = np.asarray(a_vertices).reshape(-1, 2)
    return bool(np.all(b.contains(v, tol=tol))) if len(v) else True


def scaled_mu(contacts, factor):
    return [Contact(c.position, c.normal, c.mu * factor, c.name) for c in contacts]


@needs_poly
@settings(max_examples=15, deadline=None)
@given(
    tri=triangles(),
    mu=st.floats(0.05, 2.0),
    edges=EDGES,
    method=st.sampled_from(["polyhedral", "outer"]),
)
def test_flat_ground_triangle_for_pyramids(tri, mu, edges, method):
    cs = [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in tri]
    r = feasible_region(cs, method=method, edges=edges)
    assert np.all(in_triangle(r.vertices, tri, 1e-9))
    assert support_triangle_hausdorff(r.vertices, tri) <= 1e-9


@needs_poly
@settings(max_examples=15, deadline=None)
@given(
    tri=triangles(),
    slope=st.floats(0.0, 0.8),
    azimuth=st.floats(0.0, 2 * np.pi),
    extra=st.floats(1.05, 3.0),
    edges=EDGES,
    method=st.sampled_from(["polyhedral", "outer"]),
)
def test_one_inclined_plane_is_the_triangle_for_pyramids(tri, slope, azimuth, extra, edges, method):
    # Normal components are >= 0 for either pyramid, so the region lies in the triangle; each
    # vertex is reached when the vertical force lies in the pyramid, which mu cos(pi/n) >=
    # tan(slope) guarantees for the inscribed one whatever the azimuth.
    n = tilted_normal(slope, azimuth)
    mu = extra * np.tan(slope) / np.cos(np.pi / edges) + 1e-3
    cs = [Contact([x, y, -(n[0] * x + n[1] * y) / n[2]], n, mu) for x, y in tri]
    r = feasible_region(cs, method=method, edges=edges)
    assert np.all(in_triangle(r.vertices, tri, 1e-9))
    assert support_triangle_hausdorff(r.vertices, tri) <= 1e-9


@needs_poly
@settings(max_examples=25, deadline=None)
@given(cs=uneven_stances(mu_scale=1 / np.cos(np.pi / 4)), edges=EDGES)
def test_pyramids_sandwich_the_exact_region(cs, edges):
    tol = 1e-4
    exact = socp_region(cs, tol)
    poly = feasible_region(cs, method="polyhedral", edges=edges)
    outer = feasible_region(cs, method="outer", edges=edges)
    shrunk = socp_region(scaled_mu(cs, np.cos(np.pi / edges)), tol)
    size = 1e-9
    # polyhedral(edges) inside exact (the exact polygon misses at most its tolerance).
    assert inside(poly.vertices, exact, exact.tolerance + size)
    # exact inside outer(edges).
    assert inside(exact.vertices, outer, size)
    # the cone of half-angle atan(mu cos(pi/edges)) fits inside every inscribed pyramid.
    assert inside(shrunk.vertices, poly, size)
    assert poly.area <= exact.area + 2 * tol + 1e-9
    assert exact.area <= outer.area + 1e-9
    if exact.is_empty:
        assert poly.is_empty


# A contact at its friction limit for the vertical (23.26 deg tilt, mu 0.4297, critical
# 0.42985): the exact region loses an 8.6e-6 m^2 sliver at c0 that every circumscribed pyramid
# below about 120 edges keeps, so outer - inner does not shrink from 4 to 32 edges there.
_AT_LIMIT = [
    Contact([0.0, 0.0, 0.0], [0.395, 0.0, 0.919], 0.4297, "c0"),
    Contact([0.5, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0, "c1"),
    Contact([0.0, 0.5, 0.0], [0.0, 0.0, 1.0], 1.0, "c2"),
]


@needs_poly
@settings(max_examples=10, deadline=None)
@example(cs=_AT_LIMIT)
@given(cs=uneven_stances(mu_scale=1 / np.cos(np.pi / 4)))
def test_pyramid_areas_converge_monotonically(cs):
    # Generators of n edges are among those of 2n, so inscribed areas grow with n; the
    # circumscribed pyramids are not nested (their faces sit at odd multiples of pi/n), but
    # they too close in on the exact area: an n-edge pyramid lies between the cones of
    # mu cos(pi/n) and mu / cos(pi/n), so its region lies between those exact regions, which
    # tend to the exact one as n grows (a ratio of gaps would not: near a contact at its
    # friction limit the region jumps with mu).
    tol = 1e-5
    exact = socp_region(cs, tol)
    edges = (4, 8, 16, 32)
    inner = [feasible_region(cs, method="polyhedral", edges=e).area for e in edges]
    outer = [feasible_region(cs, method="outer", edges=e).area for e in edges]
    assert all(a <= b + 1e-12 for a, b in itertools.pairwise(inner))
    assert all(o >= exact.area - 1e-12 for o in outer)
    assert inner[-1] <= exact.area + 1e-4 and exact.area <= outer[-1] + 1e-12
    for e, a, o in ((edges[0], inner[0], outer[0]), (edges[-1], inner[-1], outer[-1])):
        c = np.cos(np.pi / e)
        for scaled, bound, sign in ((c, a, 1.0), (1 / c, o, -1.0)):
            ref = socp_region(scaled_mu(cs, scaled), tol)
            v = np.asarray(ref.vertices, float).reshape(-1, 2)
            slack = tol * float(np.sum(np.linalg.norm(v - np.roll(v, 1, axis=0), axis=1)))
            assert sign * (bound - ref.area) >= -(slack + 1e-12), (e, scaled, bound, ref.area)


@settings(max_examples=20, deadline=None)
@given(cs=uneven_stances(), seed=st.integers(0, 2**31 - 1))
def test_contains_and_is_feasible_agree_with_independent_solver(cs, seed):
    tol = 1e-4
    r = socp_region(cs, tol)
    if r.is_empty:
        for xy in ([0.0, 0.0], [0.2, -0.1]):
            assert conic_feasible(cs, xy) is False
            assert not is_feasible(cs, xy)
        return
    rng = np.random.default_rng(seed)
    box = np.asarray(r.outer_vertices)
    lo, hi = box.min(axis=0) - 0.05, box.max(axis=0) + 0.05
    pts = rng.uniform(lo, hi, size=(40, 2))
    if len(r.vertices) >= 3:
        c, rad = r.inscribed_circle()
        pts = np.vstack((pts, c + rad * rng.uniform(-0.7, 0.7, size=(10, 2))))
    margin = r.margin(pts)
    away = np.abs(margin) > 2 * r.tolerance + 1e-9
    assert np.any(away)
    for p, m in zip(pts[away], margin[away], strict=True):
        truth = conic_feasible(cs, p)
        assert truth is not None
        assert bool(r.contains(p)) == truth == (m > 0), (p, m)
        assert is_feasible(cs, p) == truth, (p, m)


def pyramid_lp_margin(cs, xy, edges: int) -> float:
    """The largest ``t`` with every pyramid-generator weight ``>= t`` holding the CoM at ``xy``
    (weight 1, the six wrench equations written out), by HiGHS at 1e-10: ``> 0`` strictly
    inside the polyhedral region, ``< 0`` outside (the cone margin ``is_feasible`` is
    documented to within about 1e-6 of the weight)."""
    from scipy.optimize import linprog

    from stability.cones import inscribed_generators

    normals = np.array([c.normal for c in cs], dtype=float)
    gens = np.asarray(inscribed_generators(normals, np.array([c.mu for c in cs]), edges))
    cols = [
        np.concatenate(
            [gens[i, :, j], np.cross(np.asarray(c.position, dtype=float), gens[i, :, j])]
        )
        for i, c in enumerate(cs)
        for j in range(gens.shape[2])
    ]
    a = np.array(cols).T
    n = a.shape[1]
    res = linprog(
        np.r_[np.zeros(n), -1.0],
        A_ub=np.hstack([-np.eye(n), np.ones((n, 1))]),
        b_ub=np.zeros(n),
        A_eq=np.hstack([a, np.zeros((6, 1))]),
        b_eq=np.array([0.0, 0.0, 1.0, xy[1], -xy[0], 0.0]),
        bounds=[(None, None)] * n + [(None, 1.0)],
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    assert res.status == 0, res.message
    return float(-res.fun)


#: A sliver drawn by hypothesis (c2 1e-5 m off c1's line): the point 1.4e-6 m outside the
#: polygon is 3.2e-7 of the weight outside the pyramids (HiGHS), within is_feasible's tolerance.
SLIVER = [
    Contact([0.0, -0.5, 0.0], [0.55274162, 0.51091373, 0.65836454], 0.36227710040138583, "c0"),
    Contact([-0.2390971, 0.0, 0.27720314], [0.0, 0.0, 1.0], 0.3333333333333333, "c1"),
    Contact(
        [-1.51460396e-01, 1.0e-05, 7.91109916e-02],
        [0.4167938, 0.38634992, 0.82281023],
        0.7475104175532843,
        "c2",
    ),
]


@needs_poly
@settings(max_examples=15, deadline=None)
@given(cs=uneven_stances(), seed=st.integers(0, 2**31 - 1), edges=st.sampled_from([4, 8]))
@example(cs=SLIVER, seed=2**31 - 1, edges=4)
def test_polyhedral_is_feasible_agrees_with_polyhedral_region(cs, seed, edges):
    """The region polygon and the point query agree wherever the query's contract promises an
    answer: more than 1e-6 of the weight from the pyramids' boundary in the independent LP's
    cone margin (on slivers that is several micrometres of CoM, more than 1e-7 m)."""
    r = feasible_region(cs, method="polyhedral", edges=edges)
    if r.is_empty or len(r.vertices) < 3:
        return
    rng = np.random.default_rng(seed)
    lo, hi = r.vertices.min(axis=0) - 0.05, r.vertices.max(axis=0) + 0.05
    pts = rng.uniform(lo, hi, size=(30, 2))
    m = r.margin(pts)
    for p, mp in zip(pts, m, strict=True):
        t = pyramid_lp_margin(cs, p, edges)
        if abs(mp) > 1e-7:  # the polygon against the independent LP
            assert (mp > 0) == (t > 0) or abs(t) <= 1e-6, (p, mp, t)
        if abs(t) > 1e-6:
            assert is_feasible(cs, p, method="polyhedral", edges=edges) == (t > 0), (p, mp, t)
            assert bool(r.contains(p)) == (t > 0), (p, mp, t)


def steep_low_friction(k, tilt_deg, mu, az=0.3):
    n = tilted_normal(np.radians(tilt_deg), az)
    pts = [[0, 0, 0], [0.5, 0.05, 0.1], [0.1, 0.4, 0.2], [0.45, 0.5, -0.1]][:k]
    return [Contact(p, n, mu) for p in pts]


@pytest.mark.parametrize("k", [1, 2, 3, 4])
@pytest.mark.parametrize("tilt_deg,mu", [(30, 0.3), (45, 0.5), (20, 0.1)])
def test_low_friction_on_steep_terrain_is_empty_for_every_method(k, tilt_deg, mu):
    # Every cone lies strictly on one side of a vertical plane: no force sum can be vertical.
    cs = steep_low_friction(k, tilt_deg, mu)
    assert conic_feasible(cs, [0.2, 0.2]) is False
    assert socp_region(cs).is_empty
    assert feasible_region(cs, method="exact").is_empty
    assert not is_feasible(cs, [0.2, 0.2])
    assert force_witness(cs, [0.2, 0.2]) is None
    if HAVE_POLY and k >= 3:
        for method in ("polyhedral", "outer"):
            assert feasible_region(cs, method=method, edges=8).is_empty


def independent_residual(cs, forces, xy):
    """The six equilibrium equations written out here: sum f = e, sum p x f = (y, -x, 0)."""
    f = np.asarray(forces)
    net = f.sum(axis=0) - [0, 0, 1]
    torque = sum(np.cross(c.position, fi) for c, fi in zip(cs, f, strict=True))
    torque = torque - np.array([xy[1], -xy[0], 0.0])
    return float(np.max(np.abs(np.concatenate((net, torque)))))


def angle_from_normal(c, f):
    fn = np.dot(f, c.normal)
    ft = np.linalg.norm(f - fn * c.normal)
    return np.arctan2(ft, fn)


@settings(max_examples=20, deadline=None)
@given(cs=uneven_stances(), seed=st.integers(0, 2**31 - 1), mass=st.floats(1.0, 80.0))
def test_force_witness_holds_the_com(cs, seed, mass):
    r = socp_region(cs, 1e-4)
    if len(r.vertices) < 3:
        return
    rng = np.random.default_rng(seed)
    c, rad = r.inscribed_circle()
    xy = c + rad * rng.uniform(-0.6, 0.6, size=2)
    w = force_witness(cs, xy)
    assert w is not None and not w.newtons
    assert independent_residual(cs, w.forces, xy) < 1e-8
    assert w.residual < 1e-8
    for ci, fi, mi in zip(cs, w.forces, w.cone_margins, strict=True):
        # inside the cone, and the reported margin is the distance to the cone surface
        ang = angle_from_normal(ci, fi)
        assert ang <= np.arctan(ci.mu) + 1e-9
        dist = np.linalg.norm(fi) * np.sin(np.arctan(ci.mu) - ang)
        assert mi == pytest.approx(dist, abs=1e-9)
    # the max-min margin is at least that of any other equilibrium: e.g. a vertex witness
    assert w.min_margin >= -1e-12
    wn = force_witness(cs, xy, mass=mass)
    np.testing.assert_allclose(wn.forces, w.forces * mass * 9.81, rtol=1e-6, atol=1e-6)
    assert wn.newtons
    np.testing.assert_allclose(wn.forces.sum(axis=0), [0, 0, mass * 9.81], atol=1e-6)


# Stances on which hypothesis found polyhedral/outer failures (kept explicit so that CI, which
# starts without a hypothesis database, checks them every run).
def _n(tilt, az=0.0):
    return tilted_normal(tilt, az)


# Found by test_pyramid_areas_converge_monotonically: circumscribed regions that miss parts of
# the true region (up to 0.14 m in support value, checked against conic_reference), and an
# inscribed 32-pyramid region smaller than the 16-pyramid one.
AREA_STANCE_A = [
    Contact([-0.5, 0, 0], _n(1e-12, 1.0), 1.0),
    Contact([0, 0.5, 0], _n(0.5), 0.5),
    Contact([0, 0, 0.25], _n(1.0), 0.25),
]
AREA_STANCE_B = [
    Contact([-0.5, 0, 0], _n(1e-12, 1.0), 1.0),
    Contact([0, 0.5, 0], [0, 0, 1], 0.5),
    Contact([0, 0, 0.25], _n(1.0), 0.203125),
]


@needs_poly
@pytest.mark.parametrize("cs", [AREA_STANCE_A, AREA_STANCE_B], ids=["A", "B"])
def test_pyramid_area_regressions(cs):
    exact = socp_region(cs, 1e-5)
    inner = [feasible_region(cs, method="polyhedral", edges=e) for e in (4, 8, 16, 32)]
    outer = [feasible_region(cs, method="outer", edges=e) for e in (4, 8, 16, 32)]
    for a, b in itertools.pairwise(inner):
        assert a.area <= b.area + 1e-12
    for o in outer:
        assert inside(exact.vertices, o, 1e-9), o.edges


REGRESSION_STANCES = [
    (
        "outer",
        16,
        [
            Contact([0, 0, 0], [np.sin(0.5), 0, np.cos(0.5)], 0.5),
            Contact([0.5, 1e-7, 0], [0, 0, 1], 1.0),
            Contact([0, -0.375, 0], [0, 0, 1], 1.0),
        ],
    ),
    (
        "outer",
        16,
        [
            Contact([0, 1e-10, 0], [3.99528163e-01, 4.76274685e-08, 9.16720921e-01], 0.2),
            Contact([0.5, 1e-7, 0], [0, 0, 1], 0.8222908864166587),
            Contact([0, -0.3677845, 0], [0, 0, 1], 0.6812020739673703),
        ],
    ),
    (
        "polyhedral",
        16,
        [
            Contact([0, 0, 0], [0.47942554, 0, 0.87758256], 0.5),
            Contact([0.5, 1e-7, 0], [0, 0, 1], 1.0),
            Contact([0, -0.5, 0], [0, 0, 1], 0.5),
        ],
    ),
]


@needs_poly
@pytest.mark.parametrize("method,edges,cs", REGRESSION_STANCES)
def test_pyramid_regressions_against_exact(method, edges, cs):
    exact = socp_region(cs, 1e-5)
    r = feasible_region(cs, method=method, edges=edges)
    if method == "outer":
        assert inside(exact.vertices, r, 1e-9)
    else:
        assert inside(r.vertices, exact, exact.tolerance + 1e-9)
