"""Collision volumes of a robot's links as capsules, from the URDF's collision geometry.

Every collision element of the URDF (sphere, cylinder, box or mesh, read by Pinocchio's
geometry model; meshes through coal) becomes one capsule: a segment ``a``-``b`` in the frame
of the joint that carries it and a radius, enclosing the element (its mesh vertices; a box's
corners; a cylinder's rims, circumscribed); a flat box or mesh (a trunk plate) becomes a few
capsules side by side that together cover its surface, a long mesh of varying width (a shank
thin between a wide ankle and a wide knee) a few slabs along it (``fit_capsules``, the least
volume; a closed mesh's own faces are covered, another mesh's convex hull). Several capsules
then share the element's name. A capsule belongs to a leg (the joints of
``Robot.leg_joint_names``) or to the base, and has a part:

    * ``foot``: carried by the foot's joint, centred within the foot sphere
      (``Robot.foot_radius``), its radius at most 1.5 foot radii + 5 mm, shorter than the
      sphere's diameter;
    * ``shin``: carried by the leg's last joint (the knee);
    * ``thigh``: carried by the joint before it (a knee drive on the thigh is a thigh part);
    * ``hip``: carried by the joints before those;
    * ``base``: carried by the trunk (the free flyer).

A link without collision geometry, or whose meshes do not load, gets no capsule; a leg with
no capsule above its foot gets one along its chain (joint origins to the foot sphere centre,
radius the foot radius), said in ``RobotCapsules.notes``.

Units: metres; world frame z up; q in Pinocchio's order (base quaternion x y z w).
"""

from __future__ import annotations

import itertools
import threading
import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.legs import LEGS
from robots.model import Robot

__all__ = [
    "PARTS",
    "Capsule",
    "RobotCapsules",
    "axial_capsules",
    "clip_outside_sphere",
    "fit_capsule",
    "fit_capsules",
    "geometry_points",
    "robot_capsules",
]

FloatArray = NDArray[np.float64]

PARTS = ("foot", "shin", "thigh", "hip", "base")
_RIM = 24  #: sides of the polygon circumscribing a cylinder's rims


@dataclass(frozen=True)
class Capsule:
    """One capsule: ``a``, ``b`` (3,) end points in the frame of joint ``joint`` (m),
    ``radius`` (m), its ``leg`` ("" for the base), ``part`` (one of ``PARTS``) and ``name``
    (the URDF collision element, as Pinocchio names it: link name and index)."""

    name: str
    leg: str
    part: str
    joint: int
    a: FloatArray
    b: FloatArray
    radius: float


def fit_capsule(points: FloatArray) -> tuple[FloatArray, FloatArray, float]:
    """A capsule enclosing ``points`` (n, 3): end points (3,), (3,) and radius (m).

    The axis is the points' principal direction through the centre of their bounding box
    across it; among a few radii the one of least volume is kept. Every point is inside
    (up to rounding): the capsule is convex, so it encloses the points' convex hull too.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(p) == 1:
        return p[0].copy(), p[0].copy(), 0.0
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    frame = vt  # rows: principal axes
    for _ in range(3):  # the axis through the centres of the two end slabs' cross-sections
        local = (p - c) @ frame.T
        t = local[:, 0]
        ts = np.sort(t)
        lo, hi = ts[len(ts) // 4], ts[(3 * len(ts)) // 4]
        ends = []
        for sel in (t <= lo, t >= hi):
            box = 0.5 * (local[sel].min(axis=0) + local[sel].max(axis=0))
            box[0] = float(np.mean(t[sel]))
            ends.append(c + frame.T @ box)
        axis = ends[1] - ends[0]
        if float(np.linalg.norm(axis)) < 1e-12 or hi - lo < 1e-9:
            break
        axis /= np.linalg.norm(axis)
        # Re-orthonormalise the frame around the new axis.
        other = frame[1] - (frame[1] @ axis) * axis
        if float(np.linalg.norm(other)) < 1e-9:
            break
        other /= np.linalg.norm(other)
        frame = np.array([axis, other, np.cross(axis, other)])
        c = 0.5 * (ends[0] + ends[1])
    local = (p - c) @ frame.T
    mid = 0.5 * (local.min(axis=0) + local.max(axis=0))
    mid[0] = 0.0
    local = local - mid
    t = local[:, 0]
    d = np.hypot(local[:, 1], local[:, 2])
    d_max = float(d.max())
    best: tuple[float, float, float, float] | None = None
    for r in d_max * np.array([1.0, 1.05, 1.15, 1.3, 1.5, 2.0]) + 1e-12:
        reach = np.sqrt(np.maximum(r * r - d * d, 0.0))
        t1 = float(np.max(t - reach))
        t0 = float(np.min(t + reach))
        if t0 > t1:  # a sphere does: the segment is empty
            t0 = t1 = 0.5 * (t0 + t1)
        length = max(t1 - t0, 0.0)
        volume = np.pi * r * r * length + 4.0 / 3.0 * np.pi * r**3
        if best is None or volume < best[0]:
            best = (volume, t0, t1, float(r))
    assert best is not None
    _, t0, t1, r = best
    a = c + frame.T @ (mid + np.array([t0, 0.0, 0.0]))
    b = c + frame.T @ (mid + np.array([t1, 0.0, 0.0]))
    # Guard against rounding: grow the radius to the farthest point.
    r = max(r, float(np.max(segment_distance(p, a, b))))
    return a, b, r


def segment_distance(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance (m) of each point (n, 3) from the segment a-b."""
    ab = b - a
    den = float(ab @ ab)
    if den < 1e-24:
        return np.asarray(np.linalg.norm(points - a, axis=1), dtype=float)
    s = np.clip((points - a) @ ab / den, 0.0, 1.0)
    return np.asarray(np.linalg.norm(points - (a + s[:, None] * ab), axis=1), dtype=float)


