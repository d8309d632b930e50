"""is_feasible / force_witness: closed forms on flat ground and bad input."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from stability import Contact, ForceWitness, force_witness, is_feasible
from stability.feasibility.conic import SOLVES
from tests.stability.conic_reference import conic_feasible
from tests.stability.stances_strategies import triangles, uneven_stances

STANCES = Path(__file__).resolve().parents[3] / "examples" / "stances"

FLAT = [
    Contact([0.0, 0.0, 0.0], [0, 0, 1], 0.5, name="LF"),
    Contact([0.5, 0.05, 0.0], [0, 0, 1], 0.5, name="RF"),
    Contact([0.15, 0.45, 0.0], [0, 0, 1], 0.5, name="LH"),
]


def barycentric(tri, p):
    a, b, c = np.asarray(tri)
    lam = np.linalg.solve(np.column_stack((b - a, c - a)), np.asarray(p) - a)
    return np.array([1 - lam.sum(), lam[0], lam[1]])


@settings(max_examples=30, deadline=None)
@given(tri=triangles(), mu=st.floats(0.05, 1.5), w=st.tuples(*[st.floats(-0.3, 1.3)] * 3))
@example(
    tri=np.array([[0.0, 0.0], [0.0, 0.5], [0.5, -0.5]]),
    mu=1.0,
    w=(0.0625, 0.03125, -1.192092896e-07),
)
def test_flat_ground_feasible_iff_inside_the_support_triangle(tri, mu, w):
    cs = [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in tri]
    w = np.array(w)
    if abs(w.sum()) < 1e-3:
        return
    w = w / w.sum()
    p = w @ tri
    bary = barycentric(tri, p)
    # The distance (m) from p to the nearest edge line; a barycentric weight times the
    # triangle's extent overstates it (a weight of 1.27e-6 was a point 6.4e-7 m from an edge).
    edges = np.roll(tri, -1, axis=0) - tri
    rel = p - tri
    dist = np.abs(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]) / np.linalg.norm(edges, axis=1)
    if np.min(dist) < 1e-6:
        return  # too close to an edge to call
    inside = bool(np.all(bary > 0))
    for method in ("exact", "polyhedral"):
        assert is_feasible(cs, p, method=method, edges=4) == inside
    wit = force_witness(cs, p)
    assert (wit is not None) == inside
    if wit is not None:
        # Flat ground: vertical forces equal to the barycentric coordinates hold the CoM, and
        # they are the max-margin choice (any horizontal force only reduces a margin).
        np.testing.assert_allclose(wit.forces[:, 2], bary, atol=1e-7)
        np.testing.assert_allclose(wit.forces[:, :2], 0.0, atol=1e-7)
        np.testing.assert_allclose(wit.cone_margins, bary * mu / np.sqrt(1 + mu**2), atol=1e-7)


def test_witness_in_newtons_and_units():
    w = force_witness(FLAT, [0.2, 0.15], mass=12.0)
    assert isinstance(w, ForceWitness) and w.newtons
    np.testing.assert_allclose(w.forces.sum(axis=0), [0, 0, 12.0 * 9.81], atol=1e-7)
    assert w.residual < 1e-12
    d = w.to_dict()
    assert d["units"] == "N" and len(d["forces"]) == 3
    ws = force_witness(FLAT, [0.2, 0.15])
    assert not ws.newtons
    np.testing.assert_allclose(w.forces, ws.forces * 12.0 * 9.81)


def test_polyhedral_witness_lies_in_the_pyramid():
    n = np.array([0.2, -0.1, 1.0])
    cs = [Contact(p, n, 0.6) for p in ([0, 0, 0], [0.5, 0.05, 0.1], [0.15, 0.45, 0.05])]
    w = force_witness(cs, [0.22, 0.17], method="polyhedral", edges=6)
    assert w is not None and w.residual < 1e-10 and w.method == "polyhedral"
    # inside the inscribed 6-pyramid: angle to each face plane, checked by its generators
    for c, f in zip(cs, w.forces, strict=True):
        s, t = c.tangents()
        th = 2 * np.pi * np.arange(7) / 6
        g = [c.normal + c.mu * (np.cos(a) * s + np.sin(a) * t) for a in th]
        for g0, g1 in itertools.pairwise(g):
            assert np.dot(np.cross(g0, g1), f) >= -1e-9
    assert np.all(w.cone_margins >= -1e-12)


def test_is_feasible_matches_independent_solver_on_uneven_terrain():
    rng = np.random.default_rng(4)
    cs = [
        Contact([0, 0, 0], [0.5, 0.39, 0.77], 0.6),
        Contact([0.5, 0.05, 0.15], [-0.46, 0.19, 0.87], 0.6),
        Contact([0.15, 0.45, 0.3], [0.08, -0.33, 0.94], 0.6),
    ]
    agree = 0
    for p in rng.uniform([-0.1, -0.1], [0.6, 0.55], size=(60, 2)):
        truth = conic_feasible(cs, p)
        if truth is None:
            continue
        assert is_feasible(cs, p) == truth, p
        agree += 1
    assert agree > 50


@pytest.mark.parametrize(
    "com,match",
    [([np.nan, 0.0], "com_xy"), ([0.0, np.inf], "com_xy"), ([0.0], "com_xy"),
     ([0, 0, 0], "com_xy"), ("here", "com_xy")],
)  # fmt: skip
def test_bad_com(com, match):
    with pytest.raises(ValueError, match=match):
        is_feasible(FLAT, com)
    with pytest.raises(ValueError, match=match):
        force_witness(FLAT, com)


def test_bad_method_edges_mass_and_contacts():
    with pytest.raises(ValueError, match="method"):
        is_feasible(FLAT, [0.2, 0.2], method="outer")
    for edges in (2, 0, 3.5, True, "8"):
        with pytest.raises(ValueError, match="edges"):
            is_feasible(FLAT, [0.2, 0.2], method="polyhedral", edges=edges)
    for mass in (0.0, -3.0, float("nan")):
        with pytest.raises(ValueError, match="mass"):
            force_witness(FLAT, [0.2, 0.2], mass=mass)
    with pytest.raises(ValueError, match="at least one"):
        is_feasible([], [0.0, 0.0])
    with pytest.raises(ValueError, match="contact 1"):
        is_feasible([FLAT[0], {"position": [0, 0, 0], "normal": [0, 0, 1]}], [0.0, 0.0])


def test_one_and_two_contacts():
    c = Contact([0.3, 0.1, 0.2], [0, 0, 1], 0.5)
    assert is_feasible([c], [0.3, 0.1])
    assert not is_feasible([c], [0.31, 0.1])
    w = force_witness([c], [0.3, 0.1], mass=2.0)
    np.testing.assert_allclose(w.forces, [[0, 0, 2 * 9.81]], atol=1e-7)
    two = FLAT[:2]
    mid = 0.5 * (two[0].position[:2] + two[1].position[:2])
    assert is_feasible(two, mid)
    assert not is_feasible(two, mid + np.array([0.0, 0.05]))


# --------------------------------------------------------------------------------------------
# Certified warm-start caches (stability/feasibility_certificates.py) against independent solves


def _pyramid_lp_feasible(contacts, com, edges):
    """Independent LP (scipy HiGHS): forces as nonnegative combinations of the inscribed
    pyramid's generators n + mu (cos th s + sin th t), six wrench equations written out here."""
    from scipy.optimize import linprog

    cols = []
    for c in contacts:
        s, t = c.tangents()
        p = np.asarray(c.position)
        for th in 2 * np.pi * np.arange(edges) / edges:
            g = c.normal + c.mu * (np.cos(th) * s + np.sin(th) * t)
            cols.append(np.concatenate((g, np.cross(p, g))))
    A = np.array(cols).T
    b = np.array([0.0, 0.0, 1.0, com[1], -com[0], 0.0])
    res = linprog(np.zeros(A.shape[1]), A_eq=A, b_eq=b, bounds=(0, None), method="highs")
    return res.status == 0


