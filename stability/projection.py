"""Incremental projection of a convex set onto the CoM plane from its support function
(docs/math.md §9 and §11), generic over a batched support oracle.

An oracle answers a batch of unit directions ``D`` (m, 2) with

* ``points`` (m, 2): for each direction a point that lies in the set (NaN rows when it could not
  produce one), and
* ``bounds`` (m,): a certified upper bound ``h_j >= max_{x in set} D_j . x`` (the support value).

The inner polygon is the hull of all points (inside the set), the outer polygon the intersection
of all half-planes ``D_j . x <= h_j`` (contains the set). The Hausdorff distance between them is
therefore a certified bound on the distance from any point of the set to the inner polygon.
Refinement queries, in batches, the outward directions from the outer vertices that are farther
than the tolerance from the inner polygon, until no vertex is.

The routine knows nothing about contacts; units are whatever the oracle uses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from stability.cones import FloatArray
from stability.errors import InputError
from stability.geometry import convex_hull

#: ``oracle(directions (m, 2)) -> (points (m, 2), bounds (m,))``.
SupportOracle = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


@dataclass(frozen=True)
class Projection:
    """Result of :func:`project`.

    Attributes:
        inner: (N, 2) CCW hull of the support points; lies inside the set.
        outer: (M, 2) CCW intersection of the support half-planes; contains the set.
        gap: Hausdorff distance between ``inner`` and ``outer`` (certified bound).
        queries: number of directions sent to the oracle.
        rounds: number of oracle batches.
    """

    inner: FloatArray
    outer: FloatArray
    gap: float
    queries: int
    rounds: int


def unit_directions(m: int, phase: float = 0.0) -> FloatArray:
    """``m`` unit vectors evenly spaced in angle, starting at ``phase`` radians."""
    a = phase + 2.0 * np.pi * np.arange(m) / m
    return np.column_stack((np.cos(a), np.sin(a)))


def project(
    oracle: SupportOracle,
    tolerance: float,
    initial: int = 16,
    max_queries: int = 20000,
    max_rounds: int = 60,
) -> Projection:
    """Certified inner/outer polygons of a compact convex set given by its support oracle.

    Args:
        oracle: batched support oracle (see module docstring).
        tolerance: target Hausdorff distance between inner and outer polygons (> 0).
        initial: number of evenly spaced directions of the first batch (>= 3).
        max_queries, max_rounds: safety limits; when hit, the result's ``gap`` states what was
            reached (it may exceed ``tolerance``).

    Returns:
        A :class:`Projection`. If the oracle returns no valid point at all, ``inner`` is empty
        and ``gap`` is ``inf``.
    """
    if not (tolerance > 0):
        raise InputError(f"tolerance must be > 0, got {tolerance!r}")
    if initial < 3:
        raise InputError(f"initial must be >= 3, got {initial}")
    dirs = unit_directions(initial)
    all_dirs: list[FloatArray] = []
    all_pts: list[FloatArray] = []
    all_bounds: list[FloatArray] = []
    outer = np.zeros((0, 2))
    inner = np.zeros((0, 2))
    gap = np.inf
    queries = 0
    rounds = 0
    while len(dirs) and rounds < max_rounds and queries < max_queries:
        pts, bounds = oracle(dirs)
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        bounds = np.asarray(bounds, dtype=float).reshape(-1)
        queries += len(dirs)
        rounds += 1
        all_dirs.append(dirs)
        all_bounds.append(bounds)
        ok = np.all(np.isfinite(pts), axis=1)
        all_pts.append(pts[ok])
        good = np.concatenate(all_pts)
        inner = convex_hull(good) if len(good) else np.zeros((0, 2))
        hd, hb = np.concatenate(all_dirs), np.concatenate(all_bounds)
        fin = np.isfinite(hb)  # an infinite bound is no constraint
        outer = halfplane_polygon(hd[fin], hb[fin], inner)
        if len(good) == 0:
            return Projection(inner, outer, np.inf, queries, rounds)
        if len(outer) == 0:
            # Bounds below points: an inconsistent oracle (should not happen).
            raise RuntimeError("support oracle returned bounds below its own points")
        dist, closest = distance_to_polygon(inner, outer)
        gap = float(np.max(dist))
        if gap <= tolerance:
            break
        far = dist > tolerance
        new = outer[far] - closest[far]
        new /= np.linalg.norm(new, axis=1, keepdims=True)
        dirs = _fresh_directions(new, np.concatenate(all_dirs))
    return Projection(inner, outer, gap, queries, rounds)


def _initial_box(dirs: FloatArray, bounds: FloatArray) -> FloatArray:
    """A square that surely contains ``{x : dirs . x <= bounds}`` for evenly spaced ``dirs``."""
    m = len(dirs)
    r = 2.0 * float(np.max(np.abs(bounds))) / np.cos(np.pi / max(m, 3)) + 1.0
    return np.array([[-r, -r], [r, -r], [r, r], [-r, r]])


def _fresh_directions(new: FloatArray, old: FloatArray) -> FloatArray:
    """Drop directions that repeat one already queried (or each other) to 1e-12 rad."""
    ang_new = np.arctan2(new[:, 1], new[:, 0])
    order = np.argsort(ang_new)
    new, ang_new = new[order], ang_new[order]
    keep = np.ones(len(new), dtype=bool)
    keep[1:] = np.diff(ang_new) > 1e-12
    ang_old = np.sort(np.arctan2(old[:, 1], old[:, 0]))
    ext = np.concatenate((ang_old[-1:] - 2 * np.pi, ang_old, ang_old[:1] + 2 * np.pi))
    i = np.searchsorted(ext, ang_new)
    near = np.minimum(np.abs(ext[i] - ang_new), np.abs(ang_new - ext[i - 1]))
    return new[keep & (near > 1e-12)]


def halfplane_polygon(dirs: FloatArray, bounds: FloatArray, inner: FloatArray) -> FloatArray:
    """CCW polygon ``{x : dirs_j . x <= bounds_j}``. With a strictly interior point (the
    centroid of ``inner`` when it has area) this is the polar of a point hull (fast); otherwise
    a big box is clipped one half-plane at a time. Dropping nearly redundant half-planes only
    enlarges the result, so it always contains the true intersection."""
    if len(inner) >= 3:
        o = inner.mean(axis=0)
        u = bounds - dirs @ o
        if np.all(u > 1e-9 * max(1.0, float(np.max(np.abs(bounds))))):
            q = dirs / u[:, None]
            hv = convex_hull(q)
            if len(hv) >= 3:
                a, b = hv, np.roll(hv, -1, axis=0)
                det = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
                x = np.column_stack((b[:, 1] - a[:, 1], a[:, 0] - b[:, 0])) / det[:, None]
                return o + x
    box = _initial_box(dirs, bounds)
    return clip_halfplanes(box, dirs, bounds)


def clip_halfplanes(poly: FloatArray, dirs: FloatArray, bounds: FloatArray) -> FloatArray:
    """Intersect a convex CCW polygon with the half-planes ``dirs_j . x <= bounds_j``."""
    out = np.asarray(poly, dtype=float)
    for d, h in zip(dirs, bounds, strict=True):
        out = clip_halfplane(out, d, float(h))
        if len(out) == 0:
            break
    return out


def clip_halfplane(poly: FloatArray, d: FloatArray, h: float) -> FloatArray:
    """Sutherland-Hodgman step for one half-plane ``d . x <= h`` on a convex CCW polygon."""
    if len(poly) == 0:
        return poly
    s = poly @ d - h
    inside = s <= 0.0
    if inside.all():
        return poly
    if not inside.any():
        return np.zeros((0, 2))
    n = len(poly)
    out: list[FloatArray] = []
    for i in range(n):
        j = (i + 1) % n
        if inside[i]:
            out.append(poly[i])
        if inside[i] != inside[j]:
            t = s[i] / (s[i] - s[j])
            out.append(poly[i] + t * (poly[j] - poly[i]))
    return np.array(out)


def distance_to_polygon(poly: FloatArray, points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Euclidean distance (0 inside) from each point to a convex polygon (or point/segment), and
    the closest point found. For large inputs only the edges near each point (in angle about the
    polygon's centroid) are examined, which can only over-estimate the distance: the maximum is
    then still a valid (certified) upper bound."""
    v = np.asarray(poly, dtype=float).reshape(-1, 2)
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(v) >= 3 and len(v) * len(p) > 20000:
        return _distance_windowed(v, p, window=6)
    if len(v) == 1:
        diff = p - v[0]
        return np.linalg.norm(diff, axis=1), np.repeat(v[:1], len(p), axis=0)
    if len(v) == 2:
        a, b = v[:1], v[1:]
    else:
        a, b = v, np.roll(v, -1, axis=0)
    ab = b - a  # (N, 2)
    denom = np.einsum("ij,ij->i", ab, ab)
    denom = np.where(denom > 0, denom, 1.0)
    ap = p[:, None, :] - a[None, :, :]  # (P, N, 2)
    t = np.clip(np.einsum("pni,ni->pn", ap, ab) / denom, 0.0, 1.0)
    proj = a[None, :, :] + t[..., None] * ab[None, :, :]
    dist = np.linalg.norm(p[:, None, :] - proj, axis=2)
    idx = np.argmin(dist, axis=1)
    closest = proj[np.arange(len(p)), idx]
    d = dist[np.arange(len(p)), idx]
    if len(v) >= 3:
        # Inside points have distance 0 (the edge distance above is to the boundary).
        nrm = np.column_stack((ab[:, 1], -ab[:, 0]))
        inside = np.all(np.einsum("pni,ni->pn", ap, nrm) <= 0.0, axis=1)
        d = np.where(inside, 0.0, d)
        closest = np.where(inside[:, None], p, closest)
    return d, closest


