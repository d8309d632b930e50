"""The crawl planner's actuation-aware region (``CrawlOptions(region_method="actuation")``).

The region of a three-foot stance under the legs' torque limits depends on the configuration
q (the legs' Jacobians and own-weight torques, ``planner.actuation``), and q depends on where
the planner puts the body: the region moves with the body, nearly as far as the body moves
(solo12 + 3 kg on a 20 degree slope: about 1 m/m forward). A region computed at one pose and
used at another misleads: the CoM chases it. The planner handles it in two stages:

1. per stance (cached, for choosing legs and footholds; ``ActuationModel.posture``): a
   torque-aware body pose and the inscribed-pyramid region (``edges`` sides) cut by the region
   under the torque limits **at that pose**. The pose starts from the nominal one over the
   three feet, turned ``LEVEL`` of the way from the feet's plane to level (legs nearer the
   vertical carry the weight with less hip torque), and the base is moved up to ``SEARCH``
   times by the offset of its CoM from the centre of its own region; the pose whose CoM is
   deepest in its own region is kept;
2. per step (``ActuationModel.solve``): the step's body pose is pulled towards that pose and
   solved; the region under the torque limits **at the lift-off pose** is computed and the
   lift-off CoM and every swing sample's CoM must have the margin in it, else the body is
   moved by its CoM's offset from that region's centre and the step solved again with that
   region (at most ``ROUNDS`` solves; then the step fails: "torque limits").

During a swing the stance legs do not move, so the lift-off, mid-swing and touchdown
configurations (and every swing frame) have the same torque limits: those at the lift-off
pose, which stage 2 checks exactly (with the polyhedral region: inscribed pyramids, so
conservative). The body-shift frames (four feet down) are covered at their two ends only
(docs/planner.md, "Actuation-aware regions"). World frame, metres, newtons.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner.actuation import actuation_contacts
from planner.crawl.body_pose import halfplanes
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.regions import PlanningRegion, summarise
from planner.crawl.state import CrawlState, Failure, PlanningFailure
from planner.crawl.step import Stepper, solve_step
from planner.crawl.swing import SwingTrajectory
from planner.crawl.targets import plane_normal, stance_rotation
from planner.plan import Step
from stability import Contact, FeasibleRegion, feasible_region
from stability.geometry import convex_hull, polygon_area

__all__ = ["LEVEL", "ROUNDS", "SEARCH", "ActuationModel", "Posture", "clip_convex"]

IK_TOL = 1e-3  #: m: a configuration whose feet miss their contacts by more is skipped
ROUNDS = 4  #: solves of a step whose lift-off pose the torque limits do not hold
SEARCH = 3  #: poses tried per stance for its torque-aware pose (``ActuationModel.posture``)
#: share of the way from the feet plane's tilt to level the nominal base is turned: legs nearer
#: the vertical carry the weight with less hip torque (solo12 + 3 kg on 20 deg: see docs)
LEVEL = 0.5
MARGIN_SLACK = 1e-4  #: m: the step's QP keeps 2e-4 m to spare; the checks allow this much less


def clip_convex(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection (M, 2) of two convex CCW polygons (Sutherland-Hodgman); (0, 2) if empty."""
    out = np.asarray(a, dtype=float).reshape(-1, 2)
    bv = np.asarray(b, dtype=float).reshape(-1, 2)
    if len(out) < 3 or len(bv) < 3:
        return np.zeros((0, 2))
    for i in range(len(bv)):
        p0, p1 = bv[i], bv[(i + 1) % len(bv)]
        edge = p1 - p0
        side = edge[0] * (out[:, 1] - p0[1]) - edge[1] * (out[:, 0] - p0[0])  # >= 0: inside
        pts: list[np.ndarray] = []
        n = len(out)
        for j in range(n):
            cur, nxt = out[j], out[(j + 1) % n]
            sc, sn = side[j], side[(j + 1) % n]
            if sc >= 0:
                pts.append(cur)
            if (sc >= 0) != (sn >= 0):
                t = sc / (sc - sn)
                pts.append(cur + t * (nxt - cur))
        if len(pts) < 3:
            return np.zeros((0, 2))
        out = np.array(pts)
    return convex_hull(out)


@dataclass
class Posture:
    """A stance's torque-aware body pose and the region under the torque limits there.

    Attributes:
        q: the configuration (the stance feet on their contacts by IK).
        p, rot: its base position (3,) and rotation (3, 3), world frame.
        region: the inscribed-pyramid region cut by the region under the torque limits at
            ``q`` (CCW polygon, world xy, m).
        margin: the CoM of ``q``'s signed distance (m) to ``region`` (``-inf`` if empty).
    """

    q: np.ndarray
    p: np.ndarray
    rot: np.ndarray
    region: FeasibleRegion
    margin: float


