"""The traversability grid against independent truths: the friction-cone test against the
closed form on planes, step heights and walls at block sides, roughness against a per-window
least-squares plane fit (numpy lstsq), clearance against a brute-force distance, keep-out and
unknown cells, the opening that lets the robot step over narrow strips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.terrain import terrain_from_spec
from planner.terrain.traversability import TraversabilityOptions, traversability_grid
from stability.errors import InputError


@pytest.mark.parametrize(("angle", "mu"), [(10, 0.6), (20, 0.6), (27, 0.6), (32, 0.6), (20, 0.3)])
def test_friction_cone_holds_the_vertical_on_planes(angle: float, mu: float) -> None:
    t = terrain_from_spec(f"slope:angle={angle},direction=30,mu={mu}")
    g = traversability_grid(t, (0, 0.5, 0, 0.5))
    np.testing.assert_allclose(g.slope, math.radians(angle), atol=1e-9)
    holds = angle + 5.0 <= math.degrees(math.atan(mu))
    assert np.all(g.friction_ok == holds)
    assert np.all(g.steppable == holds)
    # A plane is not rough: the plane fit is exact (the rms is the square root of a variance
    # from moments of heights ~0.3 m: ~1e-17 m^2 of rounding gives a few nm).
    assert g.roughness.max() < 1e-7
    assert g.step.max() == pytest.approx(
        math.tan(math.radians(angle)) * 0.02 * math.sqrt(2), rel=0.2
    )


def test_steps_walls_and_blocked_cells_at_block_sides() -> None:
    t = terrain_from_spec("flat:block=1,-0.3,1.4,0.3,0.08,block=2,-0.3,2.4,0.3,0.3")
    g = traversability_grid(t, (0, 3, -1, 1))
    i, j = g.index(np.array([0.0, 1.2, 2.2, 1.0 - 0.01, 2.0 - 0.01]), np.zeros(5))
    assert g.height[i[1], j[1]] == 0.08 and g.height[i[2], j[2]] == 0.3
    assert g.step[i[3], j[3]] == pytest.approx(0.08)  # a low step: climbed
    assert not g.wall[i[3], j[3]] and not g.blocked[i[3], j[3]]
    assert g.wall[i[4], j[4]] and g.blocked[i[4], j[4]]
    # Walls only along the tall block's sides, within one cell of them.
    wi, wj = np.nonzero(g.wall)
    wx, wy = g.xs[wj], g.ys[wi]
    dx = np.maximum(np.maximum(2 - wx, wx - 2.4), 0)
    dy = np.maximum(np.maximum(-0.3 - wy, wy - 0.3), 0)
    outside = np.hypot(dx, dy)
    inside = np.minimum.reduce([wx - 2, 2.4 - wx, wy + 0.3, 0.3 - wy])
    assert np.all(
        np.where(outside > 0, outside, np.maximum(inside, 0)) <= 0.02 * math.sqrt(2) + 1e-9
    )
    # Clearance: the distance from each cell centre to the nearest blocked cell centre.
    bi, bj = np.nonzero(g.blocked)
    rng = np.random.default_rng(3)
    for ci, cj in zip(
        rng.integers(0, g.shape[0], 20), rng.integers(0, g.shape[1], 20), strict=True
    ):
        brute = np.min(np.hypot(g.xs[bj] - g.xs[cj], g.ys[bi] - g.ys[ci]))
        assert g.clearance[ci, cj] == pytest.approx(brute, abs=1e-9)


def test_roughness_is_the_rms_residual_from_a_plane_fit() -> None:
    t = terrain_from_spec("rough:seed=5,amplitude=0.06,wavelength=0.3")
    o = TraversabilityOptions(roughness_window=0.06)
    g = traversability_grid(t, (0, 1, 0, 1), o)
    r = 3  # cells
    rng = np.random.default_rng(0)
    for _ in range(15):
        i, j = (int(v) for v in rng.integers(0, g.shape[0], 2))
        di, dj = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
        x = g.xs[j] + 0.02 * dj.ravel()
        y = g.ys[i] + 0.02 * di.ravel()
        z = t.height(x, y)
        a = np.column_stack((np.ones_like(x), x - g.xs[j], y - g.ys[i]))
        coef, *_ = np.linalg.lstsq(a, z, rcond=None)
        rms = math.sqrt(float(np.mean((z - a @ coef) ** 2)))
        assert g.roughness[i, j] == pytest.approx(rms, abs=1e-7)


def test_narrow_strips_are_stepped_over_wide_ones_block() -> None:
    narrow = terrain_from_spec("gaps:width=0.1,spacing=0.5,count=2,start=0.5")
    g = traversability_grid(narrow, (0, 2, -0.5, 0.5))
    i, j = g.index(0.55, 0.0)
    assert g.hole[i, j] and not g.steppable[i, j] and not g.blocked[i, j]
    assert not g.blocked.any()
    wide = terrain_from_spec("flat:patch=0.5,-1,1.5,1,0.05")
    g = traversability_grid(wide, (0, 2, -0.5, 0.5))
    i, j = g.index(np.array([1.0, 0.2]), np.array([0.0, 0.0]))
    assert g.blocked[i[0], j[0]] and not g.blocked[i[1], j[1]]
    assert g.causes()["slippery"][i[0], j[0]]
    ko = terrain_from_spec("flat:keepout=0.5,-0.01,0.52,0.01")  # even a tiny keep-out blocks
    g = traversability_grid(ko, (0, 1, -0.5, 0.5))
    assert g.blocked[g.index(0.51, 0.0)]


def test_unknown_cells_and_bad_areas(tmp_path) -> None:
    h = np.zeros((50, 50))
    h[10:40, 20:45] = np.nan
    np.savez(tmp_path / "m.npz", heights=h, resolution=0.02, origin=[0, 0])
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'm.npz'}")
    g = traversability_grid(t, (0, 0.98, 0, 0.98))
    assert g.unknown[25, 30] and g.blocked[25, 30] and g.causes()["unknown"][25, 30]
    assert not g.unknown[5, 5] and g.steppable[5, 5]
    with pytest.raises(InputError, match="xmin < xmax"):
        traversability_grid(t, (1, 0, 0, 1))
    with pytest.raises(InputError, match="too large"):
        traversability_grid(t, (0, 1000, 0, 1000))
