"""The lift-off leg rule: which of the legs that still have progress to make lifts next.

One rule serves both the planner's choice of the next leg (``CrawlPlanner.next_step``) and its
look-ahead (the foothold re-ranking predicts the leg that will lift after this one with the
same rule), so changing the rule changes both. A rule orders candidate legs lazily: it asks
for a leg's region radius (the depth, m, of the deepest known point of the region of the
other three feet, computed on demand and cached by the planner) only when it needs it.

A new rule: a class with ``order(lags, radius)`` (see ``ProgressFirst``), registered in
``LEG_CHOICES``; ``CrawlOptions(leg_choice=name)`` selects it.

The crawl order that breaks ties is the one for walking forward; ``crawl_order_for`` turns it
to the direction of motion in the body frame (backwards it reverses: front legs lead), and the
planner builds the rule with that order.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol


class LegChoice(Protocol):
    """Orders the legs that may lift, best first."""

    def order(self, lags: Mapping[str, float], radius: Callable[[str], float]) -> Iterator[str]:
        """Yield the legs of ``lags`` (leg -> metres it lags behind its nominal foothold, along
        the heading) best first; ``radius(leg)`` is that leg's region radius (m)."""
        ...


@dataclass(frozen=True)
class ProgressFirst:
    """Rank by progress (how far the leg lags, in eighths of a stride), then by the region's
    radius (to the millimetre), then by the crawl order. On symmetric flat ground the radii tie
    and the crawl order decides."""

    stride: float  #: m
    crawl_order: tuple[str, ...]

    def order(self, lags: Mapping[str, float], radius: Callable[[str], float]) -> Iterator[str]:
        quantum = 0.125 * self.stride
        buckets: dict[int, list[str]] = {}
        for leg, lag in lags.items():
            buckets.setdefault(math.floor(lag / quantum + 1e-9), []).append(leg)
        for bucket in sorted(buckets, reverse=True):
            legs = buckets[bucket]
            depth = {leg: round(radius(leg), 3) for leg in legs}
            yield from sorted(legs, key=lambda leg: (-depth[leg], self.crawl_order.index(leg)))


@dataclass(frozen=True)
class BehindFirst:
    """``rule`` with the lag of a leg whose foot is more than ``beyond`` m behind its nominal
    place taken as that distance (``behind``: leg -> metres along its heading, not capped at a
    stride like the lags): a target is at most one
    stride ahead of its foot, so a leg left strides behind lags by one stride like a leg that
    just stepped, and the region-radius tie-break kept it last while the others walked on (go2
    on the issue-12 stones: RH stood at x = 0.35 for 13 steps, until no foothold of it was
    reachable from the body 50 cm ahead)."""

    rule: LegChoice
    behind: Mapping[str, float]
    #: m: only a foot farther behind than this counts by how far behind it is (a leg left
    #: behind); the others keep their lags (a walk with no leg left behind is unchanged)
    beyond: float = 0.0

    def order(self, lags: Mapping[str, float], radius: Callable[[str], float]) -> Iterator[str]:
        full = {}
        for leg, lag in lags.items():
            b = self.behind.get(leg, lag)
            full[leg] = b if b > max(lag, self.beyond) else lag
        return self.rule.order(full, radius)


#: rule name -> factory(stride (m), crawl order)
LEG_CHOICES: dict[str, Callable[[float, tuple[str, ...]], LegChoice]] = {
    "progress": ProgressFirst,
}


def make_leg_choice(name: str, stride: float, crawl_order: tuple[str, ...]) -> LegChoice:
    """The rule registered as ``name``."""
    return LEG_CHOICES[name](stride, crawl_order)


#: the feet counter-clockwise seen from above (LF front left, LH hind left, ...)
_CCW = ("LF", "LH", "RH", "RF")


def crawl_order_for(order: Sequence[str], direction: Sequence[float] | None) -> tuple[str, ...]:
    """The forward crawl ``order`` for motion along ``direction`` (unit (2,) body frame; ``None``
    or forward: unchanged). The robot's quarter turn nearest the direction decides: each role
    of the forward order (e.g. "the hind left leg lifts first") is played by the leg that
    stands there once the forward direction is turned onto the motion's. Backwards it is the
    forward order reversed as a cycle (RF, RH, LF, LH for LH, LF, RH, RF)."""
    if direction is None:
        return tuple(order)
    k = round(math.atan2(float(direction[1]), float(direction[0])) / (0.5 * math.pi)) % 4
    return tuple(_CCW[(_CCW.index(leg) + k) % 4] for leg in order)


def preferred_first(
    order: Iterable[str], prefer: Sequence[str], lags: Mapping[str, float]
) -> Iterator[str]:
    """The legs of ``prefer`` that may lift (keys of ``lags``), then the rest of ``order``: the
    walk's backtracking makes a leg left behind step first (``planner.crawl.backtrack``)."""
    first = [leg for leg in prefer if leg in lags]
    yield from first
    yield from (leg for leg in order if leg not in first)
