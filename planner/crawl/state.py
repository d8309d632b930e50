"""What the crawl planner knows between steps (``CrawlState``) and how it fails
(``PlanningFailure`` with its ``Failure`` list and the short reason built from it)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.crawl.route import Route
from stability import Contact
from stability.errors import CrawlstanceError

MAX_REASON = 300  #: characters of a short failure reason


@dataclass
class Failure:
    """One attempt that failed: which leg (and foothold), the constraint, how far from passing.

    Attributes:
        leg: the leg tried (``None`` for the whole stance).
        constraint: short name of what failed ("body pose QP infeasible", "swing clearance",
            "no foothold", "region too small", ...).
        detail: the number that failed, e.g. "CoM margin at mid-swing 0.012 < 0.019 m".
        shortfall: how far from passing (m, or rad for joint limits); ``inf`` when not
            measurable. The short reason names the attempt with the smallest.
        foothold: the foothold tried (world xy, m), if any.
        step: the step number (1-based) being planned.
        text: the full message.
    """

    leg: str | None
    constraint: str
    detail: str
    shortfall: float = math.inf
    foothold: tuple[float, float] | None = None
    step: int | None = None
    text: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "leg": self.leg,
            "foothold": None if self.foothold is None else [float(v) for v in self.foothold],
            "constraint": self.constraint,
            "detail": self.detail,
            "shortfall": None if not math.isfinite(self.shortfall) else float(self.shortfall),
            "text": self.text or self.detail,
        }


class PlanningFailure(CrawlstanceError):
    """No leg, foothold or body pose works: ``reason`` says which constraint failed where (one
    short line); ``failures`` is every attempt that failed (``Failure``)."""

    def __init__(self, reason: str, failures: Sequence[Failure] = ()) -> None:
        super().__init__(reason)
        self.reason = reason
        self.failures = list(failures)


def short_reason(step: int, failures: Sequence[Failure], prefix: str = "") -> str:
    """One line under ``MAX_REASON`` characters: the step, the leg, the attempt closest to
    passing (smallest shortfall) and a word on every other leg."""
    if not failures:
        return _clip(f"{prefix}step {step}: no leg can be lifted", MAX_REASON)
    best = min(failures, key=lambda f: f.shortfall)
    where = "" if best.foothold is None else f"foothold ({best.foothold[0]:.2f}, "
    where += "" if best.foothold is None else f"{best.foothold[1]:.2f}) "
    head = f"{prefix}step {step}, {best.leg or 'stance'}: {best.constraint}"
    text = f"{head}; closest: {where}{best.detail}"
    others: dict[str, Failure] = {}
    for f in failures:
        if f.leg is not None and f.leg != best.leg:
            near = others.get(f.leg)
            if near is None or f.shortfall < near.shortfall:
                others[f.leg] = f
    for leg, f in others.items():
        text += f" | {leg}: {f.constraint}"
        if not math.isfinite(f.shortfall) or f.constraint == "no foothold":
            text += f" ({_clip(f.detail, 60)})"
    if len(failures) > 1:
        text += f" ({len(failures)} attempts)"
    return _clip(text, MAX_REASON)


def _clip(text: str, n: int) -> str:
    """``text`` under ``n`` characters (cut with "..." when longer)."""
    return text if len(text) < n else text[: n - 4] + "..."


@dataclass
class CrawlState:
    """Where the robot is: all four feet down (world frame, metres).

    Attributes:
        q: configuration (nq,), pinocchio order, quaternion x y z w.
        contacts: leg -> terrain contact of each foot.
        safe_set: (N, 2) polygon, already shrunk by the margin, that holds the current CoM and
            lies inside the 4-contact region (the start of the next shift may use it).
        step_index: steps taken so far.
        start, goal: (2,) world xy of the walk; heading: unit (2,) direction from start to goal
            (the body's x axis when they coincide).
        settled: leg -> the nominal target at which no better foothold than the current one
            was found (the leg is done until its target moves).
        route: the body route followed (``planner.crawl.route.Route``; ``None``: straight).
        progress0: route arc length (m) where this walk's reference progress starts.
        goal_yaw: the goal's yaw (rad) when the caller gave one, else ``None`` (then the walk
            ends facing along the route's last pose).
        moved: leg -> why its start foothold moved from the nominal one (``initial_state``).
    """

    q: np.ndarray
    contacts: dict[str, Contact]
    safe_set: np.ndarray
    step_index: int
    start: np.ndarray
    goal: np.ndarray
    heading: np.ndarray
    settled: dict[str, tuple[float, float]] = field(default_factory=dict)
    route: Route | None = None
    progress0: float = 0.0
    goal_yaw: float | None = None
    moved: dict[str, str] = field(default_factory=dict)
