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

A leg left behind: when a leg that could not step lags its target by more than
``CrawlOptions.backtrack_lag`` strides (the other legs stepped while its own step grew too long
to hold), the walk first goes back to the latest stance of the path where that leg lagged by
at most that much and plans the step there with that leg first (``next_step(...,
prefer=(leg,))``): the leg makes a shorter step earlier. Each such jump is made once.

Work is bounded per plan: a step into a stance the path already stood in (a foot put back where
it was, or onto the foothold it stands on) is refused as a loop; at most
``CrawlOptions.max_backtracks_total`` steps are undone in all; ``CrawlOptions.cpu_budget``
(seconds of CPU, optional) ends the walk. ``WorkBudget`` counts it (shared by the plans of one
navigation, ``planner.crawl.navigate``); a budget that ran out says so in the plan's reason.

The plan's ``extra["backtracks"]`` says how many steps were undone and which (the step no step
held at, the leg and foothold xy of the step undone; m, world frame; ``jumps``: the legs left
behind and how many steps each jump undid); ``extra["budget"]`` the work spent.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

from planner.crawl.frames import emit_step
from planner.crawl.state import CrawlState, PlanningFailure
from planner.plan import Frame, Plan, Step

#: A step from a given stance: (leg, foothold x, foothold y) with the xy rounded to 0.1 mm.
StepKey = tuple[str, float, float]
#: A stance: the step key of each foot where it stands, in leg-name order.
StanceKey = tuple[StepKey, ...]


def step_key(leg: str, xy: Any) -> StepKey:
    """The key of the step lifting ``leg`` onto the foothold at ``xy`` (world, m)."""
    return (leg, round(float(xy[0]), 4), round(float(xy[1]), 4))


def stance_key(state: CrawlState) -> StanceKey:
    """The key of the stance of ``state`` (its four footholds to 0.1 mm)."""
    return tuple(step_key(leg, state.contacts[leg].position) for leg in sorted(state.contacts))


class _Walker(Protocol):
    options: Any

    def next_step(
        self, state: CrawlState, avoid: Any = ..., failed: Any = ..., prefer: Any = ...
    ) -> Step | None: ...

    def apply(self, state: CrawlState, step: Step) -> CrawlState: ...


@dataclass
class WorkBudget:
    """The work a walk may spend, and what it spent: steps undone in all (``max_undone``,
    ``CrawlOptions.max_backtracks_total``), seconds of this process's CPU since ``started``
    (``cpu_seconds``, ``CrawlOptions.cpu_budget``; ``None``: no limit); the step plans made
    (``next_step`` calls) and the steps refused as loops. One budget may serve several plans
    (a navigation's re-routes): ``exhausted`` then says what ran out first."""

    max_undone: int
    cpu_seconds: float | None = None
    started: float = field(default_factory=time.process_time)
    undone: int = 0
    step_plans: int = 0
    loops: int = 0
    exhausted: str | None = None

    @classmethod
    def of(cls, options: Any) -> WorkBudget:
        """The budget ``options`` allow, starting now."""
        total = getattr(options, "max_backtracks_total", None)
        return cls(10**9 if total is None else int(total), getattr(options, "cpu_budget", None))

    def cpu_used(self) -> float:
        """Seconds of CPU spent since ``started``."""
        return time.process_time() - self.started

    def out_of_cpu(self) -> str | None:
        """Why the CPU budget has run out, or ``None``."""
        if self.cpu_seconds is None or self.cpu_used() <= self.cpu_seconds:
            return None
        return (
            f"gave up after {self.cpu_used():.1f} s of CPU "
            f"(options.cpu_budget {self.cpu_seconds:g} s)"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "cpu_seconds": self.cpu_used(),
            "cpu_budget": self.cpu_seconds,
            "undone": self.undone,
            "max_undone": self.max_undone,
            "step_plans": self.step_plans,
            "loops_refused": self.loops,
            "exhausted": self.exhausted,
        }


