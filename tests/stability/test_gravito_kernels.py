"""The fused compiled checks of many accelerations of one stance
(``stability.gravito_inertial_batch.pyramid_margins`` / ``pyramid_checks``, kernel
``stability._numba.gravito_kernels``) against what they replace, recomputed on the same input:

* ``pyramid_cuts(...).margins(coms)`` (the numpy set-up around the batch tracking kernel, itself
  checked against the public ``gravito_inertial_region`` in ``test_gravito_inertial_batch``);
* ``gravito_inertial.zmp_shifts`` for the ZMP shifts, and its ``InputError`` for a refused
  acceleration;
* the numpy path (``CRAWLSTANCE_NUMBA=off``) of the same functions.

Tolerance 1e-12 m: the kernel repeats numpy's operations in numpy's order (on this build bit for
bit, measured), but the order in which numpy's ``einsum`` adds its products depends on its SIMD
build and CPU, so another machine may differ by rounding.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stability import Contact, InputError
from stability.contact import contact_arrays
from stability.gravito_inertial import zmp_shifts
from stability.gravito_inertial_batch import pyramid_checks, pyramid_cuts, pyramid_margins

TOL = 1e-12


def _stance(rng: np.random.Generator, k: int, tilt_deg: float) -> list[Contact]:
    out = []
    for i in range(k):
        ang = 2 * np.pi * i / k + rng.uniform(-0.3, 0.3)
        r = rng.uniform(0.1, 0.4)
        t, az = np.radians(rng.uniform(0.0, tilt_deg)), rng.uniform(0.0, 2 * np.pi)
        n = [np.sin(t) * np.cos(az), np.sin(t) * np.sin(az), np.cos(t)]
        p = [r * np.cos(ang), r * np.sin(ang), rng.uniform(-0.08, 0.08)]
        out.append(Contact(p, n, float(rng.uniform(0.2, 1.2)), name=f"c{i}"))
    return out


def _frames(rng: np.random.Generator, n: int, spread: float) -> tuple[np.ndarray, np.ndarray]:
    acc = rng.normal(0.0, spread, (n, 3))
    acc[0] = 0.0
    coms = np.column_stack((rng.normal(0.0, 0.1, (n, 2)), rng.uniform(0.15, 0.6, n)))
    return acc, coms


def _same(got: np.ndarray, ref: np.ndarray) -> None:
    assert got.shape == ref.shape
    assert np.array_equal(np.isfinite(got), np.isfinite(ref))
    assert np.array_equal(got[~np.isfinite(got)], ref[~np.isfinite(ref)])
    f = np.isfinite(ref)
    assert np.all(np.abs(got[f] - ref[f]) <= TOL)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(3, 5),
    tilt=st.sampled_from([0.0, 15.0, 35.0]),
    edges=st.sampled_from([4, 8, 16]),
    spread=st.sampled_from([0.5, 2.0, 6.0]),
)
def test_the_margins_are_pyramid_cuts_margins(
    seed: int, k: int, tilt: float, edges: int, spread: float
) -> None:
    rng = np.random.default_rng(seed)
    contacts = _stance(rng, k, tilt)
    acc, coms = _frames(rng, 24, spread)  # large spreads: refused, empty and outside frames
    p, n, mu = contact_arrays(contacts)
    got = pyramid_margins(p, n, mu, acc, coms, edges)
    _same(got, pyramid_cuts(p, n, mu, acc, edges).margins(coms))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), height=st.floats(-0.6, 0.6))
def test_the_zmp_shifts_are_zmp_shifts(seed: int, height: float) -> None:
    rng = np.random.default_rng(seed)
    contacts = _stance(rng, 4, 20.0)
    acc, coms = _frames(rng, 16, 1.5)
    acc[:, 2] = np.clip(acc[:, 2], -5.0, None)  # none refused
    p, n, mu = contact_arrays(contacts)
    m, z, exact = pyramid_checks(p, n, mu, acc, coms, 16, height)
    assert exact.all()
    ref_z = zmp_shifts(height, acc)
    assert np.all(np.abs(z - ref_z) <= TOL)
    _same(m, pyramid_cuts(p, n, mu, acc, 16).margins(coms))


def test_a_refused_acceleration_raises_as_zmp_shifts() -> None:
    rng = np.random.default_rng(3)
    contacts = _stance(rng, 3, 10.0)
    acc, coms = _frames(rng, 5, 1.0)
    acc[3] = [0.0, 0.0, -10.0]  # falls faster than gravity
    p, n, mu = contact_arrays(contacts)
    with pytest.raises(InputError, match="acceleration") as fused:
        pyramid_checks(p, n, mu, acc, coms, 16, 0.3)
    with pytest.raises(InputError) as ref:
        zmp_shifts(0.3, acc)
    assert str(fused.value) == str(ref.value)
    m = pyramid_margins(p, n, mu, acc, coms, 16)  # the margins alone: no region, no error
    assert m[3] == -np.inf
    _same(m, pyramid_cuts(p, n, mu, acc, 16).margins(coms))


def test_a_stance_the_kernel_does_not_take_goes_the_public_path() -> None:
    steep = [
        Contact([0.3, 0.0, 0.0], [0.2, 0.0, 1.0], 1e-5),  # below MIN_MU off flat ground
        Contact([-0.2, 0.2, 0.0], [0.0, 0.0, 1.0], 0.5),
        Contact([-0.2, -0.2, 0.0], [0.0, 0.0, 1.0], 0.5),
    ]
    two = steep[1:]  # fewer than 3 contacts
    acc = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]])
    coms = np.array([[-0.1, 0.0, 0.4], [-0.15, 0.0, 0.4]])
    for cs in (steep, two):
        p, n, mu = contact_arrays(cs)
        ref = pyramid_cuts(p, n, mu, acc, 16).margins(coms)
        _same(pyramid_margins(p, n, mu, acc, coms, 16), ref)


def test_the_numpy_path_gives_the_same_answers(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(11)
    contacts = _stance(rng, 4, 20.0)
    acc, coms = _frames(rng, 12, 1.5)
    p, n, mu = contact_arrays(contacts)
    fast_m, fast_z, _ = pyramid_checks(p, n, mu, acc, coms, 16, 0.35)
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "off")
    slow_m, slow_z, _ = pyramid_checks(p, n, mu, acc, coms, 16, 0.35)
    _same(fast_m, slow_m)
    assert np.all(np.abs(fast_z - slow_z) <= TOL)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(3, 4),
    tilt=st.sampled_from([0.0, 20.0]),
    at_least=st.floats(0.0, 0.06),
)
def test_a_proven_bound_lies_between_at_least_and_the_frames_own_margin(
    seed: int, k: int, tilt: float, at_least: float
) -> None:
    """``at_least``: frames proven by the corner regions get a bound in [at_least, own]; the
    others their own margin (``pyramid_margins``, independent of the bound)."""
    rng = np.random.default_rng(seed)
    contacts = _stance(rng, k, tilt)
    p, n, mu = contact_arrays(contacts)
    s = np.linspace(0.0, 1.0, 12)[:, None]  # a smooth sway: tilts close together
    acc = rng.normal(0.0, 0.8, 3) * np.sin(2 * np.pi * s) * [1.0, 1.0, 0.3]
    centre = np.append(p[:, :2].mean(axis=0), 0.4)
    coms = centre + rng.normal(0.0, 0.01, 3) * np.sin(np.pi * s) * [1.0, 1.0, 0.0]
    m, z, exact = pyramid_checks(p, n, mu, acc, coms, 16, 0.4, at_least)
    own = pyramid_margins(p, n, mu, acc, coms, 16)
    assert np.array_equal(m[exact], own[exact])
    assert np.all(m[~exact] >= at_least)
    assert np.all(m[~exact] <= own[~exact] + 1e-12)
    assert np.array_equal(m >= at_least, own >= at_least)
    assert np.all(np.abs(z - zmp_shifts(0.4, acc)) <= TOL)
