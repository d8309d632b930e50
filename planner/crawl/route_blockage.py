"""Why there is no route: the blocked region that bounds what the robot can reach, named.

``blockage`` labels the traversability grid's blocked cells (8-connected regions), keeps those
within the robot's reach of the lattice positions the search reached, picks the one nearest the
goal and says what it is from its cells' causes (``planner.terrain.traversability.CAUSES``):
"a block 0.30 m tall", "a drop 0.50 m deep (a gap)", "unknown ground (no height measured)", "a
keep-out area", "too slippery (mu 0.05)", "too steep (35 deg for mu 0.6)", "too rough", ... .
World frame, metres.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from planner.crawl.state import PlanningFailure
from planner.terrain.traversability import TraversabilityGrid

FloatArray = NDArray[np.float64]
Region = tuple[float, float, float, float]


class RouteNotFound(PlanningFailure):
    """No route: ``reason`` names the blocked region; ``region`` is its (xmin, xmax, ymin,
    ymax) (m) or None, ``cause`` one of ``traversability.CAUSES`` or "goal" (the goal pose
    itself is not free), ``grid`` the traversability grid searched, ``seconds`` the CPU time
    spent."""

    def __init__(
        self,
        reason: str,
        region: Region | None = None,
        cause: str = "",
        grid: TraversabilityGrid | None = None,
        seconds: float = 0.0,
    ) -> None:
        super().__init__(reason)
        self.region = region
        self.cause = cause
        self.grid = grid
        self.seconds = seconds


def blockage(
    grid: TraversabilityGrid,
    reached_xy: FloatArray,
    start: tuple[float, ...],
    goal: tuple[float, float],
    *,
    goal_free: bool,
    reach: float,
    seconds: float,
    start_free: bool = True,
) -> RouteNotFound:
    """The failure of a route search that reached the body positions ``reached_xy`` (K, 2)
    (m) from ``start``, never ``goal``; ``reach`` (m) is how far the robot extends from a
    reached position; ``goal_free`` / ``start_free``: whether some pose near the goal / the
    start was free."""
    head = f"no route from ({start[0]:.2f}, {start[1]:.2f}) to ({goal[0]:.2f}, {goal[1]:.2f})"
    labels, count = ndimage.label(grid.blocked, structure=np.ones((3, 3), dtype=bool))
    for free, where, point in ((start_free, "start", start[:2]), (goal_free, "goal", goal)):
        if free:
            continue
        near = _disc(grid, np.array([point]), reach)
        region_ids = np.unique(labels[near & grid.blocked])
        region_ids = region_ids[region_ids > 0]
        if len(region_ids) == 0:
            what = "lies outside the searched area" if not grid.inside(*point) else "is not free"
            return RouteNotFound(f"{head}: the {where} {what}", None, where, grid, seconds)
        label = _nearest(labels, region_ids, grid, (float(point[0]), float(point[1])))
        at_start = _disc(grid, np.array([start[:2]]), 0.0)
        region, cause, what = describe(grid, labels == label, reached=at_start, goal=goal)
        return RouteNotFound(
            f"{head}: the robot does not fit at the {where}: the region {_text(region)} is {what}",
            region,
            cause,
            grid,
            seconds,
        )
    touched = _disc(grid, reached_xy, reach + grid.cell) & grid.blocked
    region_ids = np.unique(labels[touched])
    region_ids = region_ids[region_ids > 0]
    if len(region_ids) == 0 or count == 0:
        return RouteNotFound(
            f"{head}: the way is too narrow for the robot's footprint", None, "", grid, seconds
        )
    label = _nearest(labels, region_ids, grid, goal)
    region, cause, what = describe(
        grid, labels == label, reached=_disc(grid, reached_xy, 0.0), goal=goal
    )
    return RouteNotFound(
        f"{head}: the region {_text(region)} is {what}", region, cause, grid, seconds
    )


def _text(r: Region) -> str:
    return f"x in [{r[0]:.2f}, {r[1]:.2f}], y in [{r[2]:.2f}, {r[3]:.2f}]"


def _disc(grid: TraversabilityGrid, xy: FloatArray, radius: float) -> NDArray[np.bool_]:
    """Cells within ``radius`` (m) of any of the points ``xy`` (K, 2)."""
    mark = np.zeros(grid.shape, dtype=bool)
    if len(xy):
        i, j = grid.index(xy[:, 0], xy[:, 1])
        mark[i, j] = True
    if not mark.any():
        return mark
    return np.asarray(ndimage.distance_transform_edt(~mark) * grid.cell <= radius)


def _nearest(
    labels: NDArray[np.int32],
    ids: NDArray[np.int32],
    grid: TraversabilityGrid,
    goal: tuple[float, float],
) -> int:
    """The label among ``ids`` with a cell nearest the goal."""
    ii, jj = np.nonzero(np.isin(labels, ids))
    d = np.hypot(grid.xs[jj] - goal[0], grid.ys[ii] - goal[1])
    return int(labels[ii[np.argmin(d)], jj[np.argmin(d)]])


def describe(
    grid: TraversabilityGrid,
    region: NDArray[np.bool_],
    reached: NDArray[np.bool_] | None = None,
    goal: tuple[float, float] | None = None,
) -> tuple[Region, str, str]:
    """(bounding box (m), cause, words) of a region of blocked cells. ``reached`` marks the
    cells where the robot's body got: the median height of those near the region is the ground
    a block's height or a drop's depth is measured from. Where terrain blocks make the region,
    the one nearest ``goal`` is named."""
    box = _box(grid, region)
    causes = {name: int(np.count_nonzero(mask & region)) for name, mask in grid.causes().items()}
    ground = _ground(grid, region, reached)
    if causes["keep-out"]:
        box = _overlapping(grid.keepouts, box) or box
        return box, "keep-out", "a keep-out area (no part of the robot may be over it)"
    if causes["avoided"]:
        return box, "avoided", "an area to avoid (where steps got stuck)"
    if causes["wall"]:
        top, bottom = float(np.max(grid.height[region])), float(np.min(grid.height[region]))
        step = grid.options.max_step
        jump = float(np.max(np.where(region & grid.wall, grid.step, 0.0)))
        if top - ground >= ground - bottom:
            block = _block_nearest(grid, region, goal, ground + step)
            if block is not None:
                box = (block[0], block[2], block[1], block[3])
                return (
                    box,
                    "wall",
                    f"a block {block[4] - ground:.2f} m tall (higher than it can climb)",
                )
            box = _grown(grid, region, grid.height > ground + step)
            return box, "wall", f"a step {jump:.2f} m high (higher than it can climb)"
        box = _grown(grid, region, grid.height < ground - step)
        return box, "wall", f"a drop {jump:.2f} m deep (a gap it cannot cross)"
    if causes["unknown"]:
        return box, "unknown", "unknown ground (no height measured; a hole in the map)"
    if causes["gap"]:
        return box, "gap", f"a gap {ground - float(np.min(grid.height[region])):.2f} m deep"
    if causes["slippery"]:
        mu = float(np.min(grid.mu[region]))
        return box, "slippery", f"too slippery (mu {mu:.2f})"
    if causes["steep"]:
        slope = float(np.degrees(np.max(grid.slope[region])))
        mu = float(np.median(grid.mu[region]))
        return box, "steep", f"too steep ({slope:.0f} deg for mu {mu:.2f})"
    if causes["rough"]:
        r = float(np.max(grid.roughness[region]))
        return box, "rough", f"too rough ({r * 100:.1f} cm rms from a plane)"
    if causes["layer"]:
        return box, "layer", "untraversable on the map's traversability/variance layers"
    return box, "edge", "too broken by edges for a foot"


def _box(grid: TraversabilityGrid, region: NDArray[np.bool_]) -> Region:
    ii, jj = np.nonzero(region)
    h = grid.cell / 2
    return (
        float(grid.xs[jj.min()] - h),
        float(grid.xs[jj.max()] + h),
        float(grid.ys[ii.min()] - h),
        float(grid.ys[ii.max()] + h),
    )


def _ground(
    grid: TraversabilityGrid, region: NDArray[np.bool_], reached: NDArray[np.bool_] | None
) -> float:
    """The median height of the steppable reached cells nearest the region (else of the free
    cells around it)."""
    if reached is not None and (reached & grid.steppable).any():
        reached = reached & grid.steppable
        d = ndimage.distance_transform_edt(~region) * grid.cell
        near = reached & (d <= float(np.min(d[reached])) + 0.3)
        return float(np.median(grid.height[near]))
    ring = ndimage.binary_dilation(region, iterations=3) & ~grid.blocked
    return float(np.median(grid.height[ring])) if ring.any() else float(np.min(grid.height))


def _grown(grid: TraversabilityGrid, region: NDArray[np.bool_], level: NDArray[np.bool_]) -> Region:
    """The box of the region and of the connected cells of ``level`` (all higher, or all
    lower, than the ground) that touch it: the whole block or trench, not only its rim."""
    labels, _ = ndimage.label(level, structure=np.ones((3, 3), dtype=bool))
    ids = np.unique(labels[ndimage.binary_dilation(region) & level])
    ids = ids[ids > 0]
    return _box(grid, region | np.isin(labels, ids))


def _block_nearest(
    grid: TraversabilityGrid,
    region: NDArray[np.bool_],
    goal: tuple[float, float] | None,
    above: float,
) -> tuple[float, ...] | None:
    """The terrain block (x0, y0, x1, y1, top) with its top above ``above`` that the region
    touches, nearest the region's cell nearest the goal (None if no block is in the region)."""
    ii, jj = np.nonzero(region)
    x, y = grid.xs[jj], grid.ys[ii]
    box = _box(grid, region)
    tall = [
        b
        for b in grid.blocks
        if b[4] > above and b[0] <= box[1] and b[2] >= box[0] and b[1] <= box[3] and b[3] >= box[2]
    ]
    if not tall:
        return None
    k = int(np.argmin(np.hypot(x - goal[0], y - goal[1]))) if goal is not None else 0
    px, py = float(x[k]), float(y[k])

    def distance(b: tuple[float, ...]) -> float:
        return math.hypot(max(b[0] - px, 0.0, px - b[2]), max(b[1] - py, 0.0, py - b[3]))

    return min(tall, key=distance)


def _overlapping(rects: tuple[tuple[float, ...], ...], box: Region) -> Region | None:
    """The first rectangle (x0, y0, x1, y1) overlapping the box, as (xmin, xmax, ymin, ymax)."""
    for r in rects:
        if r[0] <= box[1] and r[2] >= box[0] and r[1] <= box[3] and r[3] >= box[2]:
            return (r[0], r[2], r[1], r[3])
    return None