@dataclass
class _Taken:
    """One step taken: the state before it, the plan's frame count before it, and the steps
    already tried from that state (this one included, and the footholds that failed there:
    a re-plan from the state skips them rather than failing them again)."""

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
    the leg and foothold xy (m) of the step undone); the jumps back for a leg left behind,
    each as (the step stuck at, the leg, the steps undone)."""

    undone: list[tuple[int, str, float, float]] = field(default_factory=list)
    jumps: list[tuple[int, str, int]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "count": len(self.undone),
            "undone": [
                {"stuck_at": n, "leg": leg, "foothold": [x, y]} for n, leg, x, y in self.undone
            ],
            "jumps": [{"stuck_at": n, "leg": leg, "undone": k} for n, leg, k in self.jumps],
        }


def lagging_jump(
    p: Any, taken: list[_Taken], steps: list[Step], state: CrawlState, exc: PlanningFailure
) -> tuple[str, int] | None:
    """Where to go back for a leg left behind: ``(leg, index)`` of the latest stance of the path
    (``taken[index].state``) since that leg last stepped in which it lagged by at most
    ``options.backtrack_lag`` strides, the leg being the one that failed in ``state`` with the
    largest lag, more than that bound; ``None`` when there is none (or the walker cannot say
    its legs' lags: no ``remaining_legs``)."""
    bound = getattr(p.options, "backtrack_lag", None)
    lags_of = getattr(p, "remaining_legs", None)
    if bound is None or lags_of is None or not taken:
        return None
    limit = float(bound) * float(p.stride)
    lags = lags_of(state)
    failed = {f.leg for f in exc.failures if f.leg is not None and f.leg in lags}
    if not failed:
        return None
    leg = max(sorted(failed), key=lambda x: lags[x])
    if lags[leg] <= limit:
        return None
    for i in range(len(taken) - 1, -1, -1):
        if steps[i].leg == leg:
            return None  # it stepped, and lagged too far in every stance since
        lag = lags_of(taken[i].state).get(leg)
        if lag is not None and lag <= limit:  # absent: nothing to do there (or settled)
            return leg, i
    return None


def walk_steps(
    p: _Walker,
    plan: Plan,
    state: CrawlState,
    progress: Any = None,
    budget: WorkBudget | None = None,
) -> tuple[CrawlState, WalkLog]:
    """Step ``state`` towards its goal, appending each step and its frames to ``plan``, until
    the walk is done, ``options.max_steps`` is reached, the budget has run out, or no step
    holds even after backtracking (then ``plan.reason`` and ``plan.extra["failures"]`` say why,
    for the walk that got furthest). ``progress``: called with the state after each step.
    ``budget``: the work the walk may spend (``WorkBudget.of(options)`` when not given).
    Returns the last state and the log (``plan.extra["backtracks"]`` and ``["budget"]`` are
    set from it)."""
    opt = p.options
    budget = budget if budget is not None else WorkBudget.of(opt)
    taken: list[_Taken] = []
    stances = [stance_key(state)]
    tried: set[StepKey] = set()
    log = WalkLog()
    furthest: _Furthest | None = None
    place = int(opt.max_backtracks)  # steps that may still be undone at this stuck place
    jumped: set[tuple[int, str]] = set()
    prefer: tuple[str, ...] = ()

    while True:
        if len(plan.steps) >= opt.max_steps:
            plan.reason = f"gave up after {opt.max_steps} steps (options.max_steps)"
            break
        why = budget.exhausted or budget.out_of_cpu()
        if why is not None:
            budget.exhausted = why
            state = _give_up(plan, state, furthest, why)
            break
        try:
            failed: set[StepKey] = set()
            budget.step_plans += 1
            more = {"prefer": prefer} if prefer else {}
            step = p.next_step(state, avoid=tried, failed=failed, **more)
            prefer = ()
        except PlanningFailure as exc:
            prefer = ()
            n = len(plan.steps)
            if furthest is None or n > len(furthest.steps):
                if furthest is not None:
                    place = int(opt.max_backtracks)  # past the place it was stuck at before
                furthest = _Furthest(list(plan.steps), list(plan.frames), state, exc)
            jump = lagging_jump(p, taken, plan.steps, state, exc)
            if jump is not None and (jump[1], jump[0]) not in jumped:
                k = len(taken) - jump[1]
                if k <= place and budget.undone + k <= budget.max_undone:
                    jumped.add((jump[1], jump[0]))
                    log.jumps.append((n + 1, jump[0], k))
                    back = _undo(plan, taken, stances, log, n + 1, k)
                    state, tried = back.state, back.tried
                    place -= k
                    budget.undone += k
                    prefer = (jump[0],)
                    continue
            lowest = len(furthest.steps) - int(opt.backtrack_depth)
            if place > 0 and taken and len(taken) - 1 >= max(lowest, 0):
                if budget.undone >= budget.max_undone:
                    budget.exhausted = (
                        f"the backtracking gave up: {budget.undone} steps undone in all "
                        "(options.max_backtracks_total)"
                    )
                    state = _give_up(plan, state, furthest, budget.exhausted)
                    break
                back = _undo(plan, taken, stances, log, n + 1, 1)
                state, tried = back.state, back.tried
                place -= 1
                budget.undone += 1
                continue
            state = _give_up(plan, state, furthest, None)
            break
        if step is None:
            break
        after = tuple(
            step_key(step.leg, step.foothold) if k[0] == step.leg else k for k in stances[-1]
        )
        done = tried | failed | {step_key(step.leg, step.foothold)}
        if after in stances:  # back to a stance of this path: a loop, not a step
            budget.loops += 1
            tried = done
            continue
        taken.append(_Taken(state, len(plan.frames), done))
        stances.append(after)
        emit_step(plan, state.contacts, step)
        state = p.apply(state, step)
        tried = set()
        plan.steps.append(step)
        if progress is not None:
            progress(state)
    plan.extra["backtracks"] = log.to_dict()
    plan.extra["budget"] = budget.to_dict()
    return state, log


def _undo(
    plan: Plan,
    taken: list[_Taken],
    stances: list[StanceKey],
    log: WalkLog,
    stuck_at: int,
    k: int,
) -> _Taken:
    """Undo the last ``k`` steps of the path (their frames, plan entries and stances); the
    step taken from the stance gone back to."""
    back = None
    for _ in range(k):
        back = taken.pop()
        undone = plan.steps.pop()
        stances.pop()
        log.undone.append((stuck_at, undone.leg, *step_key(undone.leg, undone.foothold)[1:]))
    assert back is not None
    del plan.frames[back.frames :]
    return back


def _give_up(
    plan: Plan, state: CrawlState, furthest: _Furthest | None, why: str | None
) -> CrawlState:
    """End the walk: the plan becomes the walk that got furthest (when it got further than the
    current one) with the failure of its stuck step; ``why`` (a budget that ran out) leads the
    reason. Returns the walk's last state."""
    if furthest is not None and len(furthest.steps) >= len(plan.steps):
        plan.steps[:], plan.frames[:] = furthest.steps, furthest.frames
        state = furthest.state
        plan.reason = furthest.failure.reason
        plan.extra["failures"] = [f.to_dict() for f in furthest.failure.failures]
        if why is not None:
            plan.reason = f"{why}; the furthest walk: {plan.reason}"
    else:
        plan.reason = why
    return state


__all__ = [
    "StanceKey",
    "StepKey",
    "WalkLog",
    "WorkBudget",
    "lagging_jump",
    "stance_key",
    "step_key",
    "walk_steps",
]
