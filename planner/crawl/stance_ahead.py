"""Will a foothold's leg hit an edge later, while its foot stays down and the body walks on?

A foot that lands just past a stair rim (or a stone's) can clear the rim at touchdown and yet
have its shin cross it a step or two later, when the body has moved on and the leg has turned
about the foot: a shin trailing behind its foot (a1's and go2's knees point backwards) then
sweeps through the corner of the tread behind. Raising the swing cannot cure that; a foothold
farther from the rim does. ``clearance_ahead`` looks at the leg alone with its foot sphere held
on a candidate and the body moved along the direction of motion by the ``advances`` (m); the
foothold search's candidates are then re-ordered so that the ones whose leg stays clear are
tried first (``clear_first``). World frame, metres; configurations in Pinocchio's order.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol, TypeVar

import numpy as np

from planner.crawl.collisions import LegCollisions
from planner.crawl.footholds import Foothold, search_footholds
from planner.crawl.kinematics import CrawlKinematics, StepReach
from planner.crawl.ranking import LazyList

__all__ = [
    "ADVANCES",
    "AHEAD_MARGIN",
    "EDGE_WIDENINGS",
    "clear_first",
    "clear_tries",
    "clearance_ahead",
    "clearances_ahead",
]

#: strides the body is moved on, from the pose it will have when the foot lands (back too: the
#: body sways back to lift a front leg)
ADVANCES = (-0.5, 0.0, 0.5, 1.0)
#: m of clearance asked at those poses: the later poses also tilt and sink a little
AHEAD_MARGIN = 0.005
#: m added to the foothold search's edge radius, one after the other, when no candidate is clear
EDGE_WIDENINGS = (0.03, 0.06, 0.09, 0.12)
#: when neither the best candidates nor the widened searches have a clear one: how many of the
#: search's candidates (in its cheap order) are looked through for clear ones, and how many
#: of those are tried first (a foothold on a hurdle's top or short of it, not past it)
DEEP_SPOTS, DEEP_CLEAR = 180, 4
_IK_TOL = 1e-4  #: m: a body pose that leaves the foot off its spot is out of this check's scope


def clearance_ahead(
    kin: CrawlKinematics,
    collisions: LegCollisions,
    q: np.ndarray,
    leg: str,
    centre: np.ndarray,
    base: np.ndarray,
    rot: np.ndarray,
    shifts: Sequence[np.ndarray],
) -> float:
    """The worst clearance (m) of ``leg``'s capsules (its foot on the terrain: the stance rule
    of ``LegCollisions``) with its foot sphere centre on ``centre`` and the base at ``base +
    s`` (rotation ``rot``) for each horizontal shift ``s`` of ``shifts``; ``inf`` when no such
    pose reaches the foot (reach is checked elsewhere)."""
    return clearances_ahead(kin, collisions, q, leg, [centre], base, rot, shifts)[0]


def clearances_ahead(
    kin: CrawlKinematics,
    collisions: LegCollisions,
    q: np.ndarray,
    leg: str,
    centres: Sequence[np.ndarray],
    base: np.ndarray,
    rot: np.ndarray,
    shifts: Sequence[np.ndarray],
) -> list[float]:
    """``clearance_ahead`` of each of ``centres`` (m), the configurations of all of them
    checked in one ``check_many`` call (its reports do not depend on what else it checks)."""
    axis = kin.plane_axis[leg]
    rot = np.asarray(rot, dtype=float)
    # the base poses (the same for every centre) and their configurations
    poses = []
    for s in shifts:
        p = np.asarray(base, dtype=float).copy()
        p[:2] += np.asarray(s, dtype=float)[:2]
        poses.append((p, kin.with_base(q, p, rot)))
    qs: list[np.ndarray] = []
    owner: list[int] = []
    for k, centre in enumerate(centres):
        for p, qp in poses:
            sol = kin.solve_feet(qp, {leg: centre})
            if sol.worst > _IK_TOL and axis is not None:
                # A planar leg (no abduction) reaches only its plane: the body, shifted along
                # the heading with a slight yaw or sway, carries the plane a little off the
                # foot (0.2 to 0.3 mm on solo8, enough to skip every pose and call the leg
                # clear). Move the base across to the foot, as the walk's own body poses do.
                n = rot @ np.asarray(axis, dtype=float)
                p2 = p + n * float(n @ sol.residuals[leg])
                sol = kin.solve_feet(kin.with_base(q, p2, rot), {leg: centre})
            if sol.worst <= _IK_TOL:
                qs.append(sol.q)
                owner.append(k)
    out = [math.inf] * len(centres)
    if qs:
        reports = collisions.check_many(qs, (leg,), legs=(leg,), base=False)
        for k, r in zip(owner, reports, strict=True):
            out[k] = min(out[k], r.clearance)
    return out


def _shifts(heading: np.ndarray, stride: float) -> list[np.ndarray]:
    """The body's horizontal shifts (m): ``ADVANCES`` strides along the unit ``heading``."""
    h = np.asarray(heading, dtype=float)[:2]
    n = float(np.linalg.norm(h))
    h = h / n if n > 1e-9 else np.array([1.0, 0.0])
    return [a * stride * h for a in ADVANCES]


