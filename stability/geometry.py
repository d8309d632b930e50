"""Convex polygons in the horizontal CoM plane: hull, area, point tests, distances.

All functions take vertices as an (N, 2) array in metres. N = 0 is the empty set, N = 1 a point
and N = 2 a segment; N >= 3 vertices are counter-clockwise without the first one repeated.
Thresholds are relative to the polygon's size, never absolute.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from stability._numba import cache as _jit
from stability.cones import FloatArray
from stability.errors import InputError
from stability.io import real

BoolArray = NDArray[np.bool_]
#: Point tests in the compiled kernels (``_numba/polyhedral.py``) when numba is available;
#: False forces the numpy path (tests compare the two).
USE_KERNEL = True


def convex_hull(points: FloatArray, rel_tol: float = 1e-12) -> FloatArray:
    """Counter-clockwise convex hull (Andrew's monotone chain) without collinear vertices: the
    one convex hull of crawlstance.

    Points closer than ``rel_tol`` times the point set's size are merged (``rel_tol = 0``: only
    equal points). Degenerate inputs give one point or the two extreme points of a segment.
    Large sets are first reduced to qhull's extreme points (fast), then the chain runs on those
    (same answer: the hull of the extreme points is the hull).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return np.zeros((0, 2))
    if len(pts) >= _QHULL_FROM:
        pts = _extreme_points(pts)
        scale = max(float(np.max(np.ptp(pts, axis=0))), 1e-300)
        eps = rel_tol * scale
        pts = _sorted_within(pts, eps)
        if float(np.max(np.ptp(pts, axis=0))) <= eps:
            return pts[:1].copy()
        seq = pts.tolist()  # plain floats: the loop below is faster on them than on numpy rows
    else:
        # a few points (the planner's stances): the same steps on plain floats
        small = _sorted_small(pts.tolist(), rel_tol)
        if small is None:  # not finite: numpy's ordering of NaN
            scale = max(float(np.max(np.ptp(pts, axis=0))), 1e-300)
            eps = rel_tol * scale
            pts = _sorted_within(pts, eps)
            if float(np.max(np.ptp(pts, axis=0))) <= eps:
                return pts[:1].copy()
            seq = pts.tolist()
        else:
            seq, scale, eps, single = small
            if single:
                return np.array(seq[:1])
    area_eps = eps * scale

    def half(points_: list[list[float]]) -> list[list[float]]:
        chain: list[list[float]] = []
        for p in points_:
            while len(chain) >= 2:
                o, a = chain[-2], chain[-1]
                if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) > area_eps:
                    break
                chain.pop()
            chain.append(p)
        return chain

    lower = half(seq)
    upper = half(seq[::-1])
    hull = lower[:-1] + upper[:-1]
    if len(hull) < 3:
        # Collinear input: keep the two extreme points.
        return np.array([seq[0], seq[-1]])
    return np.array(hull)


def _sorted_within(pts: FloatArray, eps: float) -> FloatArray:
    """Points in the monotone chain's order: by x, and by y among points whose x lie within
    ``eps`` of the first of their run. A plain lexicographic sort puts points of one vertical
    edge whose x differ in the last bit out of y order, and the tolerant chain then drops a true
    corner (seen on the planner's safe sets)."""
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]
    xs = pts[:, 0]
    if len(pts) < 2 or not np.any(np.diff(xs) <= eps):
        return pts
    out = []
    start = 0
    for i in range(1, len(pts) + 1):
        if i == len(pts) or xs[i] - xs[start] > eps:
            run = pts[start:i]
            out.append(run[np.argsort(run[:, 1], kind="stable")])
            start = i
    return np.vstack(out)


def _sorted_small(
    seq: list[list[float]], rel_tol: float
) -> tuple[list[list[float]], float, float, bool] | None:
    """``convex_hull``'s first steps on plain floats (the same numbers as the numpy path):
    the points in ``_sorted_within``'s order, the scale, the merge distance and whether the
    points are all within it (one point); ``None`` when a coordinate is not finite."""
    xs = [p[0] for p in seq]
    ys = [p[1] for p in seq]
    if not all(math.isfinite(v) for v in xs) or not all(math.isfinite(v) for v in ys):
        return None
    spread = max(max(xs) - min(xs), max(ys) - min(ys))
    scale = max(spread, 1e-300)
    eps = rel_tol * scale
    order = sorted(range(len(seq)), key=lambda i: (xs[i], ys[i]))  # stable, as lexsort
    out = [seq[i] for i in order]
    if len(out) >= 2 and any(out[i + 1][0] - out[i][0] <= eps for i in range(len(out) - 1)):
        runs: list[list[float]] = []
        start = 0
        for i in range(1, len(out) + 1):
            if i == len(out) or out[i][0] - out[start][0] > eps:
                runs.extend(sorted(out[start:i], key=lambda p: p[1]))  # stable
                start = i
        out = runs
    return out, scale, eps, spread <= eps


