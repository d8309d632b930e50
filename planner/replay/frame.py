"""One instant of a replay (``ReplayFrame``) and the checks every replay runs on its input.

World frame, z up, metres, seconds, newtons.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from stability import Contact, FeasibleRegion
from stability.errors import InputError


@dataclass
class ReplayFrame:
    """One instant of a replay (world frame, metres, seconds, newtons).

    Attributes:
        t: time (s), increasing along the sequence.
        q: robot configuration (nq,), base quaternion x y z w.
        contacts: the stance's contacts (their ``name`` is the leg).
        com: whole-body CoM (3,).
        region: the exact feasible region of the stance; computed when None.
        forces: force witness per leg (N), or None (computed when the stability package offers
            ``force_witness``; otherwise no arrows).
        swing_foot: the swing foot's position (3,) or None.
        actuation: the actuation-aware region of the stance at this q (the legs' torque limits,
            ``planner.actuation``), drawn in its own colour when given; never computed here.
    """

    t: float
    q: ArrayLike
    contacts: list[Contact]
    com: ArrayLike
    region: FeasibleRegion | None = None
    forces: Mapping[str, ArrayLike] | None = None
    swing_foot: ArrayLike | None = None
    label: str = field(default="", compare=False)
    actuation: FeasibleRegion | None = None


def validate_frames(frames: Sequence[ReplayFrame]) -> list[ReplayFrame]:
    """The frames as a list, or an :class:`InputError` naming the first bad one (times finite
    and non-decreasing, a finite 3-vector CoM, at least one contact, a 3-vector swing foot)."""
    out = list(frames)
    if not out:
        raise InputError("frames: need at least one ReplayFrame, got none")
    prev = -np.inf
    for i, fr in enumerate(out):
        if not isinstance(fr, ReplayFrame):
            raise InputError(f"frames[{i}]: expected a ReplayFrame, got {type(fr).__name__}")
        t = float(fr.t)
        if not np.isfinite(t) or t < prev:
            raise InputError(
                f"frames[{i}].t: times must be finite and non-decreasing, got {fr.t!r}"
            )
        prev = t
        com = np.asarray(fr.com, dtype=float).reshape(-1)
        if com.shape != (3,) or not np.all(np.isfinite(com)):
            raise InputError(f"frames[{i}].com: expected 3 finite numbers, got {fr.com!r}")
        if not fr.contacts:
            raise InputError(f"frames[{i}].contacts: need at least one contact")
        if fr.swing_foot is not None and np.asarray(fr.swing_foot, dtype=float).size != 3:
            raise InputError(f"frames[{i}].swing_foot: expected 3 numbers, got {fr.swing_foot!r}")
    return out


def validate_edges(edges: Sequence[int]) -> tuple[int, ...]:
    """Pyramid sizes for the polyhedral outlines: integers >= 3 (never booleans)."""
    out = []
    for e in edges:
        if isinstance(e, bool) or not isinstance(e, (int, np.integer)) or e < 3:
            raise InputError(f"polyhedral_edges: each must be an integer >= 3, got {e!r}")
        out.append(int(e))
    return tuple(out)


@dataclass
class RobotTrack:
    """A robot drawn along its own timeline (a simulated run beside the plan).

    Attributes:
        path: its scene path under ``/crawlstance`` (``"robot"`` is the plan's robot).
        times: (n,) seconds, non-decreasing.
        qs: (n, nq) configurations, base quaternion x y z w (Pinocchio's order).
        opacity: 1 for a solid robot, below 1 for a translucent one.
        tint: one colour (0xRRGGBB) for every part, or None for the URDF's colours.
        face_budget: triangles of its meshes (a translucent ghost needs fewer).
    """

    path: str
    times: ArrayLike
    qs: ArrayLike
    opacity: float = 1.0
    tint: int | None = None
    face_budget: int | None = None


def validate_track(track: RobotTrack, nq: int) -> tuple[np.ndarray, np.ndarray]:
    """(times (n,), qs (n, nq)) of ``track``, or an :class:`InputError` naming what is wrong."""
    where = f"robot track {track.path!r}"
    t = np.asarray(track.times, dtype=float).reshape(-1)
    qs = np.asarray(track.qs, dtype=float)
    if qs.ndim != 2 or qs.shape != (len(t), nq):
        raise InputError(
            f"{where}: expected {len(t)} configurations of {nq} values, got {qs.shape}"
        )
    if len(t) == 0:
        raise InputError(f"{where}: has no configurations")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise InputError(f"{where}: times must be finite and non-decreasing")
    if not np.all(np.isfinite(qs)):
        raise InputError(f"{where}: configurations must be finite")
    if not (0.0 < float(track.opacity) <= 1.0):
        raise InputError(f"{where}: opacity must be in (0, 1], got {track.opacity!r}")
    return t, qs
