"""Physics as an independent truth for the exact feasible CoM region.

A rigid body of the stance's contacts simulated in MuJoCo (planner/physics.py) must stand still
with its CoM well inside the exact region and must fall with its CoM outside it, at any CoM height
(the region is a vertical prism). Two sources of the exact region are checked: the stability
module's ``feasible_region(..., "exact")`` and an own support-function SOCP (coulomb_support.py).

What is asserted (docs/physics.md says why):
- stands: the largest inscribed circle's centre (at two heights) and points whose margin is at
  least half the inradius. Points just inside the boundary are NOT asserted: a stance that needs
  nearly all of its friction, or internal "squeezing" forces between the contacts, may slip in
  MuJoCo (its passive soft contacts do not build up the internal forces that statics allows);
- falls: points a clear distance max(2 cm, 0.2 inradius) outside, at two heights, within 0.6 s;
  and points only 1.5 mm outside within 1.5 s (physics never holds what statics forbids).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from planner.sim.stance_check import stance_stands
from stability import Contact, load_stance
from stability.geometry import (
    edge_normals,
    largest_inscribed_circle,
    polygon_area,
    signed_distance,
)
from tests.stability.coulomb_support import exact_region_vertices, random_stance

MASS = 10.0  # kg; statics does not depend on it
STANCE_DIR = Path(__file__).resolve().parents[2] / "examples" / "stances"
N_RANDOM = 6
MIN_INRADIUS = 0.03  # m, random stances with a smaller region are redrawn
STAND_FRACTION = 0.5  # interior points asserted to stand have margin >= this * inradius
NEAR_OUTSIDE = 1.5e-3  # m


def _random_stances() -> list[tuple[str, list[Contact]]]:
    rng = np.random.default_rng(20261213)
    out: list[tuple[str, list[Contact]]] = []
    while len(out) < N_RANDOM:
        cs = random_stance(rng, max_tilt_deg=35.0)
        if all(c.holds_vertical for c in cs):
            continue  # the support triangle: flat-like stances are covered by the public ones
        v = exact_region_vertices(cs, 1e-3)
        if len(v) >= 3 and largest_inscribed_circle(v)[1] >= MIN_INRADIUS:
            out.append((f"random{len(out)}", cs))
    return out


STANCES = [(p.stem, load_stance(p)) for p in sorted(STANCE_DIR.glob("*.json"))] + _random_stances()


def _own_socp(contacts: list[Contact]) -> np.ndarray:
    return exact_region_vertices(contacts)


def _stability_exact(contacts: list[Contact]) -> np.ndarray:
    from stability import feasible_region

    return np.asarray(feasible_region(contacts, "exact").vertices)


SOURCES: dict[str, Callable[[list[Contact]], np.ndarray]] = {
    "stability-exact": _stability_exact,
    "own-socp": _own_socp,
}
_CACHE: dict[tuple[str, str], np.ndarray] = {}


@pytest.fixture(params=STANCES, ids=[name for name, _ in STANCES])
def stance(request: pytest.FixtureRequest) -> tuple[str, list[Contact]]:
    return request.param


@pytest.fixture(params=list(SOURCES))
def region(request: pytest.FixtureRequest, stance: tuple[str, list[Contact]]) -> np.ndarray:
    """Vertices (N, 2) of the stance's exact region from the given source."""
    key = (request.param, stance[0])
    if key not in _CACHE:
        _CACHE[key] = SOURCES[request.param](stance[1])
    v = _CACHE[key]
    assert len(v) >= 3, "every test stance has a 2-D region"
    return v


def _top(contacts: list[Contact]) -> float:
    return max(float(c.position[2]) for c in contacts)


def _outside_points(vertices: np.ndarray, distance: float, count: int = 6) -> np.ndarray:
    """Points ``distance`` outside the polygon along the outward normals of up to ``count`` edges
    (those whose normals are closest to ``count`` evenly spaced directions)."""
    normals, _ = edge_normals(vertices)
    mids = 0.5 * (vertices + np.roll(vertices, -1, axis=0))
    angles = np.arctan2(normals[:, 1], normals[:, 0])
    chosen = set()
    for a in np.linspace(-np.pi, np.pi, count, endpoint=False):
        chosen.add(int(np.argmax(np.cos(angles - a))))
    idx = sorted(chosen)
    return mids[idx] + distance * normals[idx]


