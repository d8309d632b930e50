"""The regions the crawl planner keeps the CoM in, summarised for planning.

A stance's region (``RegionCache.region``) is computed once per stance with the chosen method
(``CrawlOptions.region_method``) on the stance's cones narrowed to their upward part
(``upward_part``), and summarised as a ``PlanningRegion``: the polygon, a point deep inside it
and that point's margin. World frame, metres. The "actuation" method also needs the robot
(``RegionCache.actuation``: the legs' torque limits, ``planner.crawl.actuation_region``).

The friction reserve (``CrawlOptions.friction_reserve``, ``with_friction_reserve``): every
region and every gravito-inertial check of the planner uses each contact's friction scaled by
it, so that the forces a plan relies on lie inside a cone narrower than the terrain's by that
factor (docs/simulation.md, "The friction reserve").
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from stability import Contact, FeasibleRegion, feasible_region
from stability.geometry import (
    convex_hull,
    largest_inscribed_circle,
    shrink_polygon,
    signed_distance,
)


@dataclass
class PlanningRegion:
    """A planning region, a point deep inside it and that point's margin (m).

    ``radius`` is the margin of ``centre``: the region's area centroid when that is deeper than
    the required margin (no LP needed), else the largest inscribed circle's centre (so
    ``radius <= margin`` means that no CoM position has the margin).
    """

    region: FeasibleRegion
    radius: float
    centre: np.ndarray
    _shrunk: dict[float, np.ndarray] = field(default_factory=dict)

    def shrunk(self, margin: float) -> np.ndarray:
        """Vertices (N, 2) of the region shrunk by ``margin`` (needs ``radius > margin``)."""
        hit = self._shrunk.get(margin)
        if hit is None:
            hit = shrink_polygon(self.region.vertices, margin, self.centre)
            self._shrunk[margin] = hit
        return hit


def summarise(reg: FeasibleRegion, margin: float) -> PlanningRegion:
    """``reg`` with a point deep inside it: the centroid if deeper than ``margin`` (m)."""
    v = reg.vertices
    if reg.is_empty or len(v) < 3 or reg.area <= 0:
        return PlanningRegion(reg, -math.inf, np.zeros(2))
    small = centroid_margin(v) if len(v) < 8 else None
    if small is not None:
        c, m = np.array(small[0]), small[1]
    else:
        x, y = v[:, 0], v[:, 1]
        xn, yn = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))  # np.roll
        cross = x * yn - xn * y
        a = cross.sum() / 2.0
        c = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * a)
        m = float(signed_distance(v, c.reshape(1, 2))[0])  # ``reg.margin(c)``
    if m > margin:
        return PlanningRegion(reg, m, c)
    c2, r = largest_inscribed_circle(v)
    return PlanningRegion(reg, float(r), np.asarray(c2, dtype=float))


def centroid_margin(vertices: np.ndarray) -> tuple[tuple[float, float], float] | None:
    """The area centroid (m) of a convex counter-clockwise polygon of 3 to 7 vertices and its
    margin (m, ``stability.geometry.signed_distance``), in plain floats: numpy's operations in
    its order (sums of fewer than 8 terms left to right, ``edge_normals``, the compiled
    distance's ``-max_j (n_j . p - c_j)``), so the same bits (tests/planner/crawl/
    test_ranking.py); ``None`` when the centroid is not strictly inside (then ask numpy)."""
    vl = vertices.tolist()
    k = len(vl)
    xs = [p[0] for p in vl]
    ys = [p[1] for p in vl]
    nxt = [*range(1, k), 0]
    cross = [xs[i] * ys[j] - xs[j] * ys[i] for i, j in enumerate(nxt)]
    d = 6.0 * (sum(cross) / 2.0)
    cx = sum([(xs[i] + xs[j]) * cross[i] for i, j in enumerate(nxt)]) / d
    cy = sum([(ys[i] + ys[j]) * cross[i] for i, j in enumerate(nxt)]) / d
    if not (math.isfinite(cx) and math.isfinite(cy)):
        return None
    smax = -math.inf
    for i, j in enumerate(nxt):
        n0, n1 = ys[j] - ys[i], -(xs[j] - xs[i])
        length = math.sqrt(n0 * n0 + n1 * n1)
        if not length > 0.0:
            return None
        n0, n1 = n0 / length, n1 / length
        e = n0 * cx + n1 * cy - (n0 * xs[i] + n1 * ys[i])
        if e > smax:
            smax = e
    if not smax < 0.0:
        return None
    return (cx, cy), -smax


def upward_part(contact: Contact, margin_deg: float) -> Contact | None:
    """The contact with its friction cone narrowed, if needed, so that every force in it points
    upward with ``margin_deg`` degrees to spare: half-angle <= 90 - margin - tilt.

    The region methods assume upward cones; a cone wider than that (high friction, or a tilted
    surface) is replaced by its upward part, a sub-cone, so the region computed with it lies
    inside the true one. ``None`` when the surface tilts so much (>= 90 - margin degrees) that
    no cone is left."""
    nz = float(contact.normal[2])
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, nz))))
    room = 90.0 - margin_deg - tilt
    if room <= 0.0:
        return None
    mu_up = math.tan(math.radians(room))
    if contact.mu <= mu_up:
        return contact
    return Contact(
        contact.position, contact.normal, mu_up, contact.name, force_limits=contact.force_limits
    )


def with_friction_reserve(contacts: Sequence[Contact], reserve: float) -> list[Contact]:
    """``contacts`` with each friction coefficient scaled by ``reserve`` (in (0, 1]; 1: the
    contacts themselves): the cones a plan's forces must lie in."""
    if reserve == 1.0:
        return list(contacts)
    return [
        Contact(c.position, c.normal, c.mu * reserve, c.name, force_limits=c.force_limits)
        for c in contacts
    ]


