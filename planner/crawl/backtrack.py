"""The walk loop of the crawl planner with a bounded backtracking (``walk_steps``).

The planner picks each step greedily: the first leg, in the leg-choice order, with the first
foothold whose body pose and swing hold (``CrawlPlanner.next_step``). A greedy choice can walk
into a stance from which no step holds while another choice a step or two earlier would not
have. When no step holds at step k, the walk goes back one step (undoing it: its frames and its
entry in the plan are removed) and plans that step again with every step already tried from
there excluded (``next_step(state, avoid=...)``: the next foothold of the same leg, then the
next legs); when that fails too it goes back one more, at most ``CrawlOptions.backtrack_depth``
steps behind the furthest step reached. ``CrawlOptions.max_backtracks`` bounds the steps
undone while stuck at one place (the count starts again once the walk gets past it), so a true
dead end still fails after a few extra step plans. When it gives up, the plan is the one that
got furthest, with the failure of its stuck step.

The plan's ``extra["backtracks"]`` says how many steps were undone and which (the step no step
held at, the leg and foothold xy of the step undone; m, world frame).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from planner.crawl.frames import emit_step
from planner.crawl.state import CrawlState, PlanningFailure
from planner.plan import Frame, Plan, Step

#: A step from a given stance: (leg, foothold x, foothold y) with the xy rounded to 0.1 mm.
StepKey = tuple[str, float, float]


def step_key(leg: str, xy: Any) -> StepKey:
    """The key of the step lifting ``leg`` onto the foothold at ``xy`` (world, m)."""
    return (leg, round(float(xy[0]), 4), round(float(xy[1]), 4))


class _Walker(Protocol):
    options: Any

    def next_step(self, state: CrawlState, avoid: Any = ...) -> Step | None: ...

    def apply(self, state: CrawlState, step: Step) -> CrawlState: ...


@dataclass
class _Taken:
    """One step taken: the state before it, the plan's frame count before it, and the steps
    already tried from that state (this one included)."""

    state: CrawlState
    frames: int
    tried: set[StepKey]


@dataclass
class _Furthest:
    """The walk that got furthest: its steps, frames, last state and the failure there."""

    steps: list[Step]
    frames: list[Frame]
    state: CrawlState
    failure: PlanningFailure


@dataclass
class WalkLog:
    """What ``walk_steps`` did: the steps undone, each as (the step number no step held at,
    the leg and foothold xy (m) of the step undone)."""

    undone: list[tuple[int, str, float, float]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "count": len(self.undone),
            "undone": [
                {"stuck_at": n, "leg": leg, "foothold": [x, y]} for n, leg, x, y in self.undone
            ],
        }


def walk_steps(
    p: _Walker, plan: Plan, state: CrawlState, progress: Any = None
) -> tuple[CrawlState, WalkLog]:
    """Step ``state`` towards its goal, appending each step and its frames to ``plan``, until
    the walk is done, ``options.max_steps`` is reached, or no step holds even after
    backtracking (then ``plan.reason`` and ``plan.extra["failures"]`` say why, for the walk
    that got furthest). ``progress``: called with the state after each step. Returns the last
    state and the log (``plan.extra["backtracks"]`` is set from it)."""
    opt = p.options
    taken: list[_Taken] = []
    tried: set[StepKey] = set()
    log = WalkLog()
    furthest: _Furthest | None = None
    budget = int(opt.max_backtracks)
    while True:
        if len(plan.steps) >= opt.max_steps:
            plan.reason = f"gave up after {opt.max_steps} steps (options.max_steps)"
            break
        try:
            step = p.next_step(state, avoid=tried)
        except PlanningFailure as exc:
            n = len(plan.steps)
            if furthest is None or n > len(furthest.steps):
                if furthest is not None:
                    budget = int(opt.max_backtracks)  # past the place it was stuck at before
                furthest = _Furthest(list(plan.steps), list(plan.frames), state, exc)
            lowest = len(furthest.steps) - int(opt.backtrack_depth)
            if budget > 0 and taken and len(taken) - 1 >= max(lowest, 0):
                budget -= 1
                back = taken.pop()
                undone = plan.steps.pop()
                log.undone.append((n + 1, undone.leg, *step_key(undone.leg, undone.foothold)[1:]))
                del plan.frames[back.frames :]
                state, tried = back.state, back.tried
                continue
            plan.steps[:], plan.frames[:] = furthest.steps, furthest.frames
            state = furthest.state
            plan.reason = furthest.failure.reason
            plan.extra["failures"] = [f.to_dict() for f in furthest.failure.failures]
            break
        if step is None:
            break
        taken.append(_Taken(state, len(plan.frames), tried | {step_key(step.leg, step.foothold)}))
        emit_step(plan, state.contacts, step)
        state = p.apply(state, step)
        tried = set()
        plan.steps.append(step)
        if progress is not None:
            progress(state)
    plan.extra["backtracks"] = log.to_dict()
    return state, log


__all__ = ["StepKey", "WalkLog", "step_key", "walk_steps"]