def clear_first(
    kin: CrawlKinematics,
    collisions: LegCollisions,
    q: np.ndarray,
    leg: str,
    candidates: Sequence[tuple[np.ndarray, np.ndarray]],
    base: np.ndarray,
    rot: np.ndarray,
    heading: np.ndarray,
    stride: float,
) -> tuple[list[int], int]:
    """The candidates' indices and how many are clear: those whose leg stays clear of the
    terrain (``clearance_ahead`` >= ``AHEAD_MARGIN`` for the body moved on by ``ADVANCES``
    strides along the unit ``heading``) first, each group in its given order.
    ``candidates``: (contact point, unit normal) pairs."""
    shifts = _shifts(heading, stride)
    radius = kin.radius[leg]
    clear: list[int] = []
    hit: list[int] = []
    centres = [
        np.asarray(point, dtype=float) + radius * np.asarray(normal, dtype=float)
        for point, normal in candidates
    ]
    found = clearances_ahead(kin, collisions, q, leg, centres, base, rot, shifts)
    for i, c in enumerate(found):
        (clear if c >= AHEAD_MARGIN else hit).append(i)
    return clear + hit, len(clear)


class _Spot(Protocol):
    position: np.ndarray
    normal: np.ndarray


S = TypeVar("S", bound=_Spot)


def clear_tries(
    kin: CrawlKinematics,
    collisions: LegCollisions,
    q: np.ndarray,
    leg: str,
    tries: Sequence[S],
    base: np.ndarray,
    rot: np.ndarray,
    heading: np.ndarray,
    stride: float,
    research: Callable[[float], Sequence[S]],
    deeper: Callable[[], Sequence[S]] | None = None,
) -> Sequence[S]:
    """The footholds to try, in order: ``tries`` (best first) with the clear ones first
    (``clear_first``); when some are not clear, the clear ones among the best ``len(tries)`` of
    ``research(extra)`` (the search again with its edge radius grown by ``extra`` m, for each of
    ``EDGE_WIDENINGS`` until one gives some) go before those: a foothold farther from the
    rim. When none of those is clear either, the first ``DEEP_CLEAR`` clear ones among the first
    ``DEEP_SPOTS`` of ``deeper()`` (the search's candidates beyond its best few) do: a1 on the
    issue-12 hurdles had its 12 best RF spots all 8 cm past a 6 cm bar, each with its shin
    in the bar (35 to 39 mm), the wider searches only farther past it, while spots on the bar's
    8 cm top were clear. Made lazily (``planner.crawl.ranking.LazyList``): a foothold's
    clearance is checked, and a search widened, only when the order up to the asked place
    depends on it (a clearance does not depend on what else is checked: ``clearances_ahead``)."""
    return LazyList(_clear_tries(kin, collisions, q, leg, tries, base, rot, heading, stride,
                                 research, deeper))  # fmt: skip


