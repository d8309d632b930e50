"""What a replay draws, computed once: the distinct stances and regions, the polyhedral outlines,
whether each frame's CoM is inside, the force witness of each frame and the actuation-aware
regions the frames carry (``ReplayFrame.actuation``).

Regions and witnesses are display aids: a stance whose region cannot be computed is drawn
without it (with a warning), never fails the replay.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

import stability
from planner.replay.frame import ReplayFrame
from stability import Contact, FeasibleRegion
from stability.errors import InputError

FloatArray = NDArray[np.float64]


@dataclass
class Prepared:
    """A replay's drawing plan: frames map to distinct stances and regions (xy polygons, m)."""

    frames: list[ReplayFrame]
    stance_of: list[int]  # frame -> stance index
    stances: list[list[Contact]]
    region_of: list[int]  # frame -> region index (-1: none)
    regions: list[FloatArray]
    polyhedral: list[dict[int, FloatArray]]  # per stance
    inside: list[bool]
    forces: list[dict[str, FloatArray]]
    polyhedral_only: list[int]  # stances with polyhedral outlines but no exact region drawn
    actuation_of: list[int] = field(default_factory=list)  # frame -> actuation region (-1: none)
    actuation: list[FloatArray] = field(default_factory=list)  # distinct actuation polygons


def prepare(frames: list[ReplayFrame], edges: tuple[int, ...], mass: float) -> Prepared:
    """Group validated ``frames`` by stance and region, compute the exact region of stances
    whose frames carry none, the polyhedral outlines for ``edges`` and the force witness
    (newtons, for a robot of ``mass`` kg) of frames that carry no forces."""
    stances: list[list[Contact]] = []
    keys: dict[tuple, int] = {}
    stance_of = []
    for fr in frames:
        key = _stance_key(fr.contacts)
        if key not in keys:
            keys[key] = len(stances)
            stances.append(list(fr.contacts))
        stance_of.append(keys[key])

    exact_cache: dict[int, FeasibleRegion | None] = {}
    regions: list[FloatArray] = []
    region_keys: dict[bytes, int] = {}
    region_of = []
    inside = []
    for i, fr in enumerate(frames):
        reg = fr.region
        s = stance_of[i]
        if reg is None:
            if s not in exact_cache:
                exact_cache[s] = _try_region(stances[s], "exact", 8)
            reg = exact_cache[s]
        k = _intern_polygon(reg, region_keys, regions)
        region_of.append(k)
        com_xy = np.asarray(fr.com, dtype=float)[:2]
        inside.append(reg is not None and k >= 0 and bool(reg.contains(com_xy)))

    polyhedral: list[dict[int, FloatArray]] = []
    for st in stances:
        d: dict[int, FloatArray] = {}
        for e in edges:
            r = _try_region(st, "polyhedral", e)
            if r is not None and len(r.vertices) >= 3:
                d[e] = np.asarray(r.vertices, dtype=float)
        polyhedral.append(d)

    forces = [_frame_forces(fr, stances[stance_of[i]], mass) for i, fr in enumerate(frames)]
    with_region = {stance_of[i] for i in range(len(frames)) if region_of[i] >= 0}
    polyhedral_only = [s for s, d in enumerate(polyhedral) if d and s not in with_region]
    actuation_of, actuation = _actuation_polygons(frames)
    return Prepared(
        frames, stance_of, stances, region_of, regions, polyhedral, inside, forces,
        polyhedral_only, actuation_of, actuation,
    )  # fmt: skip


def _actuation_polygons(frames: list[ReplayFrame]) -> tuple[list[int], list[FloatArray]]:
    """frame -> index of its distinct actuation-aware polygon (-1: none or empty), and the
    polygons (xy, m)."""
    polys: list[FloatArray] = []
    keys: dict[bytes, int] = {}
    of = [_intern_polygon(getattr(fr, "actuation", None), keys, polys) for fr in frames]
    return of, polys


def _intern_polygon(
    reg: FeasibleRegion | None, keys: dict[bytes, int], polys: list[FloatArray]
) -> int:
    """The index of ``reg``'s polygon among the distinct ``polys`` (vertices rounded to 1e-9 m;
    appended when new), or -1 for no region, an empty one or fewer than three vertices."""
    if reg is None or reg.is_empty or len(reg.vertices) < 3:
        return -1
    v = np.round(np.asarray(reg.vertices, dtype=float), 9)
    k = v.tobytes()
    if k not in keys:
        keys[k] = len(polys)
        polys.append(v)
    return keys[k]


def _frame_forces(fr: ReplayFrame, contacts: list[Contact], mass: float) -> dict[str, FloatArray]:
    if fr.forces is not None:
        out = {}
        for leg, f in fr.forces.items():
            a = np.asarray(f, dtype=float).reshape(-1)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise InputError(f"forces[{leg!r}]: expected 3 finite newtons, got {f!r}")
            out[str(leg)] = a
        return out
    try:
        w = stability.force_witness(contacts, np.asarray(fr.com, dtype=float)[:2], mass=mass)
    except Exception as exc:  # a display aid: never fail the replay on it
        warnings.warn(f"replay: no force witness ({exc})", stacklevel=3)
        return {}
    if w is None:
        return {}
    return {c.name or f"c{i}": np.asarray(w.forces[i], dtype=float) for i, c in enumerate(contacts)}


def _try_region(contacts, method: str, edges: int) -> FeasibleRegion | None:
    try:
        return stability.feasible_region(contacts, method=method, edges=edges)
    except Exception as exc:  # a display aid: draw what we can, say what we could not
        warnings.warn(f"replay: no {method} region for this stance ({exc})", stacklevel=3)
        return None


def _stance_key(contacts: Sequence[Contact]) -> tuple:
    return tuple(
        (c.name, *np.round(c.position, 6).tolist(), *np.round(c.normal, 6).tolist(), round(c.mu, 6))
        for c in contacts
    )
