"""How a walk that ended without a failure is judged: reached, or stopped short of the goal
(``judge``), and the goal-pose tolerances (world frame, metres and radians)."""

from __future__ import annotations

import math

from planner.crawl.state import CrawlState
from planner.plan import Plan
from robots import LEGS

POSITION_TOL = 0.05  #: m: the body ends this close to a goal pose with a yaw
YAW_TOL = math.radians(5.0)  #: rad: and turned this close to its yaw


def judge(
    plan: Plan,
    state: CrawlState,
    goal_tolerance: float,
    base_err: float,
    pos_err: float,
    yaw_err: float,
) -> None:
    """Set the status and reason of ``plan``, a walk that ended in ``state`` without a
    failure: reached when the feet are centred within ``goal_tolerance`` (m) of their place at
    the goal (``base_err``, m), or, for a goal with a yaw, when the base is within
    ``POSITION_TOL`` and ``YAW_TOL`` of it (``pos_err`` m, ``yaw_err`` rad)."""
    if state.goal_yaw is None:
        if base_err <= goal_tolerance:
            plan.status = "reached"
        else:
            plan.reason = (
                f"stopped with the feet centred {base_err:.3f} m from their place at the "
                f"goal (tolerance {goal_tolerance:.3f} m)"
            )
        return
    if pos_err <= POSITION_TOL and yaw_err <= YAW_TOL:
        plan.status = "reached"
        return
    settled = [leg for leg in LEGS if leg in state.settled]
    why = (
        f"the {', '.join(settled)} feet found no foothold nearer their final targets"
        if settled
        else "the body pose over the final footholds"
    )
    plan.reason = (
        f"stopped with the body {pos_err:.3f} m and {math.degrees(yaw_err):.1f} deg from the "
        f"goal pose (tolerance {POSITION_TOL:.2f} m, {math.degrees(YAW_TOL):.0f} deg): {why}"
    )


__all__ = ["POSITION_TOL", "YAW_TOL", "judge"]
