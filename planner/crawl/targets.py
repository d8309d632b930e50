"""Nominal foot targets along a body route, and the nominal body pose over a stance.

The robot's nominal stance is its standing configuration's: each foot's offset from the base in
the body frame (``NominalStance.offsets``), the feet plane ``body_height`` below the base. For a
body pose ``(x, y, yaw)`` over the terrain the nominal feet are those offsets turned by the
pose's rotation (yaw about the normal of the plane fitted to the terrain under the feet), so the
base stands over ``(x, y)`` on slopes too. The foot target of a step is the nominal foot of the
route pose at the reference progress (a quarter stride further per step, capped at the route's
end), the direction in which that foot moves along the route is its local heading (the
foothold search measures progress along it, the leg order ranks by it), and a step is never
longer than one stride along it. World frame, metres, radians.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from planner.crawl.footholds import FootholdOptions, search_footholds
from planner.crawl.kinematics import CrawlKinematics, StepReach
from planner.crawl.route import Route
from planner.crawl.state import CrawlState
from planner.terrain import Terrain
from robots import LEGS
from stability import Contact
from stability.geometry import contains, convex_hull

LAG_TOL = 0.01  #: m a foot may lag its target along its heading and be done
SIDE_TOL = 0.03  #: m a foot may sit beside its target and be done (during the walk)
FINAL_TOL = 0.01  #: m from its final target a foot is done when the goal has a yaw
#: m from its final target a foot is done when the goal has no yaw: the final stand then moves
#: the base onto the goal within the 4-foot safe set (``start.standing_pose_at``)
GOAL_FOOT_TOL = 0.05
MAX_TILT = math.radians(35.0)  #: rad, steepest ground plane the nominal stance follows
GOAL_CHOICES = 10  #: footholds per leg the goal stance chooses among
GOAL_SPACING = 0.02  #: m between two footholds of one leg the goal stance chooses among
GOAL_RADIUS = 0.3  #: leg lengths: how far from its nominal spot a goal foothold may lie
#: weight of the feet centre's offset from the nominal centre against the feet's own offsets
#: (squared metres both): above 4 (the sum of four squared offsets is at least four times the
#: squared mean) the stance balances its offsets rather than moving each foot the least
GOAL_CENTRE_WEIGHT = 16.0
RIM_SPACING = 0.01  #: m between the terrain samples the rim search compares
#: m of height between two samples ``RIM_SPACING`` apart that makes a rim (steeper than 63 deg)
RIM_JUMP = 0.02
#: strides: the farthest a foot left below a rim steps onto the tread above it (``tread_along``)
TREAD_REACH = 1.5
#: leg lengths: the lowest riser a foot's target is moved onto the tread above for (lower
#: ones, up to 0.14 L on the benchmark's stairs, the one-stride walk climbs as it is)
TREAD_RISE = 0.2
RIM_LIFT_CAP = 0.15  #: leg lengths: the most the nominal body rises over the rims under it
#: leg lengths: the highest nominal body over the feet plane the rim lift leads to (a leg
#: stretched further leaves no reach for the swing and the next step: anymal stands at 0.85,
#: solo12 at 0.72, a1 at 0.66)
RIM_BODY_CAP = 0.82


def rot2(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def plane_normal(points: np.ndarray) -> np.ndarray:
    """Unit upward normal of the least-squares plane z = a x + b y + c through (n, 3) points."""
    a = np.column_stack((points[:, 0], points[:, 1], np.ones(len(points))))
    coef, *_ = np.linalg.lstsq(a, points[:, 2], rcond=None)
    n = np.array([-coef[0], -coef[1], 1.0])
    return n / np.linalg.norm(n)


def stance_rotation(yaw: float, normal: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose z axis is ``normal`` and whose x axis points along ``yaw``
    (projected on the plane)."""
    # Plain floats, in numpy's order of operations (``x - (x @ n) n``, ``x / |x|``, ``n x x``):
    # the same bits as the array version (tests/planner/crawl/test_ranking.py), a tenth of it.
    n0, n1, n2 = (float(v) for v in np.asarray(normal, dtype=float).reshape(3))
    c, s = math.cos(yaw), math.sin(yaw)
    d = c * n0 + s * n1 + 0.0 * n2
    x0, x1, x2 = c - d * n0, s - d * n1, 0.0 - d * n2
    length = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if not length > 0.0:  # yaw along a horizontal normal: numpy's answer (not a number)
        return stance_rotation_numpy(yaw, normal)
    x0, x1, x2 = x0 / length, x1 / length, x2 / length
    return np.array(
        [[x0, n1 * x2 - n2 * x1, n0], [x1, n2 * x0 - n0 * x2, n1], [x2, n0 * x1 - n1 * x0, n2]]
    )


