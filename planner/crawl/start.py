"""The start of a walk: the stance the robot stands in, from a pose or from a measured state.

``start_contacts``: the nominal feet of the start pose, each one that falls on an edge, a gap, a
steep or a slippery spot (the foothold search's own rejection rules) moved to the nearest valid
spot within the leg's reach (``search_footholds``). ``standing_pose``: the body pose QP that
puts the CoM deep in the stance's 4-foot safe set. ``measured_contacts``: the contacts of the
feet that are down in a measured configuration, projected on the terrain. World frame, metres,
radians; configurations in Pinocchio's order (quaternion x y z w).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np

from planner.crawl.body_pose import ComSample, solve_body_pose
from planner.crawl.collisions import LegCollisions
from planner.crawl.footholds import FootholdOptions, search_footholds
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.options import CrawlOptions
from planner.crawl.regions import upward_part
from planner.crawl.state import PlanningFailure
from planner.crawl.targets import NominalStance, stance_rotation
from planner.terrain import Terrain
from robots import LEGS
from stability import Contact
from stability.errors import InputError
from stability.geometry import edge_normals, largest_inscribed_circle, signed_distance

#: what the nominal spot of a start foot is, by the foothold search's rejection name
_WHY = {
    "steep": "a surface too steep",
    "slippery": "a slippery spot",
    "edge": "an edge of the terrain (a step or a stone rim)",
    "unreachable": "a spot out of the leg's reach (a gap or a step)",
    "gap": "a gap",
    "unknown": "unknown ground",
}
MAX_FOOT_GAP = 0.05  #: m a measured foot that is down may be off the terrain
#: m the standing body rises by per try while a link of a leg (a hind knee over a bump behind
#: the feet) is inside the terrain, up to the rim lift's caps (``RIM_LIFT_CAP``, ``RIM_BODY_CAP``)
STAND_LIFT_STEP = 0.01


class Stander(Protocol):
    """What the start needs of the planner."""

    kin: CrawlKinematics
    terrain: Terrain
    options: CrawlOptions
    nominal: NominalStance
    margin: float
    collisions: LegCollisions | None

    def four_foot_safe_set(self, contacts: dict[str, Contact]) -> np.ndarray: ...

    def centres(self, contacts: dict[str, Contact]) -> dict[str, np.ndarray]: ...


@dataclasses.dataclass
class ReachTest:
    """``(contact point, normal) -> bool``: the hip-to-foot-centre distance of ``leg`` with the
    base at ``base``/``rot`` within the leg's reach (a margin kept at both ends)."""

    kin: CrawlKinematics
    leg: str
    base: np.ndarray
    rot: np.ndarray

    def __call__(self, p: np.ndarray, n: np.ndarray) -> bool:
        hip = self.base + self.rot @ self.kin.hip[self.leg]
        dist = float(np.linalg.norm(p + self.kin.radius[self.leg] * n - hip))
        lo, hi = self.kin.reach[self.leg]
        return lo * 1.15 <= dist <= hi * 0.88


