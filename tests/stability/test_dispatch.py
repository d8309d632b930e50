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
