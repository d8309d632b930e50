"""Replay frames from a plan (docs/CONTRACTS.md), after checking that the plan agrees with itself.

``check_plan`` recomputes what a plan states: the robot it names has the plan's ``nq``, every
frame's CoM is that robot's ``com(q)`` (Pinocchio) and every position is within ``MAX_DISTANCE``
of the plan's start and goal. ``frames_from_plan`` turns a plan into ``ReplayFrame``.
World frame, metres.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.plan import Plan, load_plan, plan_robot
from planner.replay.frame import ReplayFrame
from stability import Contact
from stability.errors import InputError

#: Largest distance (m) of a plan's base, CoM, contact or swing foot from its start and goal.
MAX_DISTANCE = 1000.0
#: Largest disagreement (m) between a frame's ``com`` and the robot's CoM at the frame's ``q``
#: (a plan stores ``com(q)`` to 17 digits: the difference is rounding only).
COM_TOLERANCE = 1e-6
#: Problems named in the error message at most (the rest are counted).
MAX_LISTED = 3


def check_plan(plan: Plan, robot: Any = None) -> None:
    """An :class:`InputError` listing what in ``plan`` contradicts itself: positions that are
    not within ``MAX_DISTANCE`` m of the start and goal, a ``q`` of another size than the named
    robot's ``nq``, a ``com`` that is not the robot's CoM at ``q`` (another robot's name, edited
    values). ``robot`` defaults to ``robots.load(plan.robot)``."""
    if robot is None:
        robot = plan_robot(plan)  # with the plan's payload
    problems = _far_values(plan)
    if not problems:
        problems = _com_disagreements(plan, robot)
    if problems:
        shown = "; ".join(problems[:MAX_LISTED])
        more = len(problems) - MAX_LISTED
        tail = f" (and {more} more)" if more > 0 else ""
        raise InputError(f"plan contradicts itself: {shown}{tail}")


def _far_values(plan: Plan) -> list[str]:
    anchors = np.array([plan.start, plan.goal])

    def far(p: np.ndarray) -> bool:
        d = np.abs(anchors[:, :2] - p[None, :2]).max(axis=1).min()  # no overflow at 1e300
        return bool(d > MAX_DISTANCE or abs(p[2]) > MAX_DISTANCE)

    out = []
    for i, f in enumerate(plan.frames):
        where = f"frames[{i}]"
        named = [("q[0:3]", f.q[:3]), ("com", f.com)]
        named += [(f"contacts[{j}].position", c.position) for j, c in enumerate(f.contacts)]
        if f.swing_foot is not None:
            named.append(("swing_foot", f.swing_foot))
        out += [
            f"{where}.{name} = {_show(v)} is more than {MAX_DISTANCE:g} m from the start and goal"
            for name, v in named
            if far(np.asarray(v, dtype=float))
        ]
    return out


def _com_disagreements(plan: Plan, robot: Any) -> list[str]:
    out = []
    for i, f in enumerate(plan.frames):
        if f.q.size != robot.nq:
            out.append(f"frames[{i}].q has {f.q.size} numbers but {plan.robot} has nq = {robot.nq}")
            continue
        com = np.asarray(robot.com(f.q), dtype=float)
        if float(np.linalg.norm(com - f.com)) > COM_TOLERANCE:
            out.append(
                f"frames[{i}].com = {_show(f.com)} but {plan.robot}'s CoM at frames[{i}].q is "
                f"{_show(com)}"
            )
    return out


def _show(v: Any) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in np.asarray(v, dtype=float)) + ")"


def frames_from_plan(plan: Plan | dict[str, Any]) -> list[ReplayFrame]:
    """ReplayFrames from a plan (a ``Plan`` or a plan dict, read by ``load_plan``)."""
    p = load_plan(plan)
    if not p.frames:
        why = f" ({p.reason})" if p.reason else ""
        raise InputError(f"plan: has no frames to replay: it {p.status} before its first step{why}")
    return [
        ReplayFrame(
            t=f.t,
            q=f.q,
            contacts=[Contact(c.position, c.normal, c.mu, name=c.leg) for c in f.contacts],
            com=f.com,
            swing_foot=f.swing_foot,
            label=f.phase,
        )
        for f in p.frames
    ]
