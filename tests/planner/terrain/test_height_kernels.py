"""The compiled point queries of ``planner.terrain.height_kernels`` against the terrains' numpy
methods (the reference) on random points of every packed kind, with blocks and keep-outs, and
on points of a 1 cm lattice (stair, trench and stone edges fall on it): the same heights and
edge distances bit for bit (rough ground: its sines added in wave order in both; its compiled
``_height`` against the numpy one and the gradient path's height). Kinds the kernels do not
copy (subclasses, other terrains) are not packed; height maps are (``test_map_kernels``)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.terrain import Stairs, terrain_from_spec
from planner.terrain import height_kernels as hk
from planner.terrain.packed import ROUGH, packed

OBSTACLES = ",block=0.2,-0.2,0.5,0.4,0.3,block=0.3,0,0.8,0.1,0.05,keepout=1,1,1.2,1.3"
SPECS = [
    "flat:z=0.1",
    "slope:angle=12,direction=30",
    "slope:angle=-10,direction=180,z=0.2,x0=1,y0=-1",
    "stairs:rise=0.08,run=0.3,start=0.5",
    "stairs:rise=-0.05,run=0.2,steps=3,direction=20",
    "gaps:width=0.1,spacing=0.4,count=3,depth=0.5",
    "gaps:width=0.07,spacing=0.3,count=5,direction=-35,start=0.2",
    "stones:size=0.15,gap=0.05,start=0.3",
    "stones:size=0.2,gap=0.08,jitter=0.03,seed=4,end=2",
    "rough:seed=3,amplitude=0.04,flat=0.3",
    "rough:seed=1,waves=40,wavelength=0.3",
]
ALL = SPECS + [s + (OBSTACLES if ":" in s else ":" + OBSTACLES[1:]) for s in SPECS]


def _compare(spec: str, x: np.ndarray, y: np.ndarray) -> None:
    t = terrain_from_spec(spec)
    pk = packed(t)
    assert pk is not None
    h, e = np.empty_like(x), np.empty_like(x)
    hk.heights(pk.code, pk.prm, pk.blocks, x, y, h)
    hk.edge_distances(pk.code, pk.prm, pk.blocks, pk.keepouts, x, y, e)
    fast = t.height(x, y)  # rough ground: its ``_height`` is the compiled one
    with pytest.MonkeyPatch.context() as m:
        m.setenv("CRAWLSTANCE_NUMBA", "off")  # the numpy methods alone
        ref = terrain_from_spec(spec)
        np.testing.assert_array_equal(e, ref.edge_distance(x, y))
        np.testing.assert_array_equal(h, ref.height(x, y))
        np.testing.assert_array_equal(fast, ref.height(x, y))
        if pk.code == ROUGH:  # the same heights as the gradient path's
            np.testing.assert_array_equal(fast, ref.surface(x, y)[0])


@pytest.mark.parametrize("spec", ALL)
def test_compiled_heights_and_edges_equal_the_numpy_methods(spec: str) -> None:
    rng = np.random.default_rng(5)
    x = rng.uniform(-1.0, 3.0, 4000)
    y = rng.uniform(-1.5, 1.5, 4000)
    gx, gy = np.meshgrid(np.arange(-100, 300) / 100.0, np.arange(-30, 31, 3) / 100.0)
    _compare(spec, np.concatenate((x, gx.ravel())), np.concatenate((y, gy.ravel())))


@settings(max_examples=30, deadline=None)
@given(
    st.sampled_from(ALL),
    st.lists(st.tuples(st.floats(-2, 4), st.floats(-2, 2)), min_size=1, max_size=20),
)
def test_compiled_queries_on_drawn_points(spec: str, pts: list[tuple[float, float]]) -> None:
    p = np.array(pts, dtype=float)
    _compare(spec, p[:, 0].copy(), p[:, 1].copy())


def test_subclasses_are_not_packed(tmp_path) -> None:
    path = tmp_path / "m.npy"
    np.save(path, np.zeros((6, 6)))
    assert packed(terrain_from_spec(f"heightmap:path={path},resolution=0.1")) is not None

    class Tilted(Stairs):
        def _height(self, x, y):
            return super()._height(x, y) + 0.1 * x

    assert packed(Tilted({})) is None
    assert packed(object()) is None
