"""The certificate of the exact method: a proven Hausdorff bound between the inner polygon and the
outer polygon of the support half-planes (docs/math.md §9, §11).

Every direction ``theta_k`` carries a certified upper bound ``upper_k`` on the support value
``h(d_k)`` (a dual bound) and a verified support point ``point_k`` (an equilibrium). The inner
polygon is the hull of the verified points; the outer polygon is the intersection of the
half-planes ``d_k . x <= upper_k``. Each outer vertex's distance to the segments between
consecutive verified support points bounds how far the true region reaches outside the inner
polygon. Units: metres. numpy only (compiled counterpart: ``stability/_numba/critical_pipeline``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stability.contact import FloatArray
from stability.critical.parametrization import Mask


@dataclass
class SupportState:
    """Per-direction state of the refinement, sorted by angle.

    Attributes:
        theta: (N,) directions (radians).
        upper: (N,) certified upper bounds on ``h(d)`` (metres).
        y: (N, 3) Newton dual iterates (warm starts); beta: (N, 3) their multipliers.
        newton_ok: (N,) whether Newton converged there (usable as a warm start).
        point: (N, 2) best verified point per direction (from the pool).
    """

    theta: FloatArray
    upper: FloatArray
    y: FloatArray
    beta: FloatArray
    newton_ok: Mask
    point: FloatArray


def directions(theta: FloatArray) -> FloatArray:
    """Unit vectors (N, 2) of the angles ``theta`` (N,)."""
    return np.column_stack((np.cos(theta), np.sin(theta)))


def hull(pts: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    """CCW hull vertices and their indices into ``pts`` (scipy's qhull; a degenerate set keeps
    its two extreme points)."""
    from scipy.spatial import ConvexHull  # (scipy loads on first use)

    try:
        h = ConvexHull(pts)
    except Exception:  # degenerate (segment or point): keep the extreme points
        return hull_degenerate(pts)
    idx = np.asarray(h.vertices, dtype=np.intp)
    return pts[idx], idx


def hull_degenerate(pts: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    """The extreme points of a degenerate (collinear or single-point) set."""
    c = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    proj = c @ vt[0]
    idx = np.array(sorted({int(np.argmin(proj)), int(np.argmax(proj))}), dtype=np.intp)
    return pts[idx], idx


def interval_errors(S: SupportState) -> tuple[FloatArray, FloatArray]:
    """Per interval ``(k, k+1)``: the vertex ``o_k`` of consecutive support lines and the bound
    ``dist(o_k, segment(p_k, p_{k+1}))`` (the segment lies in the inner polygon)."""
    d = directions(S.theta)
    d2 = np.roll(d, -1, axis=0)
    u2 = np.roll(S.upper, -1)
    det = d[:, 0] * d2[:, 1] - d[:, 1] * d2[:, 0]
    with np.errstate(all="ignore"):
        ox = (S.upper * d2[:, 1] - u2 * d[:, 1]) / det
        oy = (d[:, 0] * u2 - d2[:, 0] * S.upper) / det
    o = np.column_stack((ox, oy))
    err = seg_dist(o, S.point, np.roll(S.point, -1, axis=0))
    err[~np.isfinite(err)] = np.inf
    return o, err


def interval_errors_robust(S: SupportState, centre: FloatArray) -> FloatArray:
    """Per interval ``(k, k+1)``: the bound of the outer vertex it belongs to, with redundant
    (loose) half-planes removed as in ``outer_bound``. Naive consecutive intersections would
    blow up next to a loose line (its meeting point with a close neighbour flies away) and make
    the refinement insert ever closer directions there."""
    n = len(S.theta)
    d = directions(S.theta)
    b = S.upper - d @ centre
    if n < 3 or np.any(b <= 0) or not np.all(np.isfinite(b)):
        return interval_errors(S)[1]
    _, keep = hull(d / b[:, None])
    keep = np.sort(keep)
    if len(keep) < 3:
        return interval_errors(S)[1]
    dk, bk = d[keep], b[keep]
    d2, b2 = np.roll(dk, -1, axis=0), np.roll(bk, -1)
    with np.errstate(all="ignore"):
        o = consecutive_intersections(dk, bk, d2, b2, centre)
    e, owner = vertex_errors(S, keep, o)
    gap = np.mod(np.roll(S.theta[keep], -1) - S.theta[keep], 2 * np.pi)
    e[~np.isfinite(e) | (gap >= np.pi)] = np.inf
    return np.asarray(e[owner])


def vertex_errors(
    S: SupportState, keep: NDArray[Any], o: FloatArray
) -> tuple[FloatArray, NDArray[np.intp]]:
    """Bound on the distance from each outer vertex ``o_t`` (kept pair ``keep[t], keep[t+1]``)
    to the inner polygon: the smallest distance to the segments ``(p_k, p_{k+1})`` of the support
    points of every direction from ``keep[t]`` to ``keep[t+1]`` (each segment joins two verified
    inner points, so lies in the inner polygon). Also returns each interval's pair index."""
    n = len(S.theta)
    # interval k belongs to the kept pair whose first line is the last kept index <= k
    owner = (np.searchsorted(keep, np.arange(n), side="right") - 1) % len(keep)
    with np.errstate(all="ignore"):
        seg = seg_dist(o[owner], S.point, np.roll(S.point, -1, axis=0))
    seg[~np.isfinite(seg)] = np.inf
    e = np.full(len(keep), np.inf)
    np.minimum.at(e, owner, seg)
    return e, owner


