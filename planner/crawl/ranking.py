"""The foothold ranking's look-ahead: how deep the region the step after will rely on is.

The foothold search ranks its candidates by a cheap cost (``planner.crawl.footholds``); the best
few are then re-ranked by the margin of the 3-foot region of the step after (``rerank``): the
leg the leg-choice rule predicts lifts next once the foot lands there (``future_radius``). The
rule, the step after's targets and the regions that do not hold the landed foot are the same for
every candidate of a step, so they are looked up once per step (the regions by the stance's
identity, ``planner.crawl.regions.RegionCache``). World frame, metres.
"""

from __future__ import annotations

import copy
import math
from typing import Protocol

from planner.crawl.footholds import Foothold
from planner.crawl.leg_choice import LegChoice
from planner.crawl.options import CrawlOptions
from planner.crawl.regions import PlanningRegion
from planner.crawl.state import CrawlState
from stability import Contact

__all__ = ["REJECT", "future_radius", "rerank", "touchdown_contact"]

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


def rerank(p: _Ranker, state: CrawlState, leg: str, cands: list[Foothold]) -> list[Foothold]:
    """The best ``options.foothold.rerank`` footholds re-ranked by the look-ahead margin (the
    cheap cost minus ``w_margin`` times the future radius, capped at three margins, in margins;
    ``REJECT`` more when that radius has no margin), the rest after them in their order."""
    opt = p.options.foothold
    k = opt.rerank
    head, tail = cands[:k], cands[k:]
    if not head:
        return list(tail)
    # the step after's rule, the same for every candidate (``future_radius``)
    after = _after(state, state.contacts)
    rule = p.leg_choice_for(p._ensure_route(after))
    scale = max(p.margin, 1e-9)
    scored = []
    for fh in head:
        radius = future_radius(p, state, leg, touchdown_contact(fh, leg), rule)
        future = min(radius, 3 * p.margin) if radius > -math.inf else -1.0
        fh.terms["future_radius"] = float(radius)
        score = fh.cost - opt.w_margin * future / scale
        if future <= p.margin:
            score += REJECT
        scored.append((score, fh))
    scored.sort(key=lambda t: t[0])
    return [fh for _, fh in scored] + tail
