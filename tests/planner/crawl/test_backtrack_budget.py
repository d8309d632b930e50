"""The work bounds of the walk loop (``planner.crawl.backtrack``) on scripted walkers whose steps
depend on the stance alone, against the walks written out by hand: a step back into a stance of
the path is refused as a loop (a foot put onto the foothold it stands on ran a1 past 600 s,
each such step counted as progress), the steps undone in all are bounded, and a CPU budget ends
a walk that would go on."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest

from planner.crawl import CrawlOptions
from planner.crawl.backtrack import WorkBudget, step_key, walk_steps
from planner.crawl.state import CrawlState, Failure, PlanningFailure
from planner.plan import Plan, Step
from robots import LEGS
from stability import Contact
from stability.errors import InputError


def _step(leg: str, x: float) -> Step:
    q = np.zeros(3)
    return Step(
        leg=leg, foothold=np.array([x, 0.0, 0.0]), normal=np.array([0.0, 0.0, 1.0]), mu=1.0,
        shift_q=[q] * 2, shift_coms=np.zeros((2, 3)), shift_margins=np.ones(2),
        swing_q=[q] * 2, swing_coms=np.zeros((2, 3)), swing_margins=np.ones(2),
        swing_feet=np.zeros((2, 3)),
    )  # fmt: skip


class _ByStance:
    """Steps that hold from a stance (the feet's x, in ``LEGS`` order) as ``steps(feet)``: a
    list of (leg, x) best first, ``[]`` for done, ``None`` for stuck."""

    def __init__(self, steps, cost: float = 0.0, **options) -> None:
        self.steps = steps
        self.cost = cost  # CPU seconds burnt per step plan
        base = dict(max_steps=50, max_backtracks=6, backtrack_depth=2)
        self.options = SimpleNamespace(**{**base, **options})
        self.calls = 0

    def next_step(self, state: CrawlState, avoid=(), failed=None) -> Step | None:
        self.calls += 1
        end = time.process_time() + self.cost
        while time.process_time() < end:
            pass
        feet = tuple(float(state.contacts[leg].position[0]) for leg in LEGS)
        options = self.steps(feet)
        if options == []:
            return None
        for leg, x in options or []:
            if step_key(leg, (x, 0.0)) not in avoid:
                return _step(leg, x)
        f = Failure("LF", "stuck", f"no step from {feet}", 0.01, step=state.step_index + 1)
        raise PlanningFailure(f"step {state.step_index + 1}: stuck at {feet}", [f])

    def apply(self, state: CrawlState, step: Step) -> CrawlState:
        contacts = dict(state.contacts)
        contacts[step.leg] = Contact(step.foothold, (0.0, 0.0, 1.0), 1.0)
        return CrawlState(state.q, contacts, state.safe_set, state.step_index + 1, state.start,
                          state.goal, state.heading)  # fmt: skip


def _state() -> CrawlState:
    contacts = {leg: Contact((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0) for leg in LEGS}
    return CrawlState(np.zeros(3), contacts, np.zeros((0, 2)), 0, np.zeros(2), np.ones(2),
                      np.array([1.0, 0.0]))  # fmt: skip


def _plan() -> Plan:
    return Plan("robot", "flat", 0.02, 0.04, np.zeros(2), np.ones(2), "failed")


def _xs(plan: Plan) -> list[tuple[str, float]]:
    return [(s.leg, float(s.foothold[0])) for s in plan.steps]


LH = LEGS.index("LH")


def test_a_foot_put_back_onto_its_own_foothold_is_refused_and_the_dead_end_fails():
    # a1's runaway, scripted: from the start LH may step to 1 or 2 (each a dead end) or onto
    # the foothold it stands on (0). Before, that null step was taken: one more step each
    # time, so the walk counted it as progress past its stuck place and went on to max_steps.
    def steps(feet):
        return [("LH", 1.0), ("LH", 2.0), ("LH", 0.0)] if feet[LH] == 0.0 else None

    walker = _ByStance(steps)
    plan = _plan()
    walk_steps(walker, plan, _state())
    # by hand: LH 1 stuck at step 2 (LH 1 undone), LH 2 stuck (LH 2 undone), LH 0 refused,
    # then no step holds from the start: the furthest walk (LH 1) with its failure
    assert _xs(plan) == [("LH", 1.0)]
    assert plan.reason == "step 2: stuck at (0.0, 0.0, 1.0, 0.0)"
    assert plan.extra["budget"]["loops_refused"] == 1
    assert plan.extra["backtracks"]["count"] == 2
    assert walker.calls == 6  # LH 1, stuck, LH 2, stuck, LH 0 refused, stuck at the start


def test_a_step_back_to_an_earlier_stance_of_the_path_is_refused():
    # LH 0 -> 1, then LH 1 -> 0 (back to the start stance): refused; RH 3 is taken instead
    def steps(feet):
        lh, rh = feet[LH], feet[LEGS.index("RH")]
        if lh == 0.0 and rh == 0.0:
            return [("LH", 1.0)]
        if lh == 1.0 and rh == 0.0:
            return [("LH", 0.0), ("RH", 3.0)]
        return []

    plan = _plan()
    walk_steps(_ByStance(steps), plan, _state())
    assert plan.reason is None
    assert _xs(plan) == [("LH", 1.0), ("RH", 3.0)]
    assert plan.extra["budget"]["loops_refused"] == 1


def _chain(feet):
    """A dead end at every stance two steps on, and each undone step has one alternative: the
    walk gets stuck at step 2, undoes, and so on (LH 0 -> 1 or 2, then no step)."""
    if feet[LH] == 0.0:
        return [("LH", 1.0), ("LH", 2.0), ("LH", 3.0), ("LH", 4.0)]
    return None


def test_the_steps_undone_in_all_are_bounded_and_the_reason_says_so():
    plan = _plan()
    walker = _ByStance(_chain, max_backtracks=6, max_backtracks_total=2)
    walk_steps(walker, plan, _state())
    # by hand: LH 1 stuck, undone (1); LH 2 stuck, undone (2); LH 3 stuck: the total is spent
    assert plan.extra["backtracks"]["count"] == 2
    assert plan.reason == (
        "the backtracking gave up: 2 steps undone in all (options.max_backtracks_total); "
        "the furthest walk: step 2: stuck at (0.0, 0.0, 1.0, 0.0)"
    )
    assert _xs(plan) == [("LH", 1.0)]
    assert plan.extra["budget"]["exhausted"].startswith("the backtracking gave up: 2 steps")


def test_a_cpu_budget_ends_a_walk_that_would_go_on():
    def endless(feet):  # one more step from every stance: LH forward by 1
        return [("LH", feet[LH] + 1.0)]

    walker = _ByStance(endless, cost=0.02, max_steps=10_000, cpu_budget=0.1)
    plan = _plan()
    c0 = time.process_time()
    walk_steps(walker, plan, _state())
    spent = time.process_time() - c0
    assert plan.reason.startswith("gave up after ") and "(options.cpu_budget 0.1 s)" in plan.reason
    # it stops at the first step plan after the budget: at most one step plan more
    assert 0.1 <= spent < 0.1 + 0.1
    assert 4 <= len(plan.steps) < 10
    assert plan.extra["budget"]["cpu_seconds"] > 0.1


def test_one_budget_spans_several_walks():
    budget = WorkBudget(max_undone=3)
    for _ in range(2):
        walk_steps(_ByStance(_chain, max_backtracks=2), _plan(), _state(), budget=budget)
    assert budget.undone == 3  # 2 by the first walk, 1 by the second, then it was spent
    assert budget.exhausted is not None and "3 steps undone in all" in budget.exhausted


def test_budget_options_are_checked():
    for bad in (
        {"max_backtracks_total": -1},
        {"cpu_budget": 0.0},
        {"cpu_budget": float("inf")},
        {"backtrack_lag": -0.5},
    ):
        with pytest.raises(InputError, match=next(iter(bad))):
            CrawlOptions(**bad).validate()
    CrawlOptions(cpu_budget=None, backtrack_lag=None, max_backtracks_total=0).validate()
