"""A single-stance ReplayFrame: the robot standing on a terrain (for ``crawlstance scene``).

World frame, z up, metres. The standing pose keeps the robot's reference stance in x and y,
lifts the base by the mean terrain height under the feet and puts each foot on the surface
with the leg IK; the contacts are the terrain's contacts under the feet. The frame carries the
stance's actuation-aware region at q (``planner.actuation``) when the robot's torque limits are
known, for the scene to draw beside the frictional prism.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.actuation import actuation_contacts
from planner.replay.frame import ReplayFrame
from stability import Contact, FeasibleRegion, feasible_region
from stability.errors import InputError

FloatArray = NDArray[np.float64]


def standing_q(robot: Any, terrain: Any, xy: Sequence[float] = (0.0, 0.0)) -> FloatArray:
    """The standing configuration moved to base ``xy`` (m) with its feet on the terrain."""
    q0 = np.array(robot.q_standing, dtype=float)
    q0[0] += float(xy[0])
    q0[1] += float(xy[1])
    feet = robot.contact_points(q0)
    legs = list(feet)
    px = np.array([feet[leg][0] for leg in legs])
    py = np.array([feet[leg][1] for leg in legs])
    h = np.asarray(terrain.height(px, py), dtype=float).reshape(-1)
    n = np.asarray(terrain.normal(px, py), dtype=float).reshape(-1, 3)
    base, rpy = robot.base_pose(q0)
    base = np.array(base, dtype=float)
    base[2] += float(h.mean())
    targets = {leg: np.array([px[i], py[i], h[i]]) for i, leg in enumerate(legs)}
    normals = {leg: n[i] for i, leg in enumerate(legs)}
    ik = robot.leg_ik(base, rpy, targets, normals=normals)
    if not ik.success:
        warnings.warn(f"standing pose: leg IK did not converge ({ik.message})", stacklevel=2)
    return np.asarray(ik.q, dtype=float)


def stance_frame(
    robot: Any,
    terrain: Any,
    q: FloatArray,
    stance: Sequence[str] | None = None,
    actuation: bool = True,
) -> ReplayFrame:
    """A ReplayFrame at ``q``: the contacts are the terrain's contacts under the stance feet;
    with ``actuation`` its ``actuation`` region is the stance's with each leg's torque limits at
    ``q`` (a display aid: a warning, no region, when it cannot be computed)."""
    legs = list(stance) if stance else list(robot.contact_points(q))
    feet = robot.contact_points(q)
    for leg in legs:
        if leg not in feet:
            raise InputError(f"stance: unknown leg {leg!r} (legs: {', '.join(feet)})")
    contacts = [terrain.contact(float(feet[leg][0]), float(feet[leg][1]), name=leg) for leg in legs]
    region = actuation_region(robot, q, contacts) if actuation else None
    return ReplayFrame(
        0.0, np.asarray(q, dtype=float), contacts, np.asarray(robot.com(q)), actuation=region
    )


def actuation_region(
    robot: Any, q: FloatArray, contacts: Sequence[Contact]
) -> FeasibleRegion | None:
    """The exact actuation-aware region of ``contacts`` (named by leg) at ``q`` with
    ``mass=robot.mass``, or None with a warning when it cannot be computed (no known torque
    limit, a solver failure)."""
    try:
        limited = actuation_contacts(robot, q, contacts)
        return feasible_region(limited, mass=robot.mass)
    except ValueError as exc:  # a display aid: say what could not be drawn
        warnings.warn(f"scene: no actuation-aware region ({exc})", stacklevel=2)
        return None