def _classified_points(region, rng, n, scale):
    """Random CoMs around the region with the truth from the region itself, kept only when
    farther than 1e-6 * scale (plus the region's own certified gap) from its boundary."""
    v = region.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    pad = 0.3 * (hi - lo) + 0.01 * scale
    pts = rng.uniform(lo - pad, hi + pad, size=(n, 2))
    m = region.margin(pts)
    inside = m > 1e-6 * scale
    outside = m < -(region.tolerance + 1e-6 * scale)
    keep = inside | outside
    return pts[keep], inside[keep]


@settings(max_examples=25, deadline=None)
@given(
    cs=st.sampled_from([3, 3, 4]).flatmap(lambda k: uneven_stances(k=k)),
    seed=st.integers(0, 2**31 - 1),
)
def test_warm_exact_agrees_with_independent_conic_solver_and_pyramid_sandwich(cs, seed):
    """Truth: inside the inscribed 32-pyramid region (inside the true one) or outside the
    circumscribed one (which contains it), by more than 1e-6 of the stance size; and the
    independent conic solver on every point."""
    from stability import feasible_region
    from stability.feasibility.conic import clear_cache

    inner = feasible_region(cs, method="polyhedral", edges=32)
    outer = feasible_region(cs, method="outer", edges=32)
    assume(not inner.is_empty and len(inner.vertices) >= 3)
    scale = float(np.max(np.ptp([c.position[:2] for c in cs], axis=0)))
    rng = np.random.default_rng(seed)
    v = outer.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    pts = rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), size=(150, 2))
    surely_in = inner.margin(pts) > 1e-6 * scale
    surely_out = outer.margin(pts) < -1e-6 * scale
    clear_cache()
    s0 = SOLVES[0]
    warm = np.array([is_feasible(cs, p) for p in pts])  # one cache, learning along the way
    assert SOLVES[0] - s0 < 0.8 * len(pts)  # the certificates did answer
    assert np.all(warm[surely_in]) and not np.any(warm[surely_out])
    checked = 0
    for i in rng.permutation(len(pts))[:25]:
        ref = conic_feasible(cs, pts[i])
        if ref is not None:
            assert ref == warm[i], pts[i]
            checked += 1
        clear_cache()
        assert is_feasible(cs, pts[i]) == warm[i], pts[i]  # cold call, same answer
    assert checked >= 20


