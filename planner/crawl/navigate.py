"""Plan a walk to a goal pose over a body route: route search, then the crawl along it, and
re-routing when steps get stuck.

World frame, z up, metres, yaws in radians from +x. ``plan_route`` searches a body route
(``planner.crawl.route_search.find_route``, the robot's standing footprint from
``robot_footprint``) from the start pose to the goal pose, then plans the crawl along it
(``CrawlPlanner.plan(start, goal, route=...)``). When a step gets stuck mid-walk (a
``PlanningFailure`` after some steps), the walk continues from where it stopped (the state
rebuilt from the last frame, ``CrawlPlanner.state_from``) over a new route that keeps the robot
out of a disc around the stuck spot (``find_route(..., grid=previous.grid, avoid=[(x, y, r)])``),
at most ``max_reroutes`` times. When no route exists, the plan fails at once with the
``RouteNotFound`` reason naming the blocked region (no frames).

A robot whose legs have no abduction joint (``CrawlKinematics.planar``, solo8) can neither
turn nor move sideways with its feet down (docs/planner.md, "Sagittal legs"): it walks the
straight line it faces along (forwards or backwards), searched only to name what blocks it,
never re-routed; a goal off that line, a goal yaw off its heading or a straight line that only
a detour avoids fails at once with a reason starting "no route its legs allow".

The plan's ``extra["route"]`` holds the route poses followed (the last one when re-routed),
``extra["routes"]`` every route searched, ``extra["stats"]["route_seconds"]`` (CPU) and
``extra["stats"]["reroutes"]``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.crawl.backtrack import WorkBudget
from planner.crawl.options import CrawlOptions
from planner.crawl.planner import POSITION_TOL, YAW_TOL, CrawlPlanner
from planner.crawl.route import Route, wrap_angle
from planner.crawl.route_blockage import RouteNotFound
from planner.crawl.route_search import RouteOptions, RouteResult, find_route, robot_footprint
from planner.crawl.state import PlanningFailure
from planner.plan import Plan
from planner.terrain import Terrain
from planner.terrain.traversability import TraversabilityGrid, traversability_grid
from robots import LEGS, Robot
from stability.errors import InputError
from stability.io import integer, real, real_array

PointLike = Sequence[float] | np.ndarray


@dataclass(frozen=True)
class NavigateOptions:
    """How ``plan_route`` routes and re-routes (m).

    Attributes:
        route: the route search's options (``RouteOptions``).
        footprint_margin: margin (m) added around the standing feet for the route footprint
            (``robot_footprint``).
        max_reroutes: how many times a stuck walk is re-routed before it gives up.
        avoid_radius: radius (m) of the disc around the stuck spot that a new route avoids;
            ``None``: the planner's stride.
    """

    route: RouteOptions = field(default_factory=RouteOptions)
    footprint_margin: float = 0.03
    max_reroutes: int = 3
    avoid_radius: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.route, RouteOptions):
            raise InputError(f"route: expected a RouteOptions, got {type(self.route).__name__}")
        real(self.footprint_margin, "footprint_margin", nonnegative=True)
        integer(self.max_reroutes, "max_reroutes", minimum=0)
        if self.avoid_radius is not None:
            real(self.avoid_radius, "avoid_radius", positive=True)


def _pose(v: PointLike, what: str) -> np.ndarray:
    a = real_array(v, what).reshape(-1)
    if a.shape not in ((2,), (3,)):
        raise InputError(f"{what}: expected x, y or x, y, yaw (m, rad), got {a.size} numbers")
    return a


def start_yaw(start: np.ndarray, goal: np.ndarray) -> float:
    """The start yaw (rad): the start's own, else facing the goal (0 when they coincide)."""
    if start.size == 3:
        return float(start[2])
    d = goal[:2] - start[:2]
    return math.atan2(float(d[1]), float(d[0])) if float(np.hypot(*d)) > 1e-9 else 0.0


def plan_route(
    robot: Robot,
    terrain: Terrain,
    start: PointLike,
    goal: PointLike,
    options: CrawlOptions | None = None,
    route_options: NavigateOptions | None = None,
) -> Plan:
    """A crawl of ``robot`` over ``terrain`` from ``start`` to ``goal`` (each ``(x, y)`` or
    ``(x, y, yaw)``; m, m, rad; world frame) along a searched body route; see the module
    docstring. ``options``: the crawl planner's; ``route_options``: ``NavigateOptions``. Never
    raises for a terrain that cannot be crossed: the plan then has ``status="failed"`` and a
    short reason (the ``RouteNotFound`` reason when there is no route). ``InputError`` for bad
    arguments."""
    return Navigator(robot, terrain, options, route_options).plan(start, goal)


