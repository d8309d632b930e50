"""The compiled kernels (stability/_kernels.py, numba) against their numpy reference paths and
against brute-force geometry written out here."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stances_strategies import tilted_normal, uneven_stances

from stability import Contact, polyhedral
from stability import geometry as polygon
from stability._numba import cache as _jit
from stability.geometry import hausdorff

kernels = _jit.kernels()
needs_numba = pytest.mark.skipif(kernels is None, reason="numba not available")


def test_import_stability_does_not_import_numba():
    code = "import sys, stability; assert 'numba' not in sys.modules, 'numba imported eagerly'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_without_numba_the_numpy_paths_run():
    code = (
        "import sys, numpy as np\n"
        "from stability import feasible_region\n"
        "from stability._numba import cache as _jit\n"
        "assert _jit.kernels() is None\n"
        "r = feasible_region([([0, 0, 0], [0, 0, 1], 0.5), ([1, 0, 0], [0, 0, 1], 0.5),"
        " ([0, 1, 0], [0, 0, 1], 0.5)], 'polyhedral')\n"
        "assert len(r.vertices) == 3 and abs(r.area - 0.5) < 1e-12, r.vertices\n"
        "assert abs(r.margin(np.array([2.0, 0.0])) + 1.0) < 1e-12\n"
        "assert 'numba' not in sys.modules\n"
    )
    env = {**os.environ, "CRAWLSTANCE_NO_NUMBA": "1"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


@needs_numba
def test_kernel_tolerances_are_polyhedral_s():
    for name in ("_FEAS", "_DUAL", "_PIV", "_GMIN", "_ANG", "_CERT", "_TWO_PI"):
        assert getattr(kernels, name) == getattr(polyhedral, name), name


def _both_paths(cs, edges, outer, fast_used=None):
    """(kernel result, numpy result); each a vertex array or the ValueError message.
    ``fast_used`` collects per path whether contour tracking (not the HiGHS fallback) ran."""
    out = []
    for use in (True, False):
        polyhedral.USE_KERNEL = use
        before = polyhedral.STATS["fast"]
        try:
            out.append(polyhedral.polyhedral_region(cs, edges, outer).vertices)
        except ValueError as exc:
            out.append(str(exc))
        finally:
            polyhedral.USE_KERNEL = True
        if fast_used is not None:
            fast_used.append(polyhedral.STATS["fast"] > before)
    return out


@st.composite
def stances(draw):
    kind = draw(st.sampled_from(["uneven3", "uneven4", "flat", "steep"]))
    if kind == "uneven3":
        return draw(uneven_stances(k=3))
    if kind == "uneven4":
        return draw(uneven_stances(k=4))
    if kind == "steep":  # up to 1.3x the upward limit: some projections are unbounded
        return draw(uneven_stances(k=3, tilt_factor=1.3))
    # Flat, equal heights, one mu: maximally degenerate (many tie pivots).
    cs = draw(uneven_stances(k=draw(st.sampled_from([3, 4]))))
    mu = cs[0].mu
    return [Contact([c.position[0], c.position[1], 0.0], [0, 0, 1], mu) for c in cs]


@needs_numba
@settings(max_examples=40, deadline=None)
@given(cs=stances(), edges=st.sampled_from([3, 4, 8, 16, 32]), outer=st.booleans())
def test_kernel_and_numpy_contour_tracking_give_the_same_polygon(cs, edges, outer):
    fast_used: list[bool] = []
    a, b = _both_paths(cs, edges, outer, fast_used)
    if isinstance(a, str) or isinstance(b, str):
        assert a == b  # the same ValueError (unbounded projection) on both paths
        return
    assert a.shape == b.shape
    size = max(1.0, float(np.abs(b).max(initial=0.0)))
    assert hausdorff(a, b) <= 1e-9 * size
    # The kernel certified its polygon (no HiGHS fallback) whenever the numpy path did.
    assert fast_used[0] or not fast_used[1]


@needs_numba
def test_kernel_path_on_a_tilted_stance_matches_numpy_at_many_edges():
    cs = [
        Contact([0.0, 0.0, 0.0], tilted_normal(0.3, 0.5), 0.5),
        Contact([0.6, 0.1, 0.2], tilted_normal(0.4, 2.5), 0.7),
        Contact([0.2, 0.5, -0.1], tilted_normal(0.2, 4.0), 0.4),
        Contact([-0.3, 0.4, 0.05], [0, 0, 1], 0.6),
    ]
    for edges in (8, 64):
        a, b = _both_paths(cs, edges, False)
        assert a.shape == b.shape and hausdorff(a, b) <= 1e-9


# ------------------------------------------------------------------------------ point tests


def _brute_signed_distance(v: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Per point: inside by cross products (CCW), distance = min over every edge segment."""
    out = np.empty(len(p))
    w = np.roll(v, -1, axis=0)
    for i, q in enumerate(p):
        best = math.inf
        inside = True
        for a, b in zip(v, w, strict=True):
            e = b - a
            d = q - a
            if e[0] * d[1] - e[1] * d[0] < 0:
                inside = False
            t = min(max(float(d @ e) / float(e @ e), 0.0), 1.0)
            best = min(best, float(np.hypot(*(d - t * e))))
        out[i] = best if inside else -best
    return out