def geometry_points(geometry: Any, circumscribed: bool = True, sides: int = _RIM) -> FloatArray:
    """Points (n, 3), in the geometry's own frame, whose convex hull holds a coal shape:
    a box's corners, a cylinder's rims (polygons circumscribing them, or on them when
    ``circumscribed`` is False), a capsule's or sphere's centres (radius separately, see
    ``_shape_radius``), a mesh's vertices. ``TypeError`` for another shape."""
    kind = type(geometry).__name__
    if kind == "Box":
        h = np.asarray(geometry.halfSide, dtype=float)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return np.asarray(corners * h, dtype=float)
    if kind in ("Cylinder", "Cone"):
        r = float(geometry.radius)
        if circumscribed:
            r /= np.cos(np.pi / sides)
        ang = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
        ring = np.column_stack((r * np.cos(ang), r * np.sin(ang)))
        hl = float(geometry.halfLength)
        return np.vstack(
            (
                np.column_stack((ring, np.full(sides, -hl))),
                np.column_stack((ring, np.full(sides, hl))),
            )
        )
    if kind == "Sphere":
        return np.zeros((1, 3))
    if kind == "Capsule":
        hl = float(geometry.halfLength)
        return np.array([[0.0, 0.0, -hl], [0.0, 0.0, hl]])
    if hasattr(geometry, "vertices"):
        v = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        if len(v):
            return v
    raise TypeError(f"unsupported collision shape {kind}")


def _shape_capsule(geometry: Any) -> tuple[FloatArray, FloatArray, float]:
    """The enclosing capsule of a coal shape in its own frame."""
    kind = type(geometry).__name__
    if kind == "Sphere":
        z = np.zeros(3)
        return z, z.copy(), float(geometry.radius)
    if kind == "Capsule":
        hl = float(geometry.halfLength)
        return np.array([0.0, 0.0, -hl]), np.array([0.0, 0.0, hl]), float(geometry.radius)
    if kind == "Cylinder":
        # The axial capsule (rims on the end spheres) or the fitted one, whichever is smaller.
        r, hl = float(geometry.radius), float(geometry.halfLength)
        fit = fit_capsule(geometry_points(geometry))
        axial_volume = np.pi * r * r * 2 * hl + 4.0 / 3.0 * np.pi * r**3
        fit_volume = np.pi * fit[2] ** 2 * float(np.linalg.norm(fit[1] - fit[0]))
        fit_volume += 4.0 / 3.0 * np.pi * fit[2] ** 3
        if axial_volume <= fit_volume:
            return np.array([0.0, 0.0, -hl]), np.array([0.0, 0.0, hl]), r
        return fit
    return fit_capsule(geometry_points(geometry))


