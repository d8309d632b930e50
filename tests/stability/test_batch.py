"""``feasible_regions``: every stance's region equals the one-by-one ``feasible_region`` call, the
independent conic reference agrees on a sample, statuses and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stability import BatchRegions, Contact, InputError, feasible_region, feasible_regions
from stability.stance import random_uneven_stances
from tests.stability.conic_reference import conic_support, polygon_support
from tests.stability.stances_strategies import uneven_stances

TOL = 1e-4


def _point_polygon(p: np.ndarray, poly: np.ndarray) -> float:
    """Distance from p to a convex CCW polygon (0 inside), written out here."""
    n = len(poly)
    if n == 0:
        return math.inf
    if n == 1:
        return float(np.linalg.norm(p - poly[0]))
    inside = n >= 3
    best = math.inf
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        e = b - a
        if n >= 3 and e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]) < 0.0:
            inside = False
        t = min(max(float(np.dot(p - a, e) / max(np.dot(e, e), 1e-300)), 0.0), 1.0)
        best = min(best, float(np.linalg.norm(p - (a + t * e))))
    return 0.0 if inside else best


def hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    """Hausdorff distance of two convex polygons (the largest vertex distance either way)."""
    a, b = np.asarray(a).reshape(-1, 2), np.asarray(b).reshape(-1, 2)
    if len(a) == 0 or len(b) == 0:
        return 0.0 if len(a) == len(b) else math.inf
    return max(
        max(_point_polygon(p, b) for p in a),
        max(_point_polygon(p, a) for p in b),
    )


@pytest.fixture(scope="module")
def stances() -> list[list[Contact]]:
    return random_uneven_stances(16, seed=11)


@pytest.fixture(scope="module")
def exact_batch(stances: list[list[Contact]]) -> BatchRegions:
    return feasible_regions(stances, "exact", tolerance=TOL)


def test_exact_equals_one_by_one(stances, exact_batch) -> None:
    assert len(exact_batch) == len(stances)
    worst = 0.0
    for i, cs in enumerate(stances):
        one = feasible_region(cs, "exact", tolerance=TOL)
        got = exact_batch.region(i)
        assert got.method == one.method
        assert exact_batch.statuses[i] in ("ok", "empty", "fallback")
        d = hausdorff(got.vertices, one.vertices)
        worst = max(worst, d)
        assert d <= TOL, (i, d)
        assert got.tolerance <= TOL * (1 + 1e-9)
        assert abs(exact_batch.areas[i] - one.area) <= 2 * TOL * 4.0  # perimeter < 4 m here
        assert (got.outer_vertices is None) == (one.outer_vertices is None)
        if one.outer_vertices is not None:
            assert hausdorff(got.outer_vertices, one.outer_vertices) <= TOL
    # the same compiled kernel on the same normalised data: equal to round-off
    assert worst <= 1e-9


def test_exact_against_conic_reference(stances, exact_batch) -> None:
    """Support values of the batch's inner and outer polygons bracket the independent conic
    solver's support values (inner <= true <= outer, within the certified tolerance)."""
    for i in (0, 7, 15):
        inner = exact_batch.polygon(i)
        outer = exact_batch.outer_polygon(i)
        assert outer is not None
        for a in np.linspace(0.0, 2 * np.pi, 5, endpoint=False):
            d = np.array([math.cos(a), math.sin(a)])
            h = conic_support(stances[i], d)
            assert polygon_support(inner, d) <= h + 1e-7
            assert polygon_support(inner, d) >= h - TOL - 1e-7
            assert polygon_support(outer, d) >= h - 1e-7


@pytest.mark.parametrize("method", ["polyhedral", "outer"])
def test_pyramid_equals_one_by_one(stances, method) -> None:
    res = feasible_regions(stances, method, edges=8)
    assert res.edges == 8
    for i, cs in enumerate(stances):
        one = feasible_region(cs, method, edges=8)
        assert res.statuses[i] == ("empty" if one.is_empty else "ok")
        assert res.methods[i] == method
        assert hausdorff(res.polygon(i), one.vertices) <= 1e-9
        assert res.areas[i] == pytest.approx(one.area, rel=1e-9)


