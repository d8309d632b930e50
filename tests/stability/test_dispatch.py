"""The exact-method dispatcher: which algorithm runs, and that each meets the public references."""

from __future__ import annotations

import numpy as np
import pytest

from stability import feasible_region, load_stance
from stability.geometry import polygon_area
from tests.conftest import stance_files

THREE = [p for p in stance_files() if len(load_stance(p)) == 3]


@pytest.mark.parametrize("path", THREE, ids=lambda p: p.stem)
@pytest.mark.parametrize("algorithm", ["auto", "critical", "socp"])
def test_each_algorithm_meets_the_reference_area(path, algorithm):
    import json

    ref = json.loads(path.read_text())["reference"]["exact_area_m2"]
    r = feasible_region(load_stance(path), "exact", tolerance=1e-5, exact_algorithm=algorithm)
    expected = {"socp": "exact-socp"}.get(algorithm)
    if expected:
        assert r.method == expected
    else:
        assert r.method in ("exact-critical", "exact-socp")
    # The polygon lies inside the true region and within `tolerance` of it: its area is below the
    # reference by at most perimeter * tolerance (reference relative gap <= 1e-6).
    v = r.vertices
    perimeter = float(np.sum(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)))
    assert r.area <= ref * (1 + 1e-6) + 1e-12
    assert r.area >= ref - perimeter * r.tolerance - ref * 1e-6
    assert polygon_area(r.outer_vertices) >= ref * (1 - 1e-6)


def test_critical_refuses_stances_outside_the_papers_assumptions():
    four = load_stance(next(p for p in stance_files() if len(load_stance(p)) == 4))
    with pytest.raises(ValueError, match="three upward"):
        feasible_region(four, exact_algorithm="critical")
    assert feasible_region(four, exact_algorithm="auto").method == "exact-socp"


def test_unknown_algorithm_is_named():
    three = load_stance(THREE[0])
    with pytest.raises(ValueError, match="'newton'"):
        feasible_region(three, exact_algorithm="newton")


@pytest.mark.parametrize("mu", [0.2, 0.7, 1.5])
def test_auto_uses_the_closed_form_pieces_on_flat_ground(mu):
    from stability import Contact
    from stability.geometry import hausdorff

    pts = np.array([[0.0, 0.0], [0.42, -0.07], [0.11, 0.38]])
    cs = [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in pts]
    r = feasible_region(cs, "exact", tolerance=1e-6)
    assert r.method == "exact-critical"  # E1 u V, certified by their duals (the fast path)
    assert hausdorff(r.vertices, pts) <= 1e-9  # the support triangle (closed form)
    assert r.tolerance <= 1e-6


def test_closed_form_pieces_decline_curved_regions():
    from stability.critical.region import closed_form_region

    curved = load_stance(next(p for p in THREE if "mu0.2" in p.name))
    assert closed_form_region(curved, 1e-4) is None
    # The full method (Newton on the critical-curve conditions) certifies this curved region.
    assert feasible_region(curved, "exact").method == "exact-critical"


def test_the_method_names_are_defined_once_by_the_dispatcher():
    import stability
    from stability import feasible_region as dispatcher

    assert stability.METHODS == ("exact", "polyhedral", "outer")
    assert stability.EXACT_ALGORITHMS == ("auto", "critical", "socp")
    assert set(stability.METHODS) == set(dispatcher.__globals__["_METHODS"])


def test_numpy_integers_are_edges_and_bad_values_are_input_errors():
    """Before: edges=np.int64(8) was refused as not an integer; tolerance=None raised a raw
    TypeError."""
    from stability import Contact, InputError

    cs = [Contact([x, y, 0.0], [0, 0, 1], 0.5) for x, y in ((0, 0), (1, 0), (0, 1))]
    r = feasible_region(cs, "polyhedral", edges=np.int64(8))
    assert abs(r.area - 0.5) < 1e-12 and r.edges == 8
    for bad in (dict(tolerance=None), dict(tolerance=float("nan")), dict(tolerance="1e-4")):
        with pytest.raises(InputError, match="tolerance"):
            feasible_region(cs, "exact", **bad)
    for bad_edges in (2, 8.0, True, "8", None):
        with pytest.raises(InputError, match="edges"):
            feasible_region(cs, "polyhedral", edges=bad_edges)
    with pytest.raises(InputError, match="method"):
        feasible_region(cs, "fast")
    with pytest.raises(InputError, match="contacts"):
        feasible_region([])


def test_more_contacts_than_the_documented_maximum_are_refused_at_once():
    """Before: 10,000 contacts took a minute and 8.6 GB, 500,000 tried to allocate 16 TiB."""
    import time

    from stability import Contact, OutOfRangeError
    from stability.contact import MAX_CONTACTS

    def patch(k):
        rng = np.random.default_rng(0)
        for _ in range(k):  # a generator: refused after MAX_CONTACTS + 1, not after k
            x, y = rng.uniform(-0.1, 0.1, 2)
            yield Contact([x, y, 0.0], [0, 0, 1], 0.5)

    t0 = time.perf_counter()
    with pytest.raises(OutOfRangeError, match=str(MAX_CONTACTS)):
        feasible_region(patch(500_000), "polyhedral")
    assert time.perf_counter() - t0 < 5.0
    # a foot patch of a few hundred contacts is answered: the hull of the points (flat ground)
    pts = list(patch(300))
    r = feasible_region(pts, "polyhedral")
    from scipy.spatial import ConvexHull

    xy = np.array([c.position[:2] for c in pts])
    assert abs(r.area - ConvexHull(xy).volume) <= 1e-12