def _capsule_volume(a: FloatArray, b: FloatArray, r: float) -> float:
    return float(np.pi * r * r * np.linalg.norm(b - a) + 4.0 / 3.0 * np.pi * r**3)


def _element_edges(geometry: Any, points: FloatArray) -> NDArray[np.int64]:
    """Edges (m, 2) between ``geometry_points``: a box's 12, a cylinder's rims and sides, a
    mesh's triangle edges."""
    kind = type(geometry).__name__
    if kind == "Box":
        n = len(points)
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        return np.array(
            [(i, j) for i, j in pairs if int(np.sum(points[i] != points[j])) == 1], dtype=np.int64
        )
    if kind in ("Cylinder", "Cone"):
        n = len(points) // 2
        k = np.arange(n)
        rims = [np.column_stack((k + o, (k + 1) % n + o)) for o in (0, n)]
        return np.vstack([*rims, np.column_stack((k, k + n))]).astype(np.int64)
    if hasattr(geometry, "tri_indices") and int(getattr(geometry, "num_tris", 0)):
        tris = np.array(
            [[geometry.tri_indices(i)[k] for k in range(3)] for i in range(geometry.num_tris)],
            dtype=np.int64,
        )
        e = np.vstack((tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]))
        return np.asarray(np.unique(np.sort(e, axis=1), axis=0), dtype=np.int64)
    return np.zeros((0, 2), dtype=np.int64)


def fit_capsules(
    points: FloatArray, edges: NDArray[np.int64] | None = None, max_pieces: int = 6
) -> list[tuple[FloatArray, FloatArray, float]]:
    """Capsules whose union holds the surface spanned by ``points`` (n, 3) and ``edges``
    (m, 2): one capsule (``fit_capsule``) or 2 to ``max_pieces`` slices across the middle
    principal axis, each fitted to the points in it and where the edges cross its boundary
    planes (so every face is covered piece by piece: a face's part in a slice is the convex
    hull of those points), or 2 to ``max_pieces`` slabs along its long axis
    (``axial_capsules``), whichever has the least volume."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    one = fit_capsule(p)
    if edges is None or len(edges) == 0 or len(p) < 4:
        return [one]
    across = _sliced_across(p, edges, one, max_pieces)
    along = [axial_capsules(p, edges, k) for k in range(2, max_pieces + 1)]
    return _least_volume([across, *along])


def _sliced_across(
    p: FloatArray,
    edges: NDArray[np.int64],
    one: tuple[FloatArray, FloatArray, float],
    max_pieces: int,
) -> list[tuple[FloatArray, FloatArray, float]]:
    """``one`` or slices across the middle principal axis, whichever has less volume."""
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    local = (p - c) @ vt.T
    ext = local.max(axis=0) - local.min(axis=0)
    u = local[:, 1]
    best, best_volume = [one], _capsule_volume(*one)
    for pieces in range(2, max_pieces + 1):
        if ext[1] / pieces < 0.25 * ext[2]:
            break
        levels = np.linspace(u.min(), u.max(), pieces + 1)
        out = []
        for k in range(pieces):
            chunk = _slab_points(p, edges, u, float(levels[k]), float(levels[k + 1]))
            if len(chunk):
                out.append(fit_capsule(chunk))
        volume = sum(_capsule_volume(*piece) for piece in out)
        if volume >= best_volume:
            break  # more slices only get worse from here (fatter ends, more caps)
        best, best_volume = out, volume
    return best


def _slab_points(
    p: FloatArray, edges: NDArray[np.int64], t: FloatArray, lo: float, hi: float
) -> FloatArray:
    """The points with ``lo <= t <= hi`` and where the edges cross the planes ``t = lo`` and
    ``t = hi``: a face's part in the slab is the convex hull of such points."""
    sel = [p[(t >= lo - 1e-12) & (t <= hi + 1e-12)]]
    ta, tb = t[edges[:, 0]], t[edges[:, 1]]
    for level in (lo, hi):
        cross = (np.minimum(ta, tb) < level) & (np.maximum(ta, tb) > level)
        if np.any(cross):
            e = edges[cross]
            s = (level - ta[cross]) / (tb[cross] - ta[cross])
            sel.append(p[e[:, 0]] + s[:, None] * (p[e[:, 1]] - p[e[:, 0]]))
    return np.vstack(sel)


