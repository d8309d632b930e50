"""The compiled path of ``critical_region`` (``stability/_critical_kernels.py``) against its numpy
path and against the independent clarabel reference of ``test_critical.py``; the compiled hull
against scipy's qhull."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_critical import check_against_reference, uneven_stances

from stability import critical
from stability.critical import critical_region, supports
from stability.polygon import hausdorff

pytest.importorskip("numba")


def _region(contacts, tol: float, compiled: bool):
    from stability import _critical_kernels

    saved = dict(critical._CK_STATE)
    critical._CK_STATE["mod"] = _critical_kernels if compiled else None
    try:
        return critical_region(contacts, tol)
    finally:
        critical._CK_STATE.clear()
        critical._CK_STATE.update(saved)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(uneven_stances(), st.sampled_from([1e-4, 1e-5]))
def test_compiled_and_numpy_paths_agree_with_reference(contacts, tol):
    assert supports(contacts)
    rk = _region(contacts, tol, compiled=True)
    rn = _region(contacts, tol, compiled=False)
    for r in (rk, rn):
        assert r.method in ("exact-critical", "exact-socp")
    assert rk.is_empty == rn.is_empty
    if rk.is_empty:
        return
    for r in (rk, rn):
        assert r.tolerance <= tol
    # Both are inside the true region and within their tolerance of it, hence of each other.
    assert hausdorff(rk.vertices, rn.vertices) <= rk.tolerance + rn.tolerance + 2e-8
    check_against_reference(contacts, rk)
    check_against_reference(contacts, rn)


@settings(max_examples=25, deadline=None)
@given(
    st.integers(3, 80),
    st.integers(0, 2**32 - 1),
    st.booleans(),
    st.floats(1e-3, 1e3),
)
def test_compiled_hull_matches_qhull(n, seed, duplicates, scale):
    from scipy.spatial import ConvexHull

    from stability import _critical_kernels

    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 2)) * scale
    if duplicates:
        p = np.concatenate((p, p[: n // 2]))
    idx = _critical_kernels.hull(p)
    ref = ConvexHull(p).vertices
    got = {tuple(v) for v in p[idx]}
    assert got == {tuple(v) for v in p[ref]}
    assert len(idx) == len(got)  # duplicates merged
    q = p[idx]
    area2 = np.sum(q[:, 0] * np.roll(q[:, 1], -1) - np.roll(q[:, 0], -1) * q[:, 1])
    assert area2 > 0  # counter-clockwise