#: Point sets at least this large go through qhull before the monotone chain.
_QHULL_FROM = 16


def _extreme_points(pts: FloatArray) -> FloatArray:
    """qhull's hull vertices of ``pts`` (all points when qhull cannot: degenerate input)."""
    from scipy.spatial import ConvexHull, QhullError  # loaded on first use

    try:
        h = ConvexHull(pts)
    except (QhullError, ValueError):
        return pts
    return np.asarray(pts[h.vertices])


def polygon_area(vertices: FloatArray) -> float:
    """Area of a counter-clockwise polygon (0 for points and segments)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) < 3:
        return 0.0
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))  # np.roll(., -1)
    return 0.5 * float(np.dot(x, yn) - np.dot(y, xn))


def edge_normals(vertices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Outward unit normals (N, 2) and offsets (N,) so the polygon is ``{p : n_j . p <= c_j}``."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    e = np.concatenate((v[1:], v[:1])) - v  # np.roll(v, -1, axis=0) - v
    n = np.empty_like(e)
    n[:, 0] = e[:, 1]
    n[:, 1] = -e[:, 0]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.einsum("ij,ij->i", n, v)


def signed_distance(vertices: FloatArray, points: FloatArray) -> FloatArray:
    """Signed Euclidean distance from each point to the polygon's boundary: positive inside,
    negative outside. For a point or segment (no interior) it is minus the distance to the set;
    for the empty set it is ``-inf``."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(v) == 0:
        return np.full(len(p), -np.inf)
    if len(v) < 3:
        return -_segment_distance(v[0], v[-1], p)
    k = _jit.kernels() if USE_KERNEL else None
    if k is not None:  # one compiled pass: one segment distance per outside point
        n, c = edge_normals(v)
        out = np.empty(len(p))
        px, py = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])
        k.signed_distance(np.ascontiguousarray(v), n, c, px, py, out)
        return out
    smax = _max_edge_excess(v, p)
    out = -smax
    outside = smax > 0
    if np.any(outside):
        q = p[outside]
        qx, qy = np.ascontiguousarray(q[:, 0]), np.ascontiguousarray(q[:, 1])
        d2 = np.full(len(q), np.inf)
        w = np.roll(v, -1, axis=0)
        for (ax, ay), (bx, by) in zip(v.tolist(), w.tolist(), strict=True):
            ex, ey = bx - ax, by - ay
            dx, dy = qx - ax, qy - ay
            t = (dx * ex + dy * ey) * (1.0 / (ex * ex + ey * ey))
            np.clip(t, 0.0, 1.0, out=t)
            dx -= t * ex
            dy -= t * ey
            np.minimum(d2, dx * dx + dy * dy, out=d2)
        out[outside] = -np.sqrt(d2)
    return out


