"""The compiled pipeline of the exact method (``stability/_numba/critical_pipeline.py``) against
the numpy reference (``stability.critical.region.reference_region``) and the independent clarabel
reference of ``test_critical.py``; the compiled stance data, candidates and seeds against their
numpy counterparts; the compiled hull against qhull; the kernel cache and the loader that never
makes a call wait on compilation."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_critical import check_against_reference, uneven_stances

from stability.critical import critical_region, supports
from stability.critical.assumptions import validated
from stability.critical.dual import candidates, dual_data, edge_dual_maps
from stability.critical.parametrization import Stance3
from stability.critical.refine import seed_points
from stability.critical.region import Limits, compiled_region, reference_region
from stability.geometry import hausdorff

pytest.importorskip("numba")


PATHS = ("pipeline", "numpy")
LIMITS = Limits(24, 2000, 25)


def _region(contacts, tol: float, path: str):
    """critical_region by one path: the compiled pipeline or the numpy reference."""
    from stability._numba import critical_pipeline

    cs, tol = validated(contacts, tol, "test")
    if path == "pipeline":
        return compiled_region(critical_pipeline, cs, tol, LIMITS, time.perf_counter())
    return reference_region(cs, tol, LIMITS)


def test_public_entry_runs_the_compiled_pipeline_when_forced(monkeypatch):
    """With ``CRAWLSTANCE_NUMBA=sync`` (as in this test suite) ``critical_region`` is the
    compiled pipeline: the same region as calling it directly."""
    from stability._numba import loader

    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "sync")
    monkeypatch.delenv("CRAWLSTANCE_NO_NUMBA", raising=False)
    assert loader.critical_pipeline() is not None
    cs = [
        ([0.0, 0.0, 0.0], [0.3, 0.1, 0.95], 0.6),
        ([0.5, 0.05, 0.12], [-0.25, 0.2, 0.95], 0.6),
        ([0.15, 0.45, -0.08], [0.05, -0.35, 0.94], 0.6),
    ]
    a, b = critical_region(cs, 1e-5), _region(cs, 1e-5, "pipeline")
    assert a.method == b.method == "exact-critical"
    np.testing.assert_array_equal(a.vertices, b.vertices)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(uneven_stances(), st.sampled_from([1e-4, 1e-5]))
def test_compiled_and_numpy_paths_agree_with_reference(contacts, tol):
    assert supports(contacts)
    rs = [_region(contacts, tol, path) for path in PATHS]
    for r in rs:
        assert r.method in ("exact-critical", "exact-socp")
    assert len({r.is_empty for r in rs}) == 1
    if rs[0].is_empty:
        return
    for r in rs:
        assert r.tolerance <= tol
    # Each is inside the true region and within its tolerance of it, hence of the other.
    h = hausdorff(rs[0].vertices, rs[1].vertices)
    assert h <= rs[0].tolerance + rs[1].tolerance + 2e-8, h
    for r in rs:
        check_against_reference(contacts, r)


def _arrays(contacts):
    from stability.contact import contact_arrays

    return contact_arrays(contacts)


@settings(max_examples=30, deadline=None)
@given(uneven_stances())
def test_compiled_stance_data_matches_numpy(contacts):
    from stability._numba import critical_setup

    p, n, mu = _arrays(contacts)
    M, c, Jp, B, S, T, scale = critical_setup.setup(p, n, mu)
    st3 = Stance3.from_contacts(contacts)
    D = dual_data(st3)
    np.testing.assert_allclose(M, D.M, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(c, D.c, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Jp, D.Jp, atol=1e-15)
    np.testing.assert_allclose(B, st3.B, atol=1e-15)
    np.testing.assert_allclose(S, st3.s, atol=1e-15)
    np.testing.assert_allclose(T, st3.t, atol=1e-15)
    assert scale == D.scale


@settings(max_examples=30, deadline=None)
@given(uneven_stances())
def test_compiled_candidates_match_closed_form(contacts):
    """E1 u V and the E1 dual maps against two_contact.py and critical.dual.edge_dual_maps."""
    from stability._numba import critical_setup

    p, n, mu = _arrays(contacts)
    _M, _c, Jp, B, _S, _T, _scale = critical_setup.setup(p, n, mu)
    pts, frc, is_e1, G = critical_setup.candidates(p, n, mu, B, Jp)
    st3 = Stance3.from_contacts(contacts)
    cand = candidates(contacts, st3)
    assert list(is_e1) == [k == "E1" for k in cand.kind]
    np.testing.assert_allclose(pts, cand.points, atol=1e-12)
    np.testing.assert_allclose(frc, cand.forces, atol=1e-12)
    if any(is_e1):
        G_ref = edge_dual_maps(dual_data(st3), cand)
        np.testing.assert_allclose(G[is_e1], G_ref, rtol=1e-7, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(uneven_stances())
def test_compiled_seeds_match_angle_chart(contacts):
    """The angle-chart seeds (as a set: the compiled loop orders them differently)."""
    from stability._numba import critical_setup

    p, n, mu = _arrays(contacts)
    _M, _c, _Jp, _B, S, T, _scale = critical_setup.setup(p, n, mu)
    com, frc = critical_setup.seeds(p, n, mu, S, T, 8)
    ref = seed_points(Stance3.from_contacts(contacts))
    assert len(com) == len(ref.com)
    if len(com) == 0:
        return
    X = np.concatenate((com, frc.reshape(-1, 9)), axis=1)
    R = np.concatenate((ref.com, ref.forces.reshape(-1, 9)), axis=1)
    dist = np.linalg.norm(X[:, None, :] - R[None, :, :], axis=-1)
    assert np.max(np.min(dist, axis=1)) <= 1e-9  # every compiled seed is a reference seed
    assert np.max(np.min(dist, axis=0)) <= 1e-9  # and the other way round


@pytest.mark.parametrize("tol", [1e-5, 1e-6])
@pytest.mark.parametrize("seed", [2, 3, 4])
def test_pipeline_answers_every_two_dimensional_region(seed, tol):
    """With continuation along the critical curves, the compiled method certifies every random
    stance whose region (by the conic method at 1e-6 m) has an interior; only empty and
    degenerate (point or segment) regions go to the conic method. Each answer is within the sum
    of the two stated tolerances of the conic region."""
    from stability.geometry import polygon_area
    from stability.socp import socp_region
    from stability.stance import random_uneven_stances

    for cs in random_uneven_stances(20, seed):
        ref = socp_region(cs, 1e-6)
        r = _region(cs, tol, "pipeline")
        if ref.is_empty:
            assert r.is_empty
            continue
        if len(ref.vertices) >= 3 and polygon_area(ref.vertices) > 1e-6:
            assert r.method == "exact-critical"
        assert hausdorff(r.vertices, ref.vertices) <= r.tolerance + ref.tolerance + 1e-9


@settings(max_examples=25, deadline=None)
@given(
    st.integers(3, 80),
    st.integers(0, 2**32 - 1),
    st.booleans(),
    st.floats(1e-3, 1e3),
)
def test_compiled_hull_matches_qhull(n, seed, duplicates, scale):
    from scipy.spatial import ConvexHull

    from stability._numba import critical_kernels

    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 2)) * scale
    if duplicates:
        p = np.concatenate((p, p[: n // 2]))
    idx = critical_kernels.hull(p)
    ref = ConvexHull(p).vertices
    got = {tuple(v) for v in p[idx]}
    assert got == {tuple(v) for v in p[ref]}
    assert len(idx) == len(got)  # duplicates merged
    q = p[idx]
    area2 = np.sum(q[:, 0] * np.roll(q[:, 1], -1) - np.roll(q[:, 0], -1) * q[:, 1])
    assert area2 > 0  # counter-clockwise


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(uneven_stances(), st.sampled_from([1e-4, 1e-5]))
def test_pipeline_vertices_are_equilibria(contacts, tol):
    """Every vertex the compiled kernel returns comes with forces that hold a unit weight at that
    CoM: the six Newton-Euler equations (written out here) to 1e-9 and every force in its
    Coulomb cone to 1e-9 (weight-scaled forces, metres)."""
    from stability._numba import critical_pipeline

    p, n, mu = _arrays(contacts)
    status, verts, forces, _outer, bound, _nd = critical_pipeline.region(
        p, n, mu, tol, 24, 2000, 25
    )
    if status not in (0, 6):
        return  # empty (test_batch_degenerate.py) or handed to the conic method
    assert bound <= tol
    assert len(verts) >= 3 if status == 0 else len(verts) in (1, 2)
    for v, f in zip(verts, forces, strict=True):
        assert np.max(np.abs(f.sum(axis=0) - [0.0, 0.0, 1.0])) <= 1e-9
        moment = np.sum(np.cross(p, f), axis=0)
        # gravity -e at the CoM (v, h) for any height h: moment c x (-e) balanced by the contacts
        expected = np.array([v[1], -v[0], 0.0])
        assert np.max(np.abs(moment - expected)) <= 1e-9
        fn = np.einsum("ij,ij->i", f, n)
        ft = np.linalg.norm(f - fn[:, None] * n, axis=1)
        assert np.all(ft <= mu * fn + 1e-9)


def test_compiled_candidates_when_both_cones_miss_the_pair_plane():
    """A pair whose vertical plane meets both cones only at their apexes (eight half-planes in
    the closed form, found by fuzzing with numba's bounds checks): the compiled candidates equal
    two_contact.py's, and the whole region is certified or handed to the conic method."""
    from stability import Contact
    from stability._numba import critical_pipeline, critical_setup

    p = np.array(
        [
            [159.67652619376972, -194.68128415923857, 166.12395268100113],
            [159.7085290232804, -194.6401936261253, 166.0120207795157],
            [159.64758090356548, -194.64061743515643, 166.12282584564895],
        ]
    )
    n = np.array(
        [
            [0.2052022323208805, 0.9239695860478881, 0.3227572584916127],
            [0.7516808698668697, -0.5852158352251647, 0.30413532527133236],
            [0.7145278420015051, -0.6258017423109645, 0.31276531509301575],
        ]
    )
    mu = 0.31786779032911344
    contacts = [Contact(p[i], n[i], mu) for i in range(3)]
    assert supports(contacts)
    pa, na, mua = _arrays(contacts)
    _M, _c, Jp, B, _S, _T, _scale = critical_setup.setup(pa, na, mua)
    pts, frc, is_e1, _G = critical_setup.candidates(pa, na, mua, B, Jp)
    cand = candidates(contacts, Stance3.from_contacts(contacts))
    assert list(is_e1) == [k == "E1" for k in cand.kind]
    np.testing.assert_allclose(pts, cand.points, atol=1e-9)
    np.testing.assert_allclose(frc, cand.forces, atol=1e-12)
    status, *_ = critical_pipeline.region(pa, na, mua, 5.6e-6, 24, 2000, 25)
    assert status in (0, 1, 2, 3, 4, 5, 6)


def test_cached_kernels_are_dropped_when_any_kernel_source_changes(tmp_path):
    """numba checks a cached function against its own file only; importing the kernels drops
    every cached kernel of the package when the digest of all kernel sources differs from the
    marker (no kernel is compiled here)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "CRAWLSTANCE_NO_NUMBA": ""}
    where = (
        "from stability._numba import cache, polyhedral; "
        "print(cache.cache_folder(polyhedral)); print(cache.sources_digest())"
    )

    def run() -> list[str]:
        out = subprocess.run(
            [sys.executable, "-c", where], env=env, capture_output=True, text=True, timeout=120
        )
        assert out.returncode == 0, out.stderr
        return out.stdout.split()

    folder, digest = run()
    marker = os.path.join(folder, "crawlstance-kernels.sha1")
    assert open(marker).read().strip() == digest
    fake = [os.path.join(folder, f"critical_pipeline.region-1.py{n}.nbi") for n in ("a", "b")]
    warm = os.path.join(folder, "crawlstance-warm.sha1")
    open(fake[0], "w").close()
    run()  # same sources: the cache stays
    assert os.path.exists(fake[0])
    with open(marker, "w") as f:
        f.write("stale\n")
    open(fake[1], "w").close()
    with open(warm, "w") as f:
        f.write(digest + "\n")
    run()  # other sources: every cached kernel and the warm marker go, the marker is renewed
    assert not any(os.path.exists(f) for f in fake)
    assert not os.path.exists(warm)
    assert open(marker).read().strip() == digest


_FUZZ = """
import numpy as np
from stability import Contact
from stability.contact import contact_arrays
from stability.critical import supports
from stability._numba import critical_pipeline as P
rng = np.random.default_rng(11)
done, certified = 0, 0
while done < 400:
    scale = 10 ** rng.uniform(-2, 2)
    off = rng.normal(size=3) * 10 ** rng.uniform(-3, 3)
    mu = 10 ** rng.uniform(-1.3, 0.4)
    cs = []
    for i in range(3):
        lim = np.pi / 2 - np.arctan(mu)
        tilt = lim * rng.choice([rng.uniform(0, 1), 0.999, 0.0, rng.uniform(0.9, 0.9999)])
        az = rng.uniform(0, 2 * np.pi)
        n = [np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)]
        cs.append(Contact(rng.normal(size=3) * scale + off, n, mu))
    if not supports(cs):
        continue
    done += 1
    tol = max(1e-9, float(10 ** rng.uniform(-6, -3)) * scale)
    st, v, f, o, b, nd = P.region(*contact_arrays(cs), tol, 24, 2000, 25)
    assert st in (0, 1, 2, 3, 4, 5, 6), st
    if st == 0:
        assert b <= tol and len(v) >= 3 and len(f) == len(v), (b, tol)
        certified += 1
    if st == 5:
        assert len(v) == 0 and len(o) == 0
    if st == 6:
        assert b <= tol and len(v) in (1, 2) and len(f) == len(v), (b, tol)
print(certified)
"""


def test_pipeline_stays_in_bounds_on_fuzzed_stances(tmp_path):
    """The whole-region kernel compiled with numba's bounds checks (no out-of-bounds read or
    write: numba does not check by default) on 400 extreme random stances: scales 1 cm to 100 m,
    offsets up to 1 km, mu 0.05 to 2.5, tilts up to 99.99 % of the upward limit. Compiles the
    kernels once more (about a minute)."""
    import os
    import subprocess
    import sys

    env = {
        **os.environ,
        "NUMBA_BOUNDSCHECK": "1",
        "NUMBA_CACHE_DIR": str(tmp_path),
        "CRAWLSTANCE_NO_NUMBA": "",
    }
    out = subprocess.run(
        [sys.executable, "-c", _FUZZ], env=env, capture_output=True, text=True, timeout=900
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert int(out.stdout.split()[-1]) >= 100  # most extreme stances are still certified
