"""The compiled ``a_i = 0`` duals (``stability._numba.critical_kernels.vertex_bound``) followed
past their bisection interval when their minimum lies beyond it (a dual ray): every bound is an
upper bound of the support function computed by the independent conic solver of
``conic_reference.py``, and on a region that is one point the ray reaches that point's support in
every direction, so the compiled pipeline certifies the point itself (the numpy reference hands
such a region to the conic method)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stability import Contact, feasible_region
from stability.stance import random_uneven_stances
from tests.stability.conic_reference import conic_support, polygon_support

pytest.importorskip("numba")

DIRECTIONS = [np.array([math.cos(a), math.sin(a)]) for a in np.linspace(0, 2 * np.pi, 12, False)]
#: A stance of ``benchmarks/bench_batch.py`` (seed 7, number 94) whose region is the point above
#: contact 0 (only that contact's cone holds the vertical); the bisection of its ``a_0 = 0`` dual
#: ends at its interval's end in half of the directions, 0.2 to 1.7 (normalised) above the point.
POINT = random_uneven_stances(95, seed=7)[94]


def _kernel_data(contacts: list[Contact]):
    """The compiled stance data of the contacts as the exact method normalises them (centroid at
    the origin, largest contact distance 1): (data, centre (3,), size)."""
    from stability._numba import critical_setup
    from stability._numba.critical_kernels import dual_span

    p = np.array([c.position for c in contacts], dtype=float)
    n = np.array([c.normal for c in contacts], dtype=float)
    mu = np.array([c.mu for c in contacts], dtype=float)
    centre = p.mean(axis=0)
    size = float(np.max(np.linalg.norm(p - centre, axis=1)))
    q = (p - centre) / size
    M, c, Jp, _B, _S, _T, scale = critical_setup.setup(q, n, mu)
    xt, z = q[:, :2].copy(), q[:, 2].copy()
    return (M, c, Jp, xt, z, scale, dual_span(Jp, scale)), centre, size


def _bounds(data, d) -> list[float]:
    from stability._numba.critical_kernels import vertex_bound

    M, c, Jp, xt, z, scale, span = data
    return [vertex_bound(M, c, Jp, xt, z, scale, span, d[0], d[1], i) for i in range(3)]


def test_vertex_bounds_are_upper_bounds_of_the_conic_support() -> None:
    stances = [*random_uneven_stances(30, seed=11), POINT]
    rays = 0
    for cs in stances:
        data, centre, size = _kernel_data(cs)
        for d in DIRECTIONS[::3]:
            h = conic_support(cs, d)
            if h == -math.inf:
                continue  # an empty region: every bound holds
            h_norm = (h - float(d @ centre[:2])) / size
            for b in _bounds(data, d):
                assert b >= h_norm - 1e-8, (b, h_norm)
                rays += b <= h_norm + 1e-8
    assert rays >= 4  # some of them certify the support (the point's, at least)


def test_a_point_region_is_certified_by_the_dual_ray() -> None:
    data, centre, size = _kernel_data(POINT)
    apex = (np.asarray(POINT[0].position[:2]) - centre[:2]) / size
    for d in DIRECTIONS:
        b0 = _bounds(data, d)[0]
        # the support of the point in every direction, to 1e-9 of the stance size
        assert abs(b0 - float(d @ apex)) <= 1e-9, (d, b0 - float(d @ apex))
    r = feasible_region(POINT, "exact", tolerance=1e-4)
    assert r.method == "exact-critical" and len(r.vertices) == 1 and r.tolerance <= 1e-4
    np.testing.assert_allclose(r.vertices[0], POINT[0].position[:2], atol=1e-12)
    for d in DIRECTIONS:  # the conic solver's region is within the certified tolerance of it
        h = conic_support(POINT, d)
        assert polygon_support(r.vertices, d) <= h + 1e-7
        assert h <= polygon_support(r.vertices, d) + r.tolerance + 1e-7