def consecutive_intersections(
    dk: FloatArray, bk: FloatArray, d2: FloatArray, b2: FloatArray, centre: FloatArray
) -> FloatArray:
    """Intersections of the support lines ``dk . (x - centre) = bk`` with the next ones
    ``d2 . (x - centre) = b2`` (Cramer's rule; parallel lines give inf/nan)."""
    det = dk[:, 0] * d2[:, 1] - dk[:, 1] * d2[:, 0]
    return (
        np.column_stack(
            ((bk * d2[:, 1] - b2 * dk[:, 1]) / det, (dk[:, 0] * b2 - d2[:, 0] * bk) / det)
        )
        + centre
    )


def seg_dist(o: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distances (n,) from points ``o`` to the segments ``(a, b)``, all (n, 2)."""
    ab = b - a
    den = np.einsum("nk,nk->n", ab, ab)
    t = np.clip(np.einsum("nk,nk->n", o - a, ab) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    return np.asarray(np.linalg.norm(o - a - t[:, None] * ab, axis=1))


def outer_bound(S: SupportState, centre: FloatArray) -> tuple[FloatArray, float]:
    """Outer polygon of the support half-planes and a proven bound (m) on its Hausdorff distance
    to the inner polygon (inf when not certified).

    With ``centre`` strictly inside the inner polygon, the half-planes ``d_k . (x - c) <= b_k``
    (``b_k > 0``) that are not redundant are exactly the vertices of the hull of the dual points
    ``d_k / b_k``, in angular order. Every outer vertex is then the meeting point of two
    consecutive kept lines ``a, b``, and its distance to the inner polygon is at most its distance
    to the segment between their (verified, inner) support points.
    """
    d = directions(S.theta)
    b = S.upper - d @ centre
    if np.any(b <= 0) or len(b) < 3:
        return np.zeros((0, 2)), np.inf
    _, keep = hull(d / b[:, None])
    keep = np.sort(keep)  # angular order (theta is sorted)
    dk, bk = d[keep], b[keep]
    d2, b2 = np.roll(dk, -1, axis=0), np.roll(bk, -1)
    gap = np.mod(np.roll(S.theta[keep], -1) - S.theta[keep], 2 * np.pi)
    if len(keep) < 3 or np.any(gap >= np.pi):
        return np.zeros((0, 2)), np.inf
    o = consecutive_intersections(dk, bk, d2, b2, centre)
    err, _ = vertex_errors(S, keep, o)
    return o, float(np.max(err))


__all__ = [
    "SupportState",
    "consecutive_intersections",
    "directions",
    "hull",
    "hull_degenerate",
    "interval_errors",
    "interval_errors_robust",
    "outer_bound",
    "seg_dist",
    "vertex_errors",
]
