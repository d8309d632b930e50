"""Body routes: a polyline of body poses ``(x, y, yaw)`` the crawl follows (world frame, z up).

A route's length counts turning as distance: a segment from pose ``a`` to pose ``b`` is
``sqrt(|b_xy - a_xy|^2 + (turn_radius * (b_yaw - a_yaw))^2)`` metres long, so turning in place
has length (``turn_radius`` is about the distance of a foot from the body centre: the distance a
corner foot travels per radian of turn). Yaw is in radians, unwrapped along the route (each
segment turns by less than half a turn unless the poses say otherwise), and interpolated
linearly with the position. ``pose_at(s)`` is the pose at arc length ``s`` (m); ``project``
the arc length of the route point closest to a pose.

The crawl planner takes its foot targets from the route pose at the reference progress (plus
the nominal foot offsets turned by that pose's yaw); see ``planner.crawl.targets``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner.terrain import MAX_COORDINATE
from stability.errors import InputError
from stability.io import real_array

#: m per radian of turn when the caller does not say (the planner uses its robot's own)
DEFAULT_TURN_RADIUS = 0.2


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped into [-pi, pi)."""
    return float((a + math.pi) % (2.0 * math.pi) - math.pi)


@dataclass(frozen=True)
class Route:
    """A polyline of body poses (world frame): ``poses`` (N, 3) rows ``x, y, yaw`` (m, m, rad,
    yaw unwrapped), ``turn_radius`` (m per rad) and the cumulative arc length ``s`` (N,)."""

    poses: np.ndarray
    turn_radius: float
    s: np.ndarray

    # --- construction -------------------------------------------------------------------------
    @classmethod
    def from_poses(
        cls, poses: np.ndarray | Sequence[Sequence[float]], turn_radius: float = DEFAULT_TURN_RADIUS
    ) -> Route:
        """A route through ``poses`` ((N, 3) x, y, yaw; world frame, m and rad), N >= 1.

        Yaw is unwrapped (consecutive yaws differing by more than pi are taken the short way);
        repeated poses are dropped. Raises ``InputError`` for anything but finite rows of
        three numbers within ``MAX_COORDINATE``."""
        a = real_array(poses, "route.poses")
        if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1:
            raise InputError(
                f"route.poses: expected an (N, 3) array of x, y, yaw rows, got shape {a.shape}"
            )
        if np.any(np.abs(a[:, :2]) > MAX_COORDINATE):
            raise InputError(f"route.poses: a position is outside +-{MAX_COORDINATE:g} m")
        r = float(turn_radius)
        if not (math.isfinite(r) and r > 0):
            raise InputError(f"route.turn_radius: must be > 0 m, got {turn_radius!r}")
        a = a.astype(float).copy()
        a[:, 2] = np.unwrap(a[:, 2])
        keep = [0]
        for i in range(1, len(a)):
            if np.max(np.abs(a[i] - a[keep[-1]])) > 1e-12:
                keep.append(i)
        a = a[keep]
        return cls(a, r, _arc_lengths(a, r))

    @classmethod
    def straight(
        cls,
        start_pose: Sequence[float] | np.ndarray,
        goal_pose: Sequence[float] | np.ndarray,
        turn_radius: float = DEFAULT_TURN_RADIUS,
    ) -> Route:
        """The straight route from ``start_pose`` to ``goal_pose`` (x, y, yaw each; m, rad),
        the body turning the short way (by at most half a turn) while it walks: the least
        turning, so a short walk backwards or sideways stays one."""
        a = np.asarray(start_pose, dtype=float).reshape(3)
        b = np.asarray(goal_pose, dtype=float).reshape(3).copy()
        b[2] = a[2] + wrap_angle(b[2] - a[2])
        return cls.from_poses(np.vstack((a, b)), turn_radius)

    def with_turn_radius(self, turn_radius: float) -> Route:
        """The same poses, lengths measured with another ``turn_radius`` (m per rad)."""
        if abs(float(turn_radius) - self.turn_radius) < 1e-12:
            return self
        return Route.from_poses(self.poses, turn_radius)

    # --- queries ------------------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Arc length (m), turning counted as ``turn_radius`` metres per radian."""
        return float(self.s[-1])

    @property
    def start(self) -> np.ndarray:
        return self.poses[0].copy()

    @property
    def goal(self) -> np.ndarray:
        return self.poses[-1].copy()

    def _segment(self, s: float) -> tuple[int, float]:
        """Segment index and fraction along it of arc length ``s`` (clamped to the route)."""
        if len(self.poses) == 1:
            return 0, 0.0
        s = min(max(float(s), 0.0), self.length)
        i = int(np.searchsorted(self.s, s, side="right")) - 1
        i = min(max(i, 0), len(self.poses) - 2)
        ds = self.s[i + 1] - self.s[i]
        return i, (s - self.s[i]) / ds if ds > 0 else 0.0

    def pose_at(self, s: float) -> np.ndarray:
        """The pose (3,) x, y, yaw at arc length ``s`` (m; clamped to [0, length])."""
        if len(self.poses) == 1:
            return self.poses[0].copy()
        i, t = self._segment(s)
        return self.poses[i] + t * (self.poses[i + 1] - self.poses[i])

    def yaw_at(self, s: float) -> float:
        """Body yaw (rad, unwrapped) at arc length ``s``."""
        return float(self.pose_at(s)[2])

    def heading_at(self, s: float) -> np.ndarray:
        """The local heading: unit (2,) direction of the body's horizontal motion at ``s``
        (world frame); the body's x axis where the route only turns."""
        if len(self.poses) > 1:
            i, _ = self._segment(s)
            d = self.poses[i + 1, :2] - self.poses[i, :2]
            n = float(np.linalg.norm(d))
            if n > 1e-9:
                return d / n
        yaw = self.yaw_at(s)
        return np.array([math.cos(yaw), math.sin(yaw)])

    def project(self, pose: Sequence[float] | np.ndarray) -> float:
        """Arc length (m) of the route point closest to ``pose``: (x, y) by horizontal
        distance, (x, y, yaw) in the route's metric (yaw weighted by ``turn_radius``)."""
        p = np.asarray(pose, dtype=float).reshape(-1)
        if len(self.poses) == 1:
            return 0.0
        a, b = self.poses[:-1], self.poses[1:]
        q = np.zeros_like(a)
        q[:, :2] = p[:2]
        if p.size == 3:  # the yaw unwrapped to each segment's turn
            mid = 0.5 * (a[:, 2] + b[:, 2])
            q[:, 2] = mid + (p[2] - mid + math.pi) % (2.0 * math.pi) - math.pi
        w = np.array([1.0, 1.0, self.turn_radius if p.size == 3 else 0.0])
        a, b, q = a * w, b * w, q * w
        d = b - a
        dd = np.sum(d * d, axis=1)
        t = np.where(dd > 0, np.sum((q - a) * d, axis=1) / np.where(dd > 0, dd, 1.0), 0.0)
        t = np.clip(t, 0.0, 1.0)
        dist = np.linalg.norm(a + t[:, None] * d - q, axis=1)
        k = int(np.argmin(dist))
        return float(self.s[k] + t[k] * (self.s[k + 1] - self.s[k]))

    def to_list(self) -> list[list[float]]:
        """The poses as JSON-ready rows ``[x, y, yaw]`` (m, m, rad)."""
        return [[float(v) for v in row] for row in self.poses]