def axial_capsules(
    points: FloatArray, edges: NDArray[np.int64], pieces: int
) -> list[tuple[FloatArray, FloatArray, float]]:
    """Capsules whose union holds the surface spanned by ``points`` (n, 3) and ``edges``
    (m, 2), in ``pieces`` slabs along its long (first principal) axis, each a capsule along
    that axis through the middle of its slab's cross-section (then shortened): a shank that
    is thin between a wide ankle and a wide knee is not wrapped in its widest radius."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    u, across = vt[0], vt[1:]
    t = (p - c) @ u
    levels = np.linspace(float(t.min()), float(t.max()), pieces + 1)
    out = []
    for lo, hi in itertools.pairwise(levels):
        chunk = _slab_points(p, edges, t, float(lo), float(hi))
        if not len(chunk):
            continue
        cs = (chunk - c) @ across.T
        mid = 0.5 * (cs.min(axis=0) + cs.max(axis=0))
        r = float(np.max(np.linalg.norm(cs - mid, axis=1)))
        axis_at = c + across.T @ mid
        a, b, r = _shortened((axis_at + lo * u, axis_at + hi * u, r + 1e-12), chunk)
        r = max(r, float(np.max(segment_distance(chunk, a, b))))
        out.append((a, b, r))
    return out


def _least_volume(
    tries: list[list[tuple[FloatArray, FloatArray, float]]],
) -> list[tuple[FloatArray, FloatArray, float]]:
    return min(tries, key=lambda ps: sum(_capsule_volume(*c) for c in ps))


def _closed_surface(geometry: Any, pts: FloatArray) -> NDArray[np.int64] | None:
    """The triangles (t, 3) of a mesh whose surface is closed (every edge, its vertices
    merged where they coincide, shared by exactly two triangles), else None. Capsules that
    hold a closed surface hold what it encloses from a terrain below: a vertical line
    through the volume enters and leaves it through the surface."""
    n = int(getattr(geometry, "num_tris", 0) or 0)
    if not n or not hasattr(geometry, "tri_indices"):
        return None
    tris = np.array([[geometry.tri_indices(i)[k] for k in range(3)] for i in range(n)])
    if tris.max() >= len(pts):
        return None
    _, inv = np.unique(np.round(pts, 9), axis=0, return_inverse=True)
    merged = inv.reshape(-1)[tris]
    e = np.sort(np.vstack((merged[:, [0, 1]], merged[:, [1, 2]], merged[:, [2, 0]])), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return np.asarray(tris, dtype=np.int64) if np.all(counts == 2) else None


def _edges_of(triangles: NDArray[np.int64]) -> NDArray[np.int64]:
    e = np.vstack((triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]))
    return np.asarray(np.unique(np.sort(e, axis=1), axis=0), dtype=np.int64)


def _hull_surface(pts: FloatArray) -> tuple[FloatArray, NDArray[np.int64]] | None:
    """The convex hull of ``pts`` (n, 3): its vertices (k, 3) and triangles (t, 3) indexing
    them; None when the points are flat or degenerate."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):
        return None
    keep = hull.vertices
    index = np.full(len(pts), -1, dtype=np.int64)
    index[keep] = np.arange(len(keep))
    return pts[keep], index[hull.simplices]


def _sphere_crossing(p: FloatArray, q: FloatArray, centre: FloatArray, radius: float) -> FloatArray:
    """The point where the segment from ``p`` (inside the sphere) to ``q`` (outside) crosses
    its surface."""
    d = q - p
    f = p - centre
    a, b, c = float(d @ d), 2.0 * float(f @ d), float(f @ f) - radius * radius
    t = (-b + np.sqrt(max(b * b - 4.0 * a * c, 0.0))) / (2.0 * a)
    return np.asarray(p + min(max(t, 0.0), 1.0) * d, dtype=float)