class Navigator:
    """Route search plus crawl planning for one robot on one terrain (see ``plan_route``)."""

    def __init__(
        self,
        robot: Robot,
        terrain: Terrain,
        options: CrawlOptions | None = None,
        route_options: NavigateOptions | None = None,
    ) -> None:
        self.planner = CrawlPlanner(robot, terrain, options)
        self.robot, self.terrain = robot, terrain
        self.nav = route_options or NavigateOptions()
        if not isinstance(self.nav, NavigateOptions):
            raise InputError(
                f"route_options: expected a NavigateOptions, got {type(self.nav).__name__}"
            )
        self.footprint = robot_footprint(robot, self.nav.footprint_margin)

    def route(
        self,
        start_pose: np.ndarray,
        goal: np.ndarray,
        grid: TraversabilityGrid | None = None,
        avoid: Sequence[Sequence[float]] = (),
    ) -> RouteResult:
        """The body route from ``start_pose`` (x, y, yaw) to ``goal`` (x, y[, yaw]); raises
        ``RouteNotFound``."""
        return find_route(
            self.terrain, start_pose, goal, self.footprint, self.nav.route, grid=grid, avoid=avoid
        )

    def plan(self, start: PointLike, goal: PointLike) -> Plan:
        """The whole walk (see ``plan_route``)."""
        t0 = time.perf_counter()
        budget = WorkBudget.of(self.planner.options)  # one for the walk and its re-routes
        s, g = _pose(start, "start"), _pose(goal, "goal")
        s3 = np.array([s[0], s[1], start_yaw(s, g)])
        if self.planner.kin.planar:
            why = off_axis(s3, g)
            if why:
                return self._no_route(s, g, self._sagittal(why), t0)
            res: RouteResult | None = None
            if not straight_is_clear(self.robot, self.terrain, s3, g, self.nav):
                try:
                    res = self.route(s3, g)
                except RouteNotFound as exc:
                    return self._no_route(s, g, exc, t0)
                why = route_off_axis(res.poses, s3)
                if why:
                    return self._no_route(s, g, self._sagittal(why, res.seconds), t0)
            if res is None:
                res = self._straight(s3, g)
        else:
            try:
                res = self.route(s3, g)
            except RouteNotFound as exc:
                return self._no_route(s, g, exc, t0)
        routes = [res]
        plan = self.planner.plan(s, g, route=self._as_route(res), budget=budget)
        avoid: list[tuple[float, float, float]] = []
        while self._stuck(plan) and len(routes) <= self.nav.max_reroutes:
            spot = self._stuck_spot(plan)
            try:
                state = self.planner.state_from(plan.frames[-1].q, LEGS, g)
                here = np.array([*state.start, self.planner.base_yaw(state)])
                res, spot = self._reroute(here, g, res.grid, avoid, spot)
                avoid.append(spot)
            except PlanningFailure as exc:  # RouteNotFound included
                plan.reason = f"{plan.reason}; re-route around ({spot[0]:.2f}, {spot[1]:.2f}): "
                plan.reason += exc.reason
                break
            routes.append(res)
            more = self.planner.plan(state, g, route=self._as_route(res), budget=budget)
            plan = _joined(plan, more)
        self._record(plan, routes, avoid, t0)
        return plan

    def _reroute(
        self,
        here: np.ndarray,
        goal: np.ndarray,
        grid: TraversabilityGrid,
        avoid: list[tuple[float, float, float]],
        spot: tuple[float, float, float],
    ) -> tuple[RouteResult, tuple[float, float, float]]:
        """A route from ``here`` avoiding ``avoid`` and the disc ``spot``; the disc halved
        when the robot, standing next to it, finds no free pose to start from. Raises
        ``RouteNotFound`` (the full disc's) when neither works."""
        x, y, r = spot
        try:
            return self.route(here, goal, grid=grid, avoid=[*avoid, spot]), spot
        except RouteNotFound as exc:
            half = (x, y, 0.5 * r)
            try:
                return self.route(here, goal, grid=grid, avoid=[*avoid, half]), half
            except RouteNotFound:
                raise exc from None

    def _sagittal(self, why: str, seconds: float = 0.0) -> RouteNotFound:
        """The failure of a robot whose legs have no abduction joint (``CrawlKinematics.planar``)
        asked for a turn or a sideways move: with three or four feet down its body can neither
        yaw nor move sideways (docs/planner.md, "Sagittal legs"), so a crawl keeps its heading
        and its line."""
        reason = (
            f"no route its legs allow: {self.robot.name}'s legs have no abduction joint, so "
            f"with its feet down its body can neither turn nor move sideways; {why}"
        )
        return RouteNotFound(reason, None, "sagittal legs", None, seconds)

    def _straight(self, s3: np.ndarray, g: np.ndarray) -> RouteResult:
        """The straight route from ``s3`` to ``g`` at the start's heading (no search)."""
        t0 = time.process_time()
        g3 = np.array([g[0], g[1], s3[2]])
        grid = traversability_grid(
            self.terrain, _area(s3, g3, self.footprint), self.nav.route.traversability
        )
        poses = np.vstack((s3, g3))
        length = float(np.hypot(*(g3[:2] - s3[:2])))
        return RouteResult(poses, length, length, grid, time.process_time() - t0,
                           self.footprint, self.nav.route)  # fmt: skip

    def _as_route(self, res: RouteResult) -> Route:
        return Route.from_poses(res.poses, turn_radius=self.planner.turn_radius)

    def _stuck(self, plan: Plan) -> bool:
        """A walk that failed at a step after it had made some (not at its first step, where
        the robot has not moved, not at the start, not for ``max_steps``, not when the work
        budget has run out)."""
        return (
            plan.status != "reached"
            and not plan.extra.get("budget", {}).get("exhausted")
            and not self.planner.kin.planar  # its one line: a route around would turn
            and bool(plan.steps)
            and "failures" in plan.extra
            and len(plan.steps) < self.planner.options.max_steps
        )

    def _stuck_spot(self, plan: Plan) -> tuple[float, float, float]:
        """The disc (x, y, r) (m) a new route avoids: around the footholds the stuck step
        tried (the one closest to passing first), else ahead of the body along its route."""
        r = self.nav.avoid_radius or self.planner.stride
        failures = plan.extra.get("failures", [])
        tried = [f for f in failures if f.get("foothold") is not None]
        if tried:
            best = min(tried, key=lambda f: f["shortfall"] if f["shortfall"] is not None else 1e9)
            x, y = best["foothold"]
            return float(x), float(y), float(r)
        q = plan.frames[-1].q
        route = Route.from_poses(plan.extra["route"], self.planner.turn_radius)
        ahead = route.pose_at(route.project(q[:2]) + self.planner.stride)
        return float(ahead[0]), float(ahead[1]), float(r)

    def _no_route(self, s: np.ndarray, g: np.ndarray, exc: RouteNotFound, t0: float) -> Plan:
        p = self.planner
        plan = Plan(self.robot.source, self.terrain.spec, p.margin, p.options.dt, s[:2], g[:2],
                    "failed", exc.reason, start_yaw=float(s[2]) if s.size == 3 else None,
                    goal_yaw=float(g[2]) if g.size == 3 else None,
                    payload=self.robot.payload)  # fmt: skip
        plan.extra["no_route"] = {"region": exc.region, "cause": exc.cause}
        plan.extra["stats"] = {
            "seconds": time.perf_counter() - t0,
            "route_seconds": exc.seconds,
            "reroutes": 0,
        }
        return plan

    def _record(self, plan: Plan, routes: list[RouteResult], avoid: list[Any], t0: float) -> None:
        plan.extra["route"] = routes[-1].poses.tolist()
        plan.extra["routes"] = [r.poses.tolist() for r in routes]
        if avoid:
            plan.extra["avoided"] = [list(a) for a in avoid]
        stats = plan.extra.setdefault("stats", {})
        stats["route_seconds"] = float(sum(r.seconds for r in routes))
        stats["route_length"] = float(routes[0].length)
        stats["reroutes"] = len(routes) - 1
        stats["seconds"] = time.perf_counter() - t0
        times = [st.seconds for st in plan.steps]
        stats["step_seconds_median"] = float(np.median(times)) if times else None


