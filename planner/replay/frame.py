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
    """

    t: float
    q: ArrayLike
    contacts: list[Contact]
    com: ArrayLike
    region: FeasibleRegion | None = None
    forces: Mapping[str, ArrayLike] | None = None
    swing_foot: ArrayLike | None = None
    label: str = field(default="", compare=False)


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
