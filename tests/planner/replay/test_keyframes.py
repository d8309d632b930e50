"""Key-frame reduction against independent interpolation (numpy's interp, scipy's Slerp): every
dropped key is reproduced within the tolerance; straight lines and constant-rate rotations need
only their end keys."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from replay_support import linear_at, slerp_at
from scipy.spatial.transform import Rotation

from planner.replay.keyframes import reduce_linear, reduce_slerp


def _times(n, rng):
    return np.cumsum(rng.uniform(0.01, 0.1, n)) - 0.05


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 200), noise=st.floats(0.0, 2e-3))
def test_linear_keys_reproduce_every_value(seed, n, noise):
    rng = np.random.default_rng(seed)
    t = _times(n, rng)
    v = np.column_stack([np.sin(3 * t), np.cos(2 * t), t**2]) * 0.1 + rng.normal(0, noise, (n, 3))
    keep = reduce_linear(t, v, 5e-4)
    assert keep[0] == 0 and keep[-1] == n - 1 and np.all(np.diff(keep) > 0)
    got = linear_at(t[keep], v[keep], t)
    assert np.linalg.norm(got - v, axis=1).max() <= 5e-4 * (1 + 1e-9)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 200), noise=st.floats(0.0, 0.01))
def test_slerp_keys_reproduce_every_rotation(seed, n, noise):
    rng = np.random.default_rng(seed)
    t = _times(n, rng)
    rotvec = np.column_stack([np.sin(2 * t), 0.5 * t, np.cos(t)]) + rng.normal(0, noise, (n, 3))
    quats = Rotation.from_rotvec(rotvec).as_quat()
    quats[::3] *= -1  # the same rotations with the other sign
    tol = np.radians(0.2)
    keep = reduce_slerp(t, quats, tol)
    assert keep[0] == 0 and keep[-1] == n - 1
    got = slerp_at(t[keep], quats[keep], t)
    err = (got.inv() * Rotation.from_quat(quats)).magnitude()
    assert err.max() <= tol * (1 + 1e-9)


def test_lines_and_constant_rate_rotations_keep_two_keys():
    t = np.linspace(0.0, 2.0, 51)
    line = np.outer(t, [0.3, -0.1, 0.05]) + np.array([1.0, 2.0, 0.3])
    assert reduce_linear(t, line, 5e-4).tolist() == [0, 50]
    spin = Rotation.from_rotvec(np.outer(t, [0.0, 0.0, 1.2])).as_quat()
    assert reduce_slerp(t, spin, np.radians(0.2)).tolist() == [0, 50]
    still = np.repeat([[0.1, 0.2, 0.3]], 51, axis=0)
    assert reduce_linear(t, still, 5e-4).tolist() == [0, 50]