def off_axis(start: np.ndarray, goal: np.ndarray) -> str:
    """Why a robot that can neither turn nor move sideways cannot walk from ``start`` (x, y,
    yaw) to ``goal`` (x, y[, yaw]) (m, rad): the goal off its line by more than
    ``POSITION_TOL``, or a goal yaw more than ``YAW_TOL`` from its heading; "" when it can."""
    heading = np.array([math.cos(start[2]), math.sin(start[2])])
    d = goal[:2] - start[:2]
    side = abs(float(heading[0] * d[1] - heading[1] * d[0]))
    out = []
    if side > POSITION_TOL:
        out.append(f"the goal is {side:.3f} m off the line it faces along")
    if goal.size == 3:
        turn = abs(wrap_angle(float(goal[2]) - float(start[2])))
        if turn > YAW_TOL:
            out.append(f"the goal pose is turned {math.degrees(turn):.0f} deg from its heading")
    return " and ".join(out)


def route_off_axis(poses: np.ndarray, start: np.ndarray) -> str:
    """Why a searched route (N, 3) is not one a robot that keeps its heading and its line can
    follow from ``start`` (x, y, yaw); "" when it is."""
    heading = np.array([math.cos(start[2]), math.sin(start[2])])
    d = poses[:, :2] - start[:2]
    side = float(np.max(np.abs(heading[0] * d[:, 1] - heading[1] * d[:, 0])))
    turn = float(np.max(np.abs([wrap_angle(float(y) - float(start[2])) for y in poses[:, 2]])))
    if side <= POSITION_TOL and turn <= YAW_TOL:
        return ""
    return (
        f"the straight line is blocked and the route around it goes {side:.2f} m sideways and "
        f"turns {math.degrees(turn):.0f} deg"
    )


