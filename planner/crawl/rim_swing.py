"""The swing shaped to the rims it crosses: the lowest smooth path of the foot sphere's centre
over the terrain and its edges (stair nosings, block rims) between two footholds.

The path lies in the vertical plane through the two sphere centres. Over each point of the
straight horizontal line between them, the centre must be high enough that the sphere clears
the terrain under its footprint and every edge corner by the wanted clearance, ramping up from
zero straight above the footholds (the checks of ``swing.swing_trajectory``). The path is the
upper concave hull of those heights (the tightest path that is never lower: it rises as
steeply as the nearest rim asks, passes over the rim at the clearance and descends onto the
tread, its highest point over the rim, not at mid-swing), its corners rounded, then raised
back onto the heights where the rounding dipped below them. The foot moves along it with a C2
smootherstep in arc length (zero speed and acceleration at both ends). World frame, metres.
"""

from __future__ import annotations

import numpy as np

RIM = "rim"  #: the name of this arc shape among ``swing.OVERLAPS``'s arcs
#: points of the height envelope along the horizontal line (fine: between two points a steep
#: descent past a nosing cuts its clearance circle, by 0.5 mm at 97 points over 16 cm)
RIM_POINTS = 321
RIM_MARGIN = 0.003  #: m kept above the envelope (the checks are sampled elsewhere)
ROUNDINGS = 4  #: rounds of the rounding (``rim_profile``)
ROUND = 0.006  #: m, half-width of the corner rounding (a moving average along the line)


def rim_heights(
    ca: np.ndarray,
    cb: np.ndarray,
    u: np.ndarray,
    tops: np.ndarray,
    edges: np.ndarray,
    radius: float,
    clearance: float,
) -> np.ndarray:
    """The lowest centre height (m) at each fraction ``u`` (n,) of the horizontal line from
    ``ca`` to ``cb`` (sphere centres (3,)): ``tops`` (n,) the highest terrain under the
    footprint there, ``edges`` (m, 3) the terrain's edge corners near the line. The wanted gap
    ramps from zero over a foothold to ``clearance`` at ``radius + clearance / 2`` from it
    horizontally (``swing.swing_trajectory``'s edge rule); the ends are the centres' heights."""
    xy = ca[:2] + u[:, None] * (cb[:2] - ca[:2])
    d_end = np.minimum(np.linalg.norm(xy - ca[:2], axis=1), np.linalg.norm(xy - cb[:2], axis=1))
    want = clearance * np.minimum(1.0, d_end / (radius + 0.5 * clearance + 1e-12))
    # off the footholds (beyond radius + 1 cm) the gap over the terrain is at least c / 2
    want_gap = np.where(d_end > radius + 0.01, np.maximum(want, 0.5 * clearance), want)
    z = tops + radius + want_gap + RIM_MARGIN
    if len(edges):
        reach = radius + want + RIM_MARGIN
        dh = np.linalg.norm(xy[:, None, :] - edges[None, :, :2], axis=2)
        over = np.sqrt(np.maximum(reach[:, None] ** 2 - dh**2, 0.0))
        zc = np.where(dh < reach[:, None], edges[None, :, 2] + over, -np.inf)
        z = np.maximum(z, zc.max(axis=1))
    z[0], z[-1] = ca[2], cb[2]
    return np.asarray(z, dtype=float)


def upper_hull(t: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The upper concave hull of the points ``(t, z)`` (``t`` increasing) evaluated at ``t``:
    the least concave function not below any point."""
    keep: list[int] = []
    for i in range(len(t)):
        while len(keep) >= 2:
            j, k = keep[-2], keep[-1]
            # drop k when it lies on or below the chord from j to i
            if (z[k] - z[j]) * (t[i] - t[j]) <= (z[i] - z[j]) * (t[k] - t[j]):
                keep.pop()
            else:
                break
        keep.append(i)
    return np.interp(t, t[keep], z[keep])


def rim_profile(t: np.ndarray, need: np.ndarray) -> np.ndarray:
    """Heights over the horizontal distances ``t`` (n,) (from 0 to the line's length) that are
    never below ``need`` (n,): the upper hull, its corners rounded by a moving average of
    half-width ``ROUND`` (narrower near the ends, which stay put). Where the rounding dips
    below ``need`` the dip is added to ``need`` there and the hull rounded again (a few
    rounds), and what is left of a dip is filled (the path never below ``need``)."""
    length = float(t[-1])
    if length <= 0.0:
        return upper_hull(t, need)
    half = np.minimum(ROUND, np.minimum(t, length - t))
    window = t[:, None] + half[:, None] * np.linspace(-1.0, 1.0, 9)[None, :]
    lifted = need.copy()
    for _ in range(ROUNDINGS):
        hull = upper_hull(t, lifted)
        smooth = np.interp(window.ravel(), t, hull).reshape(window.shape).mean(axis=1)
        dip = need - smooth
        if float(np.max(dip)) <= 0.0:
            break
        lifted = lifted + np.maximum(dip, 0.0)
    return np.asarray(np.maximum(smooth, need), dtype=float)


def rim_centers(
    ca: np.ndarray,
    cb: np.ndarray,
    s: np.ndarray,
    u: np.ndarray,
    need: np.ndarray,
) -> np.ndarray:
    """Sphere centres (len(s), 3) at the phases ``s`` along the path over ``need`` (the
    heights ``rim_heights`` gives at the fractions ``u`` of the horizontal line), moving with
    a C2 smootherstep of the arc length."""
    length = float(np.linalg.norm(cb[:2] - ca[:2]))
    t = u * length
    z = rim_profile(t, need)
    dense = np.linspace(0.0, 1.0, 8 * len(u))
    zd = np.interp(dense, u, z)
    pts = np.column_stack((ca[:2] + dense[:, None] * (cb[:2] - ca[:2]), zd))
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    x = np.clip(s, 0.0, 1.0)
    frac = x * x * x * (x * (6.0 * x - 15.0) + 10.0)
    at = frac * arc[-1]
    out = np.column_stack([np.interp(at, arc, pts[:, k]) for k in range(3)])
    out[0], out[-1] = ca, cb
    return out