def clip_outside_sphere(
    points: FloatArray, triangles: NDArray[np.int64], centre: FloatArray, radius: float
) -> tuple[FloatArray, NDArray[np.int64]]:
    """The part of a triangulated surface outside a sphere, as points (n, 3) and edges (m, 2)
    for ``fit_capsules``: each triangle's vertices outside the sphere and the points where its
    edges cross the sphere's surface, joined in order round the triangle. A triangle's part
    outside the sphere lies in the convex hull of those points (the sphere cuts each face in a
    disc, whose boundary bulges away from the vertices inside it), so capsules holding them
    hold, with the sphere, the whole surface. Empty arrays when every vertex is inside."""
    p = np.asarray(points, dtype=float)
    inside = np.linalg.norm(p - centre, axis=1) <= radius
    out_pts: list[FloatArray] = []
    out_edges: list[tuple[int, int]] = []
    for tri in np.asarray(triangles, dtype=np.int64):
        ring: list[FloatArray] = []
        for k in range(3):
            i, j = int(tri[k]), int(tri[(k + 1) % 3])
            if not inside[i]:
                ring.append(p[i])
            if inside[i] != inside[j]:
                a, b = (p[i], p[j]) if inside[i] else (p[j], p[i])
                ring.append(_sphere_crossing(a, b, centre, radius))
        n0 = len(out_pts)
        out_pts += ring
        if len(ring) > 1:
            out_edges += [(n0 + k, n0 + (k + 1) % len(ring)) for k in range(len(ring))]
    if not out_pts:
        return np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    return np.array(out_pts), np.array(out_edges, dtype=np.int64).reshape(-1, 2)


def _shape_capsules(geometry: Any) -> list[tuple[FloatArray, FloatArray, float]]:
    """The enclosing capsules of a coal shape in its own frame (one, or slices of a flat one)."""
    kind = type(geometry).__name__
    if kind in ("Sphere", "Capsule", "Cylinder"):
        return [_shape_capsule(geometry)]
    pts = geometry_points(geometry)
    closed = _closed_surface(geometry, pts) if kind != "Box" else None
    if closed is not None:  # a closed mesh: covering its own faces covers it
        return fit_capsules(pts, _edges_of(closed))
    if kind != "Box" and len(pts) > 16:
        # A mesh: its convex hull holds it, and a terrain point inside the hull has the
        # hull's bottom face above it, so covering the hull's faces covers the mesh.
        from scipy.spatial import ConvexHull, QhullError

        try:
            hull = ConvexHull(pts)
        except (QhullError, ValueError):
            return fit_capsules(pts, _element_edges(geometry, pts))
        keep = hull.vertices
        index = np.full(len(pts), -1, dtype=np.int64)
        index[keep] = np.arange(len(keep))
        tri = index[hull.simplices]
        e = np.vstack((tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]))
        return fit_capsules(pts[keep], np.unique(np.sort(e, axis=1), axis=0))
    return fit_capsules(pts, _element_edges(geometry, pts))


@dataclass
class RobotCapsules:
    """A robot's capsules and their world positions for a q.

    Attributes:
        capsules: every ``Capsule``, legs first (in ``LEGS`` order), then the base.
        a_local, b_local: (n, 3) end points in their joints' frames; ``radius`` (n,);
        joint (n,) int; leg (n,) str array ("" for the base); part (n,) str array.
        notes: what was derived or skipped, one sentence each.
    """

    robot_name: str
    capsules: list[Capsule]
    notes: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        caps = self.capsules
        self.a_local = np.array([c.a for c in caps], dtype=float).reshape(-1, 3)
        self.b_local = np.array([c.b for c in caps], dtype=float).reshape(-1, 3)
        self.radius = np.array([c.radius for c in caps], dtype=float)
        self.joint = np.array([c.joint for c in caps], dtype=int)
        self.leg = np.array([c.leg for c in caps], dtype=object)
        self.part = np.array([c.part for c in caps], dtype=object)
        self.names = [c.name for c in caps]
        self.joints = np.unique(self.joint)
        self._slot = np.searchsorted(self.joints, self.joint)

    def __len__(self) -> int:
        return len(self.capsules)

    def select(self, legs: tuple[str, ...] | None = None, base: bool = True) -> NDArray[np.intp]:
        """Indices of the capsules of ``legs`` (all legs when None) and of the base."""
        wanted = LEGS if legs is None else tuple(legs)
        keep = np.isin(self.leg.astype(str), list(wanted))
        if base:
            keep |= self.part == "base"
        return np.flatnonzero(keep)

    def world(self, robot: Robot, q: FloatArray, data: Any = None) -> tuple[FloatArray, FloatArray]:
        """World end points (n, 3), (n, 3) of every capsule for ``q`` (Pinocchio forward
        kinematics into ``data``, a ``pinocchio.Data`` of ``robot.model``; the robot's own
        scratch data when None)."""
        import pinocchio as pin

        model = robot.model
        data = robot.data if data is None else data
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        rot = np.array([data.oMi[int(j)].rotation for j in self.joints])
        pos = np.array([data.oMi[int(j)].translation for j in self.joints])
        r, p = rot[self._slot], pos[self._slot]
        a = np.einsum("nij,nj->ni", r, self.a_local) + p
        b = np.einsum("nij,nj->ni", r, self.b_local) + p
        return a, b