def test_inscribed_centre_stands_at_two_heights(
    stance: tuple[str, list[Contact]], region: np.ndarray
) -> None:
    _, cs = stance
    centre, _ = largest_inscribed_circle(region)
    for height in (0.1, 0.6):
        r = stance_stands(cs, [*centre, _top(cs) + height], MASS)
        assert r.stood, f"CoM height {height}: {r}"


def test_interior_points_with_margin_stand(
    stance: tuple[str, list[Contact]], region: np.ndarray
) -> None:
    _, cs = stance
    centre, radius = largest_inscribed_circle(region)
    for a in np.linspace(0.0, 2 * np.pi, 6, endpoint=False):
        # At STAND_FRACTION * radius from the inscribed centre: margin >= (1 - fraction) * radius.
        xy = centre + STAND_FRACTION * radius * np.array([np.cos(a), np.sin(a)])
        r = stance_stands(cs, [*xy, _top(cs) + 0.3], MASS)
        assert r.stood, f"point {xy} (margin >= {STAND_FRACTION * radius:.4f} m): {r}"


def test_points_clearly_outside_fall_at_two_heights(
    stance: tuple[str, list[Contact]], region: np.ndarray
) -> None:
    _, cs = stance
    _, radius = largest_inscribed_circle(region)
    for xy in _outside_points(region, max(0.02, 0.2 * radius)):
        for height in (0.1, 0.6):
            r = stance_stands(cs, [*xy, _top(cs) + height], MASS)
            assert not r.stood, f"point {xy} at height {height} outside the region stood: {r}"


def test_points_just_outside_fall(stance: tuple[str, list[Contact]], region: np.ndarray) -> None:
    """1.5 mm outside: a CoM that statics says no force can hold must not be held by physics.
    (Measured: MuJoCo's boundary lies at most 0.5 mm outside the exact region over 1.5 s.)"""
    _, cs = stance
    for xy in _outside_points(region, NEAR_OUTSIDE, count=8):
        r = stance_stands(cs, [*xy, _top(cs) + 0.3], MASS, duration=1.5)
        assert not r.stood, f"point {xy} 1.5 mm outside the region stood: {r}"


def test_own_socp_matches_reference_areas() -> None:
    """The own SOCP region agrees with the public stances' reference areas (an independent
    computation shipped with the stances, relative area gap <= 1e-6): the inner polygon within
    1e-5 m of the region has an area between ref - 1e-5 * perimeter and ref."""
    import json

    for path in sorted(STANCE_DIR.glob("*.json")):
        ref = json.loads(path.read_text())["reference"]["exact_area_m2"]
        v = exact_region_vertices(load_stance(path), 1e-5)
        area = polygon_area(v)
        perimeter = float(np.sum(np.linalg.norm(v - np.roll(v, -1, axis=0), axis=1)))
        assert ref - 1e-5 * perimeter <= area <= ref * (1 + 1e-6), path.stem


def test_physics_holds_a_com_the_4_sided_pyramid_region_rejects() -> None:
    """On stance ii (mu = 0.2) the inscribed 4-sided-pyramid region is 30 % smaller than the exact
    one; a CoM outside it but half an inradius inside the exact region stands in MuJoCo: what the
    conservative region gives away is really holdable, as the exact region says."""
    from stability import feasible_region

    cs = load_stance(STANCE_DIR / "ii_uneven_mu0.2.json")
    exact = _own_socp(cs)
    _, radius = largest_inscribed_circle(exact)
    pyramid = feasible_region(cs, "polyhedral", edges=4)
    lo, hi = exact.min(axis=0), exact.max(axis=0)
    grid = np.stack(np.meshgrid(*np.linspace(lo, hi, 120).T), axis=-1).reshape(-1, 2)
    grid = grid[signed_distance(exact, grid) >= 0.5 * radius]
    outside = -pyramid.margin(grid)
    best = grid[int(np.argmax(outside))]
    assert outside.max() > 5e-3  # a clear gap between the two regions there
    r = stance_stands(cs, [*best, _top(cs) + 0.3], MASS)
    assert r.stood, f"{best}: {outside.max() * 1e3:.1f} mm outside the pyramid region: {r}"
