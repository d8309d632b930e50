"""A body route over a terrain: a lattice search over (x, y, yaw) on the traversability grid.

World frame, z up, metres, yaw in radians from +x. ``find_route`` builds the terrain's
traversability grid (``planner.terrain.traversability``: blocked cells, clearance by a distance
transform), then searches a coarser lattice of poses: positions every ``lattice`` metres,
``headings`` yaws. A pose is free when the robot's footprint (a ``length`` x ``width``
rectangle about the pose, covered by circles along its axis) keeps ``margin`` from every
blocked cell. Moves: a translation to one of 16 neighbouring positions at the same yaw (any
direction: a crawl walks sideways and backwards, at a cost), or a turn in place by one heading
(``turn_cost`` metres per radian). Swept poses are checked by the clearance's 1-Lipschitz
bound at the move's end and middle points. The shortest path (Dijkstra on the lattice graph,
compiled, i.e. A* without a heuristic) is then pruned by straight shortcuts that stay free and
no costlier, and resampled at ``lattice`` spacing.

When no route exists, ``RouteNotFound`` (a ``PlanningFailure``, ``planner.crawl.route_blockage``)
names the blocked region that
bounds what the robot can reach, nearest the goal, and what it is ("a block 0.30 m tall", "a
drop 0.50 m deep (a gap)", "unknown ground", "a keep-out area", ...).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from planner.crawl.route_blockage import blockage
from planner.terrain.base import Terrain
from planner.terrain.traversability import (
    TraversabilityGrid,
    TraversabilityOptions,
    avoiding,
    traversability_grid,
)
from stability.errors import InputError
from stability.io import integer, real, real_array

FloatArray = NDArray[np.float64]
#: the 16 translations of the lattice (in lattice steps): 8 king moves and 8 knight moves
MOVES = np.array(
    [
        (1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1),
        (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1),
    ],
    dtype=np.int64,
)  # fmt: skip


@dataclass(frozen=True)
class RouteOptions:
    """How routes are searched (m, rad).

    Attributes:
        lattice: spacing of the search lattice's positions (m).
        headings: number of yaws of the lattice (>= 4).
        turn_cost: route cost of turning in place (m per rad).
        side_cost: extra cost per metre walked sideways (times |sin| of the angle between the
            motion and the heading).
        back_cost: extra cost per metre walked backwards (times the backward cosine).
        margin: clearance kept between the footprint and every blocked cell (m).
        area_margin: the searched area is the terrain's bounds, grown to hold the start and the
            goal with this much around them (m).
        traversability: how the terrain is judged (cell size, max step, max gap, ...).
    """

    lattice: float = 0.1
    headings: int = 16
    turn_cost: float = 0.25
    side_cost: float = 0.3
    back_cost: float = 0.6
    margin: float = 0.02
    area_margin: float = 0.5
    traversability: TraversabilityOptions = field(default_factory=TraversabilityOptions)

    def __post_init__(self) -> None:
        real(self.lattice, "route lattice", positive=True)
        integer(self.headings, "route headings", minimum=4)
        for name in ("turn_cost", "side_cost", "back_cost", "margin", "area_margin"):
            real(getattr(self, name), f"route {name}", nonnegative=True)


@dataclass
class RouteResult:
    """A body route: ``poses`` (N, 3) world x, y (m), yaw (rad), from the start pose to the
    goal pose; ``length`` (m, in the plane), ``cost`` (the search's, m-equivalent), ``grid`` (the
    traversability grid searched), ``seconds`` (CPU time, grid included), ``footprint``
    (length, width) (m)."""

    poses: FloatArray
    length: float
    cost: float
    grid: TraversabilityGrid
    seconds: float
    footprint: tuple[float, float]
    options: RouteOptions


@dataclass(frozen=True)
class Footprint:
    """The robot's footprint: a ``length`` x ``width`` rectangle (m) about the pose, x along
    the body, covered by ``centres`` (offsets along the body axis, m) of circles of ``radius``."""

    length: float
    width: float
    centres: FloatArray
    radius: float

    @classmethod
    def of(cls, dims: Sequence[float]) -> Footprint:
        d = real_array(dims, "route footprint", shape=(2,))
        length, width = float(d[0]), float(d[1])
        if not (length > 0 and width > 0):
            raise InputError(f"route footprint must be (length, width) > 0 m, got {d.tolist()}")
        short, long_ = min(length, width), max(length, width)
        n = max(1, math.ceil(1.5 * long_ / short - 1e-9))
        s = -long_ / 2 + (np.arange(n) + 0.5) * long_ / n
        radius = math.hypot(short / 2, long_ / (2 * n))
        # Circles along the long side; a footprint wider than long is turned by 90 degrees.
        centres = s if length >= width else s * 1j
        return cls(length, width, np.asarray(centres), radius)

    def offsets(self, yaw: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(dx, dy) of every circle centre for each yaw: shape yaw.shape + (n,)."""
        y = np.asarray(yaw, dtype=float)[..., None]
        c = np.asarray(self.centres)
        along = np.real(c)
        across = np.imag(c) if np.iscomplexobj(c) else np.zeros_like(along)
        return along * np.cos(y) - across * np.sin(y), along * np.sin(y) + across * np.cos(y)

    @property
    def reach(self) -> float:
        """Largest distance of a circle centre from the pose (m)."""
        return float(np.max(np.abs(self.centres)))


