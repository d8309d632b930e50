"""The stance's actuation limits: each stance leg's torque limits as force limits on its contact.

At a configuration q, the forces the ground may apply to a stance foot (on the robot, world
frame, newtons) are those inside the friction cone **and** inside the leg's force polytope
``A f <= b`` (``robots.force_polytope``: ``|g_leg(q) - J(q)^T f| <= tau_max``). This module is
the one place the planner turns a robot and a configuration into ``stability.ForceLimits`` on
the stance's contacts (docs/stability.md, "The actuation-aware region"). The limits depend on q:
a region computed with them holds for that configuration only.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from numpy.typing import ArrayLike

import robots
from stability import Contact, ForceLimits
from stability.errors import InputError

__all__ = ["actuation_contacts", "limits_name", "stance_force_limits"]


def limits_name(leg: str) -> str:
    """The ``ForceLimits.name`` of a leg's torque limits (``"LF torque limits"``)."""
    return f"{leg} torque limits"


def stance_force_limits(
    robot: robots.Robot,
    q: ArrayLike,
    legs: Iterable[str],
    *,
    normals: Mapping[str, ArrayLike] | None = None,
    effort_scale: float = 1.0,
) -> dict[str, ForceLimits]:
    """leg -> ``stability.ForceLimits`` of each of ``legs`` at ``q``.

    Args:
        robot: a ``robots.Robot`` (its payload, if any, is in its model: the leg torques do not
            change with it, the weight the stance holds does).
        q: configuration (nq,), base quaternion x y z w.
        legs: stance legs (``robots.LEGS`` names).
        normals: leg -> unit surface normal at the foot (where the foot sphere touches; default
            +z).
        effort_scale: multiplies every torque limit (0.8 keeps 20 % in reserve).

    Raises ``robots.RobotError`` (a ``ValueError``) for an unknown leg or a joint without a
    known torque limit (named).
    """
    out: dict[str, ForceLimits] = {}
    for leg, lim in robot.force_limits(
        q, tuple(legs), effort_scale=effort_scale, normals=normals
    ).items():
        out[leg] = ForceLimits(lim.A, lim.b, limits_name(leg))
    return out


def actuation_contacts(
    robot: robots.Robot,
    q: ArrayLike,
    contacts: Sequence[Contact],
    *,
    effort_scale: float = 1.0,
) -> list[Contact]:
    """The ``contacts`` (each named by its leg, as ``planner.posture`` builds them) with their
    leg's torque limits at ``q`` as ``force_limits`` (any limits they carried are replaced).
    The foot's surface normal is the contact's normal. Regions and witnesses of the result need
    ``mass=robot.mass`` (kg; the payload included).

    Raises ``InputError`` naming a contact whose name is not a leg.
    """
    legs = [c.name for c in contacts]
    bad = [n for n in legs if n not in robots.LEGS]
    if bad:
        raise InputError(
            f"contacts: names {bad} are not legs ({', '.join(robots.LEGS)}); actuation limits "
            "need each contact named by its leg"
        )
    normals = {c.name: c.normal for c in contacts}
    limits = stance_force_limits(robot, q, legs, normals=normals, effort_scale=effort_scale)
    return [c.with_limits(limits[c.name]) for c in contacts]
