"""The walk loop's bounded backtracking (``planner.crawl.backtrack.walk_steps``) on a scripted
tree of steps, against a depth-first search written out by hand: the plan keeps exactly the
steps of the path found and their frames, the steps undone are listed, and a dead end gives up
after the budget with the failure of the furthest step."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from planner.crawl import CrawlOptions
from planner.crawl.backtrack import step_key, walk_steps
from planner.crawl.state import CrawlState, Failure, PlanningFailure
from planner.plan import Plan, Step
from robots import LEGS
from stability import Contact
from stability.errors import InputError

#: stance path (the footholds' x taken so far) -> the steps that hold from it, best first
#: (leg, x); a path absent here is a stance from which no step holds
TREE = {
    (): [("LH", 1.0), ("LF", 2.0)],
    (1.0,): [("RH", 3.0)],  # LH at 1.0 leads, two steps on, to a dead end
    (1.0, 3.0): [("RF", 4.0), ("RF", 5.0)],
    (2.0,): [("RH", 6.0)],
    (2.0, 6.0): [("RF", 7.0)],
    (2.0, 6.0, 7.0): [],  # done
}


def _step(leg: str, x: float, frames: int) -> Step:
    q = np.zeros(3)
    return Step(
        leg=leg, foothold=np.array([x, 0.0, 0.0]), normal=np.array([0.0, 0.0, 1.0]), mu=1.0,
        shift_q=[q] * frames, shift_coms=np.zeros((frames, 3)), shift_margins=np.ones(frames),
        swing_q=[q] * 2, swing_coms=np.zeros((2, 3)), swing_margins=np.ones(2),
        swing_feet=np.zeros((2, 3)),
    )  # fmt: skip


class _Scripted:
    def __init__(self, tree, max_backtracks: int, depth: int = 2) -> None:
        self.tree = tree
        self.options = SimpleNamespace(max_steps=50, max_backtracks=max_backtracks,
                                       backtrack_depth=depth)  # fmt: skip
        self.calls = 0

    def next_step(self, state: CrawlState, avoid=()) -> Step | None:
        self.calls += 1
        path = state.path  # type: ignore[attr-defined]
        options = self.tree.get(path)
        if options == []:
            return None
        for leg, x in options or []:
            if step_key(leg, (x, 0.0)) not in avoid:
                return _step(leg, x, frames=len(path) + 2)
        f = Failure("LF", "stuck", f"no step after {path}", 0.01, step=len(path) + 1)
        raise PlanningFailure(f"step {len(path) + 1}: stuck after {path}", [f])

    def apply(self, state: CrawlState, step: Step) -> CrawlState:
        new = dataclasses.replace(state, step_index=state.step_index + 1)
        new.path = (*state.path, float(step.foothold[0]))  # type: ignore[attr-defined]
        return new


def _state() -> CrawlState:
    contacts = {leg: Contact((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0) for leg in LEGS}
    s = CrawlState(np.zeros(3), contacts, np.zeros((0, 2)), 0, np.zeros(2), np.ones(2),
                   np.array([1.0, 0.0]))  # fmt: skip
    s.path = ()  # type: ignore[attr-defined]
    return s


def _plan() -> Plan:
    return Plan("robot", "flat", 0.02, 0.04, np.zeros(2), np.ones(2), "failed")


def test_a_dead_end_two_steps_on_is_backtracked_and_the_plan_keeps_only_the_path_taken():
    plan = _plan()
    walker = _Scripted(TREE, max_backtracks=6, depth=3)  # the dead end is 3 steps deep
    state, log = walk_steps(walker, plan, _state())
    assert plan.reason is None
    # by hand: LH 1, RH 3, then RF 4 and RF 5 each meet a dead end (stuck at step 4, 2 undone);
    # from LH 1, RH 3 has no alternative (stuck at 3: RH undone); from the start LH undone,
    # then LF 2, RH 6, RF 7, done.
    assert [(s.leg, float(s.foothold[0])) for s in plan.steps] == [
        ("LF", 2.0), ("RH", 6.0), ("RF", 7.0)
    ]  # fmt: skip
    assert state.path == (2.0, 6.0, 7.0)  # type: ignore[attr-defined]
    undone = [(n, leg, x) for n, leg, x, _ in log.undone]
    assert undone == [(4, "RF", 4.0), (4, "RF", 5.0), (3, "RH", 3.0), (2, "LH", 1.0)]
    assert plan.extra["backtracks"]["count"] == 4
    # frames: each kept step's shift frames and its swing frames but the first (lift-off)
    assert len(plan.frames) == (2 + 1) + (3 + 1) + (4 + 1)
    t = [f.t for f in plan.frames]
    assert np.allclose(t, np.arange(len(t)) * plan.dt)


def test_without_backtracks_the_walk_is_greedy_and_too_shallow_a_depth_gives_up():
    for budget, depth, undone in ((0, 2, 0), (6, 2, 3)):
        plan = _plan()
        walk_steps(_Scripted(TREE, max_backtracks=budget, depth=depth), plan, _state())
        # the furthest walk, stuck at step 4 (going back 2 steps is not enough here)
        assert plan.reason == "step 4: stuck after (1.0, 3.0, 4.0)"
        assert [float(s.foothold[0]) for s in plan.steps] == [1.0, 3.0, 4.0]
        assert plan.extra["backtracks"]["count"] == undone
        assert plan.extra["failures"][0]["step"] == 4
        assert len(plan.frames) == (2 + 1) + (3 + 1) + (4 + 1)


def test_a_true_dead_end_gives_up_after_its_budget_with_the_furthest_failure():
    # every branch ends stuck at step 3; the depth bound keeps the start's steps
    tree = {
        (): [("LH", 1.0), ("LF", 2.0)],
        (1.0,): [("RH", 3.0), ("RH", 4.0), ("RH", 5.0)],
        (2.0,): [("RH", 6.0)],
    }
    plan = _plan()
    walker = _Scripted(tree, max_backtracks=2, depth=1)
    _, log = walk_steps(walker, plan, _state())
    assert len(log.undone) == 2
    # the furthest walk (the first to reach step 3) is the plan, with its failure
    assert [float(s.foothold[0]) for s in plan.steps] == [1.0, 3.0]
    assert plan.reason == "step 3: stuck after (1.0, 3.0)"
    assert len(plan.frames) == (2 + 1) + (3 + 1)
    # the two steps, the first stuck call, then per step undone its re-plan and the stuck call
    assert walker.calls == 2 + 1 + 2 * 2


def test_backtrack_options_are_checked():
    for bad in ({"max_backtracks": -1}, {"backtrack_depth": 0}, {"max_backtracks": 1.5}):
        with pytest.raises(InputError, match=next(iter(bad))):
            CrawlOptions(**bad).validate()