def robot_footprint(robot: Any, margin: float = 0.03) -> tuple[float, float]:
    """(length, width) (m) of a robot's standing footprint: the box of its feet at
    ``q_standing``, grown by the foot radius and ``margin`` on every side."""
    feet = robot.foot_frames_positions(robot.q_standing)
    xy = np.array([np.asarray(p, dtype=float)[:2] for p in feet.values()])
    pad = 2.0 * (max(robot.foot_radius.values()) + real(margin, "margin", nonnegative=True))
    span = xy.max(axis=0) - xy.min(axis=0) + pad
    return float(span[0]), float(span[1])


def _pose(value: ArrayLike, what: str, yaw_needed: bool) -> tuple[float, float, float | None]:
    v = real_array(value, what).reshape(-1)
    if v.size == 2 and not yaw_needed:
        return float(v[0]), float(v[1]), None
    if v.size == 2:
        return float(v[0]), float(v[1]), 0.0
    if v.size != 3:
        raise InputError(f"{what}: expected x, y or x, y, yaw (rad), got {v.size} numbers")
    return float(v[0]), float(v[1]), float(v[2])


def find_route(
    terrain: Terrain,
    start_pose: ArrayLike,
    goal_pose: ArrayLike,
    footprint: Sequence[float],
    options: RouteOptions | None = None,
    *,
    area: tuple[float, float, float, float] | None = None,
    grid: TraversabilityGrid | None = None,
    avoid: Sequence[Sequence[float]] = (),
) -> RouteResult:
    """The body route from ``start_pose`` to ``goal_pose`` (x, y[, yaw]; m, rad; a goal without
    yaw takes any) for a robot of ``footprint`` (length, width) (m) over ``terrain``.

    ``area`` (xmin, xmax, ymin, ymax) bounds the search (default: see ``RouteOptions``);
    ``grid`` reuses a traversability grid (re-routing on the same terrain); ``avoid`` lists
    discs (x, y, radius) (m) the whole robot keeps out of (re-routing around where steps got
    stuck). The start pose need not be free (the robot stands there): the route joins the free
    lattice pose nearest it within 1.5 lattice steps, else within 4. Raises ``RouteNotFound``
    (a ``PlanningFailure``) naming the blockage when there is no route, ``InputError`` for bad
    arguments. See the module docstring."""
    t0 = time.process_time()
    o = options or RouteOptions()
    fp = Footprint.of(footprint)
    sx, sy, syaw = _pose(start_pose, "route start", True)
    gx, gy, gyaw = _pose(goal_pose, "route goal", False)
    if grid is None:
        if area is None:
            xmin, xmax, ymin, ymax = terrain.bounds
            m = o.area_margin + fp.reach + fp.radius
            area = (
                min(xmin, sx - m, gx - m),
                max(xmax, sx + m, gx + m),
                min(ymin, sy - m, gy - m),
                max(ymax, sy + m, gy + m),
            )
        grid = traversability_grid(terrain, area, o.traversability)
    if len(avoid):
        grid = avoiding(grid, avoid)
    lat = _Lattice(grid, fp, o)
    start = (sx, sy, float(syaw if syaw is not None else 0.0))
    dist, pred, goal_nodes, start_free = lat.search(start, (gx, gy, gyaw))
    if goal_nodes is None or not start_free or not np.isfinite(dist[lat.goal]):
        reach = lat.reachable(dist)
        iy, ix = np.nonzero(reach)
        rx, ry = lat.xy(iy, ix)
        raise blockage(
            grid,
            np.column_stack((rx, ry)),
            start,
            (gx, gy),
            goal_free=goal_nodes is not None,
            start_free=start_free,
            reach=fp.reach + fp.radius + o.margin + o.lattice,
            seconds=time.process_time() - t0,
        )
    path = lat.path(pred)
    goal = (gx, gy, float(gyaw) if gyaw is not None else float(path[-1, 2]))
    poses = np.vstack((np.array(start), path, np.array(goal)))
    poses = lat.prune(poses)
    poses = _resample(poses, o.lattice)
    length = float(np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T)))
    return RouteResult(
        poses=poses,
        length=length,
        cost=float(dist[lat.goal]),
        grid=grid,
        seconds=time.process_time() - t0,
        footprint=(fp.length, fp.width),
        options=o,
    )


