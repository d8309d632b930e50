"""What a plan and its terrain add to a scene: the body route, the planned footholds, the
terrain's blocks and keep-out areas (docs/replay.md).

Scene tree under ``/crawlstance``: ``route`` (a tube along the plan's route, just above the
ground), ``footholds/<leg>`` (one flat disc per planned foothold, one colour per leg),
``blocks/b<k>`` (a translucent red box from the ground to the block's top) and
``keepouts/k<k>`` (a translucent red patch draped on the ground). World frame, z up, metres.
Blocks and keep-outs are read from the terrain's ``blocks`` ((x0, y0, x1, y1, top) each) and
``keepouts`` ((x0, y0, x1, y1) each) attributes when it has them; the route from the plan's
``extra["route"]`` (a list of [x, y, yaw] poses; only x and y are drawn).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.replay.meshes import prism, rotation_z_to, tube
from planner.replay.scene import mesh_object
from stability.errors import InputError
from stability.io import real_array

FloatArray = NDArray[np.float64]

ROUTE = 0x2F5BFF
KEEPOUT = 0xE23B3B
LEG_COLORS = {"LF": 0xE6194B, "RF": 0x3CB44B, "LH": 0x4363D8, "RH": 0xF58231}
#: Height (m) of the route and the keep-out patches above the ground (they must not z-fight).
LIFT = 0.006


@dataclass
class PlanMarks:
    """A plan's marks on the ground: ``route`` (n, 2) xy (m) or None, ``footholds`` as
    (leg, contact point (3,), surface normal (3,))."""

    route: FloatArray | None = None
    footholds: list[tuple[str, FloatArray, FloatArray]] = field(default_factory=list)


def plan_route(plan: Any) -> FloatArray | None:
    """The route of a ``planner.plan.Plan`` as (n, 2) xy, from ``extra["route"]`` (a top-level
    ``route`` field of the plan JSON) or ``extra["extra"]["route"]``; None when it has none."""
    extra = getattr(plan, "extra", None) or {}
    route = extra.get("route")
    if route is None and isinstance(extra.get("extra"), dict):
        route = extra["extra"].get("route")
    if route is None:
        return None
    a = real_array(route, "plan.extra.route")
    if a.ndim != 2 or a.shape[1] < 2 or len(a) < 1:
        raise InputError(f"plan.extra.route: expected a list of [x, y, yaw] poses, got {a.shape}")
    return a[:, :2].copy()


def plan_marks(plan: Any) -> PlanMarks:
    """The route and footholds of a ``planner.plan.Plan``: the first frame's contacts and every
    step's foothold (with the normal of the frame that first stands on it)."""
    feet: list[tuple[str, FloatArray, FloatArray]] = []
    seen: set[tuple] = set()
    for f in plan.frames:
        for c in f.contacts:
            p = np.asarray(c.position, dtype=float)
            key = (c.leg, *np.round(p, 4).tolist())
            if key not in seen:
                seen.add(key)
                feet.append((c.leg, p, np.asarray(c.normal, dtype=float)))
    for s in plan.steps:
        p = np.asarray(s.foothold, dtype=float)
        key = (s.leg, *np.round(p, 4).tolist())
        if key not in seen:  # a step whose landing is not in the frames (a failed plan's last)
            seen.add(key)
            feet.append((s.leg, p, np.array([0.0, 0.0, 1.0])))
    return PlanMarks(plan_route(plan), feet)


def _rects(terrain: Any, name: str, width: int) -> list[tuple[float, ...]]:
    out = []
    for k, b in enumerate(getattr(terrain, name, None) or ()):
        if all(hasattr(b, a) for a in ("x0", "y0", "x1", "y1")):
            vals = [b.x0, b.y0, b.x1, b.y1] + ([b.top] if width == 5 else [])
        else:
            vals = list(b)[:width]
        a = real_array(vals, f"terrain.{name}[{k}]", shape=(width,))
        x0, x1 = sorted(a[[0, 2]])
        y0, y1 = sorted(a[[1, 3]])
        out.append((x0, y0, x1, y1, *a[4:]))
    return out


def terrain_blocks(terrain: Any) -> list[tuple[float, ...]]:
    """(x0, y0, x1, y1, top) of each block of ``terrain`` (none when it has no ``blocks``)."""
    return _rects(terrain, "blocks", 5)


def terrain_keepouts(terrain: Any) -> list[tuple[float, ...]]:
    """(x0, y0, x1, y1) of each keep-out area of ``terrain`` (none when it has no ``keepouts``)."""
    return _rects(terrain, "keepouts", 4)