class ActuationRegions(Protocol):
    """The region under the robot's torque limits (``planner.crawl.actuation_region``)."""

    def region(self, contacts: Sequence[Contact], edges: int, margin: float) -> FeasibleRegion:
        """The actuation-aware region of a stance (``edges``-sided pyramids, margin in m)."""
        ...


class RegionCache:
    """Regions per stance, computed once: ``region(contacts)`` with the planner's method.

    Attributes:
        seconds, count: time spent (s) and regions computed (cache misses).
    """

    def __init__(
        self,
        method: str,
        margin: float,
        edges: int,
        tolerance: float,
        cone_margin: float,
        friction_reserve: float = 1.0,
    ) -> None:
        self.method = method
        #: each contact's friction is scaled by this before its region is computed
        self.friction_reserve = friction_reserve
        self.margin = margin
        self.edges = edges
        self.tolerance = tolerance
        self.cone_margin = cone_margin
        self.seconds = 0.0
        self.count = 0
        #: the robot's torque limits, for the "actuation" method (the planner sets it)
        self.actuation: ActuationRegions | None = None
        self._regions: dict[tuple, PlanningRegion] = {}
        self._by_id: dict[tuple[int, ...], tuple[tuple[Contact, ...], PlanningRegion]] = {}
        self._keys: dict[int, tuple[Contact, tuple[float, ...]]] = {}

    def region(self, contacts: Sequence[Contact]) -> PlanningRegion:
        """The planning region of a stance (cached), its inradius and centre."""
        # The same Contact objects again (the common case: the planner asks for the regions of
        # one stance from the leg choice, the look-ahead and the step): found by identity. A
        # Contact is immutable (frozen, read-only arrays) and the cache keeps it alive, so its
        # id cannot be reused for another contact while the entry exists.
        ids = tuple(map(id, contacts))
        seen = self._by_id.get(ids)
        if seen is not None and all(a is b for a, b in zip(seen[0], contacts, strict=True)):
            return seen[1]
        out = self._by_value(contacts)
        self._by_id[ids] = (tuple(contacts), out)
        return out

    def _by_value(self, contacts: Sequence[Contact]) -> PlanningRegion:
        """The planning region of a stance, cached by the contacts' values."""
        key = tuple(self._key(c) for c in contacts)
        hit = self._regions.get(key)
        if hit is not None:
            return hit
        t0 = time.perf_counter()
        reserved = with_friction_reserve(contacts, self.friction_reserve)
        cones = [upward_part(c, self.cone_margin) for c in reserved]
        if any(c is None for c in cones):
            reg = FeasibleRegion(np.zeros((0, 2)), "none: a contact too steep for any cone")
        else:
            reg = self._compute([c for c in cones if c is not None])
        self.seconds += time.perf_counter() - t0
        self.count += 1
        out = summarise(reg, self.margin)
        self._regions[key] = out
        return out

    def _key(self, c: Contact) -> tuple[float, ...]:
        """A contact's part of a stance's key, its values rounded to 1e-9 (made once per
        ``Contact`` object: the cache keeps the contact alive, so its id stays its own)."""
        seen = self._keys.get(id(c))
        if seen is not None and seen[0] is c:
            return seen[1]
        # Python floats (``tolist``): the same key, without numpy scalars
        key = tuple(round(x, 9) for x in (*c.position.tolist(), *c.normal.tolist(), c.mu))
        self._keys[id(c)] = (c, key)
        return key

    def _compute(self, contacts: list[Contact]) -> FeasibleRegion:
        method = self.method
        if method == "auto" and all(c.holds_vertical for c in contacts):
            v = convex_hull(np.array([c.position[:2] for c in contacts]))
            return FeasibleRegion(v, "support-triangle (inside the exact region)")
        if method == "support-triangle":
            v = convex_hull(np.array([c.position[:2] for c in contacts]))
            return FeasibleRegion(v, "support-triangle (unsafe comparison)")
        if method == "actuation":
            if self.actuation is None:
                raise ValueError("region method 'actuation' needs RegionCache.actuation")
            return self.actuation.region(contacts, self.edges, self.margin)
        if method in ("polyhedral", "auto"):
            return feasible_region(contacts, "polyhedral", edges=self.edges)
        return feasible_region(contacts, "exact", tolerance=self.tolerance)

    def find(self, region: FeasibleRegion) -> PlanningRegion:
        """The cached summary of ``region`` (summarised afresh when not cached)."""
        for r in self._regions.values():
            if r.region is region:
                return r
        return summarise(region, self.margin)
