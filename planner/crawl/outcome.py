"""How a walk that ended without a failure is judged: reached, or stopped short of the goal
(``judge``), and the goal-pose tolerances (world frame, metres and radians)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.crawl.state import CrawlState
from planner.plan import Plan
from robots import LEGS

POSITION_TOL = 0.05  #: m: the body (the base, horizontally) ends this close to the goal
YAW_TOL = math.radians(5.0)  #: rad: and turned this close to its yaw, for a goal with one


@dataclass
class GoalMiss:
    """What kept the base from the goal, for the reason of a walk that stops short of it:
    ``limit``, what held the base back in the final stand (``start.GoalStand.limit``, ``None``
    when nothing did), and ``foot``, the foot farthest from its goal-stance spot (leg, m)."""

    limit: str | None
    foot: tuple[str, float]


def judge(
    plan: Plan,
    state: CrawlState,
    goal_tolerance: float,
    feet_err: float,
    pos_err: float,
    yaw_err: float,
    why: GoalMiss | None = None,
) -> None:
    """Set the status and reason of ``plan``, a walk that ended in ``state`` without a
    failure: reached when the base is within ``POSITION_TOL`` of the goal (``pos_err``, m,
    horizontally) and, for a goal with a yaw, within ``YAW_TOL`` of its yaw (``yaw_err``,
    rad); a goal without a yaw also wants the feet centred within ``goal_tolerance`` (m) of
    their place at the goal (``feet_err``, m). Otherwise the reason gives the distance (and
    the angle), the tolerance and what held the base back (``why``)."""
    has_yaw = state.goal_yaw is not None
    if pos_err <= POSITION_TOL and (yaw_err <= YAW_TOL if has_yaw else True):
        if has_yaw or feet_err <= goal_tolerance:
            plan.status = "reached"
            return
        plan.reason = (
            f"stopped with the feet centred {feet_err:.3f} m from their place at the "
            f"goal (tolerance {goal_tolerance:.3f} m)"
        )
        return
    reasons = []
    settled = [leg for leg in LEGS if leg in state.settled]
    if settled:
        reasons.append(
            f"the {', '.join(settled)} feet found no foothold nearer their final targets"
        )
    if why is not None:
        leg, off = why.foot
        if off > 0.01:
            reasons.append(f"{leg} {off:.3f} m from its goal-stance spot")
        if why.limit:
            reasons.append(why.limit)
    text = "; ".join(reasons) or "the body pose over the final footholds"
    if has_yaw:
        plan.reason = (
            f"stopped with the body {pos_err:.3f} m and {math.degrees(yaw_err):.1f} deg from "
            f"the goal pose (tolerance {POSITION_TOL:.2f} m, {math.degrees(YAW_TOL):.0f} deg): "
            f"{text}"
        )
    else:
        plan.reason = (
            f"stopped with the base {pos_err:.3f} m from the goal (tolerance "
            f"{POSITION_TOL:.2f} m): {text}"
        )


__all__ = ["POSITION_TOL", "YAW_TOL", "GoalMiss", "judge"]