def _area(
    s3: np.ndarray, g3: np.ndarray, footprint: tuple[float, float]
) -> tuple[float, float, float, float]:
    """The xy box (m) around a straight walk, padded by the footprint's diagonal."""
    pad = math.hypot(*footprint)
    return (min(s3[0], g3[0]) - pad, max(s3[0], g3[0]) + pad,
            min(s3[1], g3[1]) - pad, max(s3[1], g3[1]) + pad)  # fmt: skip


def straight_is_clear(
    robot: Robot,
    terrain: Terrain,
    start: PointLike,
    goal: PointLike,
    route_options: NavigateOptions | None = None,
) -> bool:
    """Whether the straight walk from ``start`` to ``goal`` (x, y[, yaw]; m, rad) needs no
    route: the terrain has no blocks, keep-outs or unknown cells near it, and every cell of the
    traversability grid within the footprint's half diagonal (plus the route margin) of the
    straight segment is not blocked and holds the friction cones (edges, which the feet step
    over, are allowed; conservative: any yaw along the walk)."""
    nav = route_options or NavigateOptions()
    if terrain.blocks or terrain.keepouts:
        return False
    s, g = _pose(start, "start")[:2], _pose(goal, "goal")[:2]
    fl, fw = robot_footprint(robot, nav.footprint_margin)
    reach = 0.5 * math.hypot(fl, fw) + nav.route.margin
    pad = reach + 2 * nav.route.traversability.cell
    area = (min(s[0], g[0]) - pad, max(s[0], g[0]) + pad,
            min(s[1], g[1]) - pad, max(s[1], g[1]) + pad)  # fmt: skip
    grid = traversability_grid(terrain, area, nav.route.traversability)
    if bool(np.any(grid.unknown)):
        return False
    x, y = np.meshgrid(grid.xs, grid.ys)
    d = g - s
    n2 = float(d @ d)
    t = np.clip(((x - s[0]) * d[0] + (y - s[1]) * d[1]) / n2, 0.0, 1.0) if n2 > 0 else 0.0
    near = np.hypot(x - s[0] - t * d[0], y - s[1] - t * d[1]) <= reach
    bad = grid.blocked | ~grid.friction_ok  # edges (stairs, stones) are stepped over
    return not bool(np.any(bad & near))


def _joined(first: Plan, more: Plan) -> Plan:
    """``first`` followed by ``more`` (which starts where ``first`` stopped): its frames
    shifted in time, its steps, its status, reason and stats."""
    t_end = first.frames[-1].t + first.dt if first.frames else 0.0
    for f in more.frames:
        f.t += t_end
    first.frames += more.frames
    first.steps += more.steps
    first.status, first.reason = more.status, more.reason
    first.goal_yaw = more.goal_yaw
    first.extra.pop("failures", None)
    before = first.extra.get("backtracks", {"count": 0, "undone": []})
    for key, value in more.extra.items():
        if key not in ("route", "planner"):
            first.extra[key] = value
    if "backtracks" in more.extra:  # the steps undone over the whole walk
        after = more.extra["backtracks"]
        first.extra["backtracks"] = {
            "count": before["count"] + after["count"],
            "undone": before["undone"] + after["undone"],
            "jumps": before.get("jumps", []) + after.get("jumps", []),
        }
        first.extra.setdefault("stats", {})["backtracks"] = first.extra["backtracks"]["count"]
    return first


__all__ = [
    "NavigateOptions",
    "Navigator",
    "off_axis",
    "plan_route",
    "route_off_axis",
    "start_yaw",
    "straight_is_clear",
]