@st.composite
def convex_polygons(draw):
    """CCW convex polygons: sorted angles on an ellipse, random centre and scale."""
    n = draw(st.integers(3, 24))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    ang = ang[np.diff(np.concatenate((ang, ang[:1] + 2 * np.pi))) > 1e-3]
    if len(ang) < 3:
        ang = np.array([0.0, 2.0, 4.0])
    scale = 10.0 ** draw(st.floats(-2, 1))
    ax, ay = rng.uniform(0.3, 1.0, 2) * scale
    centre = rng.uniform(-1, 1, 2) * scale * 3
    v = centre + np.column_stack((ax * np.cos(ang), ay * np.sin(ang)))
    return polygon.convex_hull(v), rng


def _test_points(v: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    lo, hi = v.min(axis=0), v.max(axis=0)
    span = float(np.max(hi - lo))
    w = np.roll(v, -1, axis=0)
    e = w - v
    nrm = np.column_stack((e[:, 1], -e[:, 0])) / np.hypot(e[:, 0], e[:, 1])[:, None]
    prev = np.roll(nrm, 1, axis=0)
    t = rng.uniform(0, 1, (len(v), 1))
    a, b = rng.uniform(0, 1, (2, len(v), 1))
    return np.vstack(
        (
            rng.uniform(lo - span, hi + span, (300, 2)),  # around the polygon
            v,  # vertices
            v + t * e,  # on the edges
            v + (a * prev + b * nrm) * span,  # in the vertex regions (normal cones)
            v + t * e + a * nrm * span,  # in the edge regions
            v + t * e - 1e-3 * a * nrm * span,  # just inside
        )
    )


@needs_numba
@settings(max_examples=40, deadline=None)
@given(poly=convex_polygons())
def test_margin_and_contains_kernels_match_brute_force(poly):
    v, rng = poly
    p = _test_points(v, rng)
    span = float(np.max(np.ptp(v, axis=0)))
    truth = _brute_signed_distance(v, p)
    sd = polygon.signed_distance(v, p)
    assert np.allclose(sd, truth, rtol=0, atol=1e-12 * (span + float(np.abs(v).max())))
    on = np.abs(truth) <= 1e-12 * (span + float(np.abs(v).max()))
    ins = polygon.contains(v, p, tol=1e-9 * span)
    assert np.array_equal(ins[~on], truth[~on] > 0) and np.all(ins[on])
    far = np.abs(truth) > 1e-9 * span  # away from the decision boundary
    assert np.array_equal(polygon.contains(v, p)[far], (truth > 0)[far])
    # With tol > 0, contains is "every edge line exceeded by at most tol" (the mitred offset
    # polygon, which also holds points farther than tol from a sharp vertex).
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * (p[:, None, 1] - v[:, 1]) - e[:, 1] * (p[:, None, 0] - v[:, 0])
    excess = np.max(-cross / np.hypot(e[:, 0], e[:, 1]), axis=1)
    tol = 0.1 * span
    far = np.abs(excess - tol) > 1e-9 * span
    got = polygon.contains(v, p, tol=tol)
    assert np.array_equal(got[far], (excess <= tol)[far])
    assert np.all(got[truth >= -tol * (1 - 1e-9)])  # the Euclidean tol-neighbourhood is in


@needs_numba
@settings(max_examples=20, deadline=None)
@given(poly=convex_polygons())
def test_point_kernels_match_the_numpy_path(poly):
    v, rng = poly
    p = _test_points(v, rng)
    got = polygon.signed_distance(v, p), polygon.contains(v, p), polygon.contains(v, p, 0.01)
    polygon.USE_KERNEL = False
    try:
        ref = polygon.signed_distance(v, p), polygon.contains(v, p), polygon.contains(v, p, 0.01)
    finally:
        polygon.USE_KERNEL = True
    assert np.allclose(got[0], ref[0], rtol=0, atol=1e-12 * (1 + float(np.abs(v).max())))
    assert np.array_equal(got[1], ref[1]) and np.array_equal(got[2], ref[2])


@needs_numba
def test_point_kernels_propagate_nan_like_numpy():
    v = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    p = np.array([[np.nan, 0.2], [0.2, 0.2], [2.0, 2.0]])
    sd = polygon.signed_distance(v, p)
    assert np.isnan(sd[0]) and sd[1] == pytest.approx(0.2) and sd[2] < 0
    assert polygon.contains(v, p).tolist() == [False, True, False]
