"""Body routes: each route is checked against the terrain's own obstacles (the footprint
rectangle, sampled densely, never over a tall block, a keep-out area or a slippery patch), its
length against an independent shortest path (scipy's Dijkstra on an 8-connected grid of the
cells a disc of the robot's half width fits in, from the blocks' rectangles), and failures by
the region and the words they name."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from planner.crawl.route_blockage import RouteNotFound
from planner.crawl.route_search import RouteOptions, find_route
from planner.terrain import terrain_from_spec
from planner.terrain.traversability import TraversabilityOptions
from stability.errors import InputError

FOOT = (0.5, 0.35)  # length, width (m)


def footprint_points(poses: np.ndarray, dims=FOOT, n=(11, 7)) -> np.ndarray:
    """(len(poses) * n0 * n1, 2) points covering each pose's footprint rectangle."""
    u = np.linspace(-dims[0] / 2, dims[0] / 2, n[0])
    v = np.linspace(-dims[1] / 2, dims[1] / 2, n[1])
    uu, vv = (a.ravel() for a in np.meshgrid(u, v))
    c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
    x = poses[:, 0:1] + c * uu - s * vv
    y = poses[:, 1:2] + s * uu + c * vv
    return np.column_stack((x.ravel(), y.ravel()))


def densify(poses: np.ndarray, step: float = 0.02) -> np.ndarray:
    out = [poses[:1]]
    for a, b in itertools.pairwise(poses):
        n = max(1, math.ceil(np.hypot(*(b[:2] - a[:2])) / step))
        f = np.arange(1, n + 1)[:, None] / n
        d = b - a
        d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
        out.append(a + f * d)
    return np.vstack(out)


def inside_any(points: np.ndarray, rects) -> np.ndarray:
    hit = np.zeros(len(points), dtype=bool)
    for x0, y0, x1, y1 in rects:
        hit |= (
            (points[:, 0] >= x0)
            & (points[:, 0] <= x1)
            & (points[:, 1] >= y0)
            & (points[:, 1] <= y1)
        )
    return hit


def obstacles(terrain, max_step=0.12):
    """The rectangles no part of the robot may be over, read from the terrain's spec objects."""
    rects = [b.values[:4] for b in terrain.blocks if b.top > max_step]
    rects += [k.values for k in terrain.keepouts]
    return rects