def test_polyhedral_against_conic_reference(stances) -> None:
    """The inscribed pyramids' region lies inside the true region (conic support values)."""
    res = feasible_regions(stances[:3], "polyhedral", edges=8)
    for i in range(3):
        for a in np.linspace(0.0, 2 * np.pi, 4, endpoint=False):
            d = np.array([math.cos(a), math.sin(a)])
            assert polygon_support(res.polygon(i), d) <= conic_support(stances[i], d) + 1e-7


def test_arrays_equal_lists(stances) -> None:
    p = np.array([[c.position for c in cs] for cs in stances])
    n = np.array([[c.normal for c in cs] for cs in stances]) * 2.0  # need not be unit
    mu = np.array([cs[0].mu for cs in stances])  # one per stance
    a = feasible_regions((p, n, mu), "polyhedral")
    b = feasible_regions(stances, "polyhedral")
    assert np.array_equal(a.offsets, b.offsets)
    assert np.allclose(a.vertices, b.vertices, atol=1e-12)
    d = feasible_regions({"positions": p[:4], "normals": n[:4], "mu": mu[:4, None]}, "exact")
    for i in range(4):
        assert hausdorff(d.polygon(i), feasible_region(stances[i]).vertices) <= TOL


def test_threads_give_the_same_regions(stances) -> None:
    one = feasible_regions(stances[:8], "exact", threads=1)
    two = feasible_regions(stances[:8], "exact", threads=2)
    assert np.array_equal(one.vertices, two.vertices)
    assert np.array_equal(one.offsets, two.offsets)
    with pytest.raises(InputError, match="threads"):
        feasible_regions(stances[:2], "exact", threads=0)


def test_statuses_fallback_empty_invalid() -> None:
    good = random_uneven_stances(1, seed=5)[0]
    # a steep contact outside the paper's assumptions (not upward): the conic method, one by one
    steep = [good[0], good[1], Contact(good[2].position, [0.9, 0.0, 0.3], 0.5)]
    # collinear contacts: feasible_region raises, the batch reports
    line = [Contact([x, 0.0, 0.0], [0, 0, 1], 0.5) for x in (0.0, 0.3, 0.6)]
    # low friction on faces all tilted towards +x: no force sum is vertical, no feasible CoM
    ring = [(0.3 * math.cos(a), 0.3 * math.sin(a), 0.0) for a in (0.0, 2.1, 4.2)]
    slip = [Contact(p, [0.6, 0.0, 0.8], 0.1) for p in ring]
    res = feasible_regions([good, steep, line, slip], "exact")
    assert res.statuses[0] == "ok"
    assert res.statuses[1] == "fallback" and res.methods[1] == "exact-socp"
    assert "assumptions" in res.messages[1]
    assert hausdorff(res.polygon(1), feasible_region(steep).vertices) <= TOL
    assert res.statuses[2] == "invalid" and "collinear" in res.messages[2]
    assert math.isnan(res.areas[2])
    with pytest.raises(InputError, match="stance 2"):
        res.region(2)
    with pytest.raises(InputError, match="collinear"):
        feasible_region(line)
    assert feasible_region(slip).is_empty
    assert len(res.polygon(3)) == 0 and res.statuses[3] in ("empty", "fallback")
    pyr = feasible_regions([good, line, slip], "polyhedral")
    assert pyr.statuses == ("ok", "invalid", "empty")
    assert [len(v) for v in pyr] == [len(feasible_region(good, "polyhedral").vertices), 0, 0]


def test_more_contacts_go_one_by_one() -> None:
    angles = (0.0, 1.6, 3.2, 4.8)

    def at(a: float, j: int) -> Contact:
        return Contact([0.3 * math.cos(a), 0.3 * math.sin(a), 0.01 * j], [0, 0.1, 1], 0.6)

    four = [[at(a, j) for a in angles] for j in range(2)]
    res = feasible_regions(four, "exact")
    assert res.statuses == ("fallback", "fallback")
    pyr = feasible_regions(four, "polyhedral")
    for i, cs in enumerate(four):
        assert hausdorff(res.polygon(i), feasible_region(cs).vertices) <= TOL
        assert pyr.statuses[i] == "ok"
        assert hausdorff(pyr.polygon(i), feasible_region(cs, "polyhedral").vertices) <= 1e-9


