"""Empty, point and segment regions in the compiled exact path of ``feasible_regions`` (and so
of ``feasible_region``, which runs the same kernel): each against the independent conic solver
of ``conic_reference.py`` and against the one-by-one call."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
