"""A per-cell traversability grid of any terrain: where feet may stand and where the body may go.

World frame, z up, metres. The grid covers a rectangle with square cells of side ``cell``
(default 2 cm); cell (i, j) has its centre at ``(x0 + j cell, y0 + i cell)`` (row i is y,
column j is x, as in a height map). Everything is computed for all cells at once (numpy and
``scipy.ndimage``, no per-cell Python loop). Per cell (docs/terrain.md, "Traversability"):

- ``slope`` (rad) from the terrain normal, ``mu``, and ``friction_ok``: the friction cone about
  the normal holds the vertical with ``friction_margin`` to spare (slope + margin <= atan(mu)),
  so a foot there can carry its share of the weight without slipping;
- ``step`` (m): the largest height difference to the 8 neighbouring cells, the heights taken
  after a morphological closing of width ``max_gap`` (trenches the robot steps over are
  filled); ``wall`` where ``step > max_step`` (a jump the legs cannot climb);
- ``hole``: cells below that closing by more than ``max_step`` (a trench or hole narrower than
  ``max_gap``: stepped over, never on);
- ``roughness`` (m): the rms residual of the heights within ``roughness_window`` from their
  least-squares plane (judged only away from edges: jumps are ``step``'s);
- ``edge_distance`` (m) (the terrain's), ``keepout``, ``unknown`` (a map's NaN cells) and
  ``penalty`` (the map layers' foothold penalty, ``Terrain.foothold_penalty``);
- ``steppable``: a foot may stand there (all of the above pass, ``foot_radius`` from edges);
- ``blocked``: no part of the robot's footprint may be over it: keep-out areas, walls, and
  every region of non-steppable cells wider than ``max_gap`` (a morphological opening: narrow
  strips such as stair rims or a thin trench are stepped over);
- ``clearance`` (m): distance from the cell centre to the nearest blocked cell centre (a
  Euclidean distance transform), the robot footprint's inflation;
- ``cost`` (>= 1): the route cost per metre over the cell.

``avoiding(grid, discs)`` blocks discs more (re-routing around where steps got stuck).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from planner.terrain.base import FloatArray, Terrain, checked_length
from stability.errors import InputError
from stability.io import real, real_array

BoolArray = NDArray[np.bool_]
#: the largest grid taken (cells): 5 m x 5 m at 2 cm is 62,500
MAX_CELLS = 16_000_000

#: what makes a cell blocked, in the order a failure message names them
CAUSES = (
    "keep-out",
    "avoided",
    "wall",
    "unknown",
    "gap",
    "slippery",
    "steep",
    "rough",
    "edge",
    "layer",
)


@dataclass(frozen=True)
class TraversabilityOptions:
    """How a terrain is judged (m, degrees).

    Attributes:
        cell: cell side (m).
        max_step: the highest height jump the legs climb (m).
        max_gap: the widest strip of ground a foot may not take that the robot steps over (m).
        friction_margin: degrees between the slope and the friction cone's half-angle.
        min_friction: below it a cell is slippery whatever its slope (a crawl's feet push
            sideways too).
        max_roughness: the largest rms departure from the local plane a foot accepts (m).
        roughness_window: radius of the window the roughness is measured over (m).
        foot_radius: steppable cells are at least this far from an edge (m).
        max_penalty: cells whose layer penalty (``Terrain.foothold_penalty``) is above it are
            not steppable.
        penalty_weight: route cost per unit of layer penalty (a cell costs 1 + weight * penalty
            per metre).
        gap_cost: extra route cost per metre over a non-steppable cell the robot steps over.
    """

    cell: float = 0.02
    max_step: float = 0.12
    max_gap: float = 0.15
    friction_margin: float = 5.0
    min_friction: float = 0.15
    max_roughness: float = 0.03
    roughness_window: float = 0.06
    foot_radius: float = 0.02
    max_penalty: float = 1.0
    penalty_weight: float = 1.0
    gap_cost: float = 0.5

    def __post_init__(self) -> None:
        for name in ("cell", "max_step", "roughness_window", "max_roughness"):
            real(getattr(self, name), f"traversability {name}", positive=True)
        for name in (
            "max_gap",
            "foot_radius",
            "min_friction",
            "penalty_weight",
            "gap_cost",
            "max_penalty",
        ):
            real(getattr(self, name), f"traversability {name}", nonnegative=True)
        m = real(self.friction_margin, "traversability friction_margin", nonnegative=True)
        if m >= 90.0:
            raise InputError(f"traversability friction_margin must be < 90 deg, got {m:g}")


@dataclass
class TraversabilityGrid:
    """The per-cell layers of one terrain over one rectangle (see the module docstring)."""

    x0: float
    y0: float
    cell: float
    options: TraversabilityOptions
    height: FloatArray
    slope: FloatArray
    mu: FloatArray
    friction_ok: BoolArray
    step: FloatArray
    wall: BoolArray
    hole: BoolArray
    roughness: FloatArray
    edge_distance: FloatArray
    keepout: BoolArray
    unknown: BoolArray
    penalty: FloatArray
    steppable: BoolArray
    blocked: BoolArray
    clearance: FloatArray
    cost: FloatArray
    #: the terrain's blocks (x0, y0, x1, y1, top) and keep-outs (x0, y0, x1, y1), m
    blocks: tuple[tuple[float, ...], ...] = field(default=())
    keepouts: tuple[tuple[float, ...], ...] = field(default=())
    #: cells blocked by ``avoiding`` (areas to keep out of, e.g. where steps got stuck)
    avoided: BoolArray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """(rows along y, columns along x)."""
        return (int(self.height.shape[0]), int(self.height.shape[1]))

    @property
    def xs(self) -> FloatArray:
        """x of each column's cell centres (m)."""
        return np.asarray(self.x0 + self.cell * np.arange(self.shape[1]), dtype=float)

    @property
    def ys(self) -> FloatArray:
        """y of each row's cell centres (m)."""
        return np.asarray(self.y0 + self.cell * np.arange(self.shape[0]), dtype=float)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the cells' outer borders (m)."""
        h = self.cell / 2
        return (self.x0 - h, float(self.xs[-1]) + h, self.y0 - h, float(self.ys[-1]) + h)

    def index(self, x: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(row, column) of the cell holding each (x, y), clipped to the grid."""
        xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        j = np.clip(np.rint((xa - self.x0) / self.cell), 0, self.shape[1] - 1).astype(np.int64)
        i = np.clip(np.rint((ya - self.y0) / self.cell), 0, self.shape[0] - 1).astype(np.int64)
        return i, j

    def inside(self, x: ArrayLike, y: ArrayLike) -> BoolArray:
        """Whether each (x, y) lies on the grid."""
        xmin, xmax, ymin, ymax = self.extent
        xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return (xa >= xmin) & (xa <= xmax) & (ya >= ymin) & (ya <= ymax)

    def causes(self) -> dict[str, BoolArray]:
        """Cause name (``CAUSES``) -> the cells it makes non-steppable (they may overlap)."""
        o = self.options
        known = ~self.unknown
        return {
            "keep-out": self.keepout,
            "avoided": self.avoided if self.avoided is not None else np.zeros(self.shape, bool),
            "wall": self.wall & known,
            "unknown": self.unknown,
            "gap": self.hole & known,
            "slippery": known & ~self.friction_ok & (self.mu < o.min_friction),
            "steep": known & ~self.friction_ok & (self.mu >= o.min_friction),
            "rough": known
            & (self.roughness > o.max_roughness)
            & (self.edge_distance > math.sqrt(2.0) * o.roughness_window + self.cell),
            "edge": known & (self.edge_distance < o.foot_radius),
            "layer": known & (self.penalty > o.max_penalty),
        }


def traversability_grid(
    terrain: Terrain,
    area: tuple[float, float, float, float] | None = None,
    options: TraversabilityOptions | None = None,
) -> TraversabilityGrid:
    """The traversability grid of ``terrain`` over ``area`` = (xmin, xmax, ymin, ymax) (m,
    default ``terrain.bounds``), cells of ``options.cell`` (see the module docstring)."""
    o = options or TraversabilityOptions()
    xmin, xmax, ymin, ymax = area if area is not None else terrain.bounds
    for v, name in zip((xmin, xmax, ymin, ymax), ("xmin", "xmax", "ymin", "ymax"), strict=True):
        checked_length(v, f"traversability area {name}")
    if not (xmin < xmax and ymin < ymax):
        raise InputError(f"traversability area must have xmin < xmax, ymin < ymax, got {area}")
    c = float(o.cell)
    nx = math.floor((xmax - xmin) / c + 1e-9) + 1
    ny = math.floor((ymax - ymin) / c + 1e-9) + 1
    if nx * ny > MAX_CELLS:
        raise InputError(
            f"traversability grid of {nx} x {ny} cells at {c:g} m is too large "
            f"(at most {MAX_CELLS}); use a larger cell or a smaller area"
        )
    # Sampled with a margin of cells beyond the area, so that windows at its border are whole.
    r_cells = max(1, round(o.roughness_window / c))
    gap_cells = max(1, round(o.max_gap / c))
    pad = max(r_cells, gap_cells // 2) + 1
    gx, gy = np.meshgrid(xmin + c * np.arange(-pad, nx + pad), ymin + c * np.arange(-pad, ny + pad))
    h_all, n_all = terrain.surface(gx, gy)
    h_all = np.asarray(h_all, dtype=float)
    closed = ndimage.grey_closing(h_all, size=(2 * (gap_cells // 2) + 1,) * 2, mode="nearest")
    step = _neighbour_step(closed)[pad:-pad, pad:-pad]
    hole = (closed - h_all)[pad:-pad, pad:-pad] > o.max_step
    roughness = _roughness(h_all, r_cells)[pad:-pad, pad:-pad]
    gx, gy = gx[pad:-pad, pad:-pad], gy[pad:-pad, pad:-pad]
    h, n = h_all[pad:-pad, pad:-pad], n_all[pad:-pad, pad:-pad]
    slope = np.arccos(np.clip(n[..., 2], -1.0, 1.0))
    mu = np.asarray(terrain.friction(gx, gy), dtype=float)
    friction_ok = (slope + np.radians(o.friction_margin) <= np.arctan(mu)) & (mu >= o.min_friction)
    unknown = ~terrain.known(gx, gy)
    keepout = terrain.in_keepout(gx, gy)
    edge = np.asarray(terrain.edge_distance(gx, gy), dtype=float)
    penalty = np.asarray(terrain.foothold_penalty(gx, gy), dtype=float)
    penalty = np.where(keepout | unknown, 0.0, penalty)  # said by their own layers
    wall = step > o.max_step
    # A jump within the (square) window is step's to judge, not roughness's.
    rough = (roughness > o.max_roughness) & (edge > math.sqrt(2.0) * o.roughness_window + c)
    footing = (
        ~unknown & ~keepout & friction_ok & ~wall & ~hole & ~rough & (penalty <= o.max_penalty)
    )
    steppable = footing & (edge >= o.foot_radius)
    # The width of a strip the robot steps over is that of the ground no foot takes, without
    # the foot's margin from its rims.
    wide = _opening(~footing & ~keepout & ~wall, o.max_gap / 2.0, c)
    blocked = keepout | wall | wide
    if blocked.any():
        clearance = ndimage.distance_transform_edt(~blocked) * c
    else:
        clearance = np.full(h.shape, np.inf)
    cost = 1.0 + o.penalty_weight * np.minimum(penalty, 10.0) + o.gap_cost * ~steppable
    return TraversabilityGrid(
        x0=float(xmin),
        y0=float(ymin),
        cell=c,
        options=o,
        height=h,
        slope=slope,
        mu=mu,
        friction_ok=friction_ok,
        step=step,
        wall=wall,
        hole=hole,
        roughness=roughness,
        edge_distance=edge,
        keepout=keepout,
        unknown=unknown,
        penalty=penalty,
        steppable=steppable,
        blocked=blocked,
        clearance=np.asarray(clearance, dtype=float),
        cost=cost,
        blocks=tuple(b.values for b in terrain.blocks),
        keepouts=tuple(k.values for k in terrain.keepouts),
    )


def avoiding(grid: TraversabilityGrid, discs: Sequence[Sequence[float]]) -> TraversabilityGrid:
    """A copy of ``grid`` with the discs ``(x, y, radius)`` (m) blocked too (and the clearance
    recomputed): areas to keep the whole robot out of, e.g. where steps got stuck."""
    mask = np.zeros(grid.shape, dtype=bool) if grid.avoided is None else grid.avoided.copy()
    gx, gy = np.meshgrid(grid.xs, grid.ys)
    for k, disc in enumerate(discs):
        d = real_array(disc, f"avoid disc {k + 1}", shape=(3,))
        if d[2] < 0:
            raise InputError(f"avoid disc {k + 1}: radius must be >= 0 m, got {d[2]:g}")
        mask |= np.hypot(gx - d[0], gy - d[1]) <= d[2] + grid.cell / 2
    blocked = grid.blocked | mask
    clearance = (
        ndimage.distance_transform_edt(~blocked) * grid.cell
        if blocked.any()
        else np.full(grid.shape, np.inf)
    )
    return replace(grid, blocked=blocked, clearance=np.asarray(clearance), avoided=mask)


def _neighbour_step(h: FloatArray) -> FloatArray:
    """The largest |h - h_neighbour| over the 8 neighbours of each cell (edge cells repeat)."""
    p = np.pad(h, 1, mode="edge")
    ny, nx = h.shape
    step = np.zeros(h.shape)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di or dj:
                nb = p[1 + di : 1 + di + ny, 1 + dj : 1 + dj + nx]
                step = np.maximum(step, np.abs(nb - h))
    return step


def _roughness(h: FloatArray, r: int) -> FloatArray:
    """Rms residual of the heights in the (2r+1)^2 window around each cell from their
    least-squares plane (the window's moments by uniform filters; coordinates in cells)."""
    size = 2 * r + 1
    ny, nx = h.shape
    jj, ii = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    hc = h - float(np.mean(h))  # centred: the moments below lose fewer digits

    def mean(a: FloatArray) -> FloatArray:
        return np.asarray(ndimage.uniform_filter(a, size=size, mode="nearest"))

    m_h, m_hh = mean(hc), mean(hc * hc)
    # With local coordinates u = j - jc, v = i - ic the window is symmetric: 1, u, v orthogonal.
    m_hu = mean(hc * jj) - jj * m_h
    m_hv = mean(hc * ii) - ii * m_h
    var_u = (size * size - 1) / 12.0
    resid = m_hh - m_h * m_h - (m_hu * m_hu + m_hv * m_hv) / var_u
    return np.sqrt(np.maximum(resid, 0.0))


def _opening(mask: BoolArray, radius: float, cell: float) -> BoolArray:
    """The cells of ``mask`` covered by a disc of ``radius`` (m) that fits inside ``mask``
    (a morphological opening by two distance transforms): strips at most 2 radius wide go.
    A cell's distance to the cells outside the mask, less half a cell, is its distance to the
    region outside (whose border lies half a cell beyond the last masked centre)."""
    if not mask.any():
        return mask
    if mask.all():
        return mask
    core = ndimage.distance_transform_edt(mask) * cell - cell / 2 > radius + 1e-9
    if not core.any():
        return np.zeros(mask.shape, dtype=bool)
    near = ndimage.distance_transform_edt(~core) * cell <= radius + 1e-9
    return np.asarray(mask & near, dtype=bool)
