"""Foothold search over the stepping leg's reachable area: reject bad spots, rank the rest.

Candidates lie on a lattice through the nominal touchdown point (world frame, metres, ``grid_step``
apart, 1 cm by default) over the ground area the leg can reach within ``search_radius`` of the
nominal point (0.35 leg lengths by default): the disc around its hip for a spatial leg, the line
where its plane meets the ground for a planar leg (no abduction joint, e.g. solo8), when the
caller's reach test says where that is (a ``planner.crawl.kinematics.StepReach``); else the
whole disc of ``search_radius``. So a step lengthens or shortens to land on the next tread or
stone, but a foot never wanders off to where another foot stands. The terrain
is sampled once on a grid around the area; a spot is rejected when it is
    * on unknown ground: a height or normal that is not a number (a map's hole), ground the
      terrain says it does not know (``terrain.known``), or unknown ground under the foot;
    * in a gap: lower by more than ``gap_depth`` than the ground on both sides of it, along
      some direction, within ``gap_span`` (a trench, the space between stepping stones, a hole);
    * slippery: friction below ``min_friction`` (a spot's friction is the lowest within
      ``edge_radius``: a sphere foot's contact rolls that far);
    * on an edge: within ``edge_radius`` of a height jump the terrain knows of
      (``terrain.edge_distance``), or the terrain within ``edge_radius`` departs from the
      tangent plane by more than ``edge_height`` (a stair nosing, a stone rim, a sharp bump;
      also a height-map jump that its interpolation turns into a steep ramp: flat ground on
      both sides of it, not a slope);
    * steep: its normal tilts more than ``max_tilt``, or so much (``90 deg - cone_margin``)
      that no part of its friction cone points upward with ``cone_margin`` to spare, the
      ground around it being planar. More friction never makes a spot steeper: the planner
      narrows a cone wider than its upward part to that part (see
      ``planner.crawl.regions.upward_part``);
    * unreachable: the caller's reach test (the leg at the expected body pose) says no.
The survivors get a cheap cost: distance to the nominal point, lost progress, slope, roughness,
nearness to an edge and the terrain's own foothold penalty (``terrain.foothold_penalty``, when
it has one); the planner then re-ranks the best few by the margins of the future 3-contact
regions they belong to.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.crawl.compiled import kernel_module
from planner.crawl.kinematics import StepReach
from planner.terrain import FrictionMap, Terrain

#: rejection reasons, in the order they are tested (a spot counts once, for the first)
REASONS = ("unknown", "gap", "slippery", "edge", "steep", "unreachable")
#: how each reason reads in a message ("12 in a gap")
PHRASES = {
    "unknown": "on unknown ground",
    "gap": "in a gap",
    "slippery": "slippery",
    "edge": "on an edge",
    "steep": "steep",
    "unreachable": "unreachable",
}


@dataclass
class FootholdOptions:
    """Foothold search parameters (metres, degrees)."""

    search_radius: float | None = None  #: m from the nominal point; default 0.35 * leg length
    grid_step: float | None = None  #: default: 0.01 m (coarser beyond ``max_spots``)
    max_spots: int = 1000  #: the lattice coarsens when the area holds more spots
    max_tilt: float = 35.0  #: degrees
    cone_margin: float = 5.0  #: degrees: a planning cone's edges stay this far above horizontal
    min_friction: float = 0.15
    edge_height: float = 0.006  #: m, departure from the tangent plane that makes an edge
    edge_radius: float | None = None  #: default: foot radius + 0.012 m
    gap_depth: float | None = None  #: m, default 0.25 * leg length
    gap_span: float | None = None  #: m, half-width of the widest gap named; default 1 leg
    w_distance: float = 1.0
    w_progress: float = 0.5  #: weight of the progress lost by stepping short of the nominal
    w_roughness: float = 0.5
    w_slope: float = 0.3  #: per ``max_tilt`` of tilt
    w_edge: float = 0.5  #: a spot ``edge_radius`` from a rim costs this much more than a far one
    w_penalty: float = 1.0  #: weight of the terrain's ``foothold_penalty``
    w_margin: float = 2.0  #: weight of the future-region margin (re-ranking stage)
    rerank: int = 4  #: how many of the best cheap candidates get the region-based score


@dataclass
class Foothold:
    """A candidate touchdown point on the terrain."""

    position: np.ndarray  #: contact point (3,), world frame
    normal: np.ndarray  #: unit terrain normal
    mu: float
    cost: float  #: cheap cost (lower is better)
    roughness: float  #: largest departure from the tangent plane around it (m)
    terms: dict[str, float] = field(default_factory=dict)
    #: leg -> the ``stability.Contact`` of that leg's foot landed here (``ranking``'s, made once)
    contacts: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)


@dataclass
class FootholdSearch:
    """Ranked candidates (best first) and the count of rejections by reason (``REASONS``)."""

    candidates: list[Foothold]
    rejected: dict[str, int]
    considered: int

    def describe_rejections(self) -> str:
        """E.g. ``"12 in a gap, 14 on an edge, 19 unreachable"``."""
        parts = [f"{self.rejected[k]} {PHRASES[k]}" for k in REASONS if self.rejected.get(k)]
        extra = [f"{n} {k}" for k, n in sorted(self.rejected.items()) if n and k not in PHRASES]
        return ", ".join(parts + extra) if parts or extra else "none rejected"


@dataclass
class _Grid:
    """Terrain heights on a regular lattice (``step`` m) whose node (i0, j0) is ``origin``."""

    origin: np.ndarray
    step: float
    heights: np.ndarray  #: (nx, ny), NaN where unknown
    i0: int
    j0: int

    def index(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = np.rint((xy - self.origin) / self.step).astype(int)
        return k[:, 0] + self.i0, k[:, 1] + self.j0

    def shifted(self, ii: np.ndarray, jj: np.ndarray, di: int, dj: int) -> np.ndarray:
        return self.heights[ii + di, jj + dj]


def search_footholds(
    terrain: Terrain,
    nominal_xy: np.ndarray,
    heading: np.ndarray,
    foot_radius: float,
    leg_length: float,
    reachable: Callable[[np.ndarray, np.ndarray], bool],
    options: FootholdOptions | None = None,
) -> FootholdSearch:
    """Footholds for a foot meant to land at ``nominal_xy`` (2,), best first.

    Args:
        terrain: the terrain (heights, normals, friction, edges; optional ``known`` and
            ``foothold_penalty``).
        nominal_xy: the nominal touchdown point (world, m).
        heading: unit 2-vector of the walking direction (progress is measured along it).
        foot_radius: foot sphere radius (m).
        leg_length: the robot's leg length (m), scales the default radii and depths.
        reachable: ``reachable(contact_point, normal) -> bool`` for the stepping leg; a
            ``StepReach`` (``many`` and ``spots``) also says where to look and is tested in one
            vectorised call.
    """
    opt = options or FootholdOptions()
    nominal = np.asarray(nominal_xy, dtype=float).reshape(2)
    heading = np.asarray(heading, dtype=float).reshape(2)
    edge_r = opt.edge_radius if opt.edge_radius is not None else foot_radius + 0.012
    scale = opt.search_radius if opt.search_radius is not None else 0.3 * leg_length
    xy, step = _spots(terrain, nominal, leg_length, reachable, opt)
    rejected = dict.fromkeys(REASONS, 0)
    if len(xy) == 0:
        return FootholdSearch([], rejected, 0)
    gap_depth = opt.gap_depth if opt.gap_depth is not None else 0.25 * leg_length
    gap_span = opt.gap_span if opt.gap_span is not None else 1.0 * leg_length
    grid, highest = grid_and_highest(terrain, xy, step, 2.0 * edge_r + step, gap_span)
    ii, jj = grid.index(xy)
    with np.errstate(invalid="ignore"):
        h, n = terrain.surface(xy[:, 0], xy[:, 1])
    h = np.asarray(h, dtype=float).reshape(-1)
    n = np.asarray(n, dtype=float).reshape(-1, 3)
    unknown = ~np.isfinite(h) | ~np.all(np.isfinite(n), axis=1)
    h, n = np.where(unknown, 0.0, h), np.where(unknown[:, None], [0.0, 0.0, 1.0], n)
    rough, rough_far, unknown_near = _roughness(grid, ii, jj, xy, h, n, edge_r)
    penalty = _penalty(terrain, xy)
    unknown |= unknown_near | ~_known(terrain, xy) | ~np.isfinite(penalty)
    rise = np.tan(np.radians(opt.max_tilt))
    # Only spots lower than the ground around them by the gap depth can be in a gap.
    low = ~unknown & (h < highest - gap_depth)
    gap = np.zeros(len(xy), dtype=bool)
    if low.any():
        gap[low] = _in_gap(terrain, xy[low], h[low], gap_depth, gap_span, rise, step)
    mu = np.asarray(terrain.friction(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1)
    mu = _lowest_friction(terrain, xy, mu, edge_r)
    slippery = ~(unknown | gap) & ~(mu >= opt.min_friction)
    tilt = np.degrees(np.arccos(np.clip(n[:, 2], -1.0, 1.0)))
    with np.errstate(invalid="ignore"):
        edge_d = np.asarray(terrain.edge_distance(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1)
    edge_d = np.where(np.isnan(edge_d), 0.0, edge_d)
    too_steep = (tilt > opt.max_tilt) | (tilt >= 90.0 - opt.cone_margin)
    free = ~(unknown | gap | slippery)
    # A steep spot whose ramp ends within two edge radii is a smoothed height jump (a map's
    # interpolation across a rim), not a slope.
    ramp_ends = too_steep & (rough_far > opt.edge_height)
    edge = free & ((edge_d < edge_r) | (rough > opt.edge_height) | ramp_ends)
    steep = free & ~edge & too_steep
    for name, mask in (
        ("unknown", unknown), ("gap", gap), ("slippery", slippery), ("edge", edge),
        ("steep", steep),
    ):  # fmt: skip
        rejected[name] = int(mask.sum())
    ok = free & ~edge & ~steep
    off = xy - nominal
    d = np.linalg.norm(off, axis=1) / max(scale, 1e-9)
    prog = (off @ heading) / max(scale, 1e-9)
    # Nearness to a rim: a known edge within 2 edge radii, or a departure from the tangent
    # plane there (a height-map edge the terrain does not name).
    near = np.clip((2.0 * edge_r - np.minimum(edge_d, 2.0 * edge_r)) / edge_r, 0.0, 1.0)
    near = np.maximum(near, (rough_far > opt.edge_height).astype(float))
    cost = (
        opt.w_distance * d**2
        + opt.w_progress * np.maximum(-prog, 0.0)
        + opt.w_roughness * rough / opt.edge_height
        + opt.w_slope * tilt / opt.max_tilt
        + opt.w_edge * near
        + opt.w_penalty * np.where(ok, penalty, 0.0)
    )
    pts = np.column_stack((xy, h))
    terms = {"distance": d, "progress": prog, "roughness": rough, "tilt": tilt, "edge": near}
    out = _reachable_best(pts, n, mu, cost, rough, terms, ok, reachable, rejected, opt)
    return FootholdSearch(out, rejected, len(xy))


def _lowest_friction(terrain: Terrain, xy: np.ndarray, mu: np.ndarray, radius: float) -> np.ndarray:
    """Each spot's friction: the lowest within ``radius`` (m; the edge radius), sampled on two
    rings of 8 and 16 points. A sphere foot's contact point rolls as its shank turns (a1:
    up to 12.6 mm in a stance, simulated), so a foothold next to a slippery patch stands on
    it part of the time: a1's hind foot planned 6 mm from the slippery band's edge rolled
    onto its mu 0.18 and slid 9.4 mm (docs/simulation.md)."""
    fm = getattr(terrain, "friction_map", None)
    if type(terrain).friction is Terrain.friction and type(fm) is FrictionMap and not fm.patches:
        return mu  # one coefficient everywhere: the rings hold the same
    dx, dy = [], []
    for r, k in ((0.5 * radius, 8), (radius, 16)):
        a = 2.0 * np.pi * np.arange(k) / k
        dx.append(r * np.cos(a))
        dy.append(r * np.sin(a))
    ox, oy = np.concatenate(dx), np.concatenate(dy)
    # every ring point in one call (the terrain's friction is pointwise): (rings, spots)
    px, py = xy[:, 0][None, :] + ox[:, None], xy[:, 1][None, :] + oy[:, None]
    ring = np.asarray(terrain.friction(px.ravel(), py.ravel()), dtype=float).reshape(px.shape)
    out = np.fmin.reduce(np.vstack((mu.reshape(1, -1), ring)), axis=0)
    return out


def _spots(
    terrain: Terrain,
    nominal: np.ndarray,
    leg_length: float,
    reachable: Any,
    opt: FootholdOptions,
) -> tuple[np.ndarray, float]:
    """The spots to try (m, 2) and the lattice step (m)."""
    step = float(opt.grid_step) if opt.grid_step is not None else 0.01
    sampler = getattr(reachable, "spots", None)
    radius = opt.search_radius if opt.search_radius is not None else 0.35 * leg_length
    for _ in range(8):
        if sampler is not None:
            if isinstance(reachable, StepReach) and reachable.plane is None:
                # it keeps the search radius itself (the same test as below)
                xy = reachable.spots(nominal, step, terrain, within=radius)
            else:
                xy = np.asarray(sampler(nominal, step, terrain), dtype=float).reshape(-1, 2)
                xy = xy[np.linalg.norm(xy - nominal, axis=1) <= radius + 1e-12]
        else:
            k = int(np.floor(radius / step + 1e-9))
            g = np.arange(-k, k + 1) * step
            gx, gy = np.meshgrid(g, g, indexing="ij")
            off = np.column_stack((gx.ravel(), gy.ravel()))
            xy = nominal + off[np.linalg.norm(off, axis=1) <= radius + 1e-12]
        if len(xy) <= opt.max_spots:
            break
        step *= float(np.sqrt(len(xy) / opt.max_spots)) * 1.05
    return xy, step


def grid_and_highest(
    terrain: Terrain, xy: np.ndarray, step: float, pad: float, gap_pad: float
) -> tuple[_Grid, float]:
    """Heights on the lattice of the spots, over their bounding box widened by ``pad`` (m),
    and the highest known ground (m) on a coarse lattice over that box widened by
    ``gap_pad`` (m) (a spot this much lower may be in a gap), from one call of the
    terrain's (pointwise) height. The points come from ``grid_points_numpy`` or its compiled
    twin (``footholds_kernels.grid_points``, the same floats)."""
    p = int(np.ceil(pad / step))
    coarse = max(0.1 * gap_pad, 0.02)
    k = footholds_kernels()
    if k is None:
        px, py, nf0, nf1, i0, j0 = grid_points_numpy(xy, step, p, gap_pad, coarse)
    else:
        px, py, nf0, nf1, i0, j0 = k.grid_points(
            np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]), step, p,
            float(gap_pad), coarse,
        )  # fmt: skip
    with np.errstate(invalid="ignore"):
        hh = np.asarray(terrain.height(px, py), dtype=float).reshape(-1)
    nf = nf0 * nf1
    low = hh[nf:]
    known = np.isfinite(low).any()
    highest = float(np.nanmax(low, initial=-np.inf)) if known else -np.inf
    return _Grid(xy[0], step, hh[:nf].reshape(nf0, nf1), int(i0), int(j0)), highest


def grid_points_numpy(
    xy: np.ndarray, step: float, pad: int, gap_pad: float, coarse: float
) -> tuple[np.ndarray, np.ndarray, int, int, int, int]:
    """The points (x, y arrays, m) of ``grid_and_highest``: the lattice through ``xy[0]``
    (``step`` m) over the spots' box widened by ``pad`` steps (row by row), then a coarse
    lattice about ``coarse`` m apart over the box widened by ``gap_pad`` m; the fine
    lattice's shape and the index of ``xy[0]`` in it. The reference of the compiled one."""
    origin = xy[0]
    k = np.rint((xy - origin) / step).astype(int)
    lo, hi = k.min(axis=0) - pad, k.max(axis=0) + pad
    ax = origin[0] + np.arange(lo[0], hi[0] + 1) * step
    ay = origin[1] + np.arange(lo[1], hi[1] + 1) * step
    clo, chi = xy.min(axis=0) - gap_pad, xy.max(axis=0) + gap_pad
    cn = np.maximum(2, np.ceil((chi - clo) / coarse).astype(int) + 1)
    cx, cy = np.linspace(clo[0], chi[0], cn[0]), np.linspace(clo[1], chi[1], cn[1])
    px = np.concatenate((np.repeat(ax, len(ay)), np.tile(cx, len(cy))))
    py = np.concatenate((np.tile(ay, len(ax)), np.repeat(cy, len(cx))))
    return px, py, len(ax), len(ay), int(-lo[0]), int(-lo[1])