class ActuationModel:
    """The robot's torque limits for the planner's regions (see the module docstring).

    Attributes:
        kin: the planner's ``CrawlKinematics`` (its robot carries any payload).
        body_height: the nominal base height over the feet plane (m).
        offsets: leg -> body-frame xy offset (2,) of the foot's contact point from the base.
        effort_scale: multiplies every torque limit (1: the documented limits).
        level: share (0..1) of the way from the feet plane's tilt to level that the nominal
            base is turned (``LEVEL``).
        seconds, count: wall time (s) spent on regions under torque limits, and how many.
    """

    def __init__(
        self,
        kin: CrawlKinematics,
        offsets: dict[str, np.ndarray],
        body_height: float,
        effort_scale: float = 1.0,
        level: float = LEVEL,
    ) -> None:
        self.kin = kin
        self.offsets = offsets
        self.body_height = float(body_height)
        self.effort_scale = float(effort_scale)
        self.level = float(level)
        self.seconds = 0.0
        self.count = 0
        self._postures: dict[tuple, Posture | None] = {}
        self._frictional: dict[tuple, FeasibleRegion] = {}

    # --- poses ----------------------------------------------------------------------------------
    def nominal_pose(self, contacts: Sequence[Contact]) -> tuple[np.ndarray, np.ndarray]:
        """The nominal base pose over the stance ``contacts`` (named by leg): the yaw fitted to
        the feet, the base turned ``level`` of the way from the feet's plane to level, at
        ``body_height`` over the feet's centroid along its own z axis."""
        legs = [c.name for c in contacts]
        pts = np.array([c.position for c in contacts])
        o = np.array([self.offsets[leg] for leg in legs])
        po, oo = pts[:, :2] - pts[:, :2].mean(axis=0), o - o.mean(axis=0)
        h = oo.T @ po
        yaw = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
        n = (1.0 - self.level) * plane_normal(pts) + self.level * np.array([0.0, 0.0, 1.0])
        rot = stance_rotation(yaw, n / np.linalg.norm(n))
        local = np.array([o.mean(axis=0)[0], o.mean(axis=0)[1], -self.body_height])
        return pts.mean(axis=0) - rot @ local, rot

    def nominal_q(self, contacts: Sequence[Contact]) -> np.ndarray | None:
        """The robot at ``nominal_pose`` with the stance feet on their contacts by IK (the
        other leg at its standing angles); ``None`` when the legs cannot reach."""
        p, rot = self.nominal_pose(contacts)
        return self._solve(contacts, p, rot)

    def _solve(
        self, contacts: Sequence[Contact], p: np.ndarray, rot: np.ndarray
    ) -> np.ndarray | None:
        kin = self.kin
        q = kin.with_base(kin.q_standing, p, rot)
        targets = {c.name: c.position + kin.radius[c.name] * c.normal for c in contacts}
        sol = kin.solve_feet(q, targets)
        if max(sol.errors.values()) > IK_TOL or kin.joint_excess(sol.q) > 1e-6:
            return None
        return sol.q

    # --- regions --------------------------------------------------------------------------------
    def limited(self, q: np.ndarray, contacts: Sequence[Contact]) -> list[Contact]:
        """``contacts`` with their legs' torque polytopes at ``q`` as force limits."""
        return actuation_contacts(self.kin.robot, q, contacts, effort_scale=self.effort_scale)

    def frictional(self, contacts: Sequence[Contact], edges: int) -> FeasibleRegion:
        """The inscribed-pyramid region of ``contacts`` (cached per stance)."""
        key = (_key(contacts), edges)
        hit = self._frictional.get(key)
        if hit is None:
            hit = feasible_region(contacts, "polyhedral", edges=edges)
            self._frictional[key] = hit
        return hit

    def region_at(
        self,
        q: np.ndarray,
        contacts: Sequence[Contact],
        edges: int,
        within: np.ndarray,
        what: str,
    ) -> FeasibleRegion:
        """The polygon ``within`` (CCW) intersected with the region of ``contacts`` under the
        torque limits at ``q``."""
        t0 = time.perf_counter()
        mass = float(self.kin.robot.mass)
        reg = feasible_region(self.limited(q, contacts), "polyhedral", edges=edges, mass=mass)
        self.seconds += time.perf_counter() - t0
        self.count += 1
        v = clip_convex(within, reg.vertices)
        if len(v) < 3 or polygon_area(v) <= 0:
            return FeasibleRegion(np.zeros((0, 2)), f"actuation: torque limits {what} (empty)")
        return FeasibleRegion(v, f"actuation (polyhedral, torque limits {what})", edges=edges)

    def posture(self, contacts: Sequence[Contact], edges: int) -> Posture | None:
        """The stance's torque-aware pose (cached per stance): from ``nominal_pose``, the base
        moved ``SEARCH`` times by the offset of its CoM from the centre of the region under
        the torque limits at the pose reached (the region moves with the body: the legs'
        Jacobians change), keeping the pose whose CoM is deepest in its own region. ``None``
        when the legs cannot reach the stance or the frictional region is empty."""
        key = (_key(contacts), edges)
        if key in self._postures:
            return self._postures[key]
        fr = self.frictional(contacts, edges)
        best: Posture | None = None
        if not fr.is_empty and len(fr.vertices) >= 3:
            p0, rot = self.nominal_pose(contacts)
            shift = np.zeros(3)
            for _ in range(SEARCH):
                p = p0 + shift
                q = self._solve(contacts, p, rot)
                if q is None:
                    break
                reg = self.region_at(q, contacts, edges, fr.vertices, "at the stance's pose")
                com = self.kin.com(q)[:2]
                m = float(reg.margin(com)) if not reg.is_empty else -math.inf
                if best is None or m > best.margin:
                    best = Posture(q, p, rot, reg, m)
                if reg.is_empty:
                    break
                centre = summarise(reg, 0.0).centre
                if float(np.linalg.norm(centre - com)) < 1e-3:
                    break
                shift[:2] += centre - com
        self._postures[key] = best
        return best

    def region(self, contacts: Sequence[Contact], edges: int, margin: float) -> FeasibleRegion:
        """The actuation-aware region of ``contacts`` at the stance's torque-aware pose
        (``posture``): the planner's region for choosing legs and footholds, refined per step
        (``solve``)."""
        fr = self.frictional(contacts, edges)
        if fr.is_empty or len(fr.vertices) < 3:
            return fr
        post = self.posture(contacts, edges)
        if post is None:
            return FeasibleRegion(np.zeros((0, 2)), "actuation: the legs cannot reach the stance")
        return post.region

    # --- steps ----------------------------------------------------------------------------------
    def solve(
        self,
        planner: Stepper,
        state: CrawlState,
        leg: str,
        reg: PlanningRegion,
        args: tuple[Contact, SwingTrajectory, np.ndarray, np.ndarray],
    ) -> Step:
        """The step lifting ``leg`` (``solve_step`` with ``args``: touchdown, swing, nominal
        base position and rotation) whose lift-off and every swing CoM is the planner's margin
        (m) inside the region under the torque limits at its lift-off pose (the stance legs do
        not move during the swing: the lift-off, mid-swing and touchdown configurations have
        the same limits). The body pose is pulled towards the stance's torque-aware pose
        (``posture``); a pose that misses is moved by its CoM's offset from the centre of the
        region at that pose, and the step solved again with that region, at most ``ROUNDS``
        times. ``PlanningFailure`` when no round holds."""
        margin, edges = planner.margin, planner.options.polyhedral_edges
        touchdown, swing, p_nom, rot_nom = args
        stance = [c for x, c in state.contacts.items() if x != leg]
        post = self.posture(stance, edges)
        if post is not None:
            p_nom, rot_nom = post.p, post.rot
        fr = self.frictional(stance, edges)
        worst = -math.inf
        for _ in range(ROUNDS):
            planes = halfplanes(reg.region.vertices, margin)
            step = solve_step(planner, state, leg, reg, planes, touchdown, swing, p_nom, rot_nom)
            assert step.q_lift_off is not None and step.swing_coms is not None
            at = self.region_at(step.q_lift_off, stance, edges, fr.vertices, "at lift-off")
            com = self.kin.com(step.q_lift_off)[:2]
            coms = np.vstack((com[None, :], step.swing_coms[:, :2]))
            worst = float(np.min(at.margin(coms))) if not at.is_empty else -math.inf
            if worst >= margin - MARGIN_SLACK:
                step.region = at
                return step
            reg = summarise(at, margin)
            if reg.radius <= margin:
                break
            p_nom = p_nom.copy()
            p_nom[:2] += reg.centre - com
        detail = f"torque limits at lift-off: CoM {worst:.3f} m inside, < margin {margin:.3f} m"
        f = Failure(leg, "torque limits", detail, margin - worst, text=detail)
        raise PlanningFailure(detail, [f])


def _key(contacts: Sequence[Contact]) -> tuple:
    return tuple(
        (c.name, *(round(float(x), 9) for x in (*c.position, *c.normal, c.mu))) for c in contacts
    )
