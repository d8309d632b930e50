"""The shift check's shortcut (``planner.crawl.dynamic_bounds``) answers like the per-frame
regions it replaces: against ``timing.dynamic_margin`` recomputed frame by frame (its own
inscribed-pyramid region for each frame's acceleration), every proven bound lies below the
frame's true margin and above the required one, and every frame passes or fails alike."""

from __future__ import annotations

import numpy as np
import pytest

from planner.crawl.dynamic_bounds import checked_frame_dynamics, frame_margins
from planner.crawl.timing import (
    com_accelerations,
    dynamic_margin,
    frame_dynamics,
    min_jerk,
    swing_retiming,
)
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


def _swing(rng: np.random.Generator, frames: int) -> np.ndarray:
    """CoMs (frames + 1, 3) of a swing: the body sways a little with the leg, at rest at both
    ends (``timing.swing_retiming``'s input)."""
    a = np.array([0.0, 0.0, 0.42]) + np.append(rng.normal(0.0, 0.02, 2), 0.0)
    s = np.arange(frames + 1) / frames
    sway = rng.normal(0.0, 0.006, 3) * np.array([1.0, 1.0, 0.2])
    return a + np.sin(np.pi * s)[:, None] ** 2 * sway


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_check_proves_and_computes_like_each_frames_own_region(seed: int) -> None:
    """Compiled (the suite runs numba synchronously), the corner bound and the frames it leaves
    come from one kernel call: exact frames are ``dynamic_margin``'s values, proven ones lie
    between the required margin and the frame's own, and the worst frame is the same."""
    rng = np.random.default_rng(100 + seed)
    proved = 0
    for _ in range(3):
        contacts = _stance(rng, 20.0 if seed % 2 else 0.0)
        if seed < 3:
            coms, dt = _shift(rng, int(rng.integers(5, 20)), 0.4), 0.03
            kw = {"before": coms[0]}
        else:
            coms, dt = _swing(rng, int(rng.integers(8, 16))), 0.04
            kw = {}
        margin = float(rng.uniform(0.01, 0.05))
        got = checked_frame_dynamics(coms, dt, 0.42, contacts, 16, margin, **kw)
        ref = frame_dynamics(coms, dt, 0.42, contacts, 16, **kw)
        truth = np.array(
            [
                dynamic_margin(contacts, c, a, 16)
                for c, a in zip(coms, ref.accelerations, strict=True)
            ]
        )
        assert got.exact is not None
        ex = got.exact
        assert np.array_equal(got.margins[ex], truth[ex])
        assert np.all(got.margins[~ex] >= margin)
        assert np.all(got.margins[~ex] <= truth[~ex] + 1e-12)
        assert np.array_equal(got.zmp_shifts, ref.zmp_shifts)
        for share in (0.5, 0.8, 1.0):
            assert got.worst(margin, share) == ref.worst(margin, share)
        proved += int(np.sum(~ex))
    assert proved > 0  # the bound is exercised


def test_swing_retiming_reads_the_checks_exact_margins_as_its_own() -> None:
    """``swing_retiming`` given a compiled check's dynamics (exact margins where it needs them)
    answers as when it computes every frame's own region itself."""
    rng = np.random.default_rng(21)
    seen: set[tuple[bool, bool]] = set()
    proved = 0
    for _ in range(12):
        contacts = _stance(rng, 15.0)[:3]
        coms = _swing(rng, 10)
        coms[:, :2] += np.mean([c.position[:2] for c in contacts], axis=0)  # in the triangle
        jerk = float(rng.choice([0.0, 1e-4, 4e-4]))  # m: some swings fail, some frames proven
        coms[1:-1] += rng.normal(0.0, jerk, (len(coms) - 2, 3))
        margin = float(rng.uniform(0.005, 0.03))
        dyn = checked_frame_dynamics(coms, 0.04, 0.42, contacts, 16, margin)
        got = swing_retiming(coms, 0.04, 0.42, margin, 0.8, contacts, 16, 30, 10, dynamics=dyn)
        ref = swing_retiming(coms, 0.04, 0.42, margin, 0.8, contacts, 16, 30, 10)
        assert got == ref
        seen.add((got is None, got is not None and got.sample is not None))
        assert dyn.exact is not None
        proved += int(np.sum(~dyn.exact))
    assert len(seen) == 3 and proved > 0  # holds, slowed, and asks for margin at rest
