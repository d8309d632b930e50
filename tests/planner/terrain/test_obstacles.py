"""Blocks and keep-out areas on every terrain kind: heights against the closed form (the ground
or the highest block top over the point, whichever is higher), normals on block tops, edges at
block sides (the height is constant within edge_distance, changes just past it), contacts,
specs that round-trip (fuzzed) and bad values named."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.terrain import Block, Keepout, UnsteppableError, terrain_from_spec
from stability.errors import InputError

KINDS = [
    "flat",
    "slope:angle=10",
    "stairs:rise=0.05,run=0.3",
    "stones:size=0.2,gap=0.05",
    "gaps:width=0.1,spacing=0.5",
    "rough:seed=2,amplitude=0.03",
]
PIECEWISE = {
    "flat",
    "stairs:rise=0.05,run=0.3",
    "stones:size=0.2,gap=0.05",
    "gaps:width=0.1,spacing=0.5",
}


def closed_form(base, blocks, x, y):
    h = np.asarray(base.height(x, y), dtype=float)
    for x0, y0, x1, y1, top in blocks:
        inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        h = np.where(inside, np.maximum(h, top), h)
    return h


coord = st.floats(-1.0, 2.5, allow_nan=False).map(lambda v: round(v, 3))
size = st.floats(0.05, 1.0).map(lambda v: round(v, 3))
blocks_st = st.lists(
    st.tuples(coord, coord, size, size, st.floats(-0.2, 0.5).map(lambda v: round(v, 3))),
    max_size=3,
)
keepouts_st = st.lists(st.tuples(coord, coord, size, size), max_size=2)


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=25, deadline=None)
@given(blocks=blocks_st, keepouts=keepouts_st, data=st.data())
def test_blocks_and_keepouts_on_every_kind(kind, blocks, keepouts, data) -> None:
    bl = [(x, y, x + w, y + d, top) for x, y, w, d, top in blocks]
    ko = [(x, y, x + w, y + d) for x, y, w, d in keepouts]
    sep = "," if ":" in kind else ":"
    extra = [f"block={','.join(map(str, b))}" for b in bl]
    extra += [f"keepout={','.join(map(str, k))}" for k in ko]
    spec = kind + (sep + ",".join(extra) if extra else "")
    t = terrain_from_spec(spec)
    base = terrain_from_spec(kind)
    # The spec round-trips and the objects are exposed.
    assert terrain_from_spec(t.spec).spec == t.spec
    assert [b.values for b in t.blocks] == [tuple(map(float, b)) for b in bl]
    assert [k.values for k in t.keepouts] == [tuple(map(float, k)) for k in ko]
    x = data.draw(st.floats(-1.2, 3.5, allow_nan=False))
    y = data.draw(st.floats(-1.2, 3.5, allow_nan=False))
    h = float(t.height(x, y))
    assert h == pytest.approx(float(closed_form(base, bl, x, y)), abs=1e-12)
    h2, n = t.surface(x, y)
    assert float(h2) == h
    on_top = any(
        b[0] <= x <= b[2] and b[1] <= y <= b[3] and b[4] >= float(base.height(x, y)) for b in bl
    )
    if on_top:
        np.testing.assert_array_equal(n, [0.0, 0.0, 1.0])
    else:
        np.testing.assert_allclose(n, base.normal(x, y), atol=1e-12)
    in_ko = any(k[0] <= x <= k[2] and k[1] <= y <= k[3] for k in ko)
    assert bool(t.in_keepout(x, y)) == in_ko
    d = float(t.edge_distance(x, y))
    assert d <= float(base.edge_distance(x, y))
    if in_ko:
        assert d == 0.0
        with pytest.raises(UnsteppableError, match="keep-out"):
            t.contact(x, y)
    # Within edge_distance the height does not change (where the ground itself is flat).
    r = min(0.99 * d, 0.4)
    if kind in PIECEWISE and r > 1e-6:
        a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        ring = t.height(x + r * np.cos(a), y + r * np.sin(a))
        np.testing.assert_array_equal(ring, h)


def test_block_sides_are_edges_and_the_nearest_one_counts() -> None:
    t = terrain_from_spec("flat:block=1,0,1.5,0.5,0.2,keepout=-1,-1,-0.5,-0.5")
    # Outside, inside, on the top's border: the closed-form distance to the rectangle's sides.
    pts = np.array([[0.8, 0.25], [1.1, 0.25], [1.25, 0.25], [1.6, 0.6], [-0.3, -0.7]])
    expect = [0.2, 0.1, 0.25, math.hypot(0.1, 0.1), 0.2]
    np.testing.assert_allclose(t.edge_distance(pts[:, 0], pts[:, 1]), expect, atol=1e-12)
    # A foot on the block's top (the side is a point on the higher side: the top).
    c = t.contact(1.0, 0.25)
    assert c.position[2] == 0.2
    np.testing.assert_allclose(c.normal, [0, 0, 1])
    assert float(t.height(0.9999, 0.25)) == 0.0
    # A buried block (top below the ground) leaves the ground as it is.
    s = terrain_from_spec("slope:angle=20,block=1,-0.5,2,0.5,0.1")
    assert float(s.height(1.5, 0.0)) == pytest.approx(math.tan(math.radians(20)) * 1.5)


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        ("flat:block=1,0,0.5,1,0.2", "block 1: need x0 < x1, got x0=1, x1=0.5"),
        ("flat:block=0,1,1,1,0.2", "need y0 < y1, got y0=1, y1=1"),
        ("flat:block=0,0,1,1,nan", "must be finite"),
        ("flat:block=0,0,1,1", "needs 5 number(s), got 4"),
        ("flat:block=0,0,1,1,0.2,block=0,0,1,x,0.1", "block 2='x' is not a number"),
        ("flat:keepout=0,0,1,1,3", "keepout 1 needs 4 number(s), got 5"),
        ("flat:keepout=2,0,1,1", "keepout 1: need x0 < x1"),
        ("flat:block=0,0,1,1,1e6", "block 1 top: 1e+06 m is outside"),
        ("flat:keepout=0,0,inf,1", "keepout 1 x1"),
    ],
)
def test_bad_obstacles_are_named(spec: str, needle: str) -> None:
    with pytest.raises(InputError) as err:
        terrain_from_spec(spec)
    assert needle in str(err.value), str(err.value)


def test_obstacles_given_directly() -> None:
    from planner.terrain import Flat

    t = Flat({}, blocks=[Block(0, 0, 1, 1, 0.3), (2, 2, 3, 3, 0.1)], keepouts=[Keepout(0, 2, 1, 3)])
    assert t.spec == "flat:block=0,0,1,1,0.3,block=2,2,3,3,0.1,keepout=0,2,1,3"
    with pytest.raises(InputError, match="block 1: need x0 < x1"):
        Flat({}, blocks=[(1, 0, 0, 1, 0.2)])
    assert "block=x0,y0,x1,y1,top" in __import__("planner.terrain", fromlist=["GRAMMAR"]).GRAMMAR
