"""The walk's end: the last body shift and stand, with the base as near the goal as the final
stance allows, and the foot farthest from its place in the goal stance (``CrawlPlanner.plan``).

World frame, z up, metres.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import numpy as np

from planner.crawl.frames import emit_shift, emit_stand
from planner.crawl.start import Stander, standing_pose_at
from planner.crawl.state import CrawlState, PlanningFailure
from planner.crawl.targets import RouteTargets
from planner.plan import Plan
from robots import LEGS
from stability.geometry import convex_hull


class Ender(Stander, Protocol):
    """What the walk's end needs of the planner (``CrawlPlanner``)."""

    route_targets: RouteTargets

    def _shift(
        self, state: CrawlState, q_end: np.ndarray, centres: dict[str, np.ndarray], hull: np.ndarray
    ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]: ...

    def _ensure_route(self, state: CrawlState) -> CrawlState: ...


def final_stand(p: Ender, plan: Plan, state: CrawlState) -> tuple[CrawlState, str | None]:
    """The walk's last shift and stand: the base as near the goal as the final stance
    allows (``start.standing_pose_at``); the state, and what held the base back."""
    safe = p.four_foot_safe_set(state.contacts)
    if len(safe) < 3:
        emit_stand(plan, p.kin, state.q, state.contacts, state.safe_set, p.margin,
                   p.options.stand_time)  # fmt: skip
        return state, "every 3-foot region of the final stance too small for the margin"
    assert state.route is not None
    goal = state.route.goal
    rot = p.nominal.rotation(state.contacts, yaw=float(goal[2]))
    stand = standing_pose_at(p, state.q, state.contacts, rot, goal[:2], "final stand")
    safe = stand.safe
    hull = convex_hull(np.vstack((state.safe_set, safe)))
    centres = p.centres(state.contacts)
    limit = stand.limit
    q = stand.q
    try:
        qs, coms, margins = final_shift(p, state, q, centres, hull)
    except PlanningFailure as exc:
        if stand.centred is stand.q:
            raise
        # The shift onto the goal does not hold: the CoM to the safe set's centre instead.
        limit = f"the shift onto the goal: {exc.reason}"
        q = stand.centred
        qs, coms, margins = final_shift(p, state, q, centres, hull)
    emit_shift(plan, qs, coms, margins, state.contacts)
    new = dataclasses.replace(state, q=q, safe_set=safe)
    emit_stand(plan, p.kin, new.q, new.contacts, new.safe_set, p.margin,
               p.options.stand_time)  # fmt: skip
    return new, limit


def final_shift(
    p: Ender,
    state: CrawlState,
    q: np.ndarray,
    centres: dict[str, np.ndarray],
    hull: np.ndarray,
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """The body shift from ``state`` to the final pose ``q``, its links clear of the
    terrain; ``PlanningFailure`` when it does not hold."""
    qs, coms, margins = p._shift(state, q, centres, hull)
    if p.collisions is not None:
        for rep in p.collisions.check_many(qs, list(LEGS)):
            if not rep.ok:
                raise PlanningFailure(f"the body shift to the final stance: {rep.describe()}")
    return qs, coms, margins


def farthest_foot(p: Ender, state: CrawlState) -> tuple[str, float]:
    """The foot farthest (m, horizontally) from its spot in the goal stance
    (``RouteTargets.goal_feet``), and that distance."""
    route = p._ensure_route(state).route
    assert route is not None
    feet = p.route_targets.goal_feet(route)
    off = {leg: float(np.linalg.norm(state.contacts[leg].position[:2] - feet[leg]))
           for leg in LEGS}  # fmt: skip
    leg = max(LEGS, key=lambda x: off[x])
    return leg, off[leg]


__all__ = ["Ender", "farthest_foot", "final_shift", "final_stand"]
