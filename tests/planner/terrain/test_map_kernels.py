"""A height map's compiled queries (``planner.terrain.height_kernels``: ``HEIGHTMAP``) against
the numpy methods of its ``HeightGrid`` (the reference) on random grids drawn by hypothesis:
gentle ground with one-cell steps (edges), trenches and NaN holes (unknown cells), cells
rectangular or square, points on and off the map, on cell centres and borders: the same
heights, gradients, edge distances and known flags bit for bit; the same through the packed
point kernels (blocks and keep-outs on top) against the public methods with numba off. And a
planned walk over a map gives the same footholds and frames through the compiled queries as
through the numpy ones."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.terrain import Heightmap, terrain_from_spec
from planner.terrain import height_kernels as hk
from planner.terrain.packed import HEIGHTMAP, packed

_FOLDER = Path(tempfile.mkdtemp(prefix="map_kernels_"))


def _grid(
    seed: int, ny: int, nx: int
) -> tuple[np.ndarray, tuple[float, float], tuple[float, float]]:
    """Heights (ny, nx) with steps, a trench and NaN holes, a resolution and an origin."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:ny, 0:nx].astype(float)
    h = 0.01 * rng.normal() * xx + 0.01 * rng.normal() * yy + rng.normal(0, 0.003, (ny, nx))
    for _ in range(rng.integers(0, 3)):  # steps across x or y
        k = rng.integers(1, max(nx, ny))
        rise = rng.choice((-1, 1)) * rng.uniform(0.02, 0.15)
        h += rise * ((xx >= k) if rng.random() < 0.5 else (yy >= k))
    if rng.random() < 0.5:  # a trench one or two cells wide
        k = rng.integers(0, nx)
        h[:, k : k + rng.integers(1, 3)] -= rng.uniform(0.05, 0.3)
    for _ in range(rng.integers(0, 4)):  # holes: single cells or blocks of cells
        i, j = rng.integers(0, ny), rng.integers(0, nx)
        h[i : i + rng.integers(1, 4), j : j + rng.integers(1, 4)] = np.nan
    if not np.isfinite(h).any():
        h[0, 0] = 0.0
    dx = float(rng.uniform(0.02, 0.1))
    dy = dx if rng.random() < 0.5 else float(rng.uniform(0.02, 0.1))
    return h, (dx, dy), (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)))


def _map(seed: int, ny: int, nx: int, extra: str = "") -> Heightmap:
    h, res, origin = _grid(seed, ny, nx)
    path = _FOLDER / f"g{seed}_{ny}_{nx}.npz"
    np.savez(path, heights=h, resolution=np.array(res), origin=np.array(origin))
    t = terrain_from_spec(f"heightmap:path={path}{extra}")
    assert isinstance(t, Heightmap)
    return t


