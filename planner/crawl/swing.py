"""Swing-foot trajectories with clearance over the terrain.

The trajectory is that of the centre of the foot sphere (radius ``r``, metres, world frame):
it starts at ``lift_off + r * n_lift`` and ends at ``touchdown + r * n_touch`` (the sphere resting
on the terrain at both ends). The foot first rises, moves horizontally near the top of its arc and
then descends, so it clears steps and stones between the two footholds. Every sample is checked:
the sphere's lowest point must stay at least ``clearance`` above the highest terrain point under
the sphere's footprint once the foot is clear of its footholds (and never below the terrain),
and the sphere must stay ``clearance`` away from every edge of the terrain (the upper corner of
a height jump: a stair nosing, a block's rim), the required distance ramping from zero straight
above the footholds (where the foot lifts off and lands, beside an edge as close as it stood) to
``clearance`` at ``radius + clearance / 2`` horizontally from them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.crawl.rim_swing import RIM, RIM_POINTS, rim_centers, rim_heights
from planner.crawl.state import PlanningFailure
from stability.errors import InputError

HeightFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

#: how much of the swing's phase, at each end, is spent before the horizontal move starts and
#: after it ends: tried in turn until an arc clears (later: more vertical lift-off and landing)
OVERLAPS = (0.2, 0.28, 0.35, 0.42)
VERTICAL = 0.42  #: the most vertical arc: up, across near the apex, down
#: an arc shape: an overlap of ``OVERLAPS``, or ``RIM`` (``rim_swing``: the path shaped to the
#: rims it crosses, tried first where the line between the footholds passes a terrain edge)
Shape = float | str


@dataclass(frozen=True)
class SwingTrajectory:
    """Samples of a swing: ``s`` in [0, 1] (phase), ``centers`` (n, 3) sphere centres,
    ``lowest`` (n, 3) lowest points of the sphere, ``apex`` top height (m), ``clearance`` (m)."""

    s: np.ndarray
    centers: np.ndarray
    lowest: np.ndarray
    apex: float
    clearance: float
    radius: float
    frame_index: np.ndarray  #: indices of the frame samples s = k / frame_samples in ``s``
    #: the same swing with another clearance (m) and arc shapes: ``swing.redo(0.08, (0.42,))``
    redo: Callable[..., SwingTrajectory] | None = field(default=None, compare=False, repr=False)
    overlap: Shape = OVERLAPS[0]  #: the arc shape used (see ``OVERLAPS``, ``Shape``)
    edges: int = 0  #: how many terrain edge corners lie near the path (``terrain_edges``)

    def raised(self, extra: float, vertical: bool = False) -> SwingTrajectory:
        """The same swing with ``extra`` metres more clearance (a higher apex); ``vertical``:
        lift off and land straight up and down (the horizontal move only near the apex), so a
        trailing shin clears the edges next to the footholds."""
        if self.redo is None:
            raise InputError("swing: this trajectory does not know how it was made")
        if vertical:
            return self.redo(self.clearance + extra, (VERTICAL,))
        shapes = (RIM, *OVERLAPS) if self.overlap == RIM else OVERLAPS
        return self.redo(self.clearance + extra, shapes)

    def rim_shaped(self) -> SwingTrajectory | None:
        """The same swing (clearance, timing) shaped to the rims it crosses (``rim_swing``:
        the lowest path over the terrain's edges, its top over the rim), for a leg that cannot
        follow the arc (a knee folded out of its limits by a foot lifted straight up behind
        its hip, a shin meeting the rim the foot lands past); ``None`` when this one is that
        shape, no terrain edge is near the path, or the shape does not clear the terrain."""
        if self.redo is None or self.overlap == RIM or not self.edges:
            return None
        try:
            return self.redo(self.clearance, (RIM,))
        except PlanningFailure:
            return None

    def retimed(self, frame_samples: int) -> SwingTrajectory:
        """The same arc (clearance and shape) with ``frame_samples`` frame intervals: a slower
        or faster swing along the same path (``PlanningFailure`` if a new check sample does
        not clear the terrain)."""
        if self.redo is None:
            raise InputError("swing: this trajectory does not know how it was made")
        return self.redo(self.clearance, (self.overlap,), frame_samples)


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (x * (6.0 * x - 15.0) + 10.0)  # C2 "smootherstep": zero vel and acc at ends


def footprint_max_height(
    height: HeightFn, xy: np.ndarray, radius: float, rings: int = 2, per_ring: int = 8
) -> np.ndarray:
    """Highest terrain point (m) within ``radius`` of each (n, 2) point (sampled on rings)."""
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    off = _disk_offsets(radius, rings, per_ring)
    pts = xy[:, None, :] + off[None, :, :]
    h = np.asarray(height(pts[..., 0].ravel(), pts[..., 1].ravel()), dtype=float)
    return h.reshape(pts.shape[:2]).max(axis=1)


def sphere_gap(
    height: HeightFn, centers: np.ndarray, radius: float, rings: int = 3, per_ring: int = 12
) -> np.ndarray:
    """Smallest vertical gap (m) between each sphere (centres (n, 3)) and the terrain under it:
    negative when the terrain pierces the sphere's lower surface (sampled on rings)."""
    c = np.atleast_2d(np.asarray(centers, dtype=float))
    off = _disk_offsets(radius, rings, per_ring)
    d2 = np.sum(off**2, axis=1)
    drop = np.sqrt(np.maximum(radius**2 - d2, 0.0))  # depth of the sphere's bottom surface
    pts = c[:, None, :2] + off[None, :, :]
    h = np.asarray(height(pts[..., 0].ravel(), pts[..., 1].ravel()), dtype=float)
    h = h.reshape(pts.shape[:2])
    return np.min(c[:, 2:3] - drop[None, :] - h, axis=1)


EDGE_SPACING = 0.004  #: m, grid spacing of the edge search around a swing path
EDGE_JUMP = 0.01  #: m, a height step between neighbouring grid points that makes an edge


def terrain_edges(
    height: HeightFn,
    path: np.ndarray,
    half_width: float,
    spacing: float = EDGE_SPACING,
    jump: float = EDGE_JUMP,
) -> np.ndarray:
    """Upper corners (m, 3) of the terrain's height jumps within ``half_width`` (m) of the
    horizontal polyline ``path`` (n, 2): on a grid of ``spacing`` over the path's bounding box,
    each pair of neighbours whose heights differ by more than ``jump`` gives the point halfway
    between them at the higher height (the nosing of a stair, the rim of a block)."""
    p = np.atleast_2d(np.asarray(path, dtype=float))
    lo = p.min(axis=0) - half_width
    hi = p.max(axis=0) + half_width
    nx = max(2, int(np.ceil((hi[0] - lo[0]) / spacing)) + 1)
    ny = max(2, int(np.ceil((hi[1] - lo[1]) / spacing)) + 1)
    xs = np.linspace(lo[0], hi[0], nx)
    ys = np.linspace(lo[1], hi[1], ny)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    h = np.asarray(height(gx.ravel(), gy.ravel()), dtype=float).reshape(gx.shape)
    out = []
    for axis in (0, 1):
        a = [slice(None), slice(None)]
        b = [slice(None), slice(None)]
        a[axis], b[axis] = slice(None, -1), slice(1, None)
        ha, hb = h[tuple(a)], h[tuple(b)]
        step = np.abs(hb - ha) > jump
        if not np.any(step):
            continue
        mx = 0.5 * (gx[tuple(a)] + gx[tuple(b)])[step]
        my = 0.5 * (gy[tuple(a)] + gy[tuple(b)])[step]
        out.append(np.column_stack((mx, my, np.maximum(ha, hb)[step])))
    if not out:
        return np.zeros((0, 3))
    pts = np.vstack(out)
    # Keep the corners near the path only.
    d = np.min(np.linalg.norm(pts[:, None, :2] - p[None, :, :], axis=2), axis=1)
    return np.asarray(pts[d <= half_width + spacing], dtype=float)


def edge_gap(centers: np.ndarray, radius: float, edges: np.ndarray) -> np.ndarray:
    """Distance (m) from each sphere (centres (n, 3)) to the nearest terrain edge corner,
    minus the radius; ``inf`` when there is no edge."""
    c = np.atleast_2d(np.asarray(centers, dtype=float))
    if len(edges) == 0:
        return np.full(len(c), np.inf)
    d = np.linalg.norm(c[:, None, :] - edges[None, :, :], axis=2)
    return np.asarray(d.min(axis=1) - radius, dtype=float)


def _disk_offsets(radius: float, rings: int, per_ring: int) -> np.ndarray:
    offsets = [np.zeros((1, 2))]
    for k in range(1, rings + 1):
        a = np.linspace(0.0, 2 * np.pi, per_ring, endpoint=False) + 0.5 * k
        offsets.append(radius * k / rings * np.column_stack((np.cos(a), np.sin(a))))
    return np.vstack(offsets)


def onto_plane(centers: np.ndarray, plane: tuple[np.ndarray, float]) -> np.ndarray:
    """``centers`` (n, 3) with every sample but the first and last moved onto the world plane
    ``nu . c = offset``: horizontally (along ``nu``'s horizontal part, heights kept), or along
    ``nu`` for a plane within 1e-6 of horizontal. A body rolled by ``phi`` tilts a sagittal
    leg's plane by ``phi``: a foot raised ``dz`` straight up would leave it by ``dz sin phi``."""
    nu = np.asarray(plane[0], dtype=float).reshape(3)
    nu = nu / np.linalg.norm(nu)
    off = float(plane[1]) / float(np.linalg.norm(plane[0]))
    horizontal = np.array([nu[0], nu[1], 0.0])
    along = horizontal if float(horizontal @ nu) > 1e-6 else nu
    out = np.array(centers, dtype=float)
    err = off - out[1:-1] @ nu
    out[1:-1] += (err / float(along @ nu))[:, None] * along[None, :]
    return out


def swing_trajectory(
    lift_off: np.ndarray,
    lift_normal: np.ndarray,
    touchdown: np.ndarray,
    touch_normal: np.ndarray,
    height: HeightFn,
    radius: float,
    clearance: float = 0.04,
    samples: int = 21,
    frame_samples: int | None = None,
    overlaps: tuple[Shape, ...] = OVERLAPS,
    plane: tuple[np.ndarray, float] | None = None,
) -> SwingTrajectory:
    """A swing of the foot sphere from ``lift_off`` to ``touchdown`` (contact points, metres).

    Args:
        lift_off, touchdown: contact points on the terrain (3,), world frame.
        lift_normal, touch_normal: unit terrain normals there.
        height: the terrain height function ``height(x, y)`` (vectorised).
        radius: foot sphere radius (m); 0 for a point foot.
        clearance: wanted gap (m) between the sphere and the highest terrain under its path.
        samples: number of evenly spaced check samples including both ends (>= 5).
        frame_samples: if given, the samples ``s = k / frame_samples`` (k = 0..frame_samples)
            are added (the plan's frames); ``frame_index`` locates them.
        overlaps: the arc shapes tried in turn (see ``OVERLAPS``), each in [0, 0.5), or
            ``RIM`` (``SwingTrajectory.rim_shaped``).
        plane: ``(nu, offset)``, the world plane ``nu . c = offset`` a planar leg's sphere
            centre ``c`` cannot leave (``CrawlKinematics.leg_plane``; both footholds' centres
            on it): every sample between them is moved onto it horizontally (its height kept),
            so the foot rises along the plane's steepest direction, not straight up.

    Raises:
        InputError: on bad arguments.
        PlanningFailure: when no arc of this family clears the terrain (the reason says where).
    """
    a = np.asarray(lift_off, dtype=float).reshape(3)
    b = np.asarray(touchdown, dtype=float).reshape(3)
    na = np.asarray(lift_normal, dtype=float).reshape(3)
    nb = np.asarray(touch_normal, dtype=float).reshape(3)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise InputError("swing: lift_off and touchdown must be finite points")
    if samples < 5:
        raise InputError(f"swing: samples must be >= 5, got {samples}")
    if clearance < 0 or radius < 0:
        raise InputError(f"swing: clearance and radius must be >= 0, got {clearance}, {radius}")
    ca = a + radius * na / np.linalg.norm(na)
    cb = b + radius * nb / np.linalg.norm(nb)
    s = np.linspace(0.0, 1.0, samples)
    if frame_samples is not None:
        if frame_samples < 1:
            raise InputError(f"swing: frame_samples must be >= 1, got {frame_samples}")
        s = np.unique(
            np.round(np.concatenate((s, np.arange(frame_samples + 1) / frame_samples)), 12)
        )
        frame_index = np.searchsorted(s, np.round(np.arange(frame_samples + 1) / frame_samples, 12))
    else:
        frame_index = np.arange(len(s))
    # Highest terrain under the straight horizontal path (with the sphere's footprint).
    path = a[:2] + np.linspace(0, 1, 25)[:, None] * (b[:2] - a[:2])
    top_terrain = float(footprint_max_height(height, path, radius + 0.01).max())
    apex = max(top_terrain, ca[2] - radius, cb[2] - radius) + clearance + radius
    edges = terrain_edges(height, path, radius + clearance + 0.01)
    last_err = ""

    def redo(
        new_clearance: float, shapes: tuple[Shape, ...], frames: int | None = frame_samples
    ) -> SwingTrajectory:
        return swing_trajectory(
            a, na, b, nb, height, radius, new_clearance, samples, frames, shapes, plane
        )

    if not overlaps or not all(o == RIM or (isinstance(o, float) and 0.0 <= o < 0.5)
                               for o in overlaps):  # fmt: skip
        raise InputError(f"swing: overlaps must be in [0, 0.5) or {RIM!r}, got {overlaps}")
    # Try arcs whose horizontal move starts later (more vertical lift-off) until one clears.
    for overlap in overlaps:
        if overlap == RIM:
            u = np.linspace(0.0, 1.0, RIM_POINTS)
            tops = footprint_max_height(height, ca[:2] + u[:, None] * (cb[:2] - ca[:2]), radius)
            need_z = rim_heights(ca, cb, u, tops, edges, radius, clearance)
            centers = rim_centers(ca, cb, s, u, need_z)
            shape_apex = float(centers[:, 2].max())
        else:
            assert isinstance(overlap, float)
            h = _smoothstep((s - overlap) / (1.0 - 2.0 * overlap))
            up = _smoothstep(s / 0.4)
            down = _smoothstep((s - 0.6) / 0.4)
            z = ca[2] + (apex - ca[2]) * up
            z = np.where(s > 0.5, apex + (cb[2] - apex) * down, z)
            xy = ca[:2] + h[:, None] * (cb[:2] - ca[:2])
            centers = np.column_stack((xy, z))
            shape_apex = float(apex)
        xy = centers[:, :2]
        if plane is not None:
            centers = onto_plane(centers, plane)
            xy = centers[:, :2]
        lowest = centers - np.array([0.0, 0.0, radius])
        gap = sphere_gap(height, centers, radius)
        # The gap may be small only while the foot is still over (or next to) its footholds.
        near_a = np.linalg.norm(xy - ca[:2], axis=1) <= radius + 0.01
        near_b = np.linalg.norm(xy - cb[:2], axis=1) <= radius + 0.01
        need = np.where(near_a | near_b, -1e-4, 0.5 * clearance)
        need[0] = need[-1] = -np.inf
        # Away from the edges by the clearance, ramping up from the footholds.
        # Straight above a foothold (lifting off, landing) the foot may pass beside an edge
        # as close as it stood; the need ramps up with the horizontal distance from it.
        d_end = np.minimum(np.linalg.norm(xy - ca[:2], axis=1), np.linalg.norm(xy - cb[:2], axis=1))
        need_edge = clearance * np.minimum(1.0, d_end / (radius + 0.5 * clearance + 1e-12))
        need_edge = np.maximum(need_edge - 1e-4, -1e-4)
        need_edge[0] = need_edge[-1] = -np.inf
        egap = edge_gap(centers, radius, edges)
        bad = np.flatnonzero((gap < need) | (egap < need_edge))
        if bad.size == 0:
            return SwingTrajectory(
                s,
                centers,
                lowest,
                shape_apex,
                float(clearance),
                radius,
                frame_index,
                redo,
                overlap,
                len(edges),
            )
        i = int(bad[0])
        if gap[i] < need[i]:
            last_err = (
                f"swing: the foot passes {gap[i]:.3f} m above the terrain at "
                f"({xy[i, 0]:.3f}, {xy[i, 1]:.3f}) (s={s[i]:.2f}), needs {need[i]:.3f} m"
            )
        else:
            last_err = (
                f"swing: the foot passes {egap[i]:.3f} m from a terrain edge at "
                f"({xy[i, 0]:.3f}, {xy[i, 1]:.3f}) (s={s[i]:.2f}), needs {need_edge[i]:.3f} m"
            )
    raise PlanningFailure(last_err)