def start_contacts(p: Stander, pose: np.ndarray) -> tuple[dict[str, Contact], dict[str, str]]:
    """The start stance for the body at ``pose`` (x, y, yaw): leg -> contact, and leg -> why
    the foot moved from its nominal spot (legs that stayed are absent).

    Raises ``PlanningFailure`` naming the foot when no valid spot is within its reach."""
    kin, terrain, opt = p.kin, p.terrain, p.options.foothold
    nominal = p.nominal.feet_for_pose(pose, terrain)
    xy = np.array([nominal[leg] for leg in LEGS])
    z = np.asarray(terrain.height(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1)
    # The body over the feet that stand on the median height (a foot in a gap or on the next
    # tread must not tilt the reach test's body).
    good = _level_feet(z, 0.5 * p.nominal.body_height)
    normal = p.nominal.ground_normal(xy, z)
    rot = stance_rotation(float(pose[2]), normal)
    centroid = np.array([pose[0], pose[1], 0.0])
    centroid[2] = float(np.mean(z[good])) + float(
        normal[:2] @ (np.mean(xy[good], axis=0) - centroid[:2])
    ) / max(normal[2], 1e-6)
    base = centroid + p.nominal.body_height * normal
    heading = np.array([math.cos(pose[2]), math.sin(pose[2])])
    # The nominal spot alone, tested on the search's own lattice step: its gap test looks
    # from one step to a leg length away and its roughness a few steps around (a 1 m
    # step saw neither: a 12 cm gap's floor passed as a foothold).
    single = dataclasses.replace(opt, search_radius=0.0)
    contacts: dict[str, Contact] = {}
    moved: dict[str, str] = {}
    for leg in LEGS:
        here = np.asarray(nominal[leg], dtype=float)
        reach = ReachTest(kin, leg, base, rot)
        check = search_footholds(terrain, here, heading, kin.radius[leg], kin.leg_length, reach,
                                 single)  # fmt: skip
        c = terrain.contact(float(here[0]), float(here[1]), name=leg)
        if check.candidates and upward_part(c, opt.cone_margin) is not None:
            contacts[leg] = c
            continue
        why = next((_WHY.get(k, k) for k, n in check.rejected.items() if n), "a spot with no cone")
        search = search_footholds(terrain, here, heading, kin.radius[leg], kin.leg_length, reach,
                                  _start_search(opt))  # fmt: skip
        ok = [
            fh for fh in search.candidates
            if upward_part(Contact(fh.position, fh.normal, fh.mu), opt.cone_margin) is not None
        ]  # fmt: skip
        if not ok:
            raise PlanningFailure(
                f"start: the {leg} foot at ({here[0]:.3f}, {here[1]:.3f}) stands on {why}, "
                f"and no valid spot is within its reach ({search.considered} spots, "
                f"{search.describe_rejections()}); start elsewhere"
            )
        best = min(ok, key=lambda fh: float(np.linalg.norm(fh.position[:2] - here)))
        contacts[leg] = Contact(best.position, best.normal, best.mu, name=leg)
        d = float(np.linalg.norm(best.position[:2] - here))
        moved[leg] = f"{why}: moved {d:.3f} m"
    return contacts, moved


def _level_feet(z: np.ndarray, tol: float) -> np.ndarray:
    """The feet (mask) on the most common level of heights ``z`` (m): the largest group within
    ``tol`` of one foot's height, the higher one on a tie. Two feet in a gap deeper than
    ``2 tol`` and two on stones have no median level, so the median would keep none."""
    counts = np.sum(np.abs(z[:, None] - z[None, :]) < tol, axis=1)
    best = max(range(len(z)), key=lambda i: (int(counts[i]), float(z[i])))
    return np.asarray(np.abs(z - z[best]) < tol)


def _start_search(opt: FootholdOptions) -> FootholdOptions:
    """The start's search: the default area, more candidates kept (the nearest wins)."""
    return dataclasses.replace(opt, rerank=max(opt.rerank, 12))


def standing_pose(
    p: Stander,
    q_seed: np.ndarray,
    contacts: dict[str, Contact],
    rot: np.ndarray,
    what: str,
) -> tuple[np.ndarray, np.ndarray]:
    """A standing configuration on ``contacts`` (base rotation near ``rot``) with the CoM at
    the centre of the 4-foot safe set, and that safe set. ``PlanningFailure`` when none."""
    safe = p.four_foot_safe_set(contacts)
    if len(safe) < 3:
        raise PlanningFailure(
            f"{what}: no CoM position holds the standing stance with margin "
            f"{p.margin:.3f} m (every 3-foot region is too small)"
        )
    p_nom = p.nominal.base(contacts, rot)
    q = p.kin.with_base(q_seed, p_nom, rot)
    n, c = edge_normals(safe)
    sample = ComSample(p.centres(contacts), n, c - 2e-4, name=f"{what} stance")
    centre, _ = largest_inscribed_circle(safe)
    res = solve_body_pose(p.kin, q, [sample], p_nom, rot, p.options.pose, com_target=centre)
    if not res.success:
        raise PlanningFailure(f"{what}: no standing body pose: {res.message}")
    # On rough ground a link outside the feet's polygon (a1's hind knees stick out behind the
    # hind feet) can hang over terrain higher than the feet plane: the body rises until the
    # links clear it (each lift's pose solved anew), within the rim lift's caps. A planned start
    # no lift clears is refused naming the link; a measured state keeps its pose (the robot
    # stands there: the map or the link volumes disagree, and the steps' checks will say so).
    lc = p.collisions
    hit = lc.check(res.q, LEGS) if lc is not None else None
    if lc is not None and hit is not None and not hit.ok:
        cap = p.nominal.lift_cap()
        lift = STAND_LIFT_STEP
        while lift <= cap + 1e-9:
            p_up = p_nom + lift * rot[:, 2]
            q_up = p.kin.with_base(res.q, p_up, rot)
            up = solve_body_pose(
                p.kin, q_up, [sample], p_up, rot, p.options.pose, com_target=centre
            )
            if up.success and lc.check(up.q, LEGS).ok:
                return up.q, safe
            lift += STAND_LIFT_STEP
        if what == "start":
            raise PlanningFailure(
                f"start: standing there, {hit.describe()}, and no body lift up to "
                f"{1000 * cap:.0f} mm clears it; start elsewhere"
            )
    return res.q, safe


@dataclasses.dataclass
class GoalStand:
    """The final standing pose with the base moved towards the goal: ``q`` (nq,), the 4-foot
    safe set (V, 2), the base's horizontal distance from the goal (m), when the pose could
    not put the base on it what held it back (a short phrase, else ``None``), and the pose
    with the CoM at the safe set's centre (``standing_pose``; ``q`` itself when unmoved)."""

    q: np.ndarray
    safe: np.ndarray
    base_error: float
    limit: str | None
    centred: np.ndarray


#: share of the margin the CoM of the goal pose keeps inside the 4-foot safe set, beyond the
#: margin itself: the shift there is timed against the exact region's dynamic margin, which a
#: CoM on the safe set's very edge can lack by a fraction of a millimetre
EDGE_RESERVE = 0.1
#: m: a CoM this close to the reserve's boundary is held there
AT_EDGE = 1e-3


def standing_pose_at(
    p: Stander,
    q_seed: np.ndarray,
    contacts: dict[str, Contact],
    rot: np.ndarray,
    goal_xy: np.ndarray,
    what: str,
) -> GoalStand:
    """A standing configuration on ``contacts`` (base rotation near ``rot``) with the base as
    near the goal ``goal_xy`` (world xy, m) as the stance allows: the body pose QP pulled to the
    base on the goal (moved along the feet plane from the centred pose, ``standing_pose``), the
    CoM held in the 4-foot safe set (the margin kept), the legs within reach and their joint
    limits. The centred pose when that QP fails or a link of it is inside the terrain.
    ``PlanningFailure`` as ``standing_pose``."""
    q0, safe = standing_pose(p, q_seed, contacts, rot, what)
    goal = np.asarray(goal_xy, dtype=float)[:2]
    base0, rot0 = p.kin.base(q0)
    d = goal - base0[:2]
    err0 = float(np.linalg.norm(d))
    if err0 < 1e-4:
        return GoalStand(q0, safe, err0, None, q0)
    n = rot0[:, 2]
    dz = -float(n[:2] @ d) / max(float(n[2]), 1e-6)  # along the feet plane
    p_goal = base0 + np.array([d[0], d[1], dz])
    nrm, c = edge_normals(safe)
    reserve = max(2e-4, EDGE_RESERVE * p.margin)
    sample = ComSample(p.centres(contacts), nrm, c - reserve, name=f"{what} stance")
    res = solve_body_pose(p.kin, q0, [sample], p_goal, rot0, p.options.pose)
    if not res.success:
        return GoalStand(q0, safe, err0, f"no body pose nearer the goal ({res.message})", q0)
    if p.collisions is not None:
        hit = p.collisions.check(res.q, LEGS)
        if not hit.ok:
            why = f"a body pose nearer the goal: {hit.describe()}"
            return GoalStand(q0, safe, err0, why, q0)
    base1, _ = p.kin.base(res.q)
    err1 = float(np.linalg.norm(goal - base1[:2]))
    if err1 >= err0:
        return GoalStand(q0, safe, err0, "the body pose QP moved the base no nearer", q0)
    limit = None
    if err1 > 1e-3:
        com = p.kin.com(res.q)[:2]
        edge = float(signed_distance(safe, com[None, :])[0])
        if edge <= reserve + AT_EDGE:
            limit = f"the CoM at the edge of the 4-foot safe set (margin {p.margin:.3f} m)"
        else:
            limit = "the legs' reach or joint limits"
    return GoalStand(res.q, safe, err1, limit, q0)


def measured_contacts(
    p: Stander,
    q: np.ndarray,
    contacts_down: Sequence[str] | Mapping[str, Contact],
) -> dict[str, Contact]:
    """The contacts of the feet that are down: leg names (the robot's contact points at ``q``)
    or leg -> ``Contact`` (their xy), each projected on the terrain (its height, normal and
    friction). Every leg must be down; ``InputError`` otherwise or when a foot is more than
    ``MAX_FOOT_GAP`` off the terrain."""
    if isinstance(contacts_down, Mapping):
        legs = [str(leg) for leg in contacts_down]
    elif isinstance(contacts_down, str):
        legs = [s.strip().upper() for s in contacts_down.split(",") if s.strip()]
    else:
        legs = [str(leg) for leg in contacts_down]
    bad = [leg for leg in legs if leg not in LEGS]
    if bad:
        raise InputError(f"contacts: unknown legs {bad}; expected names from {LEGS}")
    if sorted(set(legs)) != sorted(LEGS):
        raise InputError(
            f"contacts: the crawl continues from a stance with all four feet down, got {legs}"
        )
    centres = p.kin.centres(q)
    out: dict[str, Contact] = {}
    for leg in LEGS:
        if isinstance(contacts_down, Mapping):
            c = contacts_down[leg]
            if not isinstance(c, Contact):
                raise InputError(f"contacts[{leg!r}]: expected a stability.Contact, got {c!r}")
            xy = np.asarray(c.position, dtype=float)[:2]
            foot_z = float(c.position[2])
        else:
            n = np.asarray(p.terrain.normal(centres[leg][0], centres[leg][1]), dtype=float)
            foot = centres[leg] - p.kin.radius[leg] * n.reshape(3)
            xy, foot_z = foot[:2], float(foot[2])
        c = p.terrain.contact(float(xy[0]), float(xy[1]), name=leg)
        gap = foot_z - float(c.position[2])
        if abs(gap) > MAX_FOOT_GAP:
            raise InputError(
                f"contacts: the {leg} foot is {gap:+.3f} m off the terrain at "
                f"({xy[0]:.3f}, {xy[1]:.3f}); a foot that is down touches it"
            )
        out[leg] = c
    return out


def measured_q(
    p: Stander, q: np.ndarray, contacts: dict[str, Contact]
) -> tuple[np.ndarray, np.ndarray]:
    """``q`` with the feet put on ``contacts`` by the leg IK (base kept), and the 4-foot safe
    set; when that leaves a foot off its contact, a joint past its limit or the CoM outside the
    safe set, the standing pose nearest the measured base instead."""
    kin = p.kin
    centres = p.centres(contacts)
    sol = kin.solve_feet(q, centres)
    safe = p.four_foot_safe_set(contacts)
    if len(safe) >= 3 and sol.worst <= 1e-5 and kin.joint_excess(sol.q) <= 1e-9:
        com = kin.com(sol.q)
        if float(signed_distance(safe, com[None, :2])[0]) >= 1e-6:
            return sol.q, safe
    _, rot = kin.base(q)
    return standing_pose(p, q, contacts, rot, "measured state")
