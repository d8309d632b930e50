"""Frame emission: the plan's frames (``planner.plan.Frame``) of a stand and of a step.

Each frame holds the configuration, the stance contacts, the whole-body CoM and its margin as
the planner computed them (world frame, metres); frames follow each other at the plan's
``dt``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from planner.crawl.kinematics import CrawlKinematics
from planner.plan import Frame, FrameContact, Plan, Step
from robots import LEGS
from stability import Contact
from stability.geometry import signed_distance


def add_frame(
    plan: Plan,
    q: np.ndarray,
    phase: str,
    contacts: Mapping[str, Contact],
    com: np.ndarray,
    margin: float,
    swing_foot: np.ndarray | None = None,
) -> None:
    """Append one frame at the next time step."""
    legs = [leg for leg in LEGS if leg in contacts]
    plan.frames.append(
        Frame(
            t=len(plan.frames) * plan.dt,
            q=np.array(q, dtype=float),
            phase=phase,
            stance=legs,
            contacts=[
                FrameContact(leg, contacts[leg].position, contacts[leg].normal, contacts[leg].mu)
                for leg in legs
            ],
            com=np.array(com, dtype=float),
            margin=float(margin),
            swing_foot=None if swing_foot is None else np.array(swing_foot, dtype=float),
        )
    )


def emit_stand(
    plan: Plan,
    kin: CrawlKinematics,
    q: np.ndarray,
    contacts: Mapping[str, Contact],
    safe_set: np.ndarray,
    margin: float,
    seconds: float,
) -> None:
    """``seconds`` of standing at ``q`` (at least one frame); the margin is the CoM's depth in
    ``safe_set`` (already shrunk by ``margin``) plus ``margin``."""
    n = max(1, round(seconds / plan.dt))
    com = kin.com(q)
    m = float(signed_distance(safe_set, com[None, :2])[0]) + margin
    for _ in range(n):
        add_frame(plan, q, "stand", contacts, com, m)


def emit_shift(
    plan: Plan,
    qs: list[np.ndarray],
    coms: np.ndarray,
    margins: np.ndarray,
    contacts: Mapping[str, Contact],
) -> None:
    """The frames of a body shift (all feet down)."""
    for q, com, m in zip(qs, coms, margins, strict=True):
        add_frame(plan, q, "shift", contacts, com, m)


def emit_step(plan: Plan, contacts: Mapping[str, Contact], step: Step) -> None:
    """The frames of ``step`` from a stance on ``contacts``: the shift, then the swing."""
    assert step.shift_coms is not None and step.shift_margins is not None
    emit_shift(plan, step.shift_q, step.shift_coms, step.shift_margins, contacts)
    rest = {x: contacts[x] for x in LEGS if x != step.leg}
    assert step.swing_coms is not None and step.swing_margins is not None
    assert step.swing_feet is not None
    for i, (q, com, m) in enumerate(
        zip(step.swing_q, step.swing_coms, step.swing_margins, strict=True)
    ):
        if i == 0:
            continue  # s = 0 is the lift-off pose, already the last shift frame
        add_frame(plan, q, "swing", rest, com, m, step.swing_feet[i])
