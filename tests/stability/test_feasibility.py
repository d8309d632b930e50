"""is_feasible / force_witness: closed forms on flat ground and bad input."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conic_reference import conic_feasible
from hypothesis import given, settings
from hypothesis import strategies as st
from stances_strategies import triangles

from stability import Contact, ForceWitness, force_witness, is_feasible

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
def test_flat_ground_feasible_iff_inside_the_support_triangle(tri, mu, w):
    cs = [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in tri]
    w = np.array(w)
    if abs(w.sum()) < 1e-3:
        return
    w = w / w.sum()
    p = w @ tri
    bary = barycentric(tri, p)
    scale = np.max(np.ptp(tri, axis=0))
    if np.min(np.abs(bary)) * scale < 1e-6:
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
