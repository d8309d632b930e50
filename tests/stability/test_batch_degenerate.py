"""Empty, point and segment regions in the compiled exact path of ``feasible_regions`` (and so
of ``feasible_region``, which runs the same kernel): each against the independent conic solver
of ``conic_reference.py`` and against the one-by-one call."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import stability.batch
from stability import Contact, feasible_region, feasible_regions
from stability.stance import random_uneven_stances
from tests.stability.conic_reference import conic_feasible, conic_support, polygon_support
from tests.stability.stances_strategies import uneven_stances

TOL = 1e-4
DIRECTIONS = [np.array([math.cos(a), math.sin(a)]) for a in np.linspace(0, 2 * np.pi, 8, False)]


@pytest.fixture(scope="module")
def stances() -> list[list[Contact]]:
    # seed 7: about 7 % of these stances have an empty region and 4 % a single feasible CoM
    return random_uneven_stances(120, seed=7)


@pytest.fixture(scope="module")
def batch(stances):
    return feasible_regions(stances, "exact", tolerance=TOL)


def test_empty_regions_are_certified_in_compiled_code(stances, batch) -> None:
    empty = [i for i in range(len(stances)) if batch.statuses[i] == "empty"]
    assert len(empty) >= 4, batch.statuses  # the kernel certifies them (no conic fallback)
    for i in empty:
        assert batch.methods[i] == "exact-critical" and len(batch.polygon(i)) == 0
        assert batch.outer_polygon(i) is None and batch.areas[i] == 0.0
        # the independent conic solver: no equilibrium at all (primal infeasible)
        assert conic_support(stances[i], DIRECTIONS[0]) == -math.inf, i
        one = feasible_region(stances[i], "exact", tolerance=TOL)
        assert one.is_empty and one.method == "exact-critical"


def test_point_regions_are_certified_in_compiled_code(stances, batch) -> None:
    small = [
        i for i in range(len(stances)) if batch.statuses[i] == "ok" and len(batch.polygon(i)) < 3
    ]
    assert len(small) >= 2, batch.statuses
    for i in small:
        inner, outer = batch.polygon(i), batch.outer_polygon(i)
        assert outer is not None and batch.tolerances[i] <= TOL
        assert batch.methods[i] == "exact-critical"
        # each vertex holds the robot by the conic solver (None: undecided on the boundary)
        for v in inner:
            assert conic_feasible(stances[i], v) is not False, (i, v)
        # the true region lies within the certified tolerance of the point (or segment)
        for d in DIRECTIONS:
            h = conic_support(stances[i], d)
            assert polygon_support(inner, d) <= h + 1e-7, (i, d)
            assert h <= polygon_support(inner, d) + batch.tolerances[i] + 1e-7, (i, d)
            assert polygon_support(outer, d) >= h - 1e-7, (i, d)
        one = feasible_region(stances[i], "exact", tolerance=TOL)
        assert one.method == "exact-critical"
        assert np.max(np.abs(np.asarray(one.vertices) - inner)) <= 1e-12


def test_regions_with_an_interior_are_not_affected(stances, batch) -> None:
    """Every region the conic solver finds nonempty is nonempty in the batch, and vice versa."""
    for i in range(0, len(stances), 6):
        h = conic_support(stances[i], DIRECTIONS[1])
        assert (h == -math.inf) == (batch.statuses[i] == "empty"), (i, batch.statuses[i])


# Regions certified with thousands of vertices at 1e-4 m (more than the batch's slots hold):
# the batch handed them to the conic method where the one-by-one call certified them. This one
# (3499 vertices on main) came from 2000 random stances drawn like the test below's.
OVERFLOWING = [
    Contact([0.2857619005893294, -0.10845592234354207, 0.2536154815785175],
            [-0.2144562357413099, -0.38409343848861977, 0.8980427347635839], 0.6860571606962558),
    Contact([-0.07403534343227192, 0.17158710295532253, -0.23766446264055754],
            [0.028094140357213342, 0.03685882649535487, 0.9989254958138643], 0.4583184663487959),
    Contact([-0.09685173506381828, 0.4281975648379005, 0.07096429770025031],
            [-0.174989620509539, -0.025712725863996033, 0.9842344682252144], 0.6794906422522637),
]  # fmt: skip
# main's own failure with 1000 examples of the test below (hypothesis seed 2): 2889 vertices
# (its positions and normals as hypothesis printed them, to 8 digits)
FLAT_PAIR = [
    Contact([0.25, -0.5, 2.0**-126], [0.68163876, 0.0, 0.73168887], 0.75),
    Contact([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0),
    Contact([0.5, 0.25, 0.0], [0.0, 0.0, 1.0], 1.0),
]


def test_regions_over_the_vertex_slots_are_certified_one_by_one(stances, monkeypatch) -> None:
    """With slots of 8 vertices, every curved region overflows: each is then recomputed one by
    one with the same algorithm (the paper's method, not the conic one) and equals that call."""
    monkeypatch.setattr(stability.batch, "VERTEX_CAP", 8)
    some = stances[:24]
    res = feasible_regions(some, "exact", tolerance=TOL)
    over = [i for i, m in enumerate(res.messages) if "more vertices" in m]
    assert len(over) >= 5, res.messages
    for i in over:
        one = feasible_region(some[i], "exact", tolerance=TOL)
        assert one.method == "exact-critical" and one.outer_vertices is not None
        assert max(len(one.vertices), len(one.outer_vertices)) > 8  # (inner or outer)
        assert res.methods[i] == one.method and res.statuses[i] == "fallback"
        assert np.max(np.abs(res.polygon(i) - np.asarray(one.vertices))) <= 1e-12


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@example([OVERFLOWING])
@example([FLAT_PAIR])
@given(st.lists(uneven_stances(tilt_factor=0.97), min_size=1, max_size=3))
def test_hypothesis_exact_equals_one_by_one_and_brackets_the_conic_solver(stances) -> None:
    """Random uneven stances (hypothesis; cones up to 97 % of the upward limit, so empty and
    point regions come up too): every batch region equals the one-by-one call to round-off,
    and its inner and outer polygons bracket the independent conic solver's support values."""
    res = feasible_regions(stances, "exact", tolerance=TOL)
    for i, cs in enumerate(stances):
        one = feasible_region(cs, "exact", tolerance=TOL)
        got = res.region(i)
        assert got.method == one.method and got.is_empty == one.is_empty
        a, b = np.asarray(got.vertices), np.asarray(one.vertices)
        assert a.shape == b.shape and (len(a) == 0 or np.max(np.abs(a - b)) <= 1e-12)
        assert got.tolerance <= TOL * (1 + 1e-9)
        for d in DIRECTIONS[::2]:
            h = conic_support(cs, d)
            if got.is_empty:
                assert h == -math.inf
                continue
            assert polygon_support(got.vertices, d) <= h + 1e-7
            assert h <= polygon_support(got.vertices, d) + got.tolerance + 1e-7
            if got.outer_vertices is not None:
                assert polygon_support(got.outer_vertices, d) >= h - 1e-7