def test_bad_input_names_stance_and_field(stances) -> None:
    p = np.array([[c.position for c in cs] for cs in stances[:4]])
    n = np.array([[c.normal for c in cs] for cs in stances[:4]])
    bad = p.copy()
    bad[2, 1, 0] = np.nan
    with pytest.raises(InputError, match=r"positions: stance 2, contact 1"):
        feasible_regions((bad, n, 0.5))
    zero = n.copy()
    zero[3, 0] = 0.0
    with pytest.raises(InputError, match=r"normals: stance 3, contact 0"):
        feasible_regions((p, zero, 0.5))
    with pytest.raises(InputError, match=r"mu: stance 1"):
        feasible_regions((p, n, np.array([0.5, -1.0, 0.5, 0.5])))
    with pytest.raises(InputError, match="normals: expected shape"):
        feasible_regions((p, n[:, :2], 0.5))
    with pytest.raises(InputError, match="positions: expected shape"):
        feasible_regions((p[..., :2], n, 0.5))
    with pytest.raises(InputError, match=r"stances\[1\]: 2 contacts"):
        feasible_regions([stances[0], stances[1][:2]])
    with pytest.raises(InputError, match=r"stances\[1\]: contact 0"):
        feasible_regions([stances[0], [([0, 0, float("nan")], [0, 0, 1], 0.5)] * 3])
    with pytest.raises(InputError, match="method"):
        feasible_regions(stances[:1], "nope")
    assert len(feasible_regions([], "exact")) == 0


@settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)  # fmt: skip
@given(st.lists(uneven_stances(), min_size=1, max_size=4), st.sampled_from([4, 8, 16]))
def test_hypothesis_pyramids_equal_one_by_one(batch, edges) -> None:
    res = feasible_regions(batch, "polyhedral", edges=edges)
    for i, cs in enumerate(batch):
        one = feasible_region(cs, "polyhedral", edges=edges)
        assert hausdorff(res.polygon(i), one.vertices) <= 1e-9


def test_without_kernels_every_stance_goes_one_by_one(stances, monkeypatch) -> None:
    """``CRAWLSTANCE_NUMBA=off``: the same regions, each from the one-by-one call."""
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "off")
    res = feasible_regions(stances[:3], "polyhedral")
    assert res.statuses == ("fallback",) * 3
    assert all("not available" in m for m in res.messages)
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "sync")
    for i, cs in enumerate(stances[:3]):
        assert hausdorff(res.polygon(i), feasible_region(cs, "polyhedral").vertices) <= 1e-9


def test_off_mode_never_imports_numba() -> None:
    """``CRAWLSTANCE_NUMBA=off``: numba is never imported (docs of ``stability._numba.loader``)."""
    import os
    import subprocess
    import sys

    code = (
        "import sys; from stability import feasible_regions;"
        "from stability.stance import random_uneven_stances;"
        "r = feasible_regions(random_uneven_stances(2, seed=1), 'polyhedral', threads=1);"
        "assert r.statuses == ('fallback', 'fallback'), r.statuses;"
        "assert 'numba' not in sys.modules"
    )
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "CRAWLSTANCE_NUMBA": "off"}
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=root
    )
    assert proc.returncode == 0, proc.stderr


def test_stances_with_force_limits_take_the_mass_and_match_the_one_by_one_call(
    stances: list[list[Contact]],
) -> None:
    from stability import ForceLimits

    cap = ForceLimits([[0.0, 0.0, 1.0]], [0.45 * 9.81 * 10.0])  # 45 % of a 10 kg weight, N
    limited = [[c.with_limits(cap) if j == 0 else c for j, c in enumerate(s)] for s in stances[:4]]
    batch = feasible_regions(limited, "exact", tolerance=TOL, mass=10.0)
    for i, s in enumerate(limited):
        alone = feasible_region(s, "exact", tolerance=TOL, mass=10.0)
        assert hausdorff(batch.polygon(i), alone.vertices) <= 1e-12
        assert batch.statuses[i] in ("ok", "empty", "fallback"), batch.messages[i]
    assert feasible_regions(limited[:1], "exact", tolerance=TOL).statuses[0] == "invalid"
