"""Shift timing: how long a body shift takes so that the plan holds with its own accelerations.

A shift moves the base along a minimum-jerk profile ``s(u) = 10 u^3 - 15 u^4 + 6 u^5``
(``u = t / T``): zero velocity and acceleration at both ends, so the lift-off pose at the end
of the shift is reached at rest, where the static 3-foot region (with the margin) holds. Its
peak acceleration is ``MIN_JERK_PEAK D / T^2`` for a CoM travel ``D``. The duration is the
shortest multiple of ``dt`` that is at least ``minimum`` and keeps the peak below
``max_acceleration``; the frames are then checked as emitted (finite differences of the CoM
the kinematics produce) and the shift is lengthened until every frame passes:

    * the ZMP shift ``h |a~| / (g + a^z)`` (``stability.gravito_inertial.zmp_shift``, ``h`` the
      CoM height over the contacts' mean) is at most ``zmp_share`` times the margin;
    * with ``contacts`` given, the CoM lies in the gravito-inertial region of its own
      acceleration (docs/math.md §14; inscribed pyramids, a conservative region) with at least
      the margin.

World frame, metres, seconds, m/s^2.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from planner.crawl.options import CrawlOptions
from planner.crawl.regions import with_friction_reserve
from stability import Contact, GravitoInertialRegion, gravito_inertial_region
from stability.contact import contact_arrays
from stability.equilibrium import GRAVITY
from stability.errors import InputError
from stability.gravito_inertial import zmp_shifts
from stability.gravito_inertial_batch import (
    GravitoInertialCuts,
    pyramid_checks,
    pyramid_cuts,
    pyramid_margins,
)
from stability.ranges import MAX_MU

#: Peak |s''(u)| of the minimum-jerk profile (at u = 1/2 -+ sqrt(3)/6): 10 / sqrt(3).
MIN_JERK_PEAK = 10.0 / math.sqrt(3.0)
#: Default share of the margin the ZMP shift may use.
ZMP_SHARE = 0.8
#: How often a shift is lengthened before the planner gives up.
MAX_LENGTHENINGS = 8
#: Largest growth of a shift's duration in one lengthening, and over its first timing.
MAX_GROWTH_STEP = 2.0
MAX_GROWTH = 4.0
#: Longest a swing is slowed to hold its frames, as a multiple of ``swing_time``; beyond it the
#: lift-off pose is asked for more margin at the frame instead (``swing_retiming``).
MAX_SWING_GROWTH = 2.0
#: How much a swing is slowed for the gravito-inertial region alone before its worst frame asks
#: the lift-off pose for more margin instead (the ZMP shift is met by time alone).
REGION_SLOWDOWN = 1.25
#: Metres beyond the margin a swing frame keeps in its gravito-inertial region: the planner's
#: 16-sided pyramids, one CoM height per swing and the finite differences differ from an exact
#: check of the disc by a fraction of a millimetre.
SWING_RESERVE = 1e-3
#: Seconds every timed shift holds still first: the landing foot takes its load (a controller
#: hands it over gradually; the simulation's ramps it up over 0.1 s) while the CoM is still
#: where the 3-foot swing left it, and the swing's last frame ends at rest.
TOUCHDOWN_HOLD = 0.1


def min_jerk(u: np.ndarray | float) -> np.ndarray:
    """``s(u) = 10 u^3 - 15 u^4 + 6 u^5`` for ``u`` in [0, 1]."""
    x = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return x**3 * (10.0 + x * (-15.0 + 6.0 * x))


def lengthened(frames: int, ratio: float) -> int:
    """Frames of the next try of a shift whose worst frame missed by ``ratio`` (> 1):
    accelerations scale as ``1 / T^2``, so ``sqrt(ratio)`` (with 5 % to spare), at least 10 %
    and one frame more, at most ``MAX_GROWTH_STEP`` times."""
    f = 1.05 * math.sqrt(ratio) if math.isfinite(ratio) else MAX_GROWTH_STEP
    return max(frames + 1, math.ceil(frames * min(MAX_GROWTH_STEP, max(1.1, f))))


def acceleration_limit(
    margin: float, com_height: float, zmp_share: float = ZMP_SHARE, gravity: float = GRAVITY
) -> float:
    """The CoM acceleration (m/s^2) whose ZMP shift ``h a / g`` is ``zmp_share * margin``,
    ``h = com_height`` (m, over the contacts)."""
    return zmp_share * margin * gravity / max(com_height, 1e-6)


def com_accelerations(
    coms: np.ndarray, dt: float, before: np.ndarray | None = None, after: np.ndarray | None = None
) -> np.ndarray:
    """Central second differences (m/s^2) of CoMs (n, 3) sampled every ``dt`` s; ``before`` /
    ``after`` are the CoMs one sample outside (default: at rest there, the end sample
    repeated)."""
    c = np.asarray(coms, dtype=float).reshape(-1, 3)
    first = c[0] if before is None else np.asarray(before, dtype=float)
    last = c[-1] if after is None else np.asarray(after, dtype=float)
    ext = np.vstack((first, c, last))
    return (ext[2:] - 2.0 * ext[1:-1] + ext[:-2]) / dt**2


@dataclass(frozen=True)
class ShiftTiming:
    """How a shift is timed and checked.

    Attributes:
        dt: frame time step (s).
        minimum: shortest shift (s).
        max_acceleration: peak CoM acceleration of the profile (m/s^2); ``None``: from the
            margin and the CoM height (``acceleration_limit``).
        zmp_share: the share of the margin the ZMP shift may use at any frame.
        contacts: the stance contacts of the shift (world frame); ``None`` skips the
            gravito-inertial region check (for the support-triangle comparison mode).
        edges: pyramid sides of the gravito-inertial regions.
    """

    dt: float
    minimum: float
    max_acceleration: float | None = None
    zmp_share: float = ZMP_SHARE
    contacts: Sequence[Contact] | None = None
    edges: int = 16

    def __post_init__(self) -> None:
        for name in ("dt", "minimum"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"timing.{name}: must be > 0 seconds, got {v!r}")
        a = self.max_acceleration
        if a is not None and not (math.isfinite(a) and a > 0):
            raise InputError(f"timing.max_acceleration: must be > 0 m/s^2, got {a!r}")
        if not (0 < self.zmp_share <= 1):
            raise InputError(f"timing.zmp_share: must be in (0, 1], got {self.zmp_share!r}")

    def frames(self, distance: float, peak: float) -> int:
        """Frames of a shift of ``distance`` (m) at peak acceleration ``peak`` (m/s^2)."""
        t = max(self.minimum, math.sqrt(MIN_JERK_PEAK * max(distance, 0.0) / peak))
        return max(1, math.ceil(t / self.dt - 1e-9))


def shift_timing(options: CrawlOptions, contacts: Mapping[str, Contact]) -> ShiftTiming | None:
    """The timing of a shift on ``contacts`` under ``options`` (``None``: the fixed
    ``shift_time``, when ``options.timed_shifts`` is off). The support-triangle comparison mode
    keeps its (unsafe) regions: its shifts get the acceleration bound but no region check."""
    if not options.timed_shifts:
        return None
    held = None
    if options.region_method != "support-triangle":
        held = with_friction_reserve(list(contacts.values()), options.friction_reserve)
    return ShiftTiming(
        options.dt,
        options.shift_time,
        options.max_com_acceleration,
        options.zmp_share,
        held,
        options.polyhedral_edges,
    )


def support_height(com: np.ndarray, contacts: Sequence[Contact] | None, feet: np.ndarray) -> float:
    """CoM height (m) over the mean height of the stance contacts (or the feet points)."""
    pts = np.array([c.position for c in contacts]) if contacts else np.asarray(feet)
    return float(com[2] - np.mean(pts[:, 2]))


@dataclass
class FrameDynamics:
    """Per-frame accelerations (n, 3) m/s^2, ZMP shifts (n,) m and gravito-inertial margins
    (n,) m (``inf`` where not checked); ``exact`` (n,): which margins are the frames' own
    (``None``: all; elsewhere a proven bound of at least the margin checked against,
    ``dynamic_bounds``)."""

    accelerations: np.ndarray
    zmp_shifts: np.ndarray
    margins: np.ndarray
    exact: np.ndarray | None = None

    def worst(self, margin: float, zmp_share: float) -> tuple[int, float]:
        """The worst frame and by what factor it misses (> 1 when it fails): the ZMP shift
        against ``zmp_share * margin``, or the region margin against ``margin``."""
        zr = self.zmp_shifts / max(zmp_share * margin, 1e-12)
        # a region margin m < margin fails; the ratio grows as the margin is eaten up
        deficit = np.where(self.margins >= margin, 0.0, 1.0 + (margin - self.margins) / margin)
        ratio = np.maximum(zr, deficit)
        k = int(np.argmax(ratio))
        return k, float(ratio[k])


def frame_dynamics(
    coms: np.ndarray,
    dt: float,
    height: float,
    contacts: Sequence[Contact] | None = None,
    edges: int = 16,
    before: np.ndarray | None = None,
    after: np.ndarray | None = None,
) -> FrameDynamics:
    """Accelerations, ZMP shifts and gravito-inertial margins of CoMs (n, 3) sampled every
    ``dt`` s (``height``: CoM height over the contacts, m). The margin of each frame is its
    CoM's in the inscribed-pyramid gravito-inertial region of ``contacts`` for its own
    acceleration (``-inf`` where the region is empty or cannot be computed)."""
    acc = com_accelerations(coms, dt, before, after)
    c = np.asarray(coms, dtype=float).reshape(-1, 3)
    if contacts and not any(x.force_limits is not None for x in contacts):
        p, n, mu = contact_arrays(contacts)  # both checks in one compiled pass
        m, z, _ = pyramid_checks(p, n, np.minimum(mu, MAX_MU), acc, c, edges, height)
        return FrameDynamics(acc, z, m)
    z = zmp_shifts(height, acc)
    m = np.full(len(acc), np.inf)
    if contacts:
        m = dynamic_margins(contacts, c, acc, edges)
    return FrameDynamics(acc, z, m)


def swing_slowdown(
    coms: np.ndarray,
    dt: float,
    height: float,
    margin: float,
    zmp_share: float = ZMP_SHARE,
    contacts: Sequence[Contact] | None = None,
    edges: int = 16,
) -> float:
    """How many times longer a swing must last so that its frames hold with their own CoM
    accelerations (1.0: they already do). ``coms`` (n, 3): the CoM at the swing's frames, every
    ``dt`` s, the body at rest before and after; the CoM moves with the swinging leg, and its
    acceleration scales as ``1 / T^2``, so a ZMP shift ``r`` times too large needs ``sqrt(r)``.
    ``inf`` when a frame lacks the margin in the gravito-inertial region even at rest."""
    dyn = frame_dynamics(coms, dt, height, contacts, edges)
    k, ratio = dyn.worst(margin, zmp_share)
    if ratio <= 1.0:
        return 1.0
    if contacts and dynamic_margin(contacts, coms[k], np.zeros(3), edges) < margin:
        return math.inf
    return 1.05 * math.sqrt(ratio)


@dataclass(frozen=True)
class SwingRetiming:
    """What a swing whose frames do not hold needs: ``frames`` intervals (its new duration over
    ``dt``) and, when slowing it to the longest allowed is not enough, the frame ``sample``
    (index into the CoMs) whose CoM needs ``extra`` metres more margin at rest."""

    frames: int
    sample: int | None
    extra: float
    detail: str


def swing_retiming(
    coms: np.ndarray,
    dt: float,
    height: float,
    margin: float,
    zmp_share: float,
    contacts: Sequence[Contact] | None,
    edges: int,
    max_frames: int,
    nominal: int | None = None,
    dynamics: FrameDynamics | None = None,
) -> SwingRetiming | None:
    """``None`` when every frame of a swing holds with its own CoM acceleration, else how to
    fix its worst frame. ``coms`` (n + 1, 3): the CoM at the swing's frames ``s = k / n`` (the
    lift-off pose first, the touchdown last; at rest before and after, as the shift ends and
    the next one starts at rest, ``TOUCHDOWN_HOLD``), every ``dt`` s; ``contacts``: the three
    stance contacts (``None``: the ZMP shift only). A frame holds when its ZMP shift is at most
    ``zmp_share`` of the margin and its CoM lies in the gravito-inertial region of its
    acceleration (inscribed pyramids of ``edges`` sides) with the margin. Slowing the swing by
    ``r`` scales its accelerations by ``1 / r^2``: with ``R`` the frame's margin at rest and
    ``G`` its margin now, the margin after is about ``R - (R - G) / r^2``; when that needs more
    than ``REGION_SLOWDOWN`` times the ``nominal`` intervals (or any needs more than
    ``max_frames``), the frame asks for ``extra`` margin at rest instead. ``dynamics``:
    these frames' ``frame_dynamics`` already computed, or a check's whose margins are exact
    below ``margin`` and bounds of at least it elsewhere (``dynamic_bounds``): the same answer."""
    c = np.asarray(coms, dtype=float)
    n = len(c) - 1
    dyn = frame_dynamics(c, dt, height, contacts, edges) if dynamics is None else dynamics
    k, ratio = dyn.worst(margin, zmp_share)
    if ratio <= 1.0:
        return None
    own = rest = 0.0
    if contacts and (dyn.exact is None or dyn.exact[k]):  # the worst frame's own margin
        own = float(dyn.margins[k])
        rest = dynamic_margin(contacts, c[k], np.zeros(3), edges)  # and its margin at rest
    elif contacts:  # a bound: the frame's own margin
        both = dynamic_margins(
            contacts, c[[k, k]], np.vstack((dyn.accelerations[k], np.zeros(3))), edges
        )
        own, rest = float(both[0]), float(both[1])
    if dynamics is not None and contacts:
        dyn = FrameDynamics(dyn.accelerations, dyn.zmp_shifts, dyn.margins.copy())
        dyn.margins[k] = own
    a = float(np.linalg.norm(dyn.accelerations[k]))
    detail = (
        f"swing frame {k}/{n}: CoM acceleration {a:.2f} m/s^2, ZMP shift "
        f"{dyn.zmp_shifts[k] * 1000:.1f} mm, gravito-inertial margin {dyn.margins[k]:.4f} m "
        f"(needs {margin:.4f} m)"
    )
    effect = 0.0
    g_need = 1.0
    if contacts:
        effect = max(rest - float(dyn.margins[k]), 0.0)
        g_need = effect / (rest - margin) if rest > margin else math.inf

    def frames_for(x: float) -> int:  # 5 % to spare on the 1 / r^2 scaling, one interval more
        return n if x <= 1.0 else max(n + 1, math.ceil(n * 1.05 * math.sqrt(x)))

    f_zmp = frames_for(float(dyn.zmp_shifts[k]) / max(zmp_share * margin, 1e-12))
    f_region = frames_for(g_need) if math.isfinite(g_need) else max_frames + 1
    cheap = max(f_zmp, min(max_frames, math.ceil(REGION_SLOWDOWN * (nominal or n))))
    if max(f_zmp, f_region) <= cheap:
        return SwingRetiming(max(f_zmp, f_region), None, 0.0, detail)
    # Only time lowers the ZMP shift; beyond a little slowing, margin at rest is cheaper.
    frames = max(f_zmp, min(cheap, f_region))
    extra = margin + effect / (frames / n) ** 2 - rest + 1e-3
    return SwingRetiming(frames, k, max(extra, 1e-3), detail)


def dynamic_margin(
    contacts: Sequence[Contact], com: np.ndarray, acc: np.ndarray, edges: int
) -> float:
    """Margin (m) of the CoM (3,) in the inscribed-pyramid gravito-inertial region of the
    contacts for the acceleration ``acc`` (m/s^2); ``-inf`` when there is none."""
    c = np.asarray(com, dtype=float).reshape(1, 3)
    return float(dynamic_margins(contacts, c, np.asarray(acc, dtype=float).reshape(1, 3), edges)[0])


def dynamic_margins(
    contacts: Sequence[Contact], coms: np.ndarray, accelerations: np.ndarray, edges: int
) -> np.ndarray:
    """``dynamic_margin`` of each CoM (n, 3) for its acceleration (n, 3), m: the regions of all
    frames in one compiled call (``stability.gravito_inertial_batch``)."""
    if any(c.force_limits is not None for c in contacts):  # the public path, frame by frame
        return np.array([
            _limited_margin(contacts, c, a, edges) for c, a in zip(coms, accelerations, strict=True)
        ])  # fmt: skip
    p, n, mu = contact_arrays(contacts)  # validated by Contact; friction capped as dynamic_cuts
    return pyramid_margins(p, n, np.minimum(mu, MAX_MU), accelerations, coms, edges)


def dynamic_cuts(
    contacts: Sequence[Contact], accelerations: np.ndarray, edges: int, shrink: float = 1.0
) -> GravitoInertialCuts | None:
    """The inscribed-pyramid gravito-inertial regions of the contacts for each acceleration
    (n, 3) (m/s^2), each friction capped at ``MAX_MU`` and then scaled by ``shrink``; ``None``
    when a contact carries force limits (``pyramid_cuts`` takes pure cones)."""
    # Friction beyond the methods' range off flat ground (the rotated stance is not flat) is
    # capped: a narrower cone is inside the wider one, so the region only gets smaller.
    if any(c.force_limits is not None for c in contacts):
        return None
    p, n, mu = contact_arrays(contacts)  # validated by Contact
    return pyramid_cuts(p, n, np.minimum(mu, MAX_MU) * shrink, accelerations, edges)


def _limited_margin(
    contacts: Sequence[Contact], com: np.ndarray, acc: np.ndarray, edges: int
) -> float:
    held = [
        c if c.mu <= MAX_MU else Contact(c.position, c.normal, MAX_MU, c.name) for c in contacts
    ]
    try:
        reg: GravitoInertialRegion = gravito_inertial_region(
            held, acc, method="polyhedral", edges=edges
        )
    except InputError:
        return -math.inf
    if reg.is_empty:
        return -math.inf
    return float(reg.margin(np.asarray(com, dtype=float)))


__all__ = [
    "MAX_GROWTH",
    "MAX_GROWTH_STEP",
    "MAX_LENGTHENINGS",
    "MAX_SWING_GROWTH",
    "MIN_JERK_PEAK",
    "REGION_SLOWDOWN",
    "SWING_RESERVE",
    "TOUCHDOWN_HOLD",
    "ZMP_SHARE",
    "FrameDynamics",
    "ShiftTiming",
    "SwingRetiming",
    "acceleration_limit",
    "com_accelerations",
    "dynamic_cuts",
    "dynamic_margin",
    "dynamic_margins",
    "frame_dynamics",
    "lengthened",
    "min_jerk",
    "shift_timing",
    "support_height",
    "swing_retiming",
    "swing_slowdown",
]