def _wrap(a: ArrayLike) -> FloatArray:
    return np.asarray((np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi)


def _resample(poses: FloatArray, spacing: float) -> FloatArray:
    """Poses every at most ``spacing`` metres (yaw interpolated the short way round)."""
    out = [poses[:1]]
    for a, b in itertools.pairwise(poses):
        n = max(1, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / spacing - 1e-9))
        f = np.arange(1, n + 1)[:, None] / n
        seg = a + f * (b - a)
        seg[:, 2] = a[2] + f[:, 0] * float(_wrap(b[2] - a[2]))
        out.append(seg)
    res = np.vstack(out)
    res[:, 2] = _wrap(res[:, 2])
    keep = np.ones(len(res), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(res, axis=0)) > 1e-12, axis=1)
    return res[keep]


class _Lattice:
    """The lattice graph over one grid and footprint (nodes: heading-major, then row, col)."""

    def __init__(self, grid: TraversabilityGrid, fp: Footprint, o: RouteOptions) -> None:
        self.grid, self.fp, self.o = grid, fp, o
        xmin, xmax, ymin, ymax = grid.extent
        self.h = int(o.headings)
        self.nx = math.floor((xmax - xmin) / o.lattice) + 1
        self.ny = math.floor((ymax - ymin) / o.lattice) + 1
        self.lx0, self.ly0 = xmin, ymin
        self.need = fp.radius + o.margin + grid.cell  # the cell's half-diagonal and more
        self.cost_map = ndimage.uniform_filter(
            grid.cost, size=max(1, round(fp.width / grid.cell)), mode="nearest"
        )
        # Slack (m) of the footprint on the half lattice at half headings.
        hy, hx = np.meshgrid(
            ymin + 0.5 * o.lattice * np.arange(2 * self.ny - 1),
            xmin + 0.5 * o.lattice * np.arange(2 * self.nx - 1),
            indexing="ij",
        )
        yaws = np.pi * np.arange(2 * self.h) / self.h
        self.slack2 = np.stack([self.slack(hx, hy, np.full(hx.shape, y)) for y in yaws])
        self.n = self.h * self.ny * self.nx
        self.start, self.goal = self.n, self.n + 1

    def slack(self, x: FloatArray, y: FloatArray, yaw: FloatArray) -> FloatArray:
        """Clearance minus need (m) of the footprint at poses (x, y, yaw); < 0: not free."""
        dx, dy = self.fp.offsets(yaw)
        cx, cy = x[..., None] + dx, y[..., None] + dy
        i, j = self.grid.index(cx, cy)
        c = np.where(self.grid.inside(cx, cy), self.grid.clearance[i, j], 0.0)
        return np.asarray(np.min(c, axis=-1) - self.need)

    def xy(self, iy: ArrayLike, ix: ArrayLike) -> tuple[FloatArray, FloatArray]:
        lat = self.o.lattice
        return (
            self.lx0 + lat * np.asarray(ix, dtype=float),
            self.ly0 + lat * np.asarray(iy, dtype=float),
        )

    def _edges(self) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray]:
        h, ny, nx, lat = self.h, self.ny, self.nx, self.o.lattice
        s2 = self.slack2
        free = s2[::2, ::2, ::2]  # (h, ny, nx)
        iy, ix = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
        cx, cy = self.xy(iy, ix)
        ci, cj = self.grid.index(cx, cy)
        cost = self.cost_map[ci, cj]
        src, dst, w = [], [], []
        node = np.arange(self.n).reshape(h, ny, nx)
        for k in range(h):
            theta = 2 * np.pi * k / h
            for dx, dy in MOVES:
                ys0, ys1 = max(0, -dy), min(ny, ny - dy)
                xs0, xs1 = max(0, -dx), min(nx, nx - dx)
                if ys0 >= ys1 or xs0 >= xs1:
                    continue
                a = free[k, ys0:ys1, xs0:xs1]
                b = free[k, ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx]
                mid = s2[
                    2 * k, 2 * ys0 + dy : 2 * ys1 + dy - 1 : 2, 2 * xs0 + dx : 2 * xs1 + dx - 1 : 2
                ]
                ell = lat * math.hypot(dx, dy)
                ok = (a >= ell / 4) & (b >= ell / 4) & (mid >= ell / 4)
                phi = math.atan2(dy, dx) - theta
                factor = (
                    1
                    + self.o.side_cost * abs(math.sin(phi))
                    + self.o.back_cost * max(0.0, -math.cos(phi))
                )
                c = (cost[ys0:ys1, xs0:xs1] + cost[ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx]) / 2
                src.append(node[k, ys0:ys1, xs0:xs1][ok])
                dst.append(node[k, ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx][ok])
                w.append((ell * factor * c)[ok])
        turn = self.o.turn_cost * 2 * np.pi / h
        sweep = self.fp.reach * np.pi / (2 * h)
        for k in range(h):
            for dk in (1, -1):
                k2 = (k + dk) % h
                mid = s2[(2 * k + dk) % (2 * h), ::2, ::2]
                ok = (free[k] >= sweep) & (free[k2] >= sweep) & (mid >= sweep)
                src.append(node[k][ok])
                dst.append(node[k2][ok])
                w.append(np.full(int(ok.sum()), turn))
        return np.concatenate(src), np.concatenate(dst), np.concatenate(w)

    def _near(
        self, x: float, y: float, yaw: float | None, steps: float = 1.5
    ) -> tuple[NDArray[np.int64], FloatArray]:
        """Free lattice nodes within ``steps`` lattice steps of (x, y) and the cost of joining
        them."""
        lat = self.o.lattice
        r = steps * lat
        iy0, iy1 = math.floor((y - r - self.ly0) / lat), math.ceil((y + r - self.ly0) / lat)
        ix0, ix1 = math.floor((x - r - self.lx0) / lat), math.ceil((x + r - self.lx0) / lat)
        iy, ix = np.meshgrid(
            np.arange(max(0, iy0), 1 + min(self.ny - 1, iy1)),
            np.arange(max(0, ix0), 1 + min(self.nx - 1, ix1)),
            indexing="ij",
        )
        px, py = self.xy(iy, ix)
        d = np.hypot(px - x, py - y)
        near = d <= r
        iy, ix, d = iy[near], ix[near], d[near]
        k = np.arange(self.h)[:, None]
        free = self.slack2[2 * k, 2 * iy[None, :], 2 * ix[None, :]] >= 0
        nodes = (k * self.ny + iy[None, :]) * self.nx + ix[None, :]
        cost = np.broadcast_to(d[None, :], free.shape).copy()
        if yaw is not None:
            cost = cost + self.o.turn_cost * np.abs(_wrap(2 * np.pi * k / self.h - yaw))
        return nodes[free], cost[free]

    def search(
        self, start: tuple[float, float, float], goal: tuple[float, float, float | None]
    ) -> tuple[FloatArray, NDArray[np.int64], NDArray[np.int64] | None, bool]:
        src, dst, w = self._edges()
        s_nodes, s_cost = self._near(*start)
        if not len(s_nodes):
            s_nodes, s_cost = self._near(*start, steps=4.0)
        g_nodes, g_cost = self._near(*goal)
        if goal[2] is not None:
            # The goal pose itself must be free: the route ends there.
            if (
                float(self.slack(np.array([goal[0]]), np.array([goal[1]]), np.array([goal[2]]))[0])
                < 0
            ):
                g_nodes, g_cost = g_nodes[:0], g_cost[:0]
        elif len(g_nodes):
            # Any yaw: the route ends at the goal point with its last node's yaw, so only the
            # headings at which the robot fits at the goal point itself may end it.
            k = np.arange(self.h)
            fits = (
                self.slack(
                    np.full(self.h, goal[0]), np.full(self.h, goal[1]), 2 * np.pi * k / self.h
                )
                >= 0
            )
            keep = fits[g_nodes // (self.ny * self.nx)]
            g_nodes, g_cost = g_nodes[keep], g_cost[keep]
        src = np.concatenate((src, np.full(len(s_nodes), self.start), g_nodes))
        dst = np.concatenate((dst, s_nodes, np.full(len(g_nodes), self.goal)))
        w = np.concatenate((w, s_cost, g_cost)) + 1e-9  # csgraph drops explicit zeros
        graph = csr_matrix((w, (src, dst)), shape=(self.n + 2, self.n + 2))
        dist, pred = dijkstra(graph, directed=True, indices=self.start, return_predecessors=True)
        return dist, pred, (g_nodes if len(g_nodes) else None), bool(len(s_nodes))

    def path(self, pred: NDArray[np.int64]) -> FloatArray:
        nodes = []
        v = int(pred[self.goal])
        while v != self.start and v >= 0:
            nodes.append(v)
            v = int(pred[v])
        nodes.reverse()
        arr = np.array(nodes, dtype=np.int64)
        k, rem = np.divmod(arr, self.ny * self.nx)
        iy, ix = np.divmod(rem, self.nx)
        x, y = self.xy(iy, ix)
        return np.column_stack((x, y, _wrap(2 * np.pi * k / self.h)))

    def _segment(self, a: FloatArray, b: FloatArray) -> tuple[bool, float]:
        """Whether the straight move a -> b (yaw interpolated) stays free; its max cell cost."""
        step = self.grid.cell
        n = max(2, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / step) + 1)
        f = np.linspace(0.0, 1.0, n)
        x, y = a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])
        yaw = a[2] + f * float(_wrap(b[2] - a[2]))
        i, j = self.grid.index(x, y)
        return bool(np.all(self.slack(x, y, yaw) >= 0)), float(np.max(self.cost_map[i, j]))

    def prune(self, poses: FloatArray) -> FloatArray:
        """Straight shortcuts between the poses that stay free and no costlier (greedy: from
        each kept pose, the farthest reachable one by doubling then bisection)."""
        m = len(poses)
        cost_at = self.cost_map[self.grid.index(poses[:, 0], poses[:, 1])]

        def ok(a: int, j: int) -> bool:
            free, c = self._segment(poses[a], poses[j])
            return free and c <= float(np.max(cost_at[a : j + 1])) + 1e-9

        kept, a = [0], 0
        while a < m - 1:
            best, span = a + 1, 1  # the next pose: a move of the search, free by construction
            while a + 2 * span < m - 1 and ok(a, a + 2 * span):
                best, span = a + 2 * span, 2 * span
            hi = min(m - 1, a + 2 * span)
            if hi > best and ok(a, hi):
                best = hi
            else:
                while hi - best > 1:
                    mid = (best + hi) // 2
                    if ok(a, mid):
                        best = mid
                    else:
                        hi = mid
            a = best
            kept.append(a)
        return poses[kept]

    def reachable(self, dist: FloatArray) -> NDArray[np.bool_]:
        """(ny, nx) lattice positions reached at some heading."""
        d = dist[: self.n].reshape(self.h, self.ny, self.nx)
        return np.asarray(np.isfinite(d).any(axis=0))
