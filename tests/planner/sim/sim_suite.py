"""The terrain suite executed in simulation: terrains per robot and the pass bounds.

The same terrains as the planner's suite (``tests/planner/crawl/test_crawl.py``), with go2 sized
as a1 and the stairs also taken down; plans are 0.6 m walks.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import robots

ROBOTS = ("solo12", "anymal", "a1", "go2")
RISE = {"solo12": 0.04, "anymal": 0.08, "a1": 0.05, "go2": 0.05}  #: stair rise (m)
STONE = {"solo12": (0.15, 0.05), "anymal": (0.25, 0.07), "a1": (0.18, 0.05), "go2": (0.18, 0.05)}
START = {"solo12": 0.3, "anymal": 0.5, "a1": 0.35, "go2": 0.35}  #: where stairs/stones begin
GOAL = (0.6, 0.0)

SLIP_MM = 5.0
BASE_M = 0.02
ATTITUDE_DEG = 3.0
LANDING_M = 0.02


def suite(robot: str) -> dict[str, str]:
    """Terrain name -> spec for ``robot``."""
    size, gap = STONE[robot]
    return {
        "up10": "slope:angle=10",
        "down10": "slope:angle=10,direction=180",
        "up20": "slope:angle=20",
        "down20": "slope:angle=20,direction=180",
        "stairs-up": f"stairs:rise={RISE[robot]},run=0.3,start={START[robot]}",
        "stairs-down": f"stairs:rise={-RISE[robot]},run=0.3,start={START[robot]}",
        "stones": f"stones:size={size},gap={gap},start={START[robot]}",
        "rough3": "rough:seed=1,amplitude=0.03,flat=0.3",
        "rough6": "rough:seed=2,amplitude=0.06,flat=0.3",
        # a slippery band on a slope: there the cones do not hold the vertical force
        "lowmu": "slope:angle=12,mu=0.8,patch=0.15,-1,0.4,1,0.18",
    }


TERRAINS = tuple(suite("a1"))


def failures(report: Any, steps: int) -> list[str]:
    """Every bound the simulated walk broke (issue "plans that walk"), with the step and foot."""
    out = []
    if report.fell:
        out.append(f"fell at t={report.fall_time:.2f} s")
    for leg, mm in report.max_slip_mm.items():
        if mm >= SLIP_MM:
            at = report.slip_at.get(leg, {})
            out.append(f"{leg} slipped {mm:.1f} mm (step {at.get('step')}, t={at.get('t')})")
    if report.base_error_max_m >= BASE_M:
        at = report.base_error_at
        out.append(
            f"base error {report.base_error_max_m * 100:.1f} cm (step {at.get('step')}, "
            f"t={at.get('t')})"
        )
    if report.attitude_error_max_deg >= ATTITUDE_DEG:
        out.append(f"attitude error {report.attitude_error_max_deg:.1f} deg")
    for x in report.landing_errors_m:
        if x["error_m"] >= LANDING_M:
            out.append(f"{x['leg']} landed {x['error_m'] * 100:.1f} cm off (step {x['step']})")
    if not report.fell and len(report.landing_errors_m) < steps:
        out.append(f"{len(report.landing_errors_m)} landings for {steps} steps")
    return out


def diagnostics(report: Any) -> list[str]:
    """What else a reader of a failure wants (not bounds of the issue): joints that reached
    their torque limit and non-foot geoms that touched the terrain, with step and time."""
    out = []
    for joint, at in report.saturated.items():
        out.append(f"{joint} at its torque limit (step {at['step']}, t={at['t']})")
    for geom, at in report.terrain_contacts.items():
        out.append(f"{geom} touched the terrain (step {at['step']}, t={at['first_t']})")
    return out


def stance_gaps(robot: Any, terrain: Any, q: Any) -> dict[str, float]:
    """Each foot sphere's gap to the terrain (m, negative: pressed in) from q alone, with
    Pinocchio (``robot.sphere_centres`` is its forward kinematics): the centre's distance to the
    plane tangent to the terrain at the point below it along the normal, less the radius
    (exact on planar ground)."""
    out = {}
    centres = robot.sphere_centres(q)
    for leg in robots.LEGS:
        c = np.asarray(centres[leg])
        r = float(robot.foot_radius[leg])
        n = terrain.normal(c[0], c[1]).reshape(3)
        p = c - r * n
        h, n = terrain.surface(p[0], p[1])
        n = np.asarray(n).reshape(3)
        out[leg] = float((c - np.array([p[0], p[1], float(h)])) @ n) - r
    return out