def stance_rotation_numpy(yaw: float, normal: np.ndarray) -> np.ndarray:
    """``stance_rotation`` with numpy arrays (the reference it is tested against)."""
    n = np.asarray(normal, dtype=float)
    x = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x = x - (x @ n) * n
    x /= np.linalg.norm(x)
    return np.column_stack((x, np.cross(n, x), n))


class NominalStance:
    """The robot's nominal stance: foot offsets from the base (body frame) and body height."""

    def __init__(
        self,
        kin: CrawlKinematics,
        body_height: float | None = None,
        terrain: Terrain | None = None,
        rim_lift: float = 0.0,
    ) -> None:
        self.kin = kin
        #: the terrain whose rims under the stance raise the nominal base (``rim_height``)
        self.terrain = terrain
        #: share of the highest rim's height above the feet plane the nominal base rises by
        self.rim_lift = float(rim_lift)
        self._rims: dict[tuple, float] = {}
        q0 = kin.q_standing
        feet0 = kin.robot.contact_points(q0)
        base0, rot0 = kin.base(q0)
        local = {leg: rot0.T @ (feet0[leg] - base0) for leg in LEGS}
        #: leg -> body-frame xy offset (2,) of the foot's contact point from the base (m)
        self.offsets = {leg: local[leg][:2].copy() for leg in LEGS}
        self.mean_offset = np.mean([self.offsets[leg] for leg in LEGS], axis=0)
        self.body_height = (
            float(body_height)
            if body_height is not None
            else float(-np.mean([local[leg][2] for leg in LEGS]))
        )
        #: m per radian: how far a foot travels when the body turns (mean foot distance)
        self.turn_radius = float(
            np.mean([np.linalg.norm(self.offsets[leg] - self.mean_offset) for leg in LEGS])
        )
        self._cache: dict[tuple, dict[str, np.ndarray]] = {}

    def local(self, leg: str) -> np.ndarray:
        """Body-frame offset (3,) of ``leg``'s contact point from the base."""
        o = self.offsets[leg]
        return np.array([o[0], o[1], -self.body_height])

    def feet_for_pose(self, pose: np.ndarray, terrain: Terrain) -> dict[str, np.ndarray]:
        """Nominal contact-point xy (2,) of every foot with the base over ``pose`` (x, y, yaw)."""
        key = (id(terrain), *(round(float(v), 10) for v in pose))
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        r = rot2(yaw)
        xy0 = np.array([[x, y] + r @ self.offsets[leg] for leg in LEGS])
        z = np.asarray(terrain.height(xy0[:, 0], xy0[:, 1]), dtype=float).reshape(-1)
        rot = stance_rotation(yaw, self.ground_normal(xy0, z))
        out = {leg: np.array([x, y]) + (rot @ self.local(leg))[:2] for leg in LEGS}
        if len(self._cache) > 4096:
            self._cache.clear()
        self._cache[key] = out
        return out

    def ground_normal(self, xy: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Normal of the plane through the terrain under the nominal feet ((4, 2) xy, (4,)
        heights), leaving out a foot over a gap or a step far from the others (more than half
        the body height from their median); vertical when fewer than three are left, and
        tilted at most ``MAX_TILT``."""
        good = np.abs(z - float(np.median(z))) < 0.5 * self.body_height
        if int(good.sum()) < 3:
            return np.array([0.0, 0.0, 1.0])
        n = plane_normal(np.column_stack((xy[good], z[good])))
        if n[2] < math.cos(MAX_TILT):
            h = n[:2] / np.linalg.norm(n[:2]) * math.sin(MAX_TILT)
            n = np.array([h[0], h[1], math.cos(MAX_TILT)])
        return n

    def flat_feet(self, pose: np.ndarray) -> dict[str, np.ndarray]:
        """Nominal feet xy of ``pose`` on level ground (the offsets turned by its yaw)."""
        r = rot2(float(pose[2]))
        return {leg: np.asarray(pose[:2], dtype=float) + r @ self.offsets[leg] for leg in LEGS}

    def stance_yaw(self, feet_xy: Mapping[str, np.ndarray]) -> float:
        """Yaw (rad) of the rotation that best maps the nominal offsets onto ``feet_xy`` (the
        least-squares fit in the plane): the body yaw the stance implies."""
        p = np.array([np.asarray(feet_xy[leg], dtype=float)[:2] for leg in LEGS])
        o = np.array([self.offsets[leg] for leg in LEGS])
        p = p - p.mean(axis=0)
        o = o - o.mean(axis=0)
        h = o.T @ p
        return math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])

    def rotation(self, contacts: Mapping[str, Contact], yaw: float | None = None) -> np.ndarray:
        """Nominal base rotation over ``contacts``: roll and pitch of the feet plane, yaw of the
        stance (or ``yaw``)."""
        pts = np.array([contacts[leg].position for leg in LEGS])
        if yaw is None:
            yaw = self.stance_yaw({leg: contacts[leg].position for leg in LEGS})
        return stance_rotation(yaw, plane_normal(pts))

    def base(self, contacts: Mapping[str, Contact], rot: np.ndarray) -> np.ndarray:
        """Nominal base position (3,) over ``contacts`` with rotation ``rot``: the point whose
        nominal feet have the contacts' centroid."""
        pts = np.array([contacts[leg].position for leg in LEGS])
        height = self.body_height + self.rim_lift_of(pts, rot[:, 2])
        mean_local = np.array([self.mean_offset[0], self.mean_offset[1], -height])
        return pts.mean(axis=0) - rot @ mean_local

    def lift_cap(self) -> float:
        """The most (m) the nominal base may rise over its ``body_height``: ``RIM_LIFT_CAP`` leg
        lengths, and no higher than a body ``RIM_BODY_CAP`` leg lengths over the feet plane."""
        leg = self.kin.leg_length
        return min(RIM_LIFT_CAP * leg, max(0.0, RIM_BODY_CAP * leg - self.body_height))

    def rim_lift_of(self, feet: np.ndarray, normal: np.ndarray) -> float:
        """How much (m, along ``normal``) the nominal base rises over the feet ``feet`` (4, 3):
        ``rim_lift`` times the height of the highest rim between the feet above their plane
        (``rim_height``), at most ``RIM_LIFT_CAP`` leg lengths and at most up to a body
        ``RIM_BODY_CAP`` leg lengths over the plane. On stairs the feet stand on
        treads and the plane through them runs below the nosings by up to a rise: the legs
        (shins, knees) and the swings meet those nosings unless the body rises over them.
        Zero on flat ground, slopes and smooth rough ground (no rim)."""
        if self.terrain is None or self.rim_lift <= 0.0:
            return 0.0
        key = (id(self.terrain), *np.round(feet, 6).ravel(), *np.round(normal, 6))
        hit = self._rims.get(key)
        if hit is None:
            rim = rim_height(self.terrain, feet, normal)
            hit = min(self.rim_lift * rim, self.lift_cap())
            if len(self._rims) > 4096:
                self._rims.clear()
            self._rims[key] = hit
        return hit


def rim_height(terrain: Terrain, feet: np.ndarray, normal: np.ndarray) -> float:
    """Height (m, along the unit ``normal``) of the highest rim inside the feet's polygon
    (``feet`` (k, 3), world) above their plane (the plane through their centroid normal to
    ``normal``); 0 when no rim rises above it. A rim is the upper side of a height jump: two
    terrain samples ``RIM_SPACING`` apart (along x or y) differing by more than ``RIM_JUMP``;
    unknown (NaN) samples are left out."""
    pts = np.asarray(feet, dtype=float)
    xy = pts[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    nx = max(2, math.ceil((hi[0] - lo[0]) / RIM_SPACING) + 1)
    ny = max(2, math.ceil((hi[1] - lo[1]) / RIM_SPACING) + 1)
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], nx), np.linspace(lo[1], hi[1], ny),
                         indexing="ij")  # fmt: skip
    h = np.asarray(terrain.height(gx.ravel(), gy.ravel()), dtype=float).reshape(gx.shape)
    corners = []
    for a, b in (
        ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
        ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
    ):
        ha, hb = h[a], h[b]
        with np.errstate(invalid="ignore"):
            jump = np.abs(hb - ha) > RIM_JUMP
        if np.any(jump):  # the higher sample of each pair: the rim's upper corner
            top = ha >= hb
            cx = np.where(top, gx[a], gx[b])[jump]
            cy = np.where(top, gy[a], gy[b])[jump]
            corners.append(np.column_stack((cx, cy, np.maximum(ha, hb)[jump])))
    if not corners:
        return 0.0
    c = np.vstack(corners)
    hull = convex_hull(xy)
    if len(hull) >= 3:
        c = c[contains(hull, c[:, :2], tol=RIM_SPACING)]
    if not len(c):
        return 0.0
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    return max(0.0, float(np.max((c - pts.mean(axis=0)) @ n)))