def _points(t: Heightmap, fractions: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """Drawn points (fractions of the map, beyond [0, 1] off it) and every cell centre and
    cell border corner of the map and a cell around it."""
    g = t.grid
    f = np.array(fractions, dtype=float).reshape(-1, 2)
    x = g.x0 + f[:, 0] * g.dx * (g.nx - 1)
    y = g.y0 + f[:, 1] * g.dy * (g.ny - 1)
    u, v = np.meshgrid(np.arange(-2, 2 * g.nx + 1) / 2.0, np.arange(-2, 2 * g.ny + 1) / 2.0)
    x = np.concatenate((x, g.x0 + g.dx * u.ravel()))
    y = np.concatenate((y, g.y0 + g.dy * v.ravel()))
    return x, y


GRIDS = st.tuples(st.integers(0, 2**31 - 1), st.integers(4, 12), st.integers(4, 12))
FRACTIONS = st.lists(st.tuples(st.floats(-0.3, 1.3), st.floats(-0.3, 1.3)), min_size=1, max_size=40)


@settings(max_examples=40, deadline=None)
@given(GRIDS, FRACTIONS)
def test_compiled_map_queries_equal_the_grid_methods(grid, fractions) -> None:
    t = _map(*grid)
    g = t.grid
    x, y = _points(t, fractions)
    assert t.kernel_numbers() is not None and t.kernel_numbers()[0] == HEIGHTMAP
    h, (gx, gy) = t._height_gradient(x, y)
    assert t._compiled("map_height_gradients", x, y, 3) is not None  # the compiled path ran
    h_ref, (gx_ref, gy_ref) = g.height_gradient(x, y)
    np.testing.assert_array_equal(h, h_ref)
    np.testing.assert_array_equal(gx, gx_ref)
    np.testing.assert_array_equal(gy, gy_ref)
    np.testing.assert_array_equal(t._height(x, y), h_ref)
    np.testing.assert_array_equal(t._edge_distance(x, y), g.edge_distance(x, y))
    np.testing.assert_array_equal(t._known(x, y), g.is_known(x, y))
    # 2-D inputs keep their shape
    np.testing.assert_array_equal(t._height(x.reshape(1, -1), y.reshape(1, -1)), h_ref[None])


OBSTACLES = ",block=-0.2,-0.3,0.1,0.2,0.08,keepout=0.2,-0.1,0.35,0.4"


@settings(max_examples=25, deadline=None)
@given(GRIDS, FRACTIONS, st.booleans())
def test_packed_map_point_kernels_equal_the_numpy_methods(grid, fractions, obstacles) -> None:
    t = _map(*grid, OBSTACLES if obstacles else "")
    x, y = _points(t, fractions)
    pk = packed(t)
    assert pk is not None and pk.code == HEIGHTMAP
    h, e = np.empty_like(x), np.empty_like(x)
    hk.heights(pk.code, pk.prm, pk.blocks, x, y, h)
    hk.edge_distances(pk.code, pk.prm, pk.blocks, pk.keepouts, x, y, e)
    with pytest.MonkeyPatch.context() as m:
        m.setenv("CRAWLSTANCE_NUMBA", "off")  # the numpy methods alone
        assert t._compiled("kind_heights", x, y) is None
        np.testing.assert_array_equal(h, t.height(x, y))
        np.testing.assert_array_equal(e, t.edge_distance(x, y))
        ref_surface = t.surface(x, y)
        ref_known = t.known(x, y)
    fast_surface = t.surface(x, y)
    np.testing.assert_array_equal(fast_surface[0], ref_surface[0])
    np.testing.assert_array_equal(fast_surface[1], ref_surface[1])
    np.testing.assert_array_equal(t.known(x, y), ref_known)


def test_non_finite_points_and_subclasses_take_the_numpy_methods() -> None:
    t = _map(3, 6, 7)
    x = np.array([0.1, np.nan, np.inf])
    y = np.array([0.0, 0.2, -np.inf])
    assert t._compiled("kind_heights", x, y) is None  # left to the grid's numpy methods

    class Raised(Heightmap):
        def _height(self, x, y):
            return super()._height(x, y) + 1.0

    r = Raised(dict(t.params))
    assert r.kernel_numbers() is None and packed(r) is None
    p = np.array([0.0, 0.3])
    np.testing.assert_array_equal(r.height(p, p), t.height(p, p) + 1.0)


def _step_map(tmp_path: Path) -> str:
    """A 4 cm step map with a 6 cm rise 0.25 m ahead, a 0.3 m deep trench 8 cm wide 0.55 m
    ahead and unknown cells beside the path."""
    xs = -0.6 + 0.04 * np.arange(46)
    ys = -0.6 + 0.04 * np.arange(31)
    h = np.zeros((len(ys), len(xs)))
    h[:, xs > 0.27] = 0.06
    h[:, (xs > 0.57) & (xs < 0.65)] = -0.3
    h[(ys > 0.35)[:, None] & ((xs > 0.1) & (xs < 0.3))[None, :]] = np.nan
    path = tmp_path / "step.npz"
    np.savez(path, heights=h, resolution=0.04, origin=[xs[0], ys[0]])
    return f"heightmap:path={path}"


def test_a_walk_over_a_map_has_the_numpy_paths_footholds(tmp_path, monkeypatch) -> None:
    robot = robots.load("a1")
    spec = _step_map(tmp_path)
    fast_terrain = terrain_from_spec(spec)
    assert packed(fast_terrain) is not None
    fast = CrawlPlanner(robot, fast_terrain, CrawlOptions()).plan((0, 0), (0.8, 0))
    # The numpy path: the map's queries and the leg collisions uncompiled (no kernel numbers:
    # not packed), the other kernels as they are.
    monkeypatch.setattr(Heightmap, "kernel_numbers", lambda self: None)
    slow_terrain = terrain_from_spec(spec)
    assert packed(slow_terrain) is None
    slow = CrawlPlanner(robot, slow_terrain, CrawlOptions()).plan((0, 0), (0.8, 0))
    assert fast.status == slow.status == "reached", (fast.reason, slow.reason)
    assert len(fast.steps) == len(slow.steps) > 10
    for a, b in zip(fast.steps, slow.steps, strict=True):
        assert a.leg == b.leg
        np.testing.assert_array_equal(a.foothold, b.foothold)
    assert len(fast.frames) == len(slow.frames)
    for a, b in zip(fast.frames, slow.frames, strict=True):
        np.testing.assert_array_equal(a.q, b.q)
