"""An independent check of a plan's frames, from each frame's ``q`` alone (no planner code).

For every frame, with Pinocchio's forward kinematics on the robot model, the terrain and the
``stability`` package:

* ``q`` has the robot's size and its joints are within the robot's limits;
* each stance contact lies on the terrain with the terrain's normal and friction, and the robot's
  foot (sphere centre minus radius times the normal) is on it;
* a stance foot does not move between consecutive frames in which it is down;
* the whole-body CoM recomputed from ``q`` equals the frame's ``com``;
* the CoM lies inside the exact feasible region of the stance contacts, computed afresh from the
  terrain (``stability.feasible_region(..., "exact")``, an inner polygon of the true region: a
  margin measured on it is a lower bound), with at least the plan's margin. A four-foot frame is
  first bounded by the hull of its exact three-foot regions (inside the four-foot region); only
  when that bound is short of the margin is the four-foot region itself computed.

The planner keeps its own copies of these quantities; this module recomputes every one of them
(the sweep's verification column, docs/sweep.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from stability import Contact, FeasibleRegion, feasible_region
from stability.geometry import convex_hull, signed_distance

FOOT_TOL = 5e-5  #: m, a stance foot from its contact (the planner's IK is exact to ~1e-5 m)
STILL_TOL = 5e-5  #: m, a stance foot's motion between two frames
COM_TOL = 1e-6  #: m, the recomputed CoM from the frame's
TERRAIN_TOL = 1e-7  #: m, a contact's height from the terrain's
NORMAL_TOL = 1e-6  #: a contact normal from the terrain's (norm of the difference)
JOINT_TOL = 1e-6  #: rad (or m), beyond a joint limit
MARGIN_TOL = 1e-9  #: m, below the promised margin
REGION_TOLERANCE = 1e-4  #: m, the exact regions' certified Hausdorff tolerance


@dataclass
class Verification:
    """What the check found: ``violations`` (sentences naming the frame), the smallest CoM
    margin in the recomputed regions (m, a lower bound; ``inf`` without frames), the number of
    frames checked and the CPU seconds taken."""

    violations: list[str] = field(default_factory=list)
    min_margin: float = float("inf")
    frames: int = 0
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.violations


def verify_plan(plan: Any, robot: Any, terrain: Any, margin: float | None = None) -> Verification:
    """Check every frame of ``plan`` (a ``planner.plan.Plan``) made for ``robot`` (a
    ``robots.Robot``) on ``terrain`` (a ``planner.terrain.Terrain``); ``margin`` (m) defaults
    to the plan's promised margin."""
    t0 = time.process_time()
    promised = float(plan.margin if margin is None else margin)
    data = robot.model.createData()
    lower, upper = (np.asarray(a, dtype=float) for a in robot.joint_limits)
    out = Verification()
    cache = _Cache()
    prev: dict[str, np.ndarray] = {}
    for i, fr in enumerate(plan.frames):
        out.frames += 1
        where = f"frame {i} (t={fr.t:.2f} s, {fr.phase})"
        q = np.asarray(fr.q, dtype=float)
        if q.shape != (robot.nq,):
            out.violations.append(f"{where}: q has {q.size} entries, the robot {robot.nq}")
            prev = {}
            continue
        joints = q[7:]
        excess = float(max(np.max(lower - joints), np.max(joints - upper)))
        if excess > JOINT_TOL:
            out.violations.append(f"{where}: a joint is {excess:.2e} beyond its limit")
        pin.framesForwardKinematics(robot.model, data, q)
        contacts, feet = _stance(robot, data, terrain, fr, where, out.violations, cache)
        for leg in set(prev) & set(feet):
            moved = float(np.linalg.norm(feet[leg] - prev[leg]))
            if moved > STILL_TOL:
                out.violations.append(f"{where}: stance foot {leg} moved {moved * 1000:.3f} mm")
        prev = feet
        com = np.asarray(pin.centerOfMass(robot.model, data, q, False), dtype=float)
        off = float(np.linalg.norm(com - np.asarray(fr.com, dtype=float)))
        if off > COM_TOL:
            out.violations.append(f"{where}: the frame's CoM is {off:.2e} m from Pinocchio's")
        if len(contacts) < 3:
            out.violations.append(f"{where}: {len(contacts)} stance contacts")
            continue
        m = _margin(contacts, com[:2], cache, promised)
        out.min_margin = min(out.min_margin, m)
        if m < promised - MARGIN_TOL:
            out.violations.append(
                f"{where}: CoM margin {m:.5f} m in the exact region < promised {promised:.5f} m"
            )
    out.seconds = time.process_time() - t0
    return out


