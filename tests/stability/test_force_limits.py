"""Force limits ``A f <= b`` per contact (newtons) beside the cones: every method against an
independent conic formulation (limits_reference.py), closed forms on flat ground, inactive and
impossible limits, the JSON form and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from limits_reference import reference_margin
from scipy.spatial import ConvexHull

from stability import (
    GRAVITY,
    Contact,
    ForceLimits,
    InputError,
    OutOfRangeError,
    feasible_region,
    force_witness,
    gravito_inertial_region,
    is_feasible,
)
from stability.stance import random_uneven_stances, stance_from_dict, stance_to_dict

MASS = 12.0
W = MASS * GRAVITY
TRI = [(0.05, -0.02, 0.0), (0.62, 0.08, 0.0), (0.21, 0.55, 0.0)]


def _with(cs, limits):
    return [
        Contact(c.position, c.normal, c.mu, c.name, force_limits=None if lim is None else lim)
        for c, lim in zip(cs, limits, strict=True)
    ]


def _pairs(limits):
    return [None if lim is None else (lim.A, lim.b) for lim in limits]


def _hausdorff(P, Q):
    from stability.geometry import hausdorff  # a measuring tool here, not the answer

    return hausdorff(np.asarray(P), np.asarray(Q))


def _barycentric_cut(tri, i, share):
    """Triangle ``tri`` (3, 2) cut by ``lambda_i <= share`` (0 < share < 1): the closed form."""
    a = tri[i]
    others = [tri[j] for j in range(3) if j != i]
    # lambda_i = share on the edges a-o: the point a + (1 - share) (o - a)
    cut = [a + (1.0 - share) * (o - a) for o in others]
    return np.array([cut[0], others[0], others[1], cut[1]])


def _area(P):
    return ConvexHull(P).volume


# --------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("share", [0.25, 0.6])
def test_capped_normal_force_cuts_the_triangle_by_the_barycentric_line(share):
    # Flat ground, one height: the CoM is the f_z-weighted mean of the contacts, f_z of contact
    # 0 is W times its barycentric coordinate, so f_z <= share * W keeps lambda_0 <= share.
    lim = ForceLimits([[0.0, 0.0, 1.0]], [share * W], "cap")
    cs = [
        Contact(p, (0, 0, 1), 0.7, force_limits=lim if i == 0 else None) for i, p in enumerate(TRI)
    ]
    tri = np.array(TRI)[:, :2]
    truth = _barycentric_cut(tri, 0, share)
    ex = feasible_region(cs, "exact", tolerance=1e-5, mass=MASS)
    assert ex.method == "exact-socp" and "force limits" in ex.notes
    assert _hausdorff(ex.vertices, truth) <= 1e-5 + 1e-9
    assert _hausdorff(ex.outer_vertices, truth) <= 1e-5 + 1e-9
    assert abs(ex.area - _area(truth)) <= 1e-5
    for method in ("polyhedral", "outer"):
        r = feasible_region(cs, method, edges=8, mass=MASS)
        assert _hausdorff(r.vertices, truth) <= 1e-9
    # a lower bound f_z >= 0.1 W on contact 1 as well: both barycentric cuts
    lo = ForceLimits([[0.0, 0.0, -1.0]], [-0.1 * W])
    cs2 = _with(cs, [lim, lo, None])
    r = feasible_region(cs2, "polyhedral", mass=MASS)
    grid = np.random.default_rng(3).uniform(-0.1, 0.7, (400, 2))
    M = np.vstack((tri.T, np.ones(3)))
    lam = np.linalg.solve(M, np.vstack((grid.T, np.ones(len(grid))))).T
    inside = (lam.min(axis=1) >= 0) & (lam[:, 0] <= share) & (lam[:, 1] >= 0.1)
    margin = np.min(np.abs(np.column_stack((lam, lam[:, 0] - share, lam[:, 1] - 0.1))), axis=1)
    clear = margin > 1e-6
    assert np.array_equal(r.contains(grid[clear]), inside[clear])


def test_inactive_limits_give_todays_region():
    (cs,) = random_uneven_stances(1, seed=11)
    box = ForceLimits(np.vstack((np.eye(3), -np.eye(3))), np.full(6, 1e3 * W), "box")
    lcs = _with(cs, [box, box, box])
    for method in ("polyhedral", "outer"):
        a = feasible_region(cs, method)
        b = feasible_region(lcs, method, mass=MASS)
        assert _hausdorff(a.vertices, b.vertices) <= 1e-9
    a = feasible_region(cs, "exact", tolerance=1e-4)
    b = feasible_region(lcs, "exact", tolerance=1e-4, mass=MASS)
    assert b.tolerance <= 1e-4 and "force limits" in b.notes
    # both inner polygons are within their tolerances of the same true region
    assert _hausdorff(a.vertices, b.vertices) <= 2e-4 + 1e-9
    xy = np.mean(a.vertices, axis=0)
    assert is_feasible(lcs, xy, mass=MASS) and is_feasible(cs, xy)


def test_limits_that_cannot_hold_the_weight_give_an_empty_region():
    cap = ForceLimits([[0.0, 0.0, 1.0]], [0.3 * W])  # three contacts carry at most 0.9 W
    cs = [Contact(p, (0, 0, 1), 0.7, force_limits=cap) for p in TRI]
    centre = np.mean(np.array(TRI)[:, :2], axis=0)
    for method in ("exact", "polyhedral", "outer"):
        r = feasible_region(cs, method, mass=MASS)
        assert r.is_empty and r.to_dict()["empty"]
    assert reference_margin(cs, _pairs([cap] * 3), MASS, centre) < 0
    assert not is_feasible(cs, centre, mass=MASS)
    assert not is_feasible(cs, centre, method="polyhedral", mass=MASS)
    assert force_witness(cs, centre, mass=MASS) is None
    # a lighter robot is held: the limits are newtons, the weight matters
    assert not feasible_region(cs, "exact", mass=0.8 * MASS).is_empty


# --------------------------------------------------------------------------- against the reference


def _random_limits(rng, cs):
    """1-3 random rows per contact through a random point near a loaded force, so that the
    limits bind somewhere but usually leave a region."""
    out = []
    for c in cs:
        if rng.uniform() < 0.25:
            out.append(None)
            continue
        m = int(rng.integers(1, 4))
        A = rng.normal(size=(m, 3))
        A /= np.linalg.norm(A, axis=1, keepdims=True)
        f0 = np.asarray(c.normal) * W / len(cs)
        b = A @ f0 + rng.uniform(0.05, 0.6) * W
        out.append(ForceLimits(A, b))
    return out


def _check_against_reference(cs, limits, rng, n_points=24):
    lcs = _with(cs, limits)
    r = feasible_region(lcs, "exact", tolerance=1e-4, mass=MASS)
    pairs = _pairs(limits)
    if r.is_empty:
        centre = np.mean([c.position[:2] for c in cs], axis=0)
        assert reference_margin(cs, pairs, MASS, centre) < 1e-6 * W
        return
    assert r.tolerance <= 1e-4
    outer = r.outer_vertices
    lo, hi = outer.min(axis=0) - 0.05, outer.max(axis=0) + 0.05
    pts = rng.uniform(lo, hi, (n_points, 2))
    pts = np.vstack((pts, r.vertices))  # the inner polygon's vertices are feasible
    inner_in = r.contains(pts)
    outer_out = ~r.contains(pts, tol=1e-9) & ~_in_poly(outer, pts, 1e-7)
    for p, ins, out in zip(pts, inner_in, outer_out, strict=True):
        t = reference_margin(cs, pairs, MASS, p)
        if ins:
            assert t >= -1e-6 * W, (p, t)
        if out:
            assert t < 1e-6 * W, (p, t)
        if abs(t) > 1e-4 * W:
            assert is_feasible(lcs, p, mass=MASS) == (t > 0), (p, t)
    # polyhedral (inscribed pyramids with the limits) lies inside the true region, outer
    # (circumscribed) contains it
    poly = feasible_region(lcs, "polyhedral", edges=8, mass=MASS)
    for v in poly.vertices:
        assert reference_margin(cs, pairs, MASS, v) >= -1e-6 * W
    out8 = feasible_region(lcs, "outer", edges=8, mass=MASS)
    far = pts[~_in_poly(out8.vertices, pts, 1e-7)] if not out8.is_empty else pts
    for p in far:
        assert reference_margin(cs, pairs, MASS, p) < 1e-6 * W
    # a witness satisfies the limits (newtons) and the cones
    if len(r.vertices):
        c0 = np.mean(r.vertices, axis=0)
        w = force_witness(lcs, c0, mass=MASS)
        assert w is not None and w.newtons
        for f, lim in zip(w.forces, limits, strict=True):
            if lim is not None:
                assert np.all(lim.A @ f <= lim.b + 1e-7 * W)
        assert np.all(w.cone_margins >= -1e-7 * W)


def _in_poly(P, pts, tol):
    from stability.geometry import contains

    if len(P) < 3:
        return np.zeros(len(pts), dtype=bool)
    return contains(P, pts, tol)


def test_random_uneven_stances_with_random_limits_match_the_reference():
    rng = np.random.default_rng(5)
    for cs in random_uneven_stances(4, seed=21):
        _check_against_reference(cs, _random_limits(rng, cs), rng)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1))
def test_fuzz_random_stances_and_limit_rows(seed):
    rng = np.random.default_rng(seed)
    (cs,) = random_uneven_stances(1, seed=seed % 100000 + 1)
    _check_against_reference(cs, _random_limits(rng, cs), rng, n_points=10)


def test_pyramids_with_limits_contour_tracking_matches_highs():
    # the contour tracking on the larger LP against the HiGHS projection (one LP per direction)
    from stability.force_limits import scaled_contacts
    from stability.polyhedral import polyhedral_region

    rng = np.random.default_rng(17)
    lower = ForceLimits([[0.0, 0.0, -1.0]], [-0.05 * W])  # a minimum load: b < 0
    for cs in random_uneven_stances(3, seed=31):
        lim = _random_limits(rng, cs)
        lim[0] = lower if lim[0] is None else lim[0]
        sc = scaled_contacts(_with(cs, lim), W)
        for outer in (False, True):
            a = polyhedral_region(sc, 8, outer)
            b = polyhedral_region(sc, 8, outer, fast=False)
            assert len(a.vertices) == len(b.vertices) or a.is_empty == b.is_empty
            if not a.is_empty:
                assert _hausdorff(a.vertices, b.vertices) <= 1e-8


def test_four_contacts_and_a_torque_like_box():
    # four feet, each with a box |f_x|, |f_y| <= 0.15 W and f_z <= 0.45 W (a leg's polytope is
    # of this kind); the reference decides sampled CoMs
    rng = np.random.default_rng(8)
    cs = [
        Contact((0.3, 0.2, 0.02), (0.1, 0.0, 1.0), 0.6),
        Contact((0.3, -0.2, -0.03), (0.0, 0.1, 1.0), 0.6),
        Contact((-0.3, 0.2, 0.05), (-0.05, 0.0, 1.0), 0.5),
        Contact((-0.3, -0.2, 0.0), (0.0, 0.0, 1.0), 0.8),
    ]
    A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    b = np.array([0.15, 0.15, 0.15, 0.15, 0.45]) * W
    _check_against_reference(cs, [ForceLimits(A, b, f"leg {i}") for i in range(4)], rng)


def test_gravito_inertial_with_limits_rotates_the_limits():
    cs = [Contact(p, (0, 0, 1), 0.8) for p in TRI]
    lim = ForceLimits([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]], [0.5 * W, 0.05 * W])
    lcs = _with(cs, [lim, None, lim])
    acc = np.array([1.5, -0.8, 0.5])
    g = gravito_inertial_region(lcs, acc, "exact", tolerance=1e-4, mass=MASS)
    rng = np.random.default_rng(2)
    pairs = _pairs([lim, None, lim])
    coms = np.column_stack(
        (rng.uniform(-0.2, 0.8, 40), rng.uniform(-0.2, 0.8, 40), np.full(40, 0.4))
    )
    inside = g.contains(coms)
    grown = g.contains(coms, tol=2e-4)
    for c, ins, gr in zip(coms, inside, grown, strict=True):
        t = reference_margin(cs, pairs, MASS, c, acc)
        if ins:
            assert t >= -1e-6 * W
        if not gr:
            assert t < 1e-6 * W
    with pytest.raises(InputError, match="mass"):
        gravito_inertial_region(lcs, acc)


# --------------------------------------------------------------------------- JSON and input


def test_stance_json_round_trip_and_unchanged_without_limits():
    cs = [Contact(p, (0, 0, 1), 0.7, name=str(i)) for i, p in enumerate(TRI)]
    assert "force_limits" not in json.dumps(stance_to_dict(cs))
    lim = ForceLimits([[0.0, 0.0, 1.0]], [40.0], "LF torque limits")
    d = stance_to_dict(_with(cs, [lim, None, None]))
    d = json.loads(json.dumps(d))
    assert d["contacts"][0]["force_limits"] == {
        "A": [[0.0, 0.0, 1.0]],
        "b": [40.0],
        "name": "LF torque limits",
    }
    back = stance_from_dict(d)
    assert back[0].force_limits is not None and back[1].force_limits is None
    assert np.array_equal(back[0].force_limits.b, [40.0])
    bad = json.loads(json.dumps(d))
    bad["contacts"][0]["force_limits"]["b"] = ["40"]
    with pytest.raises(InputError, match=r"contacts\[0\]\.force_limits\.b"):
        stance_from_dict(bad)
    bad["contacts"][0]["force_limits"] = {"A": [[0, 0, 1]]}
    with pytest.raises(InputError, match="missing field"):
        stance_from_dict(bad)


@pytest.mark.parametrize(
    ("A", "b", "field"),
    [
        ([[0.0, 0.0, np.nan]], [1.0], "A"),
        ([[0.0, 0.0, 1.0]], [np.inf], "b"),
        ([[0.0, 1.0]], [1.0], "A"),
        ([[0.0, 0.0, 1.0]], [1.0, 2.0], "b"),
        ([[0.0, 0.0, 1.0]], [[1.0]], "b"),
        ([[0.0, 0.0, 0.0]], [1.0], "A"),
        (np.zeros((0, 3)), np.zeros(0), "A"),
        (np.ones((300, 3)), np.ones(300), "A"),
        ([["a", 0, 1]], [1.0], "A"),
    ],
)
def test_bad_limits_name_the_field(A, b, field):
    with pytest.raises(InputError, match=rf"force_limits\.{field}"):
        ForceLimits(A, b)


def test_missing_or_bad_mass_is_named():
    lim = ForceLimits([[0.0, 0.0, 1.0]], [0.5 * W])
    cs = [
        Contact(p, (0, 0, 1), 0.7, force_limits=lim if i == 0 else None) for i, p in enumerate(TRI)
    ]
    xy = (0.3, 0.2)
    for call in (
        lambda m: feasible_region(cs, mass=m),
        lambda m: feasible_region(cs, "polyhedral", mass=m),
        lambda m: is_feasible(cs, xy, mass=m),
        lambda m: force_witness(cs, xy, mass=m),
    ):
        with pytest.raises(InputError, match="mass"):
            call(None)
        with pytest.raises(InputError, match="mass"):
            call(-1.0)
        with pytest.raises(InputError, match="mass"):
            call(float("nan"))
    with pytest.raises(InputError, match="critical"):
        feasible_region(cs, exact_algorithm="critical", mass=MASS)
    # contacts as dicts carry limits too
    d = [dict(c.to_dict()) for c in cs]
    assert is_feasible(d, xy, mass=MASS) == is_feasible(cs, xy, mass=MASS)


def test_flat_ground_friction_trick_is_not_applied_with_limits():
    # Out-of-range friction on flat ground: exact without limits (any mu gives the hull), but a
    # limit on the tangential force makes mu matter, so it is refused instead of replaced.
    lim = ForceLimits([[1.0, 0.0, 0.0]], [0.1 * W])
    cs = [Contact(p, (0, 0, 1), 1e-6) for p in TRI]
    assert abs(feasible_region(cs).area - _area(np.array(TRI)[:, :2])) < 1e-6
    with pytest.raises(OutOfRangeError, match="mu"):
        feasible_region(_with(cs, [lim, None, None]), mass=MASS)