class RouteTargets:
    """Foot targets of a walk along a route, per step (``stride``: m per gait cycle)."""

    def __init__(
        self,
        nominal: NominalStance,
        terrain: Terrain,
        stride: float,
        foothold: FootholdOptions | None = None,
    ) -> None:
        self.nominal = nominal
        self.terrain = terrain
        self.stride = stride
        self.foothold = foothold or FootholdOptions()
        self._cache: dict[tuple[int, float], tuple[Route, dict, dict]] = {}
        self._goal: dict[int, tuple[Route, dict[str, np.ndarray]]] = {}
        #: route id -> (route, xy (2,) m): how far the goal stance is moved off the goal pose
        self._goal_shift: dict[int, tuple[Route, np.ndarray]] = {}
        #: targets onto the next tread for a foot left below a rim (``tread_along``)
        self.tread_targets = True

    def _edge_radius(self, leg: str) -> float:
        r = self.foothold.edge_radius
        return self.nominal.kin.radius[leg] + 0.012 if r is None else r

    def reference(self, state: CrawlState) -> float:
        """The reference progress (m of route) of the next step."""
        route = _route(state)
        return min(state.progress0 + 0.25 * self.stride * (state.step_index + 1), route.length)

    def feet_at(self, route: Route, s: float) -> dict[str, np.ndarray]:
        """Foot targets xy (2,) at arc length ``s``: the nominal feet of the route pose, the
        goal stance (``goal_feet``) at the route's end."""
        if s >= route.length:
            return self.goal_feet(route)
        return self.nominal.feet_for_pose(route.pose_at(s), self.terrain)

    def goal_feet(self, route: Route) -> dict[str, np.ndarray]:
        """The feet xy (2,) the walk ends on: the nominal feet of the goal pose where each is
        a valid foothold; else (stairs, stones) valid footholds near them chosen together, so
        that their centre stays near the nominal centre (``goal_stance``)."""
        hit = self._goal.get(id(route))
        if hit is not None and hit[0] is route:
            return hit[1]
        pose = self.goal_stance_pose(route)
        feet = self.nominal.feet_for_pose(pose, self.terrain)
        if not self.nominal.kin.planar:  # a planar leg's footholds lie on its plane
            feet = goal_stance(self.nominal, self.terrain, pose, feet, self.foothold)
        if len(self._goal) > 64:
            self._goal.clear()
        self._goal[id(route)] = (route, feet)
        return feet

    def goal_stance_pose(self, route: Route) -> np.ndarray:
        """The body pose (x, y, yaw) the goal stance is placed around: the route's goal,
        moved by ``shift_goal_stance``."""
        pose = np.array(route.goal, dtype=float)
        moved = self._goal_shift.get(id(route))
        if moved is not None and moved[0] is route:
            pose[:2] += moved[1]
        return pose

    def shift_goal_stance(self, route: Route, xy: np.ndarray) -> None:
        """Move the goal stance of ``route`` by ``xy`` (2,) m more (world frame): where the
        4-foot safe set lies to one side of the feet (a cross slope with slippery feet
        downhill), feet placed around the goal pose keep the base off the goal."""
        moved = self._goal_shift.get(id(route))
        total = np.asarray(xy, dtype=float) + (moved[1] if moved and moved[0] is route else 0.0)
        self._goal_shift[id(route)] = (route, total)
        self._goal.pop(id(route), None)
        self._cache.clear()

    def directions(self, route: Route, ref: float) -> dict[str, np.ndarray]:
        """Unit (2,) direction in which each foot's nominal position moves along the route
        near ``ref`` (the route's heading where they do not move)."""
        d_s = 0.25 * self.stride
        lo, hi = max(0.0, ref - d_s), ref
        if hi - lo < 1e-9:
            hi = min(route.length, lo + d_s)
        a = self.nominal.flat_feet(route.pose_at(lo))
        b = self.nominal.flat_feet(route.pose_at(hi))
        out = {}
        for leg in LEGS:
            d = b[leg] - a[leg]
            n = float(np.linalg.norm(d))
            out[leg] = d / n if n > 1e-6 else route.heading_at(ref)
        return out

    def targets(self, state: CrawlState) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """Nominal touchdown xy of each leg at this step and its local heading (unit (2,))."""
        route = _route(state)
        ref = self.reference(state)
        key = (id(route), ref)
        hit = self._cache.get(key)
        if hit is None or hit[0] is not route:
            hit = (route, self.feet_at(route, ref), self.directions(route, ref))
            if len(self._cache) > 1024:
                self._cache.clear()
            self._cache[key] = hit
        _, nominal, heads = hit
        out = {}
        for leg in LEGS:
            foot = state.contacts[leg].position[:2]
            h = heads[leg]
            delta = nominal[leg] - foot
            along = float(delta @ h)
            target = nominal[leg]
            if along > self.stride:  # never step farther than one stride
                a = self.stride
                if self.tread_targets:  # ... unless that leaves the foot below a rim
                    z = float(state.contacts[leg].position[2])
                    a = tread_along(self.terrain, foot, z, h, along, self.stride,
                                    self._edge_radius(leg),
                                    TREAD_RISE * self.nominal.kin.leg_length)  # fmt: skip
                target = foot + delta - (along - a) * h
            out[leg] = target
        return out, heads

    def lags(self, state: CrawlState) -> dict[str, float]:
        """Legs that still have progress to make: leg -> metres it lags behind its target along
        its local heading."""
        t, heads = self.targets(state)
        final = self.reference(state) >= _route(state).length
        tol = FINAL_TOL if state.goal_yaw is not None else GOAL_FOOT_TOL
        out = {}
        for leg in LEGS:
            delta = t[leg] - state.contacts[leg].position[:2]
            h = heads[leg]
            lag = float(delta @ h)
            side = abs(float(delta @ np.array([-h[1], h[0]])))
            settled = state.settled.get(leg)
            if settled is not None and same_target(settled, t[leg]):
                continue  # no foothold nearer this target than where the foot already is
            if final and float(np.linalg.norm(delta)) > tol:
                out[leg] = max(lag, float(np.linalg.norm(delta)))
            elif lag > LAG_TOL or side > SIDE_TOL:
                out[leg] = lag
        return out

    def body_direction(self, state: CrawlState) -> np.ndarray | None:
        """Unit (2,) direction of the body's horizontal motion along the route at the next
        step, in the body frame; ``None`` where the route mostly turns (or ends)."""
        route = _route(state)
        ref = self.reference(state)
        lo = max(0.0, ref - 0.25 * self.stride)
        a, b = route.pose_at(lo), route.pose_at(min(route.length, lo + 0.5 * self.stride))
        d = b[:2] - a[:2]
        turn = abs(b[2] - a[2]) * self.nominal.turn_radius
        n = float(np.linalg.norm(d))
        if n < 1e-6 or n < turn:
            return None
        return rot2(-float(a[2])) @ (d / n)


