"""Height maps as sensors give them: unknown (NaN) cells, one-cell jumps read as edges with flat
treads on both sides, variance and traversability layers. Each is checked against what the map
was sampled from (a closed-form terrain) or a brute-force recomputation from the cells."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.terrain import PENALTY_SIGMA, UnsteppableError, terrain_from_spec
from stability.errors import InputError


def sample(spec: str, res: float, x=(-0.5, 2.5), y=(-0.6, 0.6)):
    src = terrain_from_spec(spec)
    xs = np.arange(x[0], x[1] + 1e-9, res)
    ys = np.arange(y[0], y[1] + 1e-9, res)
    gx, gy = np.meshgrid(xs, ys)
    return src, xs, ys, np.asarray(src.height(gx, gy), dtype=float)


def save(path, heights, res, xs, ys, **layers):
    np.savez(path, heights=heights, resolution=res, origin=[xs[0], ys[0]], **layers)
    return terrain_from_spec(f"heightmap:path={path}")


def rims(h: np.ndarray, xs, ys, res, jump=0.02):
    """Brute force: the rim segments ((x0, y0), (x1, y1)) between neighbouring cells whose
    heights differ by at least ``jump`` or where one cell is unknown."""
    segs = []
    ny, nx = h.shape
    for i in range(ny):
        for j in range(nx):
            for di, dj in ((0, 1), (1, 0)):
                a, b = i + di, j + dj
                if a >= ny or b >= nx:
                    continue
                u, v = h[i, j], h[a, b]
                if np.isnan(u) and np.isnan(v):
                    continue
                if np.isnan(u) != np.isnan(v) or abs(u - v) >= jump:
                    if dj:  # between columns: a vertical segment
                        x = xs[j] + res / 2
                        segs.append(((x, ys[i] - res / 2), (x, ys[i] + res / 2)))
                    else:
                        y = ys[i] + res / 2
                        segs.append(((xs[j] - res / 2, y), (xs[j] + res / 2, y)))
    return np.array(segs)


def seg_distance(p: np.ndarray, segs: np.ndarray) -> np.ndarray:
    a, b = segs[:, 0], segs[:, 1]
    ab = b - a
    t = np.clip(np.einsum("nk,mk->nm", p, ab) - np.einsum("mk,mk->m", a, ab), 0, None)
    t = np.clip(t / np.einsum("mk,mk->m", ab, ab), 0, 1)
    q = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None] - q, axis=-1).min(axis=1)


def test_one_cell_jumps_are_edges_with_flat_treads(tmp_path) -> None:
    # The case: 4 cm cells, 4 cm risers (a 45 deg "slope" between two cell centres).
    res = 0.04
    src, xs, ys, h = sample("stairs:rise=0.04,run=0.3,start=0.5", res)
    t = save(tmp_path / "stairs.npz", h, res, xs, ys)
    rng = np.random.default_rng(0)
    p = np.column_stack((rng.uniform(-0.4, 2.4, 400), rng.uniform(-0.5, 0.5, 400)))
    true_rim = src.edge_distance(p[:, 0], p[:, 1])
    # Away from the rims by more than the half cell the map cannot place them better than,
    # heights are the treads' and normals vertical: no steep face smeared over a cell.
    on_tread = true_rim > res / 2 + 1e-9
    np.testing.assert_allclose(
        t.height(p[on_tread, 0], p[on_tread, 1]), src.height(p[on_tread, 0], p[on_tread, 1])
    )
    np.testing.assert_allclose(t.normal(p[on_tread, 0], p[on_tread, 1])[:, 2], 1.0, atol=1e-12)
    # The rim distance: exact (against brute force over the map's rims) within 2.75 cells,
    # never more than it beyond, and within half a cell of the stairs' true risers.
    segs = rims(h, xs, ys, res)
    brute = seg_distance(p, segs)
    d = t.edge_distance(p[:, 0], p[:, 1])
    assert np.all(d <= brute + 1e-12)
    close = brute <= 2.75 * res
    np.testing.assert_allclose(d[close], brute[close], atol=1e-12)
    assert np.all(np.abs(d[close] - true_rim[close]) <= res / 2 + 1e-9)


def test_one_cell_gaps_and_ridges_have_two_edges_and_flat_ground(tmp_path) -> None:
    # Flat ground at 4 cm cells with one-cell features: a 30 cm deep gap column, a 5 cm ridge
    # column, a one-cell pit. Each jump of either rim stands out of flat ground (the ground
    # beyond the feature comes back, it does not continue a slope): every jump is a rim (the
    # brute force), and the ground is flat on every cell, exact, away from the rims.
    res = 0.04
    xs, ys = np.arange(0.0, 1.2, res), np.arange(0.0, 0.8, res)
    h = np.zeros((len(ys), len(xs)))
    h[:, 8] = -0.30
    h[:, 14] = 0.05
    h[10, 20] = -0.30
    t = save(tmp_path / "one_cell.npz", h, res, xs, ys)
    segs = rims(h, xs, ys, res)
    rng = np.random.default_rng(1)
    p = np.column_stack((rng.uniform(0.0, 1.16, 600), rng.uniform(0.0, 0.76, 600)))
    brute = seg_distance(p, segs)
    d = t.edge_distance(p[:, 0], p[:, 1])
    assert np.all(d <= brute + 1e-12)
    close = brute <= 2.75 * res
    np.testing.assert_allclose(d[close], brute[close], atol=1e-12)
    # The height of the cell a point is in, flat, wherever the point is off every rim.
    cell = h[np.rint(p[:, 1] / res).astype(int), np.rint(p[:, 0] / res).astype(int)]
    off = brute > 1e-9
    hh, n = t.surface(p[off, 0], p[off, 1])
    np.testing.assert_allclose(hh, cell[off], atol=1e-12)
    np.testing.assert_allclose(np.asarray(n)[:, 2], 1.0, atol=1e-12)


def test_smooth_steep_ground_is_not_an_edge(tmp_path) -> None:
    # 30 deg at 4 cm cells: 2.3 cm between neighbours, every difference alike: a slope.
    res = 0.04
    src, xs, ys, h = sample("slope:angle=30", res)
    t = save(tmp_path / "slope.npz", h, res, xs, ys)
    p = np.array([[0.3, 0.1], [1.21, -0.2], [2.0, 0.33]])
    assert np.all(np.isinf(t.edge_distance(p[:, 0], p[:, 1])))
    np.testing.assert_allclose(t.normal(p[:, 0], p[:, 1]), src.normal(p[:, 0], p[:, 1]), atol=1e-9)
    np.testing.assert_allclose(t.height(p[:, 0], p[:, 1]), src.height(p[:, 0], p[:, 1]), atol=1e-12)


def test_nan_cells_are_unknown_ground(tmp_path) -> None:
    res = 0.02
    _, xs, ys, h = sample("flat:z=0.1", res, x=(0, 1), y=(0, 1))
    h[20:30, 25:40] = np.nan  # y in [0.4, 0.58], x in [0.5, 0.78]
    t = save(tmp_path / "hole.npz", h, res, xs, ys)
    assert not bool(t.known(0.6, 0.5)) and bool(t.known(0.2, 0.2))
    assert np.isfinite(t.height(0.6, 0.5))  # a stand-in for display
    with pytest.raises(UnsteppableError, match="unknown ground"):
        t.contact(0.6, 0.5, name="LF")
    assert t.contact(0.2, 0.2).position[2] == pytest.approx(0.1)
    # Unknown ground counts as an edge: 0 inside, the distance to its cells' squares outside.
    p = np.array([[0.6, 0.5], [0.3, 0.5], [0.64, 0.62], [0.9, 0.3]])
    d = t.edge_distance(p[:, 0], p[:, 1])
    x0, x1, y0, y1 = xs[25] - res / 2, xs[39] + res / 2, ys[20] - res / 2, ys[29] + res / 2
    out = np.hypot(
        np.maximum(np.maximum(x0 - p[:, 0], p[:, 0] - x1), 0),
        np.maximum(np.maximum(y0 - p[:, 1], p[:, 1] - y1), 0),
    )
    assert d[0] == 0.0
    exact = out <= 2.75 * res
    np.testing.assert_allclose(d[exact], out[exact], atol=1e-12)
    assert np.all(d <= out + 1e-12)
    assert math.isinf(float(t.foothold_penalty(0.6, 0.5)))


def test_layers_and_the_foothold_penalty(tmp_path) -> None:
    res = 0.05
    _, xs, ys, h = sample("flat", res, x=(0, 1), y=(0, 1))
    var = np.full(h.shape, 1e-4)
    trav = np.ones(h.shape)
    trav[:, 10:] = 0.25  # x >= 0.5
    var[0, 0] = np.nan  # unknown
    t = save(tmp_path / "layers.npz", h, res, xs, ys, variance=var, traversability=trav)
    assert t.layer_names == ("variance", "traversability")
    assert float(t.layer("traversability", 0.7, 0.5)) == 0.25
    assert float(t.layer("variance", 0.2, 0.5)) == pytest.approx(1e-4)
    expect = (1 - 0.25) + math.sqrt(1e-4) / PENALTY_SIGMA
    assert float(t.foothold_penalty(0.7, 0.5)) == pytest.approx(expect)
    assert not bool(t.known(0.0, 0.0))  # a NaN in a layer is an unknown cell
    # Terrains without layers: variance 0, traversability 1, penalty 0.
    flat = terrain_from_spec("flat")
    assert flat.layer_names == () and float(flat.foothold_penalty(0.3, 0.1)) == 0.0
    with pytest.raises(InputError, match="unknown layer"):
        flat.layer("colour", 0, 0)
    bad = tmp_path / "bad.npz"
    np.savez(bad, heights=h, resolution=res, traversability=np.full(h.shape, 1.5))
    with pytest.raises(InputError, match=r"traversability\[0, 0\] = 1.5"):
        terrain_from_spec(f"heightmap:path={bad}")
    np.savez(bad, heights=h, resolution=res, variance=np.zeros((3, 3)))
    with pytest.raises(InputError, match="variance must have the heights' shape"):
        terrain_from_spec(f"heightmap:path={bad}")
    np.savez(bad, heights=h, resolution=res, variance=np.full(h.shape, -1.0))
    with pytest.raises(InputError, match="variance"):
        terrain_from_spec(f"heightmap:path={bad}")
    with pytest.raises(InputError, match="edge"):
        terrain_from_spec(f"heightmap:path={tmp_path / 'layers.npz'},edge=0")


def test_blocks_and_keepouts_on_a_map(tmp_path) -> None:
    res = 0.04
    _, xs, ys, h = sample("rough:seed=1,amplitude=0.02", res)
    np.savez(tmp_path / "r.npz", heights=h, resolution=res, origin=[xs[0], ys[0]])
    spec = f"heightmap:path={tmp_path / 'r.npz'},block=1,-0.2,1.4,0.2,0.3,keepout=2,-0.5,2.2,0"
    t = terrain_from_spec(spec)
    assert terrain_from_spec(t.spec).spec == t.spec
    plain = terrain_from_spec(f"heightmap:path={tmp_path / 'r.npz'}")
    p = np.array([[1.2, 0.0], [0.5, 0.1], [2.1, -0.2]])
    np.testing.assert_allclose(
        t.height(p[:, 0], p[:, 1]), [0.3, float(plain.height(0.5, 0.1)), plain.height(2.1, -0.2)]
    )
    assert float(t.edge_distance(1.2, 0.0)) == pytest.approx(0.2)
    with pytest.raises(UnsteppableError, match="keep-out"):
        t.contact(2.1, -0.2)
