"""Small triangle meshes for display: vertex-clustering decimation and simple solids.

Everything here is plain numpy (metres, any frame): the meshes go into meshcat as
``TriangularMeshGeometry`` so that the replay HTML stays a few megabytes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stability import Contact

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
_ORIGIN = np.zeros(3)


def decimate(vertices: ArrayLike, faces: ArrayLike, cell: float) -> tuple[FloatArray, IntArray]:
    """Vertex clustering: merge all vertices in each cube of side ``cell`` (metres) into their
    mean, then drop degenerate and duplicate triangles.

    Merges coincident vertices too (meshes split per material or per face come out welded).
    The result deviates from the input surface by at most about ``cell * sqrt(3)``.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if not cell > 0:
        raise ValueError(f"cell must be > 0, got {cell!r}")
    if len(v) == 0 or len(f) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    keys = np.floor((v - v.min(axis=0)) / cell).astype(np.int64)
    _, label, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    label = label.reshape(-1)
    merged = np.zeros((len(counts), 3))
    np.add.at(merged, label, v)
    merged /= counts[:, None]
    nf = label[f]
    keep = (nf[:, 0] != nf[:, 1]) & (nf[:, 1] != nf[:, 2]) & (nf[:, 0] != nf[:, 2])
    nf = nf[keep]
    if len(nf) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    _, first = np.unique(np.sort(nf, axis=1), axis=0, return_index=True)
    nf = nf[np.sort(first)]
    used, remap = np.unique(nf, return_inverse=True)
    return merged[used], remap.reshape(-1, 3)


def cone(
    apex: ArrayLike, axis: ArrayLike, half_angle: float, height: float, sides: int = 24
) -> tuple[FloatArray, IntArray]:
    """A closed circular cone: apex, unit axis (opening direction), half-angle (rad), height (m)."""
    a = np.asarray(apex, dtype=float)
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    s, t = _tangents(n)
    r = height * np.tan(half_angle)
    ang = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ring = a + height * n + r * (np.cos(ang)[:, None] * s + np.sin(ang)[:, None] * t)
    centre = a + height * n
    verts = np.vstack([a, ring, centre])
    i = np.arange(sides)
    j = (i + 1) % sides
    side = np.column_stack([np.zeros(sides, dtype=np.int64), 1 + i, 1 + j])
    cap = np.column_stack([np.full(sides, sides + 1), 1 + j, 1 + i])
    return verts, np.vstack([side, cap]).astype(np.int64)


def tube(points: ArrayLike, radius: float, closed: bool = False, sides: int = 8):
    """Thin tubes along a polyline (one open cylinder per segment), merged into one mesh.

    WebGL draws lines one pixel wide whatever the line width, so outlines are drawn as tubes.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    segs = [(p[k], p[k + 1]) for k in range(len(p) - 1)]
    if closed and len(p) > 2:
        segs.append((p[-1], p[0]))
    verts: list[FloatArray] = []
    faces: list[IntArray] = []
    ang = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    i = np.arange(sides)
    j = (i + 1) % sides
    base = 0
    for a, b in segs:
        d = b - a
        length = float(np.linalg.norm(d))
        if length < 1e-12:
            continue
        s, t = _tangents(d / length)
        ring = radius * (np.cos(ang)[:, None] * s + np.sin(ang)[:, None] * t)
        verts.append(np.vstack([a + ring, b + ring]))
        faces.append(
            base
            + np.vstack(
                [np.column_stack([i, j, sides + j]), np.column_stack([i, sides + j, sides + i])]
            )
        )
        base += 2 * sides
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.vstack(verts), np.vstack(faces).astype(np.int64)


def prism(polygon_xy: ArrayLike, z_bottom: float, z_top: float) -> tuple[FloatArray, IntArray]:
    """A closed vertical prism over a convex CCW polygon (N >= 3), from z_bottom to z_top."""
    poly = np.asarray(polygon_xy, dtype=float).reshape(-1, 2)
    n = len(poly)
    if n < 3:
        raise ValueError(f"prism: need a polygon with >= 3 vertices, got {n}")
    bottom = np.column_stack([poly, np.full(n, z_bottom)])
    top = np.column_stack([poly, np.full(n, z_top)])
    verts = np.vstack([bottom, top])
    i = np.arange(n)
    j = (i + 1) % n
    walls = np.vstack([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
    fan = np.arange(1, n - 1)
    caps = np.vstack(
        [
            np.column_stack([np.zeros(n - 2, dtype=np.int64), fan + 1, fan]),
            np.column_stack([np.full(n - 2, n), n + fan, n + fan + 1]),
        ]
    )
    return verts, np.vstack([walls, caps]).astype(np.int64)


def arrow_shaft(radius: float, sides: int = 12) -> tuple[FloatArray, IntArray]:
    """A unit-length closed cylinder along +z from z=0 to z=1 (scaled along z per frame)."""
    ang = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ring = np.column_stack([radius * np.cos(ang), radius * np.sin(ang)])
    verts = np.vstack(
        [
            np.column_stack([ring, np.zeros(sides)]),
            np.column_stack([ring, np.ones(sides)]),
            [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        ]
    )
    i = np.arange(sides)
    j = (i + 1) % sides
    faces = np.vstack(
        [
            np.column_stack([i, j, sides + j]),
            np.column_stack([i, sides + j, sides + i]),
            np.column_stack([np.full(sides, 2 * sides), j, i]),
            np.column_stack([np.full(sides, 2 * sides + 1), sides + i, sides + j]),
        ]
    )
    return verts, faces.astype(np.int64)


def rotation_z_to(direction: ArrayLike) -> FloatArray:
    """A rotation matrix (3x3) that maps +z onto the given direction."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    s, t = _tangents(d)
    return np.column_stack([s, t, d])


def _tangents(n: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit tangents (s, t) of the unit direction ``n``: the contact tangent frame of
    ``stability.Contact.tangents`` (the one implementation)."""
    return Contact(_ORIGIN, n, 1.0).tangents()