def _clear_tries(
    kin: CrawlKinematics,
    collisions: LegCollisions,
    q: np.ndarray,
    leg: str,
    tries: Sequence[S],
    base: np.ndarray,
    rot: np.ndarray,
    heading: np.ndarray,
    stride: float,
    research: Callable[[float], Sequence[S]],
    deeper: Callable[[], Sequence[S]] | None = None,
) -> Iterator[S]:
    shifts = _shifts(heading, stride)
    radius = kin.radius[leg]

    def clear(f: S) -> bool:
        centre = np.asarray(f.position, dtype=float) + radius * np.asarray(f.normal, dtype=float)
        c = clearances_ahead(kin, collisions, q, leg, [centre], base, rot, shifts)[0]
        return c >= AHEAD_MARGIN

    hit: list[S] = []
    count = 0
    for f in tries:
        count += 1
        if clear(f):
            yield f
        else:
            hit.append(f)
    if not hit:
        return
    # Some (or all) hit later: the clear ones of a search farther from the rims go before
    # them (a clear candidate may still fail its step; a hit one leads to a stuck step later:
    # solo8 on a 4 cm step took a hind foot 5.5 cm before the riser whose shin met the rim
    # two steps on).
    any_clear = len(hit) < count  # some of the tries are clear
    for extra in EDGE_WIDENINGS:
        found = False
        for f in research(extra)[:count]:
            if clear(f):
                found = True
                yield f
        if found:
            any_clear = True
            break
    if not any_clear and deeper is not None:
        taken = {tuple(np.round(np.asarray(f.position, dtype=float), 6)) for f in hit}
        more = 0
        for f in deeper()[:DEEP_SPOTS]:
            if more >= DEEP_CLEAR:
                break
            if tuple(np.round(np.asarray(f.position, dtype=float), 6)) in taken:
                continue
            if clear(f):
                more += 1
                yield f
    yield from hit


class _Planner(Protocol):
    """What ``ordered_tries`` needs of the planner."""

    kin: CrawlKinematics
    collisions: LegCollisions | None
    stride: float
    terrain: Any
    options: Any

    def _rerank(self, state: Any, leg: str, cands: list[Foothold]) -> Sequence[Foothold]: ...


def ordered_tries(
    p: _Planner,
    state: Any,
    leg: str,
    tries: Sequence[Foothold],
    target_xy: np.ndarray,
    heading: np.ndarray,
    reachable: StepReach,
    pose: tuple[np.ndarray, np.ndarray],
) -> Sequence[Foothold]:
    """``clear_tries`` for the planner's step of ``leg`` towards ``target_xy``: its foothold
    search again (``search_footholds``, re-ranked) with wider rims when none is clear.
    ``pose``: the body position and rotation expected when the foot lands."""
    assert p.collisions is not None
    opt = p.options.foothold
    radius = p.kin.radius[leg]
    edge_r = radius + 0.012 if opt.edge_radius is None else opt.edge_radius

    def research(extra: float) -> Sequence[Foothold]:
        wide = dataclasses.replace(opt, edge_radius=edge_r + extra)
        found = search_footholds(p.terrain, target_xy, heading, radius, p.kin.leg_length,
                                 reachable, wide)  # fmt: skip
        return p._rerank(state, leg, found.candidates)

    def deeper() -> Sequence[Foothold]:
        many = dataclasses.replace(opt, rerank=max(opt.rerank, math.ceil(DEEP_SPOTS / 3)))
        return search_footholds(p.terrain, target_xy, heading, radius, p.kin.leg_length,
                                reachable, many).candidates  # fmt: skip

    return clear_tries(p.kin, p.collisions, state.q, leg, tries, pose[0], pose[1], heading,
                       p.stride, research, deeper)  # fmt: skip
