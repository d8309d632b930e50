"""The foothold ranking's look-ahead: how deep the region the step after will rely on is.

The foothold search ranks its candidates by a cheap cost (``planner.crawl.footholds``); the best
few are then re-ranked by the margin of the 3-foot region of the step after (``rerank``): the
leg the leg-choice rule predicts lifts next once the foot lands there (``future_radius``). The
rule, the step after's targets and the regions that do not hold the landed foot are the same for
every candidate of a step, so they are looked up once per step (the regions by the stance's
identity, ``planner.crawl.regions.RegionCache``). The re-ranked order is produced lazily
(``LazyList``): a candidate's look-ahead is computed only when the order up to the asked place
depends on it. A score never falls below its cost minus ``w_margin`` times three margins (the
look-ahead's cap), so the best scored candidate so far is the next one as soon as no candidate
left unscored could beat it even at that cap (ties go to the earlier, as in a stable sort): the
same order as scoring every candidate and sorting, without the regions of the candidates after
the one the step takes (most steps take the first). World frame, metres.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Protocol, TypeVar, overload

from planner.crawl.footholds import Foothold
from planner.crawl.leg_choice import BehindFirst, LegChoice
from planner.crawl.options import CrawlOptions
from planner.crawl.regions import PlanningRegion
from planner.crawl.state import CrawlState
from stability import Contact

__all__ = ["REJECT", "LazyList", "future_radius", "rerank", "touchdown_contact"]

#: score added to a candidate whose look-ahead region has no margin (tried after every other)
REJECT = 100.0


class _Ranker(Protocol):
    """What the ranking needs of the planner."""

    options: CrawlOptions
    margin: float

    def stance_region(self, contacts: dict[str, Contact], lifted: str) -> PlanningRegion: ...

    def remaining_legs(self, state: CrawlState) -> dict[str, float]: ...

    def leg_choice_for(self, state: CrawlState) -> LegChoice: ...

    def _ensure_route(self, state: CrawlState) -> CrawlState: ...


T = TypeVar("T")


class LazyList(Sequence[T]):
    """A sequence whose items an iterator makes on demand: indexing, iteration and truth ask
    for no more items than they need (``len`` and negative indices ask for all of them);
    ``lazy[:n]`` is lazy too."""

    def __init__(self, items: Iterable[T]) -> None:
        self._it: Iterator[T] | None = iter(items)
        self._done: list[T] = []

    def _fill(self, n: int | None) -> None:
        """Make items until ``n`` are made (``None``: all)."""
        it = self._it
        while it is not None and (n is None or len(self._done) < n):
            try:
                self._done.append(next(it))
            except StopIteration:
                self._it = it = None

    def __iter__(self) -> Iterator[T]:
        i = 0
        while True:
            self._fill(i + 1)
            if i >= len(self._done):
                return
            yield self._done[i]
            i += 1

    def __bool__(self) -> bool:
        self._fill(1)
        return bool(self._done)

    def __len__(self) -> int:
        self._fill(None)
        return len(self._done)

    @overload
    def __getitem__(self, i: int) -> T: ...

    @overload
    def __getitem__(self, i: slice) -> Sequence[T]: ...

    def __getitem__(self, i: int | slice) -> T | Sequence[T]:
        if isinstance(i, slice):
            if i.step in (None, 1) and i.start in (None, 0) and i.stop is not None and i.stop >= 0:
                return LazyList(itertools.islice(self, i.stop))
            self._fill(None)
            return self._done[i]
        self._fill(None if i < 0 else i + 1)
        return self._done[i]


def touchdown_contact(fh: Foothold, leg: str) -> Contact:
    """The contact of ``leg``'s foot landed on ``fh`` (made once per foothold and leg and kept
    on it: the ranking, the reach and the step then share one ``Contact``, and the region cache
    finds its stances by identity)."""
    hit = fh.contacts.get(leg)
    if hit is None:
        hit = fh.contacts[leg] = Contact(fh.position, fh.normal, fh.mu, name=leg)
    return hit


def _after(state: CrawlState, contacts: dict[str, Contact]) -> CrawlState:
    """``dataclasses.replace(state, contacts=contacts, step_index=state.step_index + 1)`` without
    its ``__init__`` (a shallow copy: the other fields are the same objects, as ``replace``
    leaves them)."""
    out = copy.copy(state)
    out.contacts = contacts
    out.step_index = state.step_index + 1
    return out


def future_radius(
    p: _Ranker, state: CrawlState, leg: str, foothold: Contact, rule: LegChoice | None = None
) -> float:
    """``CrawlPlanner.future_radius``: the radius (m) of the region the next step relies on
    once ``leg`` lands on ``foothold``; ``inf`` when no leg is left to lift, ``-inf`` when none
    could be lifted."""
    contacts = dict(state.contacts)
    contacts[leg] = foothold
    after = _after(state, contacts)
    lags = p.remaining_legs(after)
    if not lags:
        return math.inf
    if rule is None:
        rule = p.leg_choice_for(after)
    radii: dict[str, float] = {}

    def radius(x: str) -> float:
        r = radii.get(x)
        if r is None:
            r = radii[x] = p.stance_region(contacts, x).radius
        return r

    for nxt in rule.order(lags, radius):
        r = radius(nxt)
        if r > p.margin:
            return r
    return -math.inf


def rerank(p: _Ranker, state: CrawlState, leg: str, cands: list[Foothold]) -> Sequence[Foothold]:
    """The best ``options.foothold.rerank`` footholds re-ranked by the look-ahead margin (the
    cheap cost minus ``w_margin`` times the future radius, capped at three margins, in margins;
    ``REJECT`` more when that radius has no margin), the rest after them in their order: the
    order of a stable sort by that score, made lazily (``LazyList``; a candidate's
    ``terms["future_radius"]`` is set once it is scored)."""
    opt = p.options.foothold
    k = opt.rerank
    head, tail = cands[:k], cands[k:]
    if not head:
        return list(tail)
    # the step after's rule, the same for every candidate (``future_radius``)
    after = _after(state, state.contacts)
    rule = p.leg_choice_for(p._ensure_route(after))
    if isinstance(rule, BehindFirst) and leg in rule.behind:
        # the landing foot moves to the candidate, near its target: it is not the leg left
        # behind once it has landed
        rule = dataclasses.replace(rule, behind={k: b for k, b in rule.behind.items() if k != leg})
    scale = max(p.margin, 1e-9)
    cap = 3 * p.margin

    def score(fh: Foothold) -> float:
        radius = future_radius(p, state, leg, touchdown_contact(fh, leg), rule)
        future = min(radius, cap) if radius > -math.inf else -1.0
        fh.terms["future_radius"] = float(radius)
        out = fh.cost - opt.w_margin * future / scale
        if future <= p.margin:
            out += REJECT
        return out

    # the lowest score a candidate can get: its look-ahead at the cap (``score`` is monotone
    # in the future radius when ``w_margin >= 0``, rounding included)
    bounds = [fh.cost - opt.w_margin * cap / scale for fh in head]
    if not (opt.w_margin >= 0.0 and all(math.isfinite(b) for b in bounds)):
        scored = [(score(fh), fh) for fh in head]
        scored.sort(key=lambda t: t[0])
        return [fh for _, fh in scored] + tail
    return LazyList(_lazy_order(head, tail, score, bounds))


def _lazy_order(
    head: list[Foothold],
    tail: list[Foothold],
    score: Callable[[Foothold], float],
    bounds: list[float],
) -> Iterator[Foothold]:
    """``head`` in the order of a stable sort by ``score`` (computed in ``head``'s order, only
    as far as needed: candidate ``i`` scores at least ``bounds[i]``), then ``tail``."""
    scores: list[float] = []  # of head[0], head[1], ... as far as scored
    left = list(range(len(head)))  # not yet yielded, in order
    while left:
        done = [i for i in left if i < len(scores)]
        if done:
            best = min(done, key=lambda i: (scores[i], i))
            # unscored candidates come after every scored one: a tie goes to ``best``
            if all(scores[best] <= bounds[j] for j in range(len(scores), len(head))):
                yield head[best]
                left.remove(best)
                continue
        value = score(head[len(scores)])
        if math.isnan(value):  # no order to be lazy about: score the rest and sort
            scores.append(value)
            scores += [score(head[j]) for j in range(len(scores), len(head))]
            order = sorted(left, key=lambda i: scores[i])
            yield from (head[i] for i in order)
            break
        scores.append(value)
    yield from tail