def _clip(r: Sequence[float], window: Sequence[float]) -> tuple[float, ...] | None:
    x0, y0, x1, y1 = (
        max(r[0], window[0]),
        max(r[1], window[2]),
        min(r[2], window[1]),
        min(r[3], window[3]),
    )
    if x0 >= x1 or y0 >= y1:
        return None
    return (x0, y0, x1, y1, *r[4:])


def draw_blocks(vis: Any, root: str, terrain: Any, window: Sequence[float]) -> int:
    """Each block inside ``window`` as a translucent red box; returns how many were drawn."""
    n = 0
    for k, r in enumerate(terrain_blocks(terrain)):
        c = _clip(r, window)
        if c is None:
            continue
        x0, y0, x1, y1, top = c
        # The ground beside the block (the terrain's height includes the block itself).
        ex = np.linspace(x0 - 0.03, x1 + 0.03, 9)
        ey = np.linspace(y0 - 0.03, y1 + 0.03, 9)
        ring_x = np.concatenate([ex, ex, np.full(9, x0 - 0.03), np.full(9, x1 + 0.03)])
        ring_y = np.concatenate([np.full(9, y0 - 0.03), np.full(9, y1 + 0.03), ey, ey])
        ground = np.asarray(terrain.height(ring_x, ring_y), dtype=float).reshape(-1)
        bottom = min(float(ground.min()), top) - 0.003
        rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        v, f = prism(rect, bottom, max(top, bottom + 1e-3) + 0.002)
        vis[f"{root}/blocks/b{k}"].set_object(*mesh_object(v, f, KEEPOUT, 0.35))
        n += 1
    return n


def draw_keepouts(vis: Any, root: str, terrain: Any, window: Sequence[float]) -> int:
    """Each keep-out area inside ``window`` as a translucent red patch on the ground."""
    n = 0
    for k, r in enumerate(terrain_keepouts(terrain)):
        c = _clip(r, window)
        if c is None:
            continue
        x0, y0, x1, y1 = c
        nx = int(np.clip(np.ceil((x1 - x0) / 0.02), 1, 60)) + 1
        ny = int(np.clip(np.ceil((y1 - y0) / 0.02), 1, 60)) + 1
        gx, gy = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny), indexing="xy")
        gz = np.asarray(terrain.height(gx, gy), dtype=float).reshape(gx.shape) + LIFT
        v = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
        rr, cc = np.meshgrid(np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
        a = (rr * nx + cc).ravel()
        f = np.vstack(
            [np.column_stack([a, a + 1, a + nx + 1]), np.column_stack([a, a + nx + 1, a + nx])]
        )
        vis[f"{root}/keepouts/k{k}"].set_object(*mesh_object(v, f, KEEPOUT, 0.4))
        n += 1
    return n


def draw_route(vis: Any, root: str, terrain: Any, route_xy: FloatArray, radius: float) -> None:
    """The route as a tube ``LIFT`` above the ground, resampled every 2 cm so it follows the
    terrain between the route's poses."""
    pts = [route_xy[0]]
    for a, b in itertools.pairwise(route_xy):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / 0.02)))
        u = np.linspace(0.0, 1.0, k + 1)[1:, None]
        pts.extend(a + u * (b - a))
    xy = np.array(pts)
    if len(xy) < 2:
        xy = np.vstack([xy, xy + np.array([1e-3, 0.0])])
    z = np.asarray(terrain.height(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1) + LIFT + radius
    v, f = tube(np.column_stack([xy, z]), radius, closed=False)
    vis[f"{root}/route"].set_object(*mesh_object(v, f, ROUTE))


def draw_footholds(vis: Any, root: str, marks: PlanMarks, radius: float) -> None:
    """Each leg's planned footholds as flat discs (one mesh per leg) on the surface."""
    ang = np.linspace(0.0, 2 * np.pi, 14, endpoint=False)
    disc = radius * np.column_stack([np.cos(ang), np.sin(ang)])
    base_v, base_f = prism(disc, 0.0, 0.15 * radius)
    for leg in sorted({leg for leg, _, _ in marks.footholds}):
        vs, fs = [], []
        for name, p, n in marks.footholds:
            if name != leg:
                continue
            R = rotation_z_to(n)
            vs.append(base_v @ R.T + p + 0.001 * R[:, 2])
            fs.append(base_f + sum(len(x) for x in vs[:-1]))
        color = LEG_COLORS.get(leg, 0xFFFFFF)
        geom, mat = mesh_object(np.vstack(vs), np.vstack(fs), color, 0.9)
        vis[f"{root}/footholds/{leg}"].set_object(geom, mat)