def _distance_windowed(v: FloatArray, p: FloatArray, window: int) -> tuple[FloatArray, FloatArray]:
    n = len(v)
    o = v.mean(axis=0)
    ang_v = np.arctan2(v[:, 1] - o[1], v[:, 0] - o[0])
    start = int(np.argmin(ang_v))
    v = np.roll(v, -start, axis=0)
    ang_v = np.unwrap(np.roll(ang_v, -start))
    ang_p = np.mod(np.arctan2(p[:, 1] - o[1], p[:, 0] - o[0]) - ang_v[0], 2 * np.pi) + ang_v[0]
    i0 = np.searchsorted(ang_v, ang_p) - 1
    offs = np.arange(-window, window + 1)
    idx = np.mod(i0[:, None] + offs[None, :], n)  # (P, W) candidate edges
    a = v[idx]
    b = v[np.mod(idx + 1, n)]
    ab = b - a
    denom = np.einsum("pwi,pwi->pw", ab, ab)
    denom = np.where(denom > 0, denom, 1.0)
    ap = p[:, None, :] - a
    t = np.clip(np.einsum("pwi,pwi->pw", ap, ab) / denom, 0.0, 1.0)
    proj = a + t[..., None] * ab
    dist = np.linalg.norm(p[:, None, :] - proj, axis=2)
    j = np.argmin(dist, axis=1)
    rows = np.arange(len(p))
    d = dist[rows, j]
    closest = proj[rows, j]
    # A point inside every half-plane of the polygon is inside: distance 0.
    ev = np.roll(v, -1, axis=0) - v
    nrm = np.column_stack((ev[:, 1], -ev[:, 0]))
    off = np.einsum("ij,ij->i", nrm, v)
    inside = np.all(p @ nrm.T - off <= 0.0, axis=1)
    d = np.where(inside, 0.0, d)
    closest = np.where(inside[:, None], p, closest)
    return d, closest