def contains(vertices: FloatArray, points: FloatArray, tol: float = 0.0) -> BoolArray:
    """Boolean mask: points no more than ``tol`` metres beyond any edge line (inside, on it, or in
    the polygon grown by ``tol``; slightly farther than ``tol`` at sharp corners)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(v) == 0:
        return np.zeros(len(p), dtype=bool)
    if len(v) < 3:
        scale = max(1.0, float(np.max(np.abs(v))))
        return _segment_distance(v[0], v[-1], p) <= max(tol, 1e-12 * scale)
    k = _jit.kernels() if USE_KERNEL else None
    if k is not None:
        n, c = edge_normals(v)
        out = np.empty(len(p), dtype=bool)
        px, py = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])
        k.max_excess_below(n, c, px, py, float(tol), out)
        return out
    return np.asarray(_max_edge_excess(v, p) <= tol)


def _max_edge_excess(v: FloatArray, p: FloatArray) -> FloatArray:
    """``max_j (n_j . p - c_j)`` per point, one edge at a time: no (P, N) temporaries and no
    BLAS call (a (100000, 2) @ (2, N) product is slow and thread-hungry on small machines)."""
    n, c = edge_normals(v)
    x = np.ascontiguousarray(p[:, 0])
    y = np.ascontiguousarray(p[:, 1])
    out = n[0, 0] * x + n[0, 1] * y - c[0]
    tmp = np.empty_like(out)
    for (a, b), cj in zip(n[1:].tolist(), c[1:].tolist(), strict=True):
        np.multiply(x, a, out=tmp)
        tmp += b * y
        tmp -= cj
        np.maximum(out, tmp, out=out)
    return out


def hausdorff_nested(inner: FloatArray, outer: FloatArray) -> float:
    """Hausdorff distance between convex polygons with ``inner`` inside ``outer``: the largest
    distance from a vertex of ``outer`` to ``inner``."""
    o = np.asarray(outer, dtype=float).reshape(-1, 2)
    if len(o) == 0:
        return 0.0
    i = np.asarray(inner, dtype=float).reshape(-1, 2)
    if len(i) == 0:
        return np.inf
    return float(np.max(np.maximum(-signed_distance(i, o), 0.0)))


def hausdorff(a: FloatArray, b: FloatArray) -> float:
    """Hausdorff distance between two convex polygons (vertices suffice for convex sets)."""
    va = np.asarray(a, dtype=float).reshape(-1, 2)
    vb = np.asarray(b, dtype=float).reshape(-1, 2)
    if len(va) == 0 and len(vb) == 0:
        return 0.0
    if len(va) == 0 or len(vb) == 0:
        return np.inf
    dab = float(np.max(np.maximum(-signed_distance(vb, va), 0.0)))
    dba = float(np.max(np.maximum(-signed_distance(va, vb), 0.0)))
    return max(dab, dba)


def largest_inscribed_circle(vertices: FloatArray) -> tuple[FloatArray, float]:
    """Chebyshev centre and radius (metres) of a convex polygon: the point farthest from the
    boundary. Radius 0 for points and segments (their midpoint is returned)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) == 0:
        raise InputError("the empty region has no inscribed circle")
    if len(v) < 3:
        return v.mean(axis=0), 0.0
    from scipy.optimize import linprog  # loaded on first use

    n, c = edge_normals(v)
    centre0 = v.mean(axis=0)
    # max r  s.t.  n_j . (centre0 + d) + r <= c_j   (shifted for conditioning)
    res = linprog(
        c=[0.0, 0.0, -1.0],
        A_ub=np.column_stack((n, np.ones(len(n)))),
        b_ub=c - n @ centre0,
        bounds=[(None, None), (None, None), (0.0, None)],
        method="highs",
    )
    if res.status != 0:
        raise RuntimeError(f"inscribed-circle LP failed: {res.message}")
    return centre0 + res.x[:2], float(res.x[2])


def _segment_distance(a: FloatArray, b: FloatArray, p: FloatArray) -> FloatArray:
    ab = b - a
    denom = float(ab @ ab)
    if denom == 0.0:
        return np.asarray(np.linalg.norm(p - a, axis=1))
    t = np.clip((p - a) @ ab / denom, 0.0, 1.0)
    proj = a + t[:, None] * ab
    return np.asarray(np.linalg.norm(p - proj, axis=1))


def shrink_polygon(
    vertices: FloatArray, margin: float, interior: FloatArray | None = None
) -> FloatArray:
    """The convex polygon of the points at least ``margin`` (m, >= 0) inside the convex CCW
    polygon ``vertices`` (N, 2): its edges moved inwards by ``margin``. Returns an empty (0, 2)
    array when nothing is left (the largest inscribed circle's radius is at most ``margin``).
    ``interior``, a point known to lie deeper than ``margin``, saves the inscribed-circle LP."""
    margin = real(margin, "margin", nonnegative=True)
    v = np.asarray(vertices, dtype=float)
    if len(v) < 3:
        return np.zeros((0, 2))
    if interior is None:
        centre, r = largest_inscribed_circle(v)
        if r <= margin:
            return np.zeros((0, 2))
    else:
        centre = np.asarray(interior, dtype=float)
    from scipy.spatial import HalfspaceIntersection  # loaded on first use

    n, c = edge_normals(v)
    hs = np.column_stack((n, -(c - margin)))
    return convex_hull(HalfspaceIntersection(hs, centre).intersections)
