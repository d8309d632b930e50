"""The shift check's shortcut (``planner.crawl.dynamic_bounds``) answers like the per-frame
regions it replaces: against ``timing.dynamic_margin`` recomputed frame by frame (its own
inscribed-pyramid region for each frame's acceleration), every proven bound lies below the
frame's true margin and above the required one, and every frame passes or fails alike."""

from __future__ import annotations

import numpy as np
import pytest

from planner.crawl.dynamic_bounds import checked_frame_dynamics, frame_margins
from planner.crawl.timing import com_accelerations, dynamic_margin, frame_dynamics, min_jerk
from stability import Contact


def _stance(rng: np.random.Generator, tilt_deg: float) -> list[Contact]:
    """Four feet on a rectangle, each on its own tilted patch."""
    out = []
    for i, (x, y) in enumerate(((0.2, 0.15), (0.2, -0.15), (-0.2, 0.15), (-0.2, -0.15))):
        t = np.radians(rng.uniform(0.0, tilt_deg))
        az = rng.uniform(0.0, 2 * np.pi)
        n = np.array([np.sin(t) * np.cos(az), np.sin(t) * np.sin(az), np.cos(t)])
        p = np.array([x, y, rng.uniform(-0.03, 0.03)]) + rng.normal(0.0, 0.01, 3)
        out.append(Contact(p, n, float(rng.uniform(0.4, 1.0)), name=str(i)))
    return out


def _shift(rng: np.random.Generator, frames: int, seconds: float) -> np.ndarray:
    """CoMs (frames, 3) of a minimum-jerk shift with a little lateral wobble."""
    a = np.array([0.0, 0.0, 0.45]) + np.append(rng.normal(0.0, 0.02, 2), 0.0)
    b = a + np.append(rng.normal(0.0, 0.06, 2), rng.normal(0.0, 0.01))
    s = min_jerk(np.arange(1, frames + 1) / frames)
    wobble = 0.003 * np.sin(np.pi * s)[:, None] * np.array([0.3, 1.0, 0.0])
    return a + s[:, None] * (b - a) + wobble * rng.normal()


@pytest.mark.parametrize("seed", range(6))
def test_bounds_agree_with_each_frames_own_region(seed: int) -> None:
    rng = np.random.default_rng(seed)
    contacts = _stance(rng, 20.0 if seed % 2 else 0.0)
    frames = int(rng.integers(5, 14))
    coms = _shift(rng, frames, 0.4)
    acc = com_accelerations(coms, 0.4 / frames, before=coms[0])
    margin = float(rng.uniform(0.01, 0.04))
    values, exact = frame_margins(coms, acc, contacts, 16, margin)
    truth = np.array([dynamic_margin(contacts, c, a, 16) for c, a in zip(coms, acc, strict=True)])
    assert np.array_equal(values[exact], truth[exact])
    assert np.all(values[~exact] >= margin)
    assert np.all(values[~exact] <= truth[~exact] + 1e-12)
    assert np.array_equal(values >= margin, truth >= margin)


def test_checked_frame_dynamics_judges_like_frame_dynamics() -> None:
    rng = np.random.default_rng(7)
    for _ in range(4):
        contacts = _stance(rng, 15.0)
        coms = _shift(rng, 10, 0.3)
        margin = float(rng.uniform(0.015, 0.03))
        ref = frame_dynamics(coms, 0.03, 0.45, contacts, 16, before=coms[0])
        got = checked_frame_dynamics(coms, 0.03, 0.45, contacts, 16, margin, before=coms[0])
        assert np.array_equal(got.accelerations, ref.accelerations)
        assert np.array_equal(got.zmp_shifts, ref.zmp_shifts)
        assert got.worst(margin, 0.8) == ref.worst(margin, 0.8)