def _roughness(
    grid: _Grid,
    ii: np.ndarray,
    jj: np.ndarray,
    xy: np.ndarray,
    h: np.ndarray,
    n: np.ndarray,
    edge_r: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Largest departure (m) of the terrain from each spot's tangent plane within ``edge_r``
    (``rough``) and within ``(edge_r, 2 edge_r]`` (``rough_far``), and whether unknown ground
    lies within ``edge_r`` (where the foot would rest on it)."""
    base = np.column_stack((ii, jj))
    node = grid.origin + (base - [grid.i0, grid.j0]) * grid.step
    dx0, dy0 = (node - xy).T  # the spot's offset from its lattice node (planar spots)
    cells = ring_cells(edge_r, grid.step)
    return spot_roughness(grid.heights, ii, jj, cells, dx0, dy0, grid.step, h, n, edge_r)


_CELLS: dict[tuple[float, float], np.ndarray] = {}


def ring_cells(edge_r: float, step: float) -> np.ndarray:
    """The lattice offsets (k, 2) (ints, ``step`` m apart) nearest five rings of 24 directions
    each: four within ``edge_r`` (m), one at twice it (for the nearness-to-a-rim cost)."""
    key = (float(edge_r), float(step))
    hit = _CELLS.get(key)
    if hit is None:
        ang = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        ring = np.column_stack((np.cos(ang), np.sin(ang)))
        fractions = (0.25, 0.5, 0.75, 1.0, 2.0)
        cells = np.vstack([np.rint(f * edge_r * ring / step) for f in fractions])
        hit = np.unique(cells.astype(int), axis=0)
        if len(_CELLS) > 256:
            _CELLS.clear()
        _CELLS[key] = hit
    return hit


def spot_roughness(
    heights: np.ndarray,
    ii: np.ndarray,
    jj: np.ndarray,
    cells: np.ndarray,
    dx0: np.ndarray,
    dy0: np.ndarray,
    step: float,
    h: np.ndarray,
    n: np.ndarray,
    edge_r: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``roughness_numpy``'s answer, from the compiled kernel when numba is on
    (``planner.crawl.footholds_kernels.roughness``: the same numbers)."""
    k = footholds_kernels()
    if k is None:
        return roughness_numpy(heights, ii, jj, cells, dx0, dy0, step, h, n, edge_r)
    m = len(ii)
    rough, far, unknown = np.empty(m), np.empty(m), np.empty(m, dtype=np.bool_)
    k.roughness(
        np.ascontiguousarray(heights, dtype=float),
        np.ascontiguousarray(ii, dtype=np.int64),
        np.ascontiguousarray(jj, dtype=np.int64),
        np.ascontiguousarray(cells[:, 0], dtype=np.int64),
        np.ascontiguousarray(cells[:, 1], dtype=np.int64),
        np.ascontiguousarray(dx0, dtype=float),
        np.ascontiguousarray(dy0, dtype=float),
        float(step),
        np.ascontiguousarray(h, dtype=float),
        np.ascontiguousarray(n, dtype=float),
        float(edge_r),
        rough,
        far,
        unknown,
    )
    return rough, far, unknown


def roughness_numpy(
    heights: np.ndarray,
    ii: np.ndarray,
    jj: np.ndarray,
    cells: np.ndarray,
    dx0: np.ndarray,
    dy0: np.ndarray,
    step: float,
    h: np.ndarray,
    n: np.ndarray,
    edge_r: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For spots at lattice nodes ``(ii, jj)`` of ``heights`` (``step`` m apart), offset by
    ``(dx0, dy0)`` (m) from them, with heights ``h`` (m) and unit normals ``n`` (m, 3): the
    largest departure (m) of ``heights`` at the offsets ``cells`` (k, 2) from each spot's
    tangent plane within ``edge_r`` (m), within ``(edge_r, 2 edge_r]``, and whether a height
    within ``edge_r`` is not finite (unknown ground). The reference of the compiled kernel."""
    # All offsets at once: (spots, offsets) arrays.
    dx = dx0[:, None] + cells[None, :, 0] * step
    dy = dy0[:, None] + cells[None, :, 1] * step
    r = np.hypot(dx, dy)
    inner, outer = r <= edge_r, (r > edge_r) & (r <= 2.0 * edge_r)
    hr = heights[ii[:, None] + cells[None, :, 0], jj[:, None] + cells[None, :, 1]]
    plane = h[:, None] - (n[:, 0:1] * dx + n[:, 1:2] * dy) / n[:, 2:3]
    dev = np.abs(hr - plane)
    bad = ~np.isfinite(dev)
    unknown = np.any(bad & inner, axis=1)
    dev = np.where(bad, 0.0, dev)
    rough = np.max(np.where(inner, dev, 0.0), axis=1, initial=0.0)
    far = np.max(np.where(outer, dev, 0.0), axis=1, initial=0.0)
    return rough, far, unknown


def footholds_kernels() -> Any:
    """:mod:`planner.crawl.footholds_kernels` (numba, compiled on first use), or None when numba
    is off (``CRAWLSTANCE_NUMBA=off``) or missing: ``roughness_numpy`` then answers, the same
    numbers."""
    return kernel_module("planner.crawl.footholds_kernels")


def _in_gap(
    terrain: Terrain,
    xy: np.ndarray,
    h: np.ndarray,
    depth: float,
    span: float,
    rise: float,
    step: float,
) -> np.ndarray:
    """Spots lower by more than ``depth`` than the ground on both sides, along one of four
    directions, at some distance ``r`` up to ``span``, the ground rising faster than ``rise``
    (m per m: steeper than a walkable slope, so a smooth valley is no gap); unknown ground is
    no evidence."""
    radii = np.unique(np.geomspace(step, span, 8))
    dirs = (
        np.array([(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, -1.0)])
        / np.array([1.0, 1.0, np.sqrt(2.0), np.sqrt(2.0)])[:, None]
    )
    off = (radii[:, None, None] * dirs[None, :, :]).reshape(-1, 2)  # (r, dir) pairs
    pts = np.concatenate((xy[:, None, :] + off, xy[:, None, :] - off), axis=1)
    with np.errstate(invalid="ignore"):
        hh = np.asarray(terrain.height(pts[..., 0], pts[..., 1]), dtype=float)
        hh = hh.reshape(len(xy), 2, len(off))
        up = np.fmin(hh[:, 0], hh[:, 1]) - h[:, None]
        dist = np.repeat(radii, len(dirs))[None, :]
        return np.any((up > depth) & (up > rise * dist), axis=1)


def _known(terrain: Terrain, xy: np.ndarray) -> np.ndarray:
    """Where the terrain knows its ground (``terrain.known``, when it says)."""
    fn = getattr(terrain, "known", None)
    if not callable(fn):
        return np.ones(len(xy), dtype=bool)
    return np.asarray(fn(xy[:, 0], xy[:, 1]), dtype=bool).reshape(-1)


def _penalty(terrain: Terrain, xy: np.ndarray) -> np.ndarray:
    """The terrain's foothold penalty (dimensionless, 0 = no penalty; not finite: forbidden)."""
    fn = getattr(terrain, "foothold_penalty", None)
    if not callable(fn):
        return np.zeros(len(xy))
    p = np.asarray(fn(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1)
    return np.where(np.isnan(p), np.inf, p)


def _reachable_best(
    pts: np.ndarray,
    n: np.ndarray,
    mu: np.ndarray,
    cost: np.ndarray,
    rough: np.ndarray,
    terms: dict[str, np.ndarray],
    ok: np.ndarray,
    reachable: Any,
    rejected: dict[str, int],
    opt: FootholdOptions,
) -> list[Foothold]:
    """The cheapest reachable spots, best first (enough for the planner's re-ranking)."""
    want = max(opt.rerank * 3, 8)
    idx = np.flatnonzero(ok)
    idx = idx[np.argsort(cost[idx], kind="stable")]
    many = getattr(reachable, "many", None)
    if many is not None:
        reach = np.asarray(many(pts[idx], n[idx]), dtype=bool)
        rejected["unreachable"] += int((~reach).sum())
        chosen = idx[reach][:want]
    else:
        picked = []
        for i in idx:
            if reachable(pts[i], n[i]):
                picked.append(i)
                if len(picked) >= want:
                    break  # enough candidates; reachability is the costly test
            else:
                rejected["unreachable"] += 1
        chosen = np.array(picked, dtype=int)
    # One gather per field (rows of fresh arrays, Python floats) instead of one per candidate.
    p_c, n_c = pts[chosen], n[chosen]
    mu_c, cost_c, rough_c = mu[chosen].tolist(), cost[chosen].tolist(), rough[chosen].tolist()
    cols = {k: v[chosen].tolist() for k, v in terms.items()}
    return [
        Foothold(p_c[a], n_c[a], mu_c[a], cost_c[a], rough_c[a], {k: v[a] for k, v in cols.items()})
        for a in range(len(chosen))
    ]
