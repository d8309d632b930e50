"""The planner's fast path for many accelerations of one stance
(``stability.gravito_inertial_batch.pyramid_cuts``) against independent answers:

* the public ``gravito_inertial_region(..., method="polyhedral")`` for each acceleration on its
  own (``Contact`` objects, validation, one region per call): the same cuts and margins, the
  same refusals (a CoM falling faster than gravity, a load near the horizontal, friction
  outside the numerical range);
* the world-frame Newton-Euler conic problem of ``test_gravito_inertial`` (true Coulomb cones,
  no rotation): every CoM the inscribed-pyramid region holds with a margin is held;
* ``zmp_shift`` frame by frame for the vectorised ``zmp_shifts``.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_gravito_inertial import ne_feasible

from stability import Contact, InputError, gravito_inertial_region
from stability.contact import contact_arrays
from stability.gravito_inertial import rotation_to_vertical, zmp_shift, zmp_shifts
from stability.gravito_inertial_batch import pyramid_cuts, rotations_to_vertical


def _stance(rng: np.random.Generator, k: int, tilt_deg: float) -> list[Contact]:
    out = []
    for i in range(k):
        ang = 2 * np.pi * i / k + rng.uniform(-0.3, 0.3)
        r = rng.uniform(0.2, 0.4)
        t, az = np.radians(rng.uniform(0.0, tilt_deg)), rng.uniform(0.0, 2 * np.pi)
        n = [np.sin(t) * np.cos(az), np.sin(t) * np.sin(az), np.cos(t)]
        p = [r * np.cos(ang), r * np.sin(ang), rng.uniform(-0.05, 0.05)]
        out.append(Contact(p, n, float(rng.uniform(0.3, 1.0)), name=f"c{i}"))
    return out


def _public(contacts: list[Contact], acc: np.ndarray, coms: np.ndarray) -> tuple[list, list]:
    """Per acceleration: the public region's cut at z = 0 (None when refused) and margin."""
    cuts, margins = [], []
    for a, c in zip(acc, coms, strict=True):
        try:
            reg = gravito_inertial_region(contacts, a, method="polyhedral", edges=16)
        except InputError:
            cuts.append(None)
            margins.append(-np.inf)
            continue
        cuts.append(None if reg.is_empty else reg.at_height(0.0).vertices)
        margins.append(-np.inf if reg.is_empty else float(reg.margin(c)))
    return cuts, margins


@pytest.mark.parametrize("seed", range(8))
def test_every_region_is_the_public_ones(seed: int) -> None:
    rng = np.random.default_rng(seed)
    contacts = _stance(rng, 3 + seed % 2, 30.0 if seed % 3 else 0.0)
    acc = rng.normal(0.0, 2.0, (12, 3))
    acc[0] = 0.0
    acc[1] = [0.0, 0.0, -10.0]  # falls faster than gravity: refused
    acc[2] = [30.0, 0.0, -9.0]  # the load almost horizontal
    acc[3] = [8.0, -5.0, 0.0]  # beyond most stances' friction: empty
    coms = np.column_stack((rng.normal(0.0, 0.08, (12, 2)), rng.uniform(0.2, 0.5, 12)))
    p, n, mu = contact_arrays(contacts)
    got = pyramid_cuts(p, n, mu, acc, 16)
    ref_cuts, ref_margins = _public(contacts, acc, coms)
    assert not got.held[1] and not got.held[2]
    for i, ref in enumerate(ref_cuts):
        assert got.held[i] == (ref is not None)
        if ref is not None:
            assert got.cut(i).shape == ref.shape
            assert np.max(np.abs(got.cut(i) - ref)) < 1e-12
            ref_many = gravito_inertial_region(contacts, acc[i], method="polyhedral", edges=16)
            assert np.max(np.abs(got.margins_of(i, coms) - ref_many.margin(coms))) < 1e-12
    m = got.margins(coms)
    finite = np.isfinite(ref_margins)
    assert np.array_equal(np.isfinite(m), finite)
    assert np.max(np.abs(m[finite] - np.array(ref_margins)[finite])) < 1e-12


def test_a_stance_outside_the_numerical_range_is_refused_as_publicly() -> None:
    steep = [
        Contact([0.3, 0.0, 0.0], [0.2, 0.0, 1.0], 1e-5),  # below MIN_MU off flat ground
        Contact([-0.2, 0.2, 0.0], [0.0, 0.0, 1.0], 0.5),
        Contact([-0.2, -0.2, 0.0], [0.0, 0.0, 1.0], 0.5),
    ]
    acc = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]])
    coms = np.array([[0.0, 0.0, 0.4], [0.0, 0.0, 0.4]])
    p, n, mu = contact_arrays(steep)
    got = pyramid_cuts(p, n, mu, acc, 16)
    _, ref = _public(steep, acc, coms)
    assert ref == [-np.inf, -np.inf]
    assert np.array_equal(got.margins(coms), np.array(ref))


def test_the_numpy_path_gives_the_same_answers(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(11)
    contacts = _stance(rng, 4, 20.0)
    acc = rng.normal(0.0, 1.5, (5, 3))
    coms = np.column_stack((rng.normal(0.0, 0.05, (5, 2)), np.full(5, 0.4)))
    p, n, mu = contact_arrays(contacts)
    fast = pyramid_cuts(p, n, mu, acc, 16).margins(coms)
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "off")
    slow = pyramid_cuts(p, n, mu, acc, 16).margins(coms)
    assert np.max(np.abs(fast - slow)) < 1e-12


def test_held_coms_are_held_by_the_newton_euler_equations() -> None:
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(3):
        contacts = _stance(rng, 4, 20.0)
        acc = rng.normal(0.0, 1.5, (4, 3))
        coms = np.column_stack((rng.normal(0.0, 0.06, (4, 2)), rng.uniform(0.3, 0.5, 4)))
        p, n, mu = contact_arrays(contacts)
        m = pyramid_cuts(p, n, mu, acc, 16).margins(coms)
        for a, c, mi in zip(acc, coms, m, strict=True):
            if mi > 1e-6:
                assert ne_feasible(contacts, a, c) is True
                checked += 1
    assert checked >= 4


def test_rotations_are_rotation_to_vertical() -> None:
    rng = np.random.default_rng(2)
    d = rng.normal(size=(20, 3))
    d[:, 2] = -np.abs(d[:, 2]) - 0.1
    d[0] = [0.0, 0.0, -1.0]
    d /= np.linalg.norm(d, axis=1)[:, None]
    got = rotations_to_vertical(d)
    for r, u in zip(got, d, strict=True):
        assert np.max(np.abs(r - rotation_to_vertical(u))) < 1e-14
        assert np.max(np.abs(r @ u - [0.0, 0.0, -1.0])) < 1e-14


def test_zmp_shifts_are_zmp_shift_frame_by_frame() -> None:
    rng = np.random.default_rng(3)
    acc = rng.normal(0.0, 2.0, (30, 3))
    got = zmp_shifts(0.42, acc)
    assert np.max(np.abs(got - [zmp_shift(0.42, a) for a in acc])) < 1e-15
    acc[7] = [0.0, 0.0, -12.0]
    with pytest.raises(InputError, match="acceleration"):
        zmp_shifts(0.42, acc)
