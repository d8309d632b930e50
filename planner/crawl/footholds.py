"""Foothold search around the nominal step: reject bad spots, rank the rest.

Candidates lie on a square grid (world frame, metres) around the nominal touchdown point. A spot
is rejected when it is
    * slippery: friction below ``min_friction``;
    * steep: its normal tilts more than ``max_tilt``, or so much (``90 deg - cone_margin``)
      that no part of its friction cone points upward with ``cone_margin`` to spare. More
      friction never makes a spot steeper: the planner narrows a cone wider than its upward
      part to that part (a sub-cone, so the regions stay inside the true ones; see
      ``planner.crawl.regions.upward_part``);
    * an edge: the terrain within ``edge_radius`` departs from the tangent plane by more than
      ``edge_height`` (a stair nosing, the rim of a stone, a sharp bump);
    * unreachable: the caller's reach test (the leg IK at the expected body pose) says no.
The survivors get a cheap cost (distance to the nominal point, lost progress, roughness); the
planner then re-ranks the best few by the margins of the future 3-contact regions they belong to.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.terrain import Terrain


@dataclass
class FootholdOptions:
    """Foothold search parameters (metres, degrees)."""

    search_radius: float | None = None  #: default: 0.3 * leg length
    grid_step: float | None = None  #: default: search_radius / 4
    max_tilt: float = 35.0  #: degrees
    cone_margin: float = 5.0  #: degrees: a planning cone's edges stay this far above horizontal
    min_friction: float = 0.15
    edge_height: float = 0.006  #: m, departure from the tangent plane that makes an edge
    edge_radius: float | None = None  #: default: foot radius + 0.012 m
    w_distance: float = 1.0
    w_progress: float = 0.5  #: weight of the progress lost by stepping short of the nominal
    w_roughness: float = 0.5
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


@dataclass
class FootholdSearch:
    """Ranked candidates (best first) and the count of rejections by reason."""

    candidates: list[Foothold]
    rejected: dict[str, int]
    considered: int

    def describe_rejections(self) -> str:
        parts = [f"{n} {why}" for why, n in sorted(self.rejected.items()) if n]
        return ", ".join(parts) if parts else "none rejected"


def search_footholds(
    terrain: Terrain,
    nominal_xy: np.ndarray,
    heading: np.ndarray,
    foot_radius: float,
    leg_length: float,
    reachable: Callable[[np.ndarray, np.ndarray], bool],
    options: FootholdOptions | None = None,
) -> FootholdSearch:
    """Footholds around ``nominal_xy`` (2,), best first.

    Args:
        terrain: the terrain (heights, normals, friction, edges).
        nominal_xy: the nominal touchdown point (world, m).
        heading: unit 2-vector of the walking direction (progress is measured along it).
        foot_radius: foot sphere radius (m).
        leg_length: the robot's leg length (m), scales the default search radius.
        reachable: ``reachable(contact_point, normal) -> bool`` for the stepping leg.
    """
    opt = options or FootholdOptions()
    radius = opt.search_radius if opt.search_radius is not None else 0.3 * leg_length
    step = opt.grid_step if opt.grid_step is not None else radius / 4.0
    edge_r = opt.edge_radius if opt.edge_radius is not None else foot_radius + 0.012
    nominal_xy = np.asarray(nominal_xy, dtype=float).reshape(2)
    heading = np.asarray(heading, dtype=float).reshape(2)
    k = int(np.floor(radius / step + 1e-9))
    g = np.arange(-k, k + 1) * step
    gx, gy = np.meshgrid(g, g, indexing="ij")
    off = np.column_stack((gx.ravel(), gy.ravel()))
    off = off[np.linalg.norm(off, axis=1) <= radius + 1e-12]
    xy = nominal_xy + off
    h, n = terrain.surface(xy[:, 0], xy[:, 1])
    n = n.reshape(-1, 3)
    mu = np.asarray(terrain.friction(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1)
    rejected = {"steep": 0, "slippery": 0, "edge": 0, "unreachable": 0}
    tilt = np.degrees(np.arccos(np.clip(n[:, 2], -1.0, 1.0)))
    slippery = mu < opt.min_friction
    steep = (~slippery) & ((tilt > opt.max_tilt) | (tilt >= 90.0 - opt.cone_margin))
    # Roughness: departure of the terrain on a ring around each spot from its tangent plane.
    ang = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    rings = []
    for rr in (0.5 * edge_r, edge_r):
        ring = rr * np.column_stack((np.cos(ang), np.sin(ang)))  # (12, 2)
        pts = xy[:, None, :] + ring[None, :, :]
        hr = terrain.height(pts[..., 0].ravel(), pts[..., 1].ravel()).reshape(len(xy), -1)
        plane = (
            h[:, None]
            - (n[:, None, 0] * ring[None, :, 0] + n[:, None, 1] * ring[None, :, 1]) / n[:, None, 2]
        )
        rings.append(np.abs(hr - plane).max(axis=1))
    rough = np.max(np.column_stack(rings), axis=1)
    # The terrain knows its height jumps: keep the foot off them.
    near_edge = terrain.edge_distance(xy[:, 0], xy[:, 1]).reshape(-1) < edge_r
    edge = (~steep) & (~slippery) & ((rough > opt.edge_height) | near_edge)
    rejected["steep"] = int(steep.sum())
    rejected["slippery"] = int(slippery.sum())
    rejected["edge"] = int(edge.sum())
    ok = ~(steep | slippery | edge)
    d = np.linalg.norm(off, axis=1) / max(radius, 1e-9)
    prog = (off @ heading) / max(radius, 1e-9)
    cost = (
        opt.w_distance * d**2
        + opt.w_progress * np.maximum(-prog, 0.0)
        + opt.w_roughness * rough / opt.edge_height
    )
    order = np.argsort(np.where(ok, cost, np.inf), kind="stable")
    out: list[Foothold] = []
    for i in order:
        if not ok[i]:
            break
        p = np.array([xy[i, 0], xy[i, 1], h[i]])
        if not reachable(p, n[i]):
            rejected["unreachable"] += 1
            continue
        out.append(
            Foothold(
                p,
                n[i].copy(),
                float(mu[i]),
                float(cost[i]),
                float(rough[i]),
                {"distance": float(d[i]), "progress": float(prog[i]), "roughness": float(rough[i])},
            )
        )
        if len(out) >= max(opt.rerank * 3, 8):
            break  # enough candidates; reachability is the costly test
    return FootholdSearch(out, rejected, len(xy))