@pytest.mark.parametrize("name", sorted(p.stem for p in STANCES.glob("*.json")))
def test_warm_answers_match_the_exact_region_on_public_stances(name):
    from stability import feasible_region, load_stance
    from stability.feasibility.conic import clear_cache

    cs = load_stance(STANCES / f"{name}.json")
    region = feasible_region(cs, method="exact", tolerance=1e-4)
    scale = float(np.max(np.ptp([c.position[:2] for c in cs], axis=0)))
    pts, truth = _classified_points(region, np.random.default_rng(1), 400, scale)
    clear_cache()
    warm = [is_feasible(cs, p) for p in pts]
    np.testing.assert_array_equal(warm, truth)


@settings(max_examples=20, deadline=None)
@given(
    cs=st.sampled_from([3, 3, 4]).flatmap(lambda k: uneven_stances(k=k)),
    seed=st.integers(0, 2**31 - 1),
    edges=st.sampled_from([4, 6, 8]),
)
def test_warm_polyhedral_agrees_with_independent_lp_and_region(cs, seed, edges):
    from stability import feasible_region
    from stability.feasibility.conic import clear_cache

    region = feasible_region(cs, method="polyhedral", edges=edges)
    assume(not region.is_empty and len(region.vertices) >= 3)
    scale = float(np.max(np.ptp([c.position[:2] for c in cs], axis=0)))
    rng = np.random.default_rng(seed)
    pts, truth = _classified_points(region, rng, 120, scale)
    clear_cache()
    s0 = SOLVES[0]
    warm = [is_feasible(cs, p, method="polyhedral", edges=edges) for p in pts]
    assert SOLVES[0] - s0 < 0.8 * len(pts)  # the certificates did answer
    np.testing.assert_array_equal(warm, truth)
    for p, w in zip(pts[:20], warm[:20], strict=True):
        assert _pyramid_lp_feasible(cs, p, edges) == w, p
        clear_cache()
        assert is_feasible(cs, p, method="polyhedral", edges=edges) == w, p


@settings(max_examples=15, deadline=None)
@given(cs=uneven_stances(), seed=st.integers(0, 2**31 - 1))
def test_cache_answers_do_not_depend_on_query_order(cs, seed):
    from stability.feasibility.conic import clear_cache

    p = np.array([c.position[:2] for c in cs])
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.ones(len(cs)) * 0.7, size=60)
    pts = w @ p + rng.normal(0.0, 0.05, size=(60, 2))  # inside, near and outside the region
    for method in ("exact", "polyhedral"):
        clear_cache()
        cold = []
        for q in pts:
            clear_cache()
            cold.append(is_feasible(cs, q, method=method))
        # the same queries twice in two shuffled orders through one warm cache
        for order in (rng.permutation(60), rng.permutation(60)):
            got = {int(i): is_feasible(cs, pts[i], method=method) for i in order}
            mism = [i for i in range(60) if got[i] != cold[i]]
            for i in mism:  # only allowed within the solver tolerance of the boundary
                ref = conic_feasible(cs, pts[i]) if method == "exact" else None
                assert ref is None or method == "polyhedral"
                assert _near_boundary(cs, pts[i], method), (i, pts[i])


