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
    regions: dict[tuple, FeasibleRegion] = {}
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
        contacts, feet = _stance(robot, data, terrain, fr, where, out.violations)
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
        m = _margin(contacts, com[:2], regions, promised)
        out.min_margin = min(out.min_margin, m)
        if m < promised - MARGIN_TOL:
            out.violations.append(
                f"{where}: CoM margin {m:.5f} m in the exact region < promised {promised:.5f} m"
            )
    out.seconds = time.process_time() - t0
    return out


def _stance(
    robot: Any, data: Any, terrain: Any, fr: Any, where: str, violations: list[str]
) -> tuple[list[Contact], dict[str, np.ndarray]]:
    """The frame's stance contacts rebuilt from the terrain, and the feet from the kinematics."""
    contacts: list[Contact] = []
    feet: dict[str, np.ndarray] = {}
    for c in fr.contacts:
        x, y, z = (float(v) for v in c.position)
        h = float(np.asarray(terrain.height(x, y)))
        n = np.asarray(terrain.normal(x, y), dtype=float).reshape(3)
        mu = float(np.asarray(terrain.friction(x, y)))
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
        contacts.append(Contact((x, y, h), n, mu, name=c.leg))
    return contacts, feet


def _region(contacts: list[Contact], regions: dict[tuple, FeasibleRegion]) -> FeasibleRegion:
    key = tuple(
        (tuple(np.round(c.position, 9)), tuple(np.round(c.normal, 9)), round(c.mu, 12))
        for c in contacts
    )
    if key not in regions:
        regions[key] = feasible_region(contacts, "exact", tolerance=REGION_TOLERANCE)
    return regions[key]


def _margin(
    contacts: list[Contact], xy: np.ndarray, regions: dict[tuple, FeasibleRegion], promised: float
) -> float:
    """The CoM's margin (m) in the exact region of the contacts, a lower bound."""
    if len(contacts) == 3:
        return float(_region(contacts, regions).margin(xy))
    subsets = [[c for j, c in enumerate(contacts) if j != k] for k in range(len(contacts))]
    pts = [r.vertices for r in (_region(s, regions) for s in subsets) if len(r.vertices)]
    if pts:
        m = float(signed_distance(convex_hull(np.vstack(pts)), xy[None, :])[0])
        if m >= promised:
            return m
    return float(_region(contacts, regions).margin(xy))