def _arc_lengths(poses: np.ndarray, turn_radius: float) -> np.ndarray:
    d = np.diff(poses, axis=0)
    seg = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (turn_radius * d[:, 2]) ** 2)
    return np.concatenate(([0.0], np.cumsum(seg)))


def walk_route(
    start: np.ndarray,
    goal: np.ndarray,
    route: Route | None,
    turn_radius: float,
) -> Route:
    """The route a walk from ``start`` to ``goal`` follows (each (2,) x, y or (3,) x, y, yaw;
    m, rad, world frame).

    Without ``route``: the straight route; a missing yaw faces the goal (the start's yaw when
    the goal is where the robot stands, else 0). With ``route``: its poses, measured with
    ``turn_radius``, with the start and goal poses added at its ends where they differ from
    its first and last poses (a missing start or goal yaw takes the route's)."""
    s = np.asarray(start, dtype=float).reshape(-1)
    g = np.asarray(goal, dtype=float).reshape(-1)
    if route is None:
        d = g[:2] - s[:2]
        if float(np.linalg.norm(d)) > 1e-9:
            face = math.atan2(d[1], d[0])
        else:
            face = float(s[2]) if s.size == 3 else 0.0
        sy = float(s[2]) if s.size == 3 else face
        gy = float(g[2]) if g.size == 3 else face
        return Route.straight((s[0], s[1], sy), (g[0], g[1], gy), turn_radius)
    poses = [row for row in route.poses]
    sy = float(s[2]) if s.size == 3 else float(poses[0][2])
    gy = float(g[2]) if g.size == 3 else float(poses[-1][2])
    first = np.array([s[0], s[1], sy])
    last = np.array([g[0], g[1], gy])
    if _differs(first, poses[0]):
        poses.insert(0, first)
    if _differs(last, poses[-1]):
        poses.append(last)
    return Route.from_poses(np.array(poses), turn_radius)


def _differs(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.linalg.norm(a[:2] - b[:2]) > 1e-3 or abs(wrap_angle(float(a[2] - b[2]))) > 1e-3)


__all__ = ["DEFAULT_TURN_RADIUS", "Route", "walk_route", "wrap_angle"]


def parse_pose(v: Sequence[float] | np.ndarray | None, what: str) -> np.ndarray:
    """``(x, y)`` or ``(x, y, yaw)`` (m, m, rad) as an array, checked."""
    if v is None:
        raise InputError(f"{what}: expected x, y or x, y, yaw (m, rad), got None")
    try:
        a = real_array(v, what).reshape(-1)
    except InputError as exc:
        raise InputError(f"{exc}; expected x, y or x, y, yaw (m, rad)") from None
    if a.shape not in ((2,), (3,)):
        raise InputError(f"{what}: expected x, y or x, y, yaw (m, rad), got {a.size} numbers")
    if np.any(np.abs(a[:2]) > MAX_COORDINATE):
        raise InputError(
            f"{what}: {a.tolist()} is outside the coordinate range +-{MAX_COORDINATE:g} m"
        )
    if a.size == 3 and abs(a[2]) > 1e3:
        raise InputError(f"{what}: yaw {a[2]!r} rad is not an angle")
    return a


def checked_route(route: Route | None) -> Route | None:
    """``route`` if it is a ``Route`` or None; anything else is an ``InputError``."""
    if route is not None and not isinstance(route, Route):
        raise InputError(f"route: expected a planner.crawl.route.Route, got {type(route).__name__}")
    return route