def tread_along(
    terrain: Terrain,
    foot: np.ndarray,
    z: float,
    h: np.ndarray,
    along: float,
    stride: float,
    edge_r: float,
    min_rise: float = RIM_JUMP,
) -> float:
    """How far (m, along the unit heading ``h``) a foot at ``foot`` (xy, height ``z``) steps
    towards a nominal target ``along`` m ahead (more than one ``stride``): one stride, unless
    a rim rising above the foot (a jump of more than ``RIM_JUMP`` between samples
    ``RIM_SPACING`` apart, its top ``RIM_JUMP`` above ``z``, the first such rim at least
    ``min_rise`` m above ``z``) lies on the way and one stride
    ends short of its tread's usable part (``edge_r`` past the rim): then onto that tread, at
    the nominal target if it lies on the tread, else at the tread's middle, at most
    ``TREAD_REACH`` strides. A foot held one stride at a time before a riser keeps its shin on
    the rim and lets the body walk away from it (docs/planner.md, the staircase map)."""
    reach = TREAD_REACH * stride
    # (a stride past the reach: the far rim of a tread that starts within it)
    s = np.arange(0.0, min(along, reach + stride) + edge_r + 2.5 * RIM_SPACING, RIM_SPACING)
    xy = np.asarray(foot, dtype=float)[:2] + s[:, None] * np.asarray(h, dtype=float)[None, :2]
    zs = np.asarray(terrain.height(xy[:, 0], xy[:, 1]), dtype=float)
    with np.errstate(invalid="ignore"):
        rise = (np.diff(zs) > RIM_JUMP) & (zs[1:] > z + RIM_JUMP)
    k = np.flatnonzero(rise)
    if not len(k) or zs[k[0] + 1] - z < min_rise:
        return stride  # no rim on the way, or the first one too low to matter
    rim = 0.5 * (s[k[0]] + s[k[0] + 1])
    lo = rim + edge_r
    if stride >= lo or lo > reach or along < lo:
        return stride  # the stride crosses the rim already, or the tread is out of reach
    tread = zs[k[0] + 1 :]
    with np.errstate(invalid="ignore"):
        beyond = np.flatnonzero((np.abs(tread - tread[0]) > RIM_JUMP) | np.isnan(tread))
    # (no rim beyond within the samples: the tread reaches past the nominal target or the reach)
    hi = (s[k[0] + 1 + beyond[0]] - RIM_SPACING if len(beyond) else s[-1]) - edge_r
    if hi < lo:
        return stride  # a tread too narrow for the foot
    return float(min(along if along <= hi else 0.5 * (lo + hi), reach, max(lo, hi)))


