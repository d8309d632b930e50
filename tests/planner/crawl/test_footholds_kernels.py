"""The compiled lattice points of the foothold search (``footholds_kernels.grid_points``) are
those of its numpy reference (``grid_points_numpy``), bit for bit, on random spot sets; and
the grid and highest point built from them are the plain meshgrid/linspace recomputation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.crawl import footholds_kernels as kern
from planner.crawl.footholds import grid_and_highest, grid_points_numpy
from planner.terrain import terrain_from_spec

spot_sets = st.tuples(
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
    st.integers(1, 40),
    st.sampled_from([0.01, 0.0137, 0.02]),
    st.integers(0, 2**31 - 1),
)


def _spots(x0: float, y0: float, m: int, step: float, seed: int) -> np.ndarray:
    """``m`` spots near lattice nodes through (x0, y0) (planar legs' spots are off-node)."""
    rng = np.random.default_rng(seed)
    k = rng.integers(-15, 16, size=(m, 2))
    jitter = rng.uniform(-0.3, 0.3, size=(m, 2)) * step * rng.integers(0, 2)
    xy = np.array([x0, y0]) + k * step + jitter
    xy[0] = [x0, y0]
    return xy


@settings(max_examples=120, deadline=None)
@given(spots=spot_sets, pad=st.integers(0, 8), gap_pad=st.floats(0.05, 0.8))
def test_compiled_grid_points_are_the_numpy_ones(spots, pad, gap_pad):
    xy = _spots(*spots)
    step = spots[3]
    coarse = max(0.1 * gap_pad, 0.02)
    ref = grid_points_numpy(xy, step, pad, gap_pad, coarse)
    got = kern.grid_points(
        np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]), step, pad, gap_pad, coarse
    )
    assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
    assert tuple(got[2:]) == tuple(ref[2:])


@pytest.mark.parametrize("spec", ["flat", "rough:seed=3,amplitude=0.04,flat=0.3", "stones"])
@settings(max_examples=15, deadline=None)
@given(spots=spot_sets, gap_pad=st.floats(0.05, 0.8))
def test_grid_and_highest_is_the_meshgrid_recomputation(spec, spots, gap_pad):
    """Independent: heights on a meshgrid of the lattice through spot 0, and the largest known
    height of a linspace meshgrid over the box widened by ``gap_pad``."""
    terrain = terrain_from_spec(spec)
    xy = _spots(*spots)
    step = spots[3]
    pad = 0.045
    grid, highest = grid_and_highest(terrain, xy, step, pad, gap_pad)
    origin = xy[0]
    k = np.rint((xy - origin) / step).astype(int)
    p = int(np.ceil(pad / step))
    lo, hi = k.min(axis=0) - p, k.max(axis=0) + p
    gx, gy = np.meshgrid(
        origin[0] + np.arange(lo[0], hi[0] + 1) * step,
        origin[1] + np.arange(lo[1], hi[1] + 1) * step,
        indexing="ij",
    )
    assert np.array_equal(grid.heights, terrain.height(gx, gy), equal_nan=True)
    assert (grid.i0, grid.j0) == (-lo[0], -lo[1])
    blo, bhi = xy.min(axis=0) - gap_pad, xy.max(axis=0) + gap_pad
    n = np.maximum(2, np.ceil((bhi - blo) / max(0.1 * gap_pad, 0.02)).astype(int) + 1)
    cx, cy = np.meshgrid(np.linspace(blo[0], bhi[0], n[0]), np.linspace(blo[1], bhi[1], n[1]))
    hh = terrain.height(cx, cy)
    assert highest == float(np.nanmax(hh))