@dataclass
class _Cache:
    """What one check computes once: the terrain at each contact point, each contact, the
    region of each stance and the hull of a four-foot stance's three-foot regions. Stance
    feet stay put over many frames, so most frames repeat these (the answers are the same
    function of the same inputs: caching changes no number)."""

    terrain: dict[tuple[float, float], tuple[float, np.ndarray, float]] = field(
        default_factory=dict
    )
    contacts: dict[tuple, Contact] = field(default_factory=dict)
    rkeys: dict[int, tuple] = field(default_factory=dict)
    regions: dict[tuple, FeasibleRegion] = field(default_factory=dict)
    hulls: dict[tuple, np.ndarray | None] = field(default_factory=dict)

    def ground(self, terrain: Any, x: float, y: float) -> tuple[float, np.ndarray, float]:
        """The terrain's height (m), unit normal and friction at (x, y)."""
        got = self.terrain.get((x, y))
        if got is None:
            h = float(np.asarray(terrain.height(x, y)))
            n = np.asarray(terrain.normal(x, y), dtype=float).reshape(3)
            mu = float(np.asarray(terrain.friction(x, y)))
            got = self.terrain[(x, y)] = (h, n, mu)
        return got

    def contact(self, leg: str, p: tuple[float, float, float], n: np.ndarray, mu: float) -> Contact:
        """The contact of ``leg`` at ``p`` (one object per contact: its region key by its id)."""
        key = (leg, p, mu)
        c = self.contacts.get(key)
        if c is None:
            c = self.contacts[key] = Contact(p, n, mu, name=leg)
            self.rkeys[id(c)] = (
                tuple(np.round(c.position, 9)), tuple(np.round(c.normal, 9)), round(c.mu, 12)
            )  # fmt: skip
        return c

    def key(self, contacts: list[Contact]) -> tuple:
        """A stance's region key: its contacts rounded (to 1e-9), as the regions are shared."""
        return tuple(self.rkeys[id(c)] for c in contacts)


def _stance(
    robot: Any,
    data: Any,
    terrain: Any,
    fr: Any,
    where: str,
    violations: list[str],
    cache: _Cache,
) -> tuple[list[Contact], dict[str, np.ndarray]]:
    """The frame's stance contacts rebuilt from the terrain, and the feet from the kinematics."""
    contacts: list[Contact] = []
    feet: dict[str, np.ndarray] = {}
    for c in fr.contacts:
        x, y, z = (float(v) for v in c.position)
        h, n, mu = cache.ground(terrain, x, y)
        if abs(z - h) > TERRAIN_TOL:
            violations.append(f"{where}: {c.leg} contact {z - h:+.2e} m off the terrain")
        if np.linalg.norm(n - np.asarray(c.normal)) > NORMAL_TOL or abs(mu - c.mu) > 1e-9:
            violations.append(f"{where}: {c.leg} contact normal or mu differ from the terrain's")
        oMf = data.oMf[robot.foot_frame_ids[c.leg]]
        centre = oMf.rotation @ np.asarray(robot.foot_offset[c.leg]) + oMf.translation
        foot = centre - robot.foot_radius[c.leg] * n
        gap = float(np.linalg.norm(foot - np.array([x, y, h])))
        if gap > FOOT_TOL:
            violations.append(f"{where}: {c.leg} foot {gap * 1000:.3f} mm from its contact")
        feet[c.leg] = foot
        contacts.append(cache.contact(c.leg, (x, y, h), n, mu))
    return contacts, feet


def _region(contacts: list[Contact], cache: _Cache) -> FeasibleRegion:
    key = cache.key(contacts)
    if key not in cache.regions:
        cache.regions[key] = feasible_region(contacts, "exact", tolerance=REGION_TOLERANCE)
    return cache.regions[key]


def _margin(contacts: list[Contact], xy: np.ndarray, cache: _Cache, promised: float) -> float:
    """The CoM's margin (m) in the exact region of the contacts, a lower bound."""
    if len(contacts) == 3:
        return float(_region(contacts, cache).margin(xy))
    key = cache.key(contacts)
    if key not in cache.hulls:
        subsets = [[c for j, c in enumerate(contacts) if j != k] for k in range(len(contacts))]
        pts = [r.vertices for r in (_region(s, cache) for s in subsets) if len(r.vertices)]
        cache.hulls[key] = convex_hull(np.vstack(pts)) if pts else None
    hull = cache.hulls[key]
    if hull is not None:
        m = float(signed_distance(hull, xy[None, :])[0])
        if m >= promised:
            return m
    return float(_region(contacts, cache).margin(xy))
