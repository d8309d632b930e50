"""Hypothesis strategies and geometry helpers shared by the exact-method tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from stability import Contact


def tilted_normal(tilt: float, azimuth: float) -> np.ndarray:
    return np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), np.cos(tilt)])


@st.composite
def triangles(draw, min_area_ratio: float = 0.05) -> np.ndarray:
    """Three horizontal points in [-0.5, 0.5]^2 that are far from collinear."""
    pts = np.array([[draw(st.floats(-0.5, 0.5)), draw(st.floats(-0.5, 0.5))] for _ in range(3)])
    a, b, c = pts
    area = 0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
    longest = max(np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c))
    from hypothesis import assume

    assume(longest > 0.2 and area > min_area_ratio * longest**2)
    return pts


@st.composite
def uneven_stances(draw, k: int = 3, tilt_factor: float = 0.9, mu_scale: float = 1.0):
    """Random uneven stances: mu in [0.2, 1], heights +-0.3 m, normal tilts up to
    ``tilt_factor`` of the upward limit ``90 deg - atan(mu * mu_scale)``."""
    xy = draw(triangles()) if k == 3 else None
    if xy is None:
        # Evenly spread azimuths with a jitter that keeps neighbours > 0.6 rad apart (drawn
        # directly: rejecting close angles filtered too many inputs for hypothesis at k = 4).
        a0 = draw(st.floats(0, 2 * np.pi))
        slack = max(0.0, (2 * np.pi / k - 0.61) / 2)
        jit = np.array([draw(st.floats(-slack, slack)) for _ in range(k)])
        ang = a0 + 2 * np.pi * np.arange(k) / k + jit
        rad = np.array([draw(st.floats(0.25, 0.5)) for _ in range(k)])
        xy = np.column_stack((rad * np.cos(ang), rad * np.sin(ang)))
    out = []
    for i in range(k):
        mu = draw(st.floats(0.2, 1.0))
        z = draw(st.floats(-0.3, 0.3))
        limit = np.pi / 2 - np.arctan(mu * mu_scale)
        tilt = draw(st.floats(0.0, tilt_factor * limit))
        az = draw(st.floats(0.0, 2 * np.pi))
        out.append(Contact([xy[i, 0], xy[i, 1], z], tilted_normal(tilt, az), mu, name=f"c{i}"))
    return out


def _dist_to_convex(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from points to a convex CCW polygon (0 inside), written out independently of
    stability.geometry: inside test by edge cross products, else the nearest edge segment."""
    v = np.asarray(poly, float)
    w = np.roll(v, -1, axis=0)
    out = []
    for p in np.asarray(points, float):
        cross = (w[:, 0] - v[:, 0]) * (p[1] - v[:, 1]) - (w[:, 1] - v[:, 1]) * (p[0] - v[:, 0])
        if len(v) >= 3 and np.all(cross >= 0):
            out.append(0.0)
            continue
        best = np.inf
        for a, b in zip(v, w, strict=True):
            ab = b - a
            t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0, 1)
            best = min(best, float(np.linalg.norm(p - a - t * ab)))
        out.append(best)
    return np.array(out)


def support_triangle_hausdorff(vertices: np.ndarray, tri: np.ndarray) -> float:
    """Exact Hausdorff distance between a convex polygon and a triangle: for convex sets the
    largest distance is attained at a vertex of one of them."""
    t = np.asarray(tri, float)
    a, b, c = t
    if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0:
        t = t[::-1]
    v = np.asarray(vertices, float)
    return float(max(_dist_to_convex(v, t).max(), _dist_to_convex(t, v).max()))


def in_triangle(points: np.ndarray, tri: np.ndarray, tol: float) -> np.ndarray:
    """Barycentric test (independent of stability.geometry)."""
    a, b, c = np.asarray(tri, float)
    m = np.column_stack((b - a, c - a))
    lam = np.linalg.solve(m, (np.asarray(points, float) - a).T).T
    bary = np.column_stack((1 - lam.sum(axis=1), lam))
    scale = np.max(np.linalg.norm(np.array([b - a, c - a]), axis=1))
    return np.all(bary >= -tol / scale, axis=1)