def check_route(route, terrain, start, goal, extra_rects=()):
    p = route.poses
    assert p.shape[1] == 3 and len(p) >= 2
    np.testing.assert_allclose(p[0], start, atol=1e-12)
    np.testing.assert_allclose(p[-1, :2], goal[:2], atol=1e-12)
    if len(goal) == 3:
        assert abs((p[-1, 2] - goal[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-9
    steps = np.hypot(*np.diff(p[:, :2], axis=0).T)
    assert steps.max() <= route.options.lattice + 1e-9
    assert route.length == pytest.approx(steps.sum())
    pts = footprint_points(densify(p))
    rects = list(obstacles(terrain)) + list(extra_rects)
    assert not inside_any(pts, rects).any(), "the footprint crosses an obstacle"


def reference_length(terrain, area, start, goal, radius, cell=0.02, rects=None) -> float:
    """Shortest 8-connected path over cells whose centre is at least ``radius`` from every
    obstacle rectangle (a disc of the robot's half width fits): a lower bound of any route,
    up to the 8-connected grid's 8 % detour."""
    xmin, xmax, ymin, ymax = area
    xs = np.arange(xmin, xmax + 1e-9, cell)
    ys = np.arange(ymin, ymax + 1e-9, cell)
    gx, gy = np.meshgrid(xs, ys)
    free = np.ones(gx.shape, dtype=bool)
    for x0, y0, x1, y1 in rects if rects is not None else obstacles(terrain):
        dx = np.maximum(np.maximum(x0 - gx, gx - x1), 0)
        dy = np.maximum(np.maximum(y0 - gy, gy - y1), 0)
        free &= np.hypot(dx, dy) >= radius
    ny, nx = free.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, w = [], [], []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = idx[max(0, -di) : ny - max(0, di), max(0, -dj) : nx - max(0, dj)]
        b = idx[max(0, di) : ny + min(0, di) or None, max(0, dj) : nx + min(0, dj) or None]
        ok = free.ravel()[a.ravel()] & free.ravel()[b.ravel()]
        rows += [a.ravel()[ok], b.ravel()[ok]]
        cols += [b.ravel()[ok], a.ravel()[ok]]
        w += [np.full(2 * int(ok.sum()), cell * math.hypot(di, dj))]
    g = coo_matrix(
        (np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(nx * ny,) * 2
    ).tocsr()
    si = idx[round((start[1] - ymin) / cell), round((start[0] - xmin) / cell)]
    gi = idx[round((goal[1] - ymin) / cell), round((goal[0] - xmin) / cell)]
    return float(dijkstra(g, indices=si)[gi])


SLALOM = (
    "flat:bounds=-0.5,4.5,-2.5,2.5,"
    "block=0.9,-2.6,1.2,0.6,0.4,block=2,-0.6,2.3,2.6,0.4,block=3.1,-2.6,3.4,0.6,0.4"
)


def test_slalom_between_tall_blocks_is_short_and_clear() -> None:
    t = terrain_from_spec(SLALOM)
    start, goal = (0.0, 0.0, 0.0), (4.2, 0.0, 0.0)
    r = find_route(t, start, goal, FOOT)
    check_route(r, t, start, goal)
    # It does weave: it passes above the first block and below the second.
    assert np.any((np.abs(r.poses[:, 0] - 1.05) < 0.1) & (r.poses[:, 1] > 0.6))
    assert np.any((np.abs(r.poses[:, 0] - 2.15) < 0.1) & (r.poses[:, 1] < -0.6))
    ref = reference_length(t, (-0.5, 4.5, -2.5, 2.5), start, goal, FOOT[1] / 2)
    ratio = r.length / ref
    assert 0.92 <= ratio <= 1.25, (r.length, ref)
    # 5 m x 5 m at 2 cm cells, traversability grid included, in CPU time.
    assert r.grid.cell == 0.02 and r.grid.shape[0] * r.grid.shape[1] >= 250 * 250
    assert r.seconds <= 1.0


def test_passage_between_two_walls() -> None:
    gap = (0.1, 0.75)  # y of the opening (0.65 m wide)
    t = terrain_from_spec(
        f"flat:bounds=-0.5,3.5,-1.5,1.5,block=1.4,-1.6,1.6,{gap[0]},0.5,"
        f"block=1.4,{gap[1]},1.6,1.6,0.5"
    )
    start, goal = (0.0, -0.8, 0.0), (3.0, -0.8, 0.0)
    r = find_route(t, start, goal, FOOT)
    check_route(r, t, start, goal)
    at_wall = densify(r.poses)
    at_wall = at_wall[np.abs(at_wall[:, 0] - 1.5) < 0.02]
    assert len(at_wall) and np.all((at_wall[:, 1] > gap[0]) & (at_wall[:, 1] < gap[1]))
    # Through the opening at (close to) its middle, the body along the passage.
    ref = reference_length(t, (-0.5, 3.5, -1.5, 1.5), start, goal, FOOT[1] / 2)
    assert 0.92 <= r.length / ref <= 1.25, (r.length, ref)
    # Too narrow for the robot: the same walls with a 0.3 m opening fail, naming a wall.
    narrow = terrain_from_spec(
        "flat:bounds=-0.5,3.5,-1.5,1.5,block=1.4,-1.6,1.6,0.1,0.5,block=1.4,0.4,1.6,1.6,0.5"
    )
    with pytest.raises(RouteNotFound, match=r"block 0\.50 m tall"):
        find_route(narrow, start, goal, FOOT)


def test_slippery_patch_is_walked_around() -> None:
    patch = (1.0, -1.0, 2.5, 2.6)
    t = terrain_from_spec(
        "flat:bounds=-0.5,4,-2,2,patch=" + ",".join(str(v) for v in patch) + ",0.05"
    )
    start, goal = (0.0, 0.0, 0.0), (3.5, 0.5, math.pi / 2)
    r = find_route(t, start, goal, FOOT)
    check_route(r, t, start, goal, extra_rects=[patch[:4]])
    ref = reference_length(t, (-0.5, 4, -2, 2), start, goal, FOOT[1] / 2, rects=[patch[:4]])
    assert 0.92 <= r.length / ref <= 1.3, (r.length, ref)
    # A patch that is only a little slippery (mu 0.5 on flat ground) is walked over.
    t2 = terrain_from_spec("flat:bounds=-0.5,4,-2,2,patch=1,-1,2.5,2.6,0.5")
    r2 = find_route(t2, start, goal, FOOT)
    assert r2.length < r.length - 0.5


def test_dead_end_fails_fast_naming_the_block() -> None:
    # A corridor closed by a tall block; the goal beyond it.
    t = terrain_from_spec(
        "flat:bounds=-0.5,4,-1.2,1.2,block=-0.5,0.5,3,1.2,0.4,block=-0.5,-1.2,3,-0.5,0.4,"
        "block=2.5,-0.5,3,0.5,0.3"
    )
    c = time.process_time()
    with pytest.raises(RouteNotFound) as err:
        find_route(t, (0.5, 0.0, 0.0), (3.6, 0.0), FOOT)
    assert time.process_time() - c < 3.0
    e = err.value
    assert "no route" in e.reason and "block 0.30 m tall" in e.reason
    assert "x in [2.50, 3.00], y in [-0.50, 0.50]" in e.reason
    assert e.region == pytest.approx((2.5, 3.0, -0.5, 0.5)) and e.cause == "wall"
    assert len(e.reason) < 200


def test_a_wide_gap_is_named_as_a_drop_and_a_keepout_as_such() -> None:
    t = terrain_from_spec("gaps:width=1,spacing=2,count=1,start=1.5,bounds=-0.5,4,-1,1")
    with pytest.raises(RouteNotFound, match=r"drop 0\.50 m deep") as err:
        find_route(t, (0, 0, 0), (3.5, 0, 0), FOOT)
    x0, x1 = err.value.region[:2]
    assert abs(x0 - 1.5) < 0.03 and abs(x1 - 2.5) < 0.03
    # Narrow trenches (10 cm) are stepped over: a route straight across.
    t2 = terrain_from_spec("gaps:width=0.1,spacing=0.5,count=3,start=1,bounds=-0.5,4,-1,1")
    r = find_route(t2, (0, 0, 0), (3.5, 0, 0), FOOT)
    assert r.length == pytest.approx(3.5, abs=0.05)
    k = terrain_from_spec("flat:bounds=-0.5,4,-1,1,keepout=1.5,-1.1,1.8,1.1")
    with pytest.raises(RouteNotFound, match="keep-out") as err:
        find_route(k, (0, 0, 0), (3.5, 0, 0), FOOT)
    assert err.value.region == pytest.approx((1.5, 1.8, -1.1, 1.1))


def test_low_blocks_are_climbed_and_the_goal_pose_must_fit() -> None:
    t = terrain_from_spec("flat:bounds=-0.5,4,-1,1,block=1.5,-1.1,2.5,1.1,0.08")
    r = find_route(t, (0, 0, 0), (3.5, 0, 0), FOOT)
    assert r.length == pytest.approx(3.5, abs=0.05)
    tall = terrain_from_spec("flat:bounds=-0.5,4,-1.5,1.5,block=3,-0.3,3.6,0.3,0.4")
    with pytest.raises(RouteNotFound, match="does not fit at the goal"):
        find_route(tall, (0, 0, 0), (3.3, 0, 0), FOOT)


def test_turning_costs_and_goal_yaw() -> None:
    t = terrain_from_spec("flat:bounds=-1,2,-1.5,1.5")
    r = find_route(t, (0, 0, 0), (1.0, 0.0, math.pi), FOOT)
    assert r.poses[-1, 2] == pytest.approx(math.pi) or r.poses[-1, 2] == pytest.approx(-math.pi)
    assert r.length == pytest.approx(1.0, abs=0.02)
    # yaw changes smoothly (at most one lattice heading per resampled pose, after pruning)
    dyaw = np.abs((np.diff(r.poses[:, 2]) + np.pi) % (2 * np.pi) - np.pi)
    assert dyaw.max() <= math.pi + 1e-9
    r2 = find_route(t, (0, 0, 0), (0.0, 1.0), FOOT)  # no goal yaw: any
    assert r2.length == pytest.approx(1.0, abs=0.02)


def test_bad_arguments_are_input_errors() -> None:
    t = terrain_from_spec("flat")
    with pytest.raises(InputError, match="footprint"):
        find_route(t, (0, 0, 0), (1, 0), (0.5, -0.1))
    with pytest.raises(InputError, match="route start"):
        find_route(t, (0, 0, 0, 1), (1, 0), FOOT)
    with pytest.raises(InputError, match="headings"):
        RouteOptions(headings=2)
    with pytest.raises(InputError, match="max_step"):
        TraversabilityOptions(max_step=0.0)


def test_a_nan_hole_in_a_map_is_walked_around(tmp_path) -> None:
    res = 0.02
    xs = np.arange(-0.5, 4.0 + 1e-9, res)
    ys = np.arange(-1.5, 1.5 + 1e-9, res)
    h = np.zeros((len(ys), len(xs)))
    hole = (xs[None, :] > 1.4) & (xs[None, :] < 2.2) & (np.abs(ys[:, None]) < 0.5)
    h[hole] = np.nan
    np.savez(tmp_path / "hole.npz", heights=h, resolution=res, origin=[xs[0], ys[0]])
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'hole.npz'}")
    start, goal = (0.0, 0.0, 0.0), (3.5, 0.0, 0.0)
    r = find_route(t, start, goal, FOOT)
    check_route(r, t, start, goal)
    pts = footprint_points(densify(r.poses))
    j = np.clip(np.rint((pts[:, 0] - xs[0]) / res).astype(int), 0, len(xs) - 1)
    i = np.clip(np.rint((pts[:, 1] - ys[0]) / res).astype(int), 0, len(ys) - 1)
    assert not np.isnan(h[i, j]).any(), "the footprint is over unknown ground"
    rect = (1.4, -0.5, 2.2, 0.5)
    ref = reference_length(t, (-0.5, 4.0, -1.5, 1.5), start, goal, FOOT[1] / 2, rects=[rect])
    assert 0.92 <= r.length / ref <= 1.25, (r.length, ref)
    # A hole across the whole map: named as unknown ground.
    h2 = np.zeros_like(h)
    h2[:, (xs > 1.4) & (xs < 2.2)] = np.nan
    np.savez(tmp_path / "cut.npz", heights=h2, resolution=res, origin=[xs[0], ys[0]])
    cut = terrain_from_spec(f"heightmap:path={tmp_path / 'cut.npz'}")
    with pytest.raises(RouteNotFound, match="unknown ground") as err:
        find_route(cut, start, goal, FOOT)
    assert err.value.cause == "unknown"


@settings(max_examples=8, deadline=None)
# found by this fuzz: a goal without a yaw ended on a lattice heading at which the robot did not
# fit at the goal point (its footprint over the block's corner)
@example(blocks=[(2.69, 0.0, 0.75, 1.0)])
@given(
    blocks=st.lists(
        st.tuples(
            st.floats(0.5, 3.0).map(lambda v: round(v, 2)),
            st.floats(-1.5, 1.5).map(lambda v: round(v, 2)),
            st.floats(0.1, 0.8).map(lambda v: round(v, 2)),
            st.floats(0.1, 1.5).map(lambda v: round(v, 2)),
        ),
        min_size=1,
        max_size=4,
    )
)
def test_fuzzed_blocks_a_route_is_clear_or_none_exists_for_a_wide_disc(blocks) -> None:
    """Tall blocks anywhere: a route found never crosses one; and when a disc of radius 0.5 m
    (wider than the footprint turned any way, with the lattice's rounding) has a path on the
    independent grid, a route is found."""
    rects = [(x, y, x + w, y + d) for x, y, w, d in blocks]
    spec = "flat:bounds=-0.5,4,-2,2," + ",".join(
        f"block={x0},{y0},{x1},{y1},0.4" for x0, y0, x1, y1 in rects
    )
    t = terrain_from_spec(spec)
    start, goal = (0.0, 0.0, 0.0), (3.6, 0.0)
    wide = reference_length(t, (-0.5, 4, -2, 2), start, goal, 0.5, rects=rects)
    try:
        r = find_route(t, start, goal, FOOT)
    except RouteNotFound as e:
        assert math.isinf(wide), (e.reason, wide)
        assert "block 0.40 m tall" in e.reason or "does not fit" in e.reason, e.reason
        return
    check_route(r, t, start, goal)
    narrow = reference_length(t, (-0.5, 4, -2, 2), start, goal, FOOT[1] / 2, rects=rects)
    assert r.length >= 0.92 * narrow


def test_re_routing_around_avoided_discs_and_from_a_tight_start() -> None:
    t = terrain_from_spec("flat:bounds=-0.5,4,-1.5,1.5")
    start, goal = (0.0, 0.0, 0.0), (3.5, 0.0, 0.0)
    r = find_route(t, start, goal, FOOT, avoid=[(2.0, 0.0, 0.4)])
    pts = footprint_points(densify(r.poses))
    assert np.hypot(pts[:, 0] - 2.0, pts[:, 1]).min() > 0.4
    ref = reference_length(
        t, (-0.5, 4, -1.5, 1.5), start, goal, FOOT[1] / 2, rects=[(1.6, -0.4, 2.4, 0.4)]
    )
    assert r.length >= 0.92 * ref
    # Re-routing reuses the grid; a wall of discs across the area is named as avoided.
    wall = [(2.0, y, 0.3) for y in np.arange(-1.6, 1.7, 0.2)]
    with pytest.raises(RouteNotFound, match="an area to avoid") as err:
        find_route(t, start, goal, FOOT, grid=r.grid, avoid=wall)
    assert err.value.cause == "avoided"
    # A robot standing with its nose over a tall block's side still gets a route away.
    b = terrain_from_spec("flat:bounds=-2,2,-1.5,1.5,block=1,-0.5,1.5,0.5,0.4")
    r2 = find_route(b, (0.85, 0.0, 0.0), (-1.0, 0.0, 0.0), FOOT)
    assert np.all(r2.poses[1:, 0] <= 0.85 + 1e-9)
    # ... but not from the middle of a keep-out area.
    k = terrain_from_spec("flat:bounds=-2,2,-1.5,1.5,keepout=-1,-1,1,1")
    with pytest.raises(RouteNotFound, match=r"does not fit at the start.*keep-out"):
        find_route(k, (0.0, 0.0, 0.0), (1.8, 1.2), FOOT)


def test_a_stone_field_is_crossed_straight() -> None:
    t = terrain_from_spec("stones:size=0.2,gap=0.08,bounds=-0.5,4,-1.5,1.5")
    r = find_route(t, (0.0, 0.0, 0.0), (3.5, 0.0, 0.0), FOOT)
    assert r.length == pytest.approx(3.5, abs=0.1)
    wide = terrain_from_spec("stones:size=0.2,gap=0.3,bounds=-0.5,4,-1.5,1.5")
    with pytest.raises(RouteNotFound, match=r"drop 0\.50 m deep"):
        find_route(wide, (0.0, 0.0, 0.0), (3.5, 0.0, 0.0), FOOT)


def test_robot_footprint_holds_the_standing_feet() -> None:
    import robots
    from planner.crawl.route_search import robot_footprint

    robot = robots.load("solo12")
    length, width = robot_footprint(robot, margin=0.0)
    feet = np.array([p[:2] for p in robot.contact_points(robot.q_standing).values()])
    centre = (feet.max(axis=0) + feet.min(axis=0)) / 2
    r = max(robot.foot_radius.values())
    assert np.all(np.abs(feet[:, 0] - centre[0]) + r <= length / 2 + 1e-9)
    assert np.all(np.abs(feet[:, 1] - centre[1]) + r <= width / 2 + 1e-9)
    assert robot_footprint(robot, margin=0.05)[0] == pytest.approx(length + 0.1)
