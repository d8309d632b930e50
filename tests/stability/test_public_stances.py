"""The public stances of examples/stances/ against their reference exact areas."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stability import feasible_region, load_stance
from stability.socp import socp_region


def perimeter(v):
    return float(np.sum(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1))) if len(v) > 2 else 0.0


def check_area(region, ref):
    # The polygon lies inside the true region and the true region within region.tolerance of
    # it, so the true area exceeds the polygon's by at most about perimeter * tolerance; the
    # reference itself is good to a relative 1e-6.
    slack = perimeter(region.vertices) * region.tolerance + 1e-6 * ref + 1e-12
    assert region.area <= ref + 1e-6 * ref + 1e-12
    assert ref - region.area <= slack, (region.area, ref, slack)


@pytest.mark.parametrize("tol", [1e-4, 1e-6])
def test_socp_area_matches_reference(public_stance, tol):
    ref = public_stance["reference"]["exact_area_m2"]
    r = socp_region(load_stance_dict(public_stance), tol)
    assert r.tolerance <= tol
    check_area(r, ref)


def test_dispatcher_exact_area_matches_reference(public_stance):
    ref = public_stance["reference"]["exact_area_m2"]
    r = feasible_region(public_stance["contacts"], method="exact")
    assert r.method.startswith("exact") and r.tolerance <= 1e-4
    check_area(r, ref)


def load_stance_dict(d):
    from stability.stance import stance_from_dict

    return stance_from_dict(d)


@pytest.mark.parametrize("edges", [4, 8, 16])
def test_pyramids_sandwich_the_exact_region(public_stance, edges):
    cs = load_stance_dict(public_stance)
    exact = socp_region(cs, 1e-5)
    try:
        poly = feasible_region(cs, method="polyhedral", edges=edges)
        outer = feasible_region(cs, method="outer", edges=edges)
    except ImportError:
        pytest.skip("stability/polyhedral.py not available")
    assert np.all(exact.contains(poly.vertices, tol=exact.tolerance + 1e-9))
    assert np.all(outer.contains(exact.vertices, tol=1e-9))
    ref = public_stance["reference"]["exact_area_m2"]
    assert poly.area <= ref * (1 + 1e-6) and ref * (1 - 1e-6) <= outer.area


def test_every_public_stance_file_loads():
    files = sorted((Path(__file__).resolve().parents[2] / "examples" / "stances").glob("*.json"))
    assert len(files) >= 6
    for f in files:
        assert len(load_stance(f)) >= 3


def test_random_uneven_stances_are_upward_spread_and_deterministic():
    """The fuzzing generator: three upward cones (n_z > mu / sqrt(1 + mu^2), written out here),
    a support triangle of non-trivial area, and the same stances for the same seed."""
    from stability.stance import random_uneven_stances

    a = random_uneven_stances(12, seed=5)
    b = random_uneven_stances(12, seed=5)
    assert len(a) == 12
    for cs, cs2 in zip(a, b, strict=True):
        assert len(cs) == 3
        for c, c2 in zip(cs, cs2, strict=True):
            assert np.array_equal(c.position, c2.position) and c.mu == c2.mu
            assert c.normal[2] > c.mu / np.sqrt(1 + c.mu**2)
        p = np.array([c.position[:2] for c in cs])
        e1, e2 = p[1] - p[0], p[2] - p[0]
        assert abs(e1[0] * e2[1] - e1[1] * e2[0]) / 2 > 0.01  # m^2