def _part(robot: Robot, leg: str, joint: int, a: FloatArray, b: FloatArray, r: float) -> str:
    """The part of a leg capsule (module docstring)."""
    model = robot.model
    fid = robot.foot_frame_ids[leg]
    frame = model.frames[fid]
    chain = [int(model.getJointId(n)) for n in robot.leg_joint_names[leg]]
    if joint == int(frame.parentJoint):
        centre = np.asarray(frame.placement.act(robot.foot_offset[leg]), dtype=float)
        rf = robot.foot_radius[leg]
        mid = float(np.linalg.norm(0.5 * (a + b) - centre))
        if mid <= rf and r <= 1.5 * rf + 0.005 and float(np.linalg.norm(b - a)) <= 2 * rf:
            return "foot"
    k = chain.index(joint)
    if k == len(chain) - 1:
        return "shin"
    if k == len(chain) - 2:
        return "thigh"
    return "hip"


def _shortened(
    piece: tuple[FloatArray, FloatArray, float], points: FloatArray
) -> tuple[FloatArray, FloatArray, float]:
    """The shortest sub-segment of a capsule's axis that, with the same radius, still holds
    ``points`` (n, 3), all inside the capsule: it holds their convex hull too."""
    a, b, r = piece
    ab = b - a
    length = float(np.linalg.norm(ab))
    if length < 1e-12:
        return piece
    u = ab / length
    t = (points - a) @ u
    d2 = np.sum((points - a) ** 2, axis=1) - t * t
    reach = np.sqrt(np.maximum(r * r - d2, 0.0))
    t1 = min(float(np.max(t - reach)), length)
    t0 = max(float(np.min(t + reach)), 0.0)
    if t0 > t1:
        t0 = t1 = 0.5 * (t0 + t1)
    return a + t0 * u, a + t1 * u, r


def _clipped_at_foot(
    robot: Robot,
    leg: str,
    joint: int,
    go: Any,
    placed: list[tuple[FloatArray, FloatArray, float]],
) -> tuple[list[tuple[FloatArray, FloatArray, float]], list[str]] | None:
    """A lower-leg element carried by the foot's joint that reaches into the foot sphere, as
    capsules of its part outside the sphere (``clip_outside_sphere``) plus the foot sphere
    itself (part ``foot``): together they hold the element, and the capsule fitted to the
    whole element would reach past the foot sphere's bottom (a box or mesh ending inside the
    foot is enclosed by a capsule whose rounded end pokes out below it). None when the element
    is not on the foot's joint, is a sphere or capsule, or stays out of the foot sphere."""
    model = robot.model
    frame = model.frames[robot.foot_frame_ids[leg]]
    if joint != int(frame.parentJoint) or type(go.geometry).__name__ in ("Sphere", "Capsule"):
        return None
    centre = np.asarray(frame.placement.act(robot.foot_offset[leg]), dtype=float)
    rf = float(robot.foot_radius[leg])
    m = go.placement
    pts = np.asarray(geometry_points(go.geometry), dtype=float) @ np.asarray(m.rotation).T
    pts = pts + np.asarray(m.translation, dtype=float)
    if not np.any(np.linalg.norm(pts - centre, axis=1) < rf):
        return None
    closed = _closed_surface(go.geometry, pts)
    surface = (pts, closed) if closed is not None else _hull_surface(pts)
    if surface is None:
        return None
    outside, edges = clip_outside_sphere(surface[0], surface[1], centre, rf)
    if len(outside):
        # The least volume of a refit and, for a single capsule, the same one shortened.
        tries = [fit_capsules(outside, edges)]
        if len(placed) == 1:
            tries.append([_shortened(placed[0], outside)])
        best = min(tries, key=lambda ps: sum(_capsule_volume(*c) for c in ps))
    else:
        best = []
    if sum(_capsule_volume(*c) for c in best) >= sum(_capsule_volume(*c) for c in placed):
        return None
    parts = [_part(robot, leg, joint, a, b, r) for a, b, r in best]
    return [*best, (centre, centre.copy(), rf)], [*parts, "foot"]