def goal_stance(
    nominal: NominalStance,
    terrain: Terrain,
    pose: np.ndarray,
    feet: Mapping[str, np.ndarray],
    options: FootholdOptions,
) -> dict[str, np.ndarray]:
    """The final stance for the body at ``pose`` (x, y, yaw) whose nominal feet xy are
    ``feet``: ``feet`` itself when every nominal spot is a valid foothold; else, per leg, up to
    ``GOAL_CHOICES`` valid footholds within reach (the foothold search's rules, the body at
    ``pose`` over the terrain), ``GOAL_SPACING`` apart, and of all their combinations the one
    minimising the feet's squared offsets from their nominal spots plus ``GOAL_CENTRE_WEIGHT``
    times the squared offset of their centre (m^2). Moving each foot to its nearest valid spot
    alone can shift the centre by as much as the offsets (two feet pushed the same way across
    a stone field's gaps); the goal is judged at the centre. A leg with no valid spot keeps its
    nominal one (its step then fails with the search's reason)."""
    kin = nominal.kin
    xy = np.array([feet[leg] for leg in LEGS], dtype=float)
    z = np.asarray(terrain.height(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1)
    good = np.isfinite(z)
    if not good.any():
        return dict(feet)
    normal = nominal.ground_normal(np.where(good[:, None], xy, xy[good][0]),
                                   np.where(good, z, float(np.median(z[good]))))  # fmt: skip
    rot = stance_rotation(float(pose[2]), normal)
    base = np.array([pose[0], pose[1], float(np.median(z[good]))]) + nominal.body_height * normal
    heading = np.array([math.cos(float(pose[2])), math.sin(float(pose[2]))])
    # The nominal spot alone, tested on the search's own lattice step: its gap test looks
    # from one step to a leg length away and its roughness a few steps around (a 1 m
    # step saw neither: a 12 cm gap's floor passed as a foothold).
    single = dataclasses.replace(options, search_radius=0.0)
    wide = dataclasses.replace(
        options, search_radius=GOAL_RADIUS * kin.leg_length, rerank=max(options.rerank, 100)
    )
    choices = []
    moved = False
    for leg in LEGS:
        hip = base + rot @ kin.hip[leg]
        lo, hi = kin.reach[leg]
        reach = StepReach(hip, kin.radius[leg], lo * 1.15, hi * 0.88)
        here = np.asarray(feet[leg], dtype=float)
        args = (terrain, here, heading, kin.radius[leg], kin.leg_length, reach)
        if search_footholds(*args, single).candidates:
            choices.append([here])
            continue
        found = [fh.position[:2] for fh in search_footholds(*args, wide).candidates]
        found.sort(key=lambda p: float(np.linalg.norm(p - here)))
        kept: list[np.ndarray] = []
        for p in found:
            if all(float(np.linalg.norm(p - k)) >= GOAL_SPACING for k in kept):
                kept.append(np.array(p, dtype=float))
            if len(kept) >= GOAL_CHOICES:
                break
        choices.append(kept or [here])
        moved = True
    if not moved:
        return dict(feet)
    offs = [np.asarray(c) - xy[i] for i, c in enumerate(choices)]
    grids = np.meshgrid(*[np.arange(len(o)) for o in offs], indexing="ij")
    idx = [g.ravel() for g in grids]
    d = np.stack([offs[i][idx[i]] for i in range(len(LEGS))])  # (4, combos, 2)
    cost = np.sum(d**2, axis=(0, 2)) + GOAL_CENTRE_WEIGHT * np.sum(d.mean(axis=0) ** 2, axis=1)
    best = int(np.argmin(cost))
    return {leg: xy[i] + d[i, best] for i, leg in enumerate(LEGS)}


def same_target(settled: tuple[float, float], target: np.ndarray) -> bool:
    """``np.allclose(settled, target, atol=1e-9)`` (its default ``rtol`` 1e-5) on two
    2-vectors, in plain floats."""
    t0, t1 = float(target[0]), float(target[1])
    return abs(settled[0] - t0) <= 1e-9 + 1e-5 * abs(t0) and abs(
        settled[1] - t1
    ) <= 1e-9 + 1e-5 * abs(t1)


def _route(state: CrawlState) -> Route:
    assert state.route is not None, "CrawlState.route is set by the planner"
    return state.route
