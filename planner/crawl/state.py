"""What the crawl planner knows between steps (``CrawlState``) and how it fails
(``PlanningFailure``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stability import Contact
from stability.errors import CrawlstanceError


class PlanningFailure(CrawlstanceError):
    """No leg, foothold or body pose works: ``reason`` says which constraint failed where."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class CrawlState:
    """Where the robot is: all four feet down (world frame, metres).

    Attributes:
        q: configuration (nq,), pinocchio order, quaternion x y z w.
        contacts: leg -> terrain contact of each foot.
        safe_set: (N, 2) polygon, already shrunk by the margin, that holds the current CoM and
            lies inside the 4-contact region (the start of the next shift may use it).
        step_index: steps taken so far.
        start, goal: (2,) world xy of the walk; heading: unit (2,) walking direction.
        settled: leg -> the nominal target at which no better foothold than the current one
            was found (the leg is done until its target moves).
    """

    q: np.ndarray
    contacts: dict[str, Contact]
    safe_set: np.ndarray
    step_index: int
    start: np.ndarray
    goal: np.ndarray
    heading: np.ndarray
    settled: dict[str, tuple[float, float]] = field(default_factory=dict)