def _chain_capsules(robot: Robot, leg: str) -> list[Capsule]:
    """Capsules along the leg's chain (joint origins to the foot sphere centre)."""
    model = robot.model
    chain = [int(model.getJointId(n)) for n in robot.leg_joint_names[leg]]
    frame = model.frames[robot.foot_frame_ids[leg]]
    tip = np.asarray(frame.placement.act(robot.foot_offset[leg]), dtype=float)
    out = []
    rf = float(robot.foot_radius[leg])
    for k, j in enumerate(chain):
        if k + 1 < len(chain):
            end = np.asarray(model.jointPlacements[chain[k + 1]].translation, dtype=float)
        else:
            end = tip
        part = "shin" if k == len(chain) - 1 else "thigh" if k == len(chain) - 2 else "hip"
        if float(np.linalg.norm(end)) < 1e-9:
            continue
        out.append(Capsule(f"{leg}_chain_{k}", leg, part, j, np.zeros(3), end, rf))
    return out


def _build(robot: Robot) -> RobotCapsules:
    import pinocchio as pin

    model = robot.model
    notes: list[str] = []
    try:
        gm = pin.buildGeomFromUrdf(
            model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
        )
        objects = list(gm.geometryObjects)
    except (RuntimeError, ValueError, OSError) as exc:
        notes.append(f"collision geometry not read ({exc}): capsules along the leg chains")
        objects = []
    leg_of: dict[int, str] = {}
    for leg in LEGS:
        for n in robot.leg_joint_names[leg]:
            leg_of[int(model.getJointId(n))] = leg
    per_leg: dict[str, list[Capsule]] = {leg: [] for leg in LEGS}
    base: list[Capsule] = []
    for go in objects:
        try:
            pieces = _shape_capsules(go.geometry)
        except TypeError as exc:
            notes.append(f"{go.name}: {exc}: skipped")
            continue
        m = go.placement
        joint = int(go.parentJoint)
        if joint not in leg_of and joint != 1:
            notes.append(f"{go.name}: on joint {model.names[joint]}, neither a leg nor the base")
            continue
        placed = [(np.asarray(m.act(a), dtype=float), np.asarray(m.act(b), dtype=float), r)
                  for a, b, r in pieces]  # fmt: skip
        if joint in leg_of:
            leg = leg_of[joint]
            parts = [_part(robot, leg, joint, a, b, r) for a, b, r in placed]
            if any(part != "foot" for part in parts):
                clipped = _clipped_at_foot(robot, leg, joint, go, placed)
                if clipped is not None:
                    placed, parts = clipped
            for (a_j, b_j, r), part in zip(placed, parts, strict=True):
                per_leg[leg].append(Capsule(str(go.name), leg, part, joint, a_j, b_j, r))
        else:
            for a_j, b_j, r in placed:
                base.append(Capsule(str(go.name), "", "base", joint, a_j, b_j, r))
    caps: list[Capsule] = []
    for leg in LEGS:
        mine = per_leg[leg]
        if not any(c.part != "foot" for c in mine):
            mine = mine + _chain_capsules(robot, leg)
            notes.append(f"leg {leg}: no collision geometry above the foot: capsules on its chain")
        caps += mine
    return RobotCapsules(robot.name, caps + base, notes)


_CACHE: weakref.WeakKeyDictionary[Robot, RobotCapsules] = weakref.WeakKeyDictionary()
_LOCK = threading.Lock()


def robot_capsules(robot: Robot) -> RobotCapsules:
    """The capsules of ``robot`` (built once per robot object: reading meshes takes up to
    a few tenths of a second)."""
    with _LOCK:
        found = _CACHE.get(robot)
    if found is None:
        found = _build(robot)
        with _LOCK:
            found = _CACHE.setdefault(robot, found)
    return found