def _near_boundary(cs, q, method):
    from stability.feasibility.conic import margin_at

    kind = "exact" if method == "exact" else "pyramid"
    return abs(margin_at(cs, q, kind, 8)) < 1e-5


def test_certificates_reject_what_they_cannot_verify():
    from stability.equilibrium import wrench_matrix
    from stability.feasibility.certificates import StanceCertificates

    cs = FLAT
    G = wrench_matrix(np.array([c.position for c in cs]))
    for kind in ("exact", "pyramid"):
        cert = StanceCertificates(cs, kind, 8, G, 1e-6)
        # forces that hold the CoM but leave a cone (one contact pulls): no certificate
        bad = np.array([[0.0, 0.0, -0.5], [0.0, 0.0, 1.0], [0.0, 0.0, 0.5]])
        xy = bad[:, 2] @ np.array([c.position[:2] for c in cs])  # an exact equilibrium there
        cert.learn_feasible(xy, bad.reshape(-1))
        assert cert.hull_N is None and cert.answer(xy) is None
        # a "dual" that is not in the dual cones (a pulling functional) proves nothing
        z = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
        cert.learn_infeasible(np.array([5.0, 5.0]), z)
        assert len(cert.H) == 0
        # a genuine Farkas functional: the half-plane beyond the edge LF-RF of the triangle
        a, b = cs[0].position[:2], cs[1].position[:2]
        nrm = np.array([-(b - a)[1], (b - a)[0]])  # points into the triangle (CCW)
        # z . w(x) = z2 + z3 y - z4 x  with  v_i = z_f + z_t x p_i  vertical and >= 0 on the
        # contacts: z_f = (0,0,c), z_t chosen so v_i.z = c + nrm.(p_i - a) (0 on LF and RF)
        zt = np.array([nrm[1], -nrm[0], 0.0])  # (z_t x p)_z = zt_x p_y - zt_y p_x = nrm . p
        z = np.concatenate(([0.0, 0.0, -nrm @ a], zt))
        far = a + (b - a) / 2 - 0.1 * nrm / np.linalg.norm(nrm)
        cert.learn_infeasible(far, z)
        assert len(cert.H) == 1
        assert cert.answer(far) is False
        assert cert.answer(np.array([0.2, 0.15])) is None  # inside: not decided by it


def test_numpy_integer_edges_and_strict_numbers():
    """Before: edges=np.int64(8) was refused; a string or boolean CoM coordinate was read."""
    from stability import InputError

    inside = [0.2, 0.15]
    assert is_feasible(FLAT, inside, method="polyhedral", edges=np.int64(8))
    assert force_witness(FLAT, inside, method="polyhedral", edges=np.int32(6)) is not None
    for bad in (["0.2", "0.1"], [True, 0.1], [0.2, 0.1j]):
        with pytest.raises(InputError, match="com_xy"):
            is_feasible(FLAT, bad)
    with pytest.raises(InputError, match="mass"):
        force_witness(FLAT, inside, mass=True)


def test_far_and_huge_stances_are_answered_in_their_own_frame():
    """Before: the stance scaled by 1e12 was called infeasible at its incentre."""
    from tests.stability.conic_reference import conic_feasible

    p = np.array([c.position[:2] for c in FLAT])
    centroid = p.mean(axis=0)
    assert conic_feasible(FLAT, centroid) is True  # the truth at unit scale
    assert conic_feasible(FLAT, centroid + 2 * (p[0] - centroid)) is False
    for scale in (1e-6, 1e6, 1e9, 1e12):
        cs = [Contact(c.position * scale, c.normal, c.mu) for c in FLAT]
        assert is_feasible(cs, centroid * scale)
        assert not is_feasible(cs, (centroid + 2 * (p[0] - centroid)) * scale)
        w = force_witness(cs, centroid * scale)
        # torques in metres: the residual is rounding relative to the coordinates
        assert w is not None and w.min_margin > 0 and w.residual < 1e-12 * max(1.0, scale)


def test_newtons_use_the_one_gravity_constant():
    from stability import GRAVITY

    assert GRAVITY == 9.81
    w1 = force_witness(FLAT, [0.2, 0.15])
    w2 = force_witness(FLAT, [0.2, 0.15], mass=2.0)
    np.testing.assert_allclose(w2.forces, w1.forces * 2.0 * GRAVITY, rtol=1e-9)
