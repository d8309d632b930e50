"""The planner's actuation-aware region (``CrawlOptions(region_method="actuation")``), checked
frame by frame with the joint torques written out from Pinocchio (not through the force-polytope
helper): ``tau = g(q) - sum_c J_c(q)^T f_c`` at the contact points, ``|tau| <= effort``, with
the friction cones as pyramids; the base rows of the same equation are the equilibrium.

The case: solo12 (2.7 N m per joint) with a 3 kg payload on a 20 degree slope. The frictional
plan ("auto") has frames whose weight no contact forces can hold within the torque limits
(even with circumscribed pyramids, a relaxation of the true cones; it fails in its first swing,
so a short walk shows it); the actuation-aware plan walks 0.5 m uphill to its goal and every
frame of it, body shifts included, is held within the limits with inscribed pyramids (inside
the true cones).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.crawl.actuation_region import clip_convex
from planner.plan import Frame, Plan
from planner.terrain.spec import terrain_from_spec
from stability.geometry import polygon_area

PAYLOAD = (3.0, (0.0, 0.0, 0.05))
SLOPE = "slope:angle=20"
SHORT_GOAL = (0.06, 0.0)  #: the frictional plan: its first swing already needs too much
GOAL = (0.5, 0.0)  #: the actuation-aware plan walks this far uphill


@cache
def robot() -> robots.Robot:
    return robots.load("solo12", payload=PAYLOAD)


@cache
def plan(method: str, goal: tuple[float, float]) -> Plan:
    planner = CrawlPlanner(robot(), terrain_from_spec(SLOPE), CrawlOptions(region_method=method))
    return planner.plan((0.0, 0.0), goal)


def contact_jacobian(r: robots.Robot, q: np.ndarray, leg: str, point: np.ndarray) -> np.ndarray:
    """World-frame linear Jacobian (3, nv) of the foot's material point at ``point``."""
    model, data = r.model, r.model.createData()
    fid = r.foot_frame_ids[leg]
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    d = point - data.oMf[fid].translation
    skew = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    return J[:3] - skew @ J[3:]


def min_torque_use(r: robots.Robot, f: Frame, mu_scale: float, edges: int = 16) -> float:
    """min over contact forces holding the robot still at ``f.q`` of max_j |tau_j| / limit_j;
    friction pyramids of ``edges`` sides with mu * ``mu_scale`` (cos(pi/edges): inscribed,
    1/cos(pi/edges): circumscribed). ``inf`` when no force holds it."""
    model = r.model
    g = pin.computeGeneralizedGravity(model, model.createData(), f.q)
    n = 3 * len(f.contacts) + 1
    rows, rhs = [], []
    tau_rows = np.zeros((model.nv, n))  # tau = g - sum J^T f  ->  tau_rows @ x = -sum J^T f
    for i, fc in enumerate(f.contacts):
        sl = slice(3 * i, 3 * i + 3)
        nrm = np.asarray(fc.normal, dtype=float)
        t1 = np.cross(nrm, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(nrm, t1)
        for a in np.linspace(0, 2 * math.pi, edges, endpoint=False):
            row = np.zeros(n)
            row[sl] = math.cos(a) * t1 + math.sin(a) * t2 - fc.mu * mu_scale * nrm
            rows.append(row)
            rhs.append(0.0)
        tau_rows[:, sl] = -contact_jacobian(r, f.q, fc.leg, np.asarray(fc.position)).T
    # the base's 6 rows of the equations of motion (no base actuator): g_base = sum J_base^T f
    a_eq, b_eq = -tau_rows[:6], g[:6]
    effort = np.asarray(r.effort_limits, dtype=float)
    for j in range(model.nv - 6):
        for sign in (1.0, -1.0):
            row = sign * tau_rows[6 + j].copy()
            row[-1] = -effort[j]
            rows.append(row)
            rhs.append(-sign * g[6 + j])
    cost = np.zeros(n)
    cost[-1] = 1.0
    res = linprog(cost, np.array(rows), np.array(rhs), a_eq, b_eq, bounds=[(None, None)] * n)
    return float(res.fun) if res.status == 0 else math.inf


def test_actuation_plan_frames_within_torque_limits() -> None:
    p = plan("actuation", GOAL)
    assert p.reached, p.reason
    base_x = float(p.frames[-1].q[0])
    assert base_x >= GOAL[0] - 0.05, base_x
    r = robot()
    inscribed = math.cos(math.pi / 16)
    use = [min_torque_use(r, f, inscribed) for f in p.frames]
    worst = int(np.argmax(use))
    assert use[worst] <= 1.0, (use[worst], p.frames[worst].t, p.frames[worst].phase)


def test_frictional_plan_needs_more_torque_than_the_motors_have() -> None:
    p = plan("auto", SHORT_GOAL)
    r = robot()
    outer = 1.0 / math.cos(math.pi / 16)
    use = [min_torque_use(r, f, outer) for f in p.frames]
    assert max(use) > 1.05, max(use)


def test_clip_convex_against_closed_form() -> None:
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    shifted = sq + 0.5
    assert polygon_area(clip_convex(sq, shifted)) == pytest.approx(0.25)
    assert len(clip_convex(sq, sq + 2.0)) == 0


def test_upward_part_keeps_force_limits() -> None:
    from planner.crawl.regions import upward_part
    from stability import Contact, ForceLimits

    lim = ForceLimits(np.array([[0.0, 0.0, 1.0]]), np.array([10.0]), "cap")
    tilt = math.radians(30.0)
    c = Contact((0, 0, 0), (math.sin(tilt), 0.0, math.cos(tilt)), 2.0, "LF", force_limits=lim)
    narrowed = upward_part(c, 5.0)
    assert narrowed is not None and narrowed.mu == pytest.approx(math.tan(math.radians(55.0)))
    assert narrowed.force_limits is lim
