"""Certified shortcuts for the per-frame gravito-inertial check (``timing.frame_dynamics``).

``timing.dynamic_margin`` computes, for one frame, the margin (m) of the CoM in the
inscribed-pyramid gravito-inertial region of the stance for the frame's own acceleration: one
polygon projection per frame. ``frame_margins`` gives the same answer to the question the
planner asks of it (is the margin at least ``margin``?) with a few regions per shift instead of
one per frame, by a proof that covers every frame of the shift at once:

* Only the load direction matters: the frame's CoM ``c`` holds with the contacts' forces iff it
  does for the load ``L = g_vec - a`` scaled by any positive factor, so a frame is its tilt
  ``t = -a_xy / (g + a_z)`` (the load is proportional to ``(t, -1)``).
* For a fixed CoM the loads the contacts can hold form a convex cone (the forces of two loads
  add up to forces of their sum, each in its convex cone). So a CoM held for the loads of the
  corner tilts ``t_j`` is held for every load whose tilt lies in their convex hull.
* A frame's margin is at least ``b`` iff every CoM of the horizontal disc of radius ``b``
  around its CoM (at its height) is held: the region at the CoM's height is the cut of a
  prism along the load, and a horizontal shift of the CoM shifts its reference point
  (``GravitoInertialRegion.reference_points``) by the same vector.
* The check's pyramids (``edges`` sides, inscribed, oriented by the rotated contact normals so
  different at every frame) all contain the circular cone of friction ``mu cos(pi / edges)``,
  and any pyramid inscribed in that cone lies inside it.

So with the corner regions computed on the contacts' pyramids of friction ``mu cos(pi /
edges)``, a frame whose CoM has at least ``b`` in every corner region (its tilt in the hull of
the corners) has at least ``b`` in the region ``timing.dynamic_margin`` computes for it. Frames
that this does not prove to hold get their own region, as before. World frame, metres, m/s^2.

Compiled (``stability.gravito_inertial_batch.pyramid_checks``, numba), the corner regions,
the bound and the regions of the frames it leaves run in one kernel call per check; the numpy
path (numba off or still compiling) is ``frame_margins``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from planner.crawl.timing import (
    FrameDynamics,
    com_accelerations,
    dynamic_cuts,
    dynamic_margins,
    frame_dynamics,
)
from stability import Contact
from stability.contact import contact_arrays
from stability.equilibrium import GRAVITY
from stability.gravito_inertial import zmp_shifts
from stability.gravito_inertial_batch import fused, pyramid_checks
from stability.ranges import MAX_MU

#: m a corner bound must exceed the required margin by before it counts as a proof (the
#: projections are exact to rounding; this keeps a borderline frame on its own exact region)
PROOF_SLACK = 1e-9


def frame_margins(
    coms: np.ndarray,
    accelerations: np.ndarray,
    contacts: Sequence[Contact],
    edges: int,
    margin: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Per frame (CoMs (n, 3), accelerations (n, 3)): a margin (m) and whether it is exact.

    Where ``exact`` is False the margin is a proven lower bound of at least ``margin`` on what
    ``timing.dynamic_margin(contacts, com, acceleration, edges)`` returns (module docstring);
    elsewhere it is that function's value itself. Either way ``value >= margin`` exactly when
    ``dynamic_margin >= margin``."""
    c = np.asarray(coms, dtype=float).reshape(-1, 3)
    acc = np.asarray(accelerations, dtype=float).reshape(-1, 3)
    n = len(c)
    out = np.full(n, -np.inf)
    exact = np.ones(n, dtype=bool)
    bound = _corner_bound(c, acc, contacts, edges) if n > 2 else np.full(n, -np.inf)
    proved = bound >= margin + PROOF_SLACK
    out[proved] = bound[proved]
    exact[proved] = False
    rest = np.flatnonzero(~proved)
    if len(rest):  # the frames left, in one compiled call
        out[rest] = dynamic_margins(contacts, c[rest], acc[rest], edges)
    return out, exact


def checked_frame_dynamics(
    coms: np.ndarray,
    dt: float,
    height: float,
    contacts: Sequence[Contact] | None,
    edges: int,
    margin: float,
    before: np.ndarray | None = None,
    after: np.ndarray | None = None,
) -> FrameDynamics:
    """``timing.frame_dynamics`` for a check against ``margin`` (m): the same accelerations
    and ZMP shifts, and region margins exact below ``margin`` and a proven bound of at least
    ``margin`` otherwise (``FrameDynamics.exact`` says which), so ``FrameDynamics.worst(margin,
    share)`` answers exactly as it does on ``frame_dynamics``'s result, for a few regions per
    call (compiled: ``stability.gravito_inertial_batch.pyramid_checks``; else
    ``frame_margins``). Force limits: ``frame_dynamics`` itself."""
    if not contacts or any(c.force_limits is not None for c in contacts):
        return frame_dynamics(coms, dt, height, contacts, edges, before, after)
    acc = com_accelerations(coms, dt, before, after)
    if fused():  # the corner bound and the frames left in one compiled call
        p, n, mu = contact_arrays(contacts)
        c = np.asarray(coms, dtype=float).reshape(-1, 3)
        at_least = margin + PROOF_SLACK if len(c) > 2 else None
        m, z, exact = pyramid_checks(p, n, np.minimum(mu, MAX_MU), acc, c, edges, height, at_least)
        return FrameDynamics(acc, z, m, exact)
    z = zmp_shifts(height, acc)
    m, exact = frame_margins(coms, acc, contacts, edges, margin)
    return FrameDynamics(acc, z, m, exact)


def _corner_bound(
    coms: np.ndarray, acc: np.ndarray, contacts: Sequence[Contact], edges: int
) -> np.ndarray:
    """The smallest margin (m) of each CoM over the regions of the corners of a box around the
    frames' tilts, on the narrowed pyramids (``-inf`` where no bound is found)."""
    lift = GRAVITY + acc[:, 2]
    if np.any(lift <= 0.0):
        return np.full(len(coms), -np.inf)
    tilt = -acc[:, :2] / lift[:, None]
    far = int(np.argmax(np.einsum("ij,ij->i", tilt, tilt)))
    size = float(np.linalg.norm(tilt[far]))
    u = tilt[far] / size if size > 1e-12 else np.array([1.0, 0.0])
    v = np.array([-u[1], u[0]])
    s, lat = tilt @ u, tilt @ v
    corners: list[np.ndarray] = []
    for along in (float(s.min()), float(s.max())):
        for across in (float(lat.min()), float(lat.max())):
            t = along * u + across * v
            if not any(np.array_equal(t, x) for x in corners):
                corners.append(t)
    # the horizontal accelerations whose loads g_vec - a are along (t, -1)
    a_t = np.array([[-GRAVITY * t[0], -GRAVITY * t[1], 0.0] for t in corners])
    cuts = dynamic_cuts(contacts, a_t, edges, math.cos(math.pi / edges))
    if cuts is None or not cuts.held.all():
        return np.full(len(coms), -np.inf)
    best = np.full(len(coms), np.inf)
    for i in range(len(corners)):
        best = np.minimum(best, cuts.margins_of(i, coms))
    return best


__all__ = ["PROOF_SLACK", "checked_frame_dynamics", "frame_margins"]
