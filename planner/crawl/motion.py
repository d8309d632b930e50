"""The joint motion of a step, sample by sample: the swing (one foot follows its trajectory, the
body holds still) and the body shift (all feet held, the base interpolated). World frame,
metres, radians; configurations in Pinocchio's order (quaternion x y z w)."""

from __future__ import annotations

import math

import numpy as np

from planner.crawl.collisions import LegCollisions
from planner.crawl.dynamic_bounds import checked_frame_dynamics
from planner.crawl.kinematics import CrawlKinematics, ik_kernels, quat_from_rotation
from planner.crawl.state import PlanningFailure
from planner.crawl.swing import SwingTrajectory
from planner.crawl.timing import (
    MAX_GROWTH,
    MAX_LENGTHENINGS,
    TOUCHDOWN_HOLD,
    ShiftTiming,
    acceleration_limit,
    dynamic_margin,
    lengthened,
    min_jerk,
    support_height,
)
from robots.rotations import exp_so3, log_so3
from stability.geometry import signed_distance

IK_TOL = 1e-5  #: m, how far a foot may miss its target
ZMP_CHECK = 0.99  #: share of ``zmp_share`` a timed shift's own check allows
#: rad, joint-limit excess tolerated: what the body-pose QP accepts (body_pose.py); at 1e-9 a
#: lift-off pose 2e-9 rad past a knee limit failed every swing (go2 on 5 cm stairs, step 21)
JOINT_TOL = 1e-6
#: rad, the most a joint may turn between two samples of a swing or a shift. The closed-form leg
#: IK keeps the previous sample's branch only while it is within the limits; past them it takes
#: the other knee branch (solo12's RF swing on rough ground: HFE -1.45 -> 0.69 rad, KFE 2.21 ->
#: -2.16 rad between two samples 3 mm apart), a jump no motor makes in one sample.
MAX_JOINT_STEP = 0.5


def joint_jump(q_prev: np.ndarray, q_next: np.ndarray) -> float:
    """The largest joint change (rad) between two configurations (Pinocchio order: the 7 base
    coordinates first, not compared)."""
    d = np.abs(np.asarray(q_next, dtype=float)[7:] - q_prev[7:])
    return float(d.max()) if d.size else 0.0


RAISES = (0.02, 0.05, 0.1)  #: m of extra swing clearance tried when the leg would hit


def swing_configs(
    kin: CrawlKinematics,
    q_lift_off: np.ndarray,
    leg: str,
    swing: SwingTrajectory,
    collisions: LegCollisions | None = None,
) -> tuple[list[np.ndarray], np.ndarray, str | None]:
    """The configurations at the swing's frame samples and the CoM (n, 3) at every swing sample,
    the body held at ``q_lift_off``'s base pose; or, third item, why the leg cannot follow.
    With ``collisions``, the whole swing leg (shin, knee, thigh) is checked against the
    terrain at every sample (``LegCollisions.check_leg``) and a hit is a reason naming the
    link and the depth."""
    fast = _swing_samples(kin, q_lift_off, leg, swing)
    if fast is not None:
        qs, why = fast
        if why is not None:
            return qs, np.zeros((0, 3)), why
        coms = [kin.com(q) for q in qs]
    else:
        qs, coms, why = _swing_samples_python(kin, q_lift_off, leg, swing)
        if why is not None:
            return qs, np.zeros((0, 3)), why
    if collisions is not None:
        # The swing leg alone (the body holds still): its foot is the trajectory's business,
        # its lower shin gets the stance tolerance (``LegCollisions.check_leg``), all samples
        # in one terrain query.
        for i, hit in enumerate(collisions.check_many(qs, (leg,), legs=(leg,), base=False)):
            if not hit.ok:
                why = f"the {leg} swing hits at s={swing.s[i]:.2f}: {hit.describe()}"
                return qs[:i], np.zeros((0, 3)), why
    return [qs[i] for i in swing.frame_index], np.array(coms), None


def _swing_samples_python(
    kin: CrawlKinematics, q_lift_off: np.ndarray, leg: str, swing: SwingTrajectory
) -> tuple[list[np.ndarray], list[np.ndarray], str | None]:
    """The configurations and CoMs of the swing samples up to the first that fails, and why it
    fails (None: none does): the reference of ``motion_kernels.swing_samples``."""
    q = q_lift_off.copy()
    qs: list[np.ndarray] = []
    coms: list[np.ndarray] = []
    for i in range(len(swing.s)):
        sol = kin.solve_feet(q, {leg: swing.centers[i]})
        if sol.worst > IK_TOL:
            why = (
                f"the {leg} foot cannot follow its swing at s={swing.s[i]:.2f} "
                f"(misses by {sol.worst * 1000:.1f} mm)"
            )
            return qs, [], why
        excess = kin.joint_excess(sol.q)
        if excess > JOINT_TOL:
            why = f"the {leg} swing exceeds joint limits at s={swing.s[i]:.2f} by {excess:.3f} rad"
            return qs, [], why
        jump = joint_jump(q, sol.q)
        if jump > MAX_JOINT_STEP:
            why = (
                f"the {leg} swing would flip its leg's IK branch at s={swing.s[i]:.2f} (a joint "
                f"turns {jump:.2f} rad in one sample: its own branch leaves the joint limits)"
            )
            return qs, [], why
        q = sol.q
        qs.append(q.copy())
        coms.append(kin.com(q))
    return qs, coms, None


def _swing_samples(
    kin: CrawlKinematics, q_lift_off: np.ndarray, leg: str, swing: SwingTrajectory
) -> tuple[list[np.ndarray], str | None] | None:
    """``_swing_samples_python``'s configurations and reason through the compiled loop
    (``motion_kernels.swing_samples``), the CoMs left to the caller; None when the kernel does
    not apply (numba off or missing, a planar robot or a leg without a closed form: there
    ``kin.solve_feet`` does not use the closed-form kernel either)."""
    packed = _leg_kernel_params(kin, (leg,))
    if packed is None:
        return None
    from planner.crawl import motion_kernels as mk

    params, qidx = packed
    centers = np.ascontiguousarray(swing.centers, dtype=float)
    q0 = np.asarray(q_lift_off, dtype=float)
    out = np.empty((len(centers), len(q0)))
    done, fail, value = mk.swing_samples(
        q0, centers, params, qidx, kin.lower, kin.upper, IK_TOL, JOINT_TOL, MAX_JOINT_STEP, out
    )
    qs = list(out[:done])
    if fail == mk.OK:
        return qs, None
    s = swing.s[done]
    if fail == mk.MISSES:
        why = (
            f"the {leg} foot cannot follow its swing at s={s:.2f} (misses by {value * 1000:.1f} mm)"
        )
    elif fail == mk.LIMITS:
        why = f"the {leg} swing exceeds joint limits at s={s:.2f} by {value:.3f} rad"
    else:
        why = (
            f"the {leg} swing would flip its leg's IK branch at s={s:.2f} (a joint "
            f"turns {value:.2f} rad in one sample: its own branch leaves the joint limits)"
        )
    return qs, why


def collision_free_swing(
    kin: CrawlKinematics,
    q_lift_off: np.ndarray,
    leg: str,
    swing: SwingTrajectory,
    collisions: LegCollisions,
    raises: tuple[float, ...] = RAISES,
) -> tuple[SwingTrajectory, list[np.ndarray], np.ndarray, str | None]:
    """``swing_configs`` with the whole leg checked; when the leg would hit the terrain the
    swing is made straight up and down, then its apex raised (``swing.raised(extra,
    vertical)`` for each of ``raises``, metres, both arc shapes) before giving up. Returns the
    swing used, its frame configurations, the CoMs at every sample and, when every swing
    fails, why (the first hit and what the last retry met)."""
    qs, coms, why = swing_configs(kin, q_lift_off, leg, swing, collisions)
    if why is None:
        return swing, qs, coms, why
    rim = swing.rim_shaped()  # over a rim: the path shaped to it (swing.py, rim_swing.py)
    if rim is not None:
        qr, cr, why_rim = swing_configs(kin, q_lift_off, leg, rim, collisions)
        if why_rim is None:
            return rim, qr, cr, None
        if " hits " in why_rim and " hits " not in why:  # raise the one that only hits
            swing, qs, coms, why = rim, qr, cr, why_rim
    if " hits " not in why:
        return swing, qs, coms, why
    touchdown = touchdown_hit(kin, q_lift_off, leg, swing, collisions)
    if touchdown is not None:  # every shape ends there, the body held: no raise can help
        return swing, [], np.zeros((0, 3)), touchdown
    first, last = why, ""
    # Straight up and down first (a shin trailing over an edge next to a foothold), then
    # higher arcs of both shapes.
    tries = [(0.0, True)] + [(extra, vertical) for extra in raises for vertical in (False, True)]
    for extra, vertical in tries:
        what = f"{extra * 100:.0f} cm higher" + (", straight up and down" if vertical else "")
        try:
            cand = swing.raised(extra, vertical)
        except PlanningFailure as exc:
            last = f"{what}: {exc.reason}"
            continue
        qs, coms, why = swing_configs(kin, q_lift_off, leg, cand, collisions)
        if why is None:
            return cand, qs, coms, None
        last = f"{what}: {why}"
        if " hits " not in why and not vertical:  # unreachable or a joint limit
            break
    return swing, [], np.zeros((0, 3)), f"{first}; tried up to {last}"


def touchdown_hit(
    kin: CrawlKinematics,
    q_lift_off: np.ndarray,
    leg: str,
    swing: SwingTrajectory,
    collisions: LegCollisions,
) -> str | None:
    """Why ``leg`` hits the terrain at touchdown with the body held at ``q_lift_off``'s base
    pose (the swing's last sample: its foot sphere on the foothold, the leg checked as in
    ``swing_configs``), or ``None`` when it clears there (or the foot cannot reach it: the
    swing's own check says so). Every swing shape (``SwingTrajectory.raised``,
    ``rim_shaped``) ends at that configuration, so a hit there is no apex's business: a1 on
    6 cm hurdles landing 6.6 cm past a bar had its nearly horizontal shin 36.7 mm inside it,
    and the raised arcs only ran into the knee's limit at their apex."""
    sol = kin.solve_feet(q_lift_off, {leg: swing.centers[-1]})
    if sol.worst > IK_TOL or kin.joint_excess(sol.q) > JOINT_TOL:
        return None
    hit = collisions.check_many([sol.q], (leg,), legs=(leg,), base=False)[0]
    if hit.ok:
        return None
    return (
        f"the {leg} swing hits at touchdown (s=1.00, the body at its lift-off pose, where "
        f"every swing shape ends): {hit.describe()}"
    )


def limit_sample(
    kin: CrawlKinematics, q_lift_off: np.ndarray, leg: str, swing: SwingTrajectory
) -> int | None:
    """The index in ``swing.s`` of the first sample at which ``leg``'s joints leave their
    limits (by more than ``JOINT_TOL`` rad) with the body held at ``q_lift_off``'s base pose,
    or ``None`` when none does (or the swing fails otherwise first)."""
    fast = _swing_samples(kin, q_lift_off, leg, swing)
    if fast is not None:
        qs, why = fast
    else:
        qs, _, why = _swing_samples_python(kin, q_lift_off, leg, swing)
    if why is None or "exceeds joint limits" not in why:
        return None
    return len(qs)


def shift_configs(
    kin: CrawlKinematics,
    q_start: np.ndarray,
    q_end: np.ndarray,
    centres: dict[str, np.ndarray],
    hull: np.ndarray,
    margin: float,
    frames: int,
    *,
    timing: ShiftTiming | None = None,
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """The body shift from ``q_start`` to ``q_end``, the feet held on their sphere ``centres``:
    configurations, CoMs (n, 3) and CoM margins (m) in the 4-foot safe set ``hull`` (already
    shrunk by ``margin``). ``PlanningFailure`` when a foot or a joint cannot follow or the CoM
    leaves the safe set.

    Without ``timing``: ``frames`` samples of a smooth (half-cosine) start and stop. With
    ``timing`` (``planner.crawl.timing``): a minimum-jerk profile timed from the CoM's travel so
    that the peak acceleration stays below ``timing.max_acceleration`` (default from the margin
    and the CoM height), at least ``timing.minimum`` s; then lengthened until every emitted
    frame holds with its own acceleration (ZMP shift within ``timing.zmp_share`` of the margin,
    the CoM inside the gravito-inertial region of ``timing.contacts`` with the margin)."""
    if timing is None:
        n = max(1, frames)
        u = np.arange(1, n + 1) / n
        qs, coms_arr = _shift_samples(kin, q_start, q_end, centres, 0.5 - 0.5 * np.cos(np.pi * u))
        return qs, coms_arr, _safe_set_margins(hull, margin, coms_arr)
    return _timed_shift(kin, q_start, q_end, centres, hull, margin, timing)


def _timed_shift(
    kin: CrawlKinematics,
    q_start: np.ndarray,
    q_end: np.ndarray,
    centres: dict[str, np.ndarray],
    hull: np.ndarray,
    margin: float,
    timing: ShiftTiming,
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """``shift_configs`` with ``timing``: time the shift, then lengthen it until it holds."""
    c0, c1 = kin.com(q_start), kin.com(q_end)
    feet = np.array(list(centres.values()))
    # The highest CoM of the two ends, and 1 % kept back from the share: the check uses one
    # height per shift and the ZMP shift of the tilted gravito-inertial vector, which differ
    # from a frame's own h |a_xy| / g by about 0.1 %.
    height = max(support_height(c, timing.contacts, feet) for c in (c0, c1))
    peak = timing.max_acceleration or acceleration_limit(margin, height, timing.zmp_share)
    n = first = timing.frames(float(np.linalg.norm(c1 - c0)), peak)
    why = ""
    for _ in range(MAX_LENGTHENINGS + 1):
        qs, coms = _shift_samples(kin, q_start, q_end, centres, min_jerk(np.arange(1, n + 1) / n))
        margins = _safe_set_margins(hull, margin, coms)
        # frame_dynamics' answer, with a few regions per shift (dynamic_bounds)
        dyn = checked_frame_dynamics(
            coms, timing.dt, height, timing.contacts, timing.edges, margin, before=c0
        )
        k, ratio = dyn.worst(margin, ZMP_CHECK * timing.zmp_share)
        if ratio <= 1.0:
            hold = max(1, math.ceil(TOUCHDOWN_HOLD / timing.dt - 1e-9))  # the CoM at rest first
            still = _safe_set_margins(hull, margin, c0[None, :])
            return (
                [q_start.copy()] * hold + qs,
                np.vstack([c0] * hold + [coms]),
                np.concatenate([still] * hold + [margins]),
            )
        m_k = float(dyn.margins[k])
        if timing.contacts and m_k >= margin:  # a bound: the message gives the frame's own
            m_k = dynamic_margin(timing.contacts, coms[k], dyn.accelerations[k], timing.edges)
        why = (
            f"frame {k + 1}/{n}: acceleration {np.linalg.norm(dyn.accelerations[k]):.2f} m/s^2, "
            f"ZMP shift {dyn.zmp_shifts[k] * 1000:.1f} mm, gravito-inertial margin "
            f"{m_k:.4f} m (needs {margin:.4f} m)"
        )
        if (
            timing.contacts
            and dynamic_margin(timing.contacts, coms[k], np.zeros(3), timing.edges) < margin
        ):
            # lengthening cannot help a CoM that lacks the margin even at rest
            break
        n = lengthened(n, ratio)
        if n > MAX_GROWTH * first:
            break
    raise PlanningFailure(f"body shift: the CoM cannot hold its own acceleration ({why})")


def _shift_samples(
    kin: CrawlKinematics,
    q_start: np.ndarray,
    q_end: np.ndarray,
    centres: dict[str, np.ndarray],
    profile: np.ndarray,
) -> tuple[list[np.ndarray], np.ndarray]:
    """Configurations and CoMs (n, 3) at the base interpolated by ``profile`` (fractions in
    (0, 1], the last one 1: ``q_end`` itself), the feet held on ``centres``; the legs' IK of
    every sample in one compiled call where ``kin.solve_feet`` uses the closed-form kernel
    (``_shift_samples_compiled``), else sample by sample (the reference)."""
    fast = _shift_samples_compiled(kin, q_start, q_end, centres, profile)
    if fast is not None:
        return fast
    p0, r0 = kin.base(q_start)
    p1, r1 = kin.base(q_end)
    w = log_so3(r0.T @ r1)
    qs: list[np.ndarray] = []
    coms: list[np.ndarray] = []
    q = q_start.copy()
    for k, a in enumerate(profile):
        qb = kin.with_base(q, p0 + a * (p1 - p0), r0 @ exp_so3(a * w))
        if k == len(profile) - 1:
            qb = q_end.copy()
        sol = kin.solve_feet(qb, centres)
        if sol.worst > IK_TOL or kin.joint_excess(sol.q) > JOINT_TOL:
            raise PlanningFailure(
                f"body shift: a foot leaves its contact or a joint its limits at {a:.0%} "
                f"of the shift (IK error {sol.worst * 1000:.1f} mm)"
            )
        jump = joint_jump(q, sol.q)
        if jump > MAX_JOINT_STEP:
            raise PlanningFailure(
                f"body shift: a leg's IK flips its branch at {a:.0%} of the shift (a joint "
                f"turns {jump:.2f} rad in one frame)"
            )
        q = sol.q
        qs.append(q.copy())
        coms.append(kin.com(q))
    return qs, np.array(coms)


def _leg_kernel_params(
    kin: CrawlKinematics, legs: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray] | None:
    """The closed-form parameter rows (k, PARAMS) and q indices (k, 3) of ``legs`` as
    ``CrawlKinematics.solve_feet`` packs them for ``robots.ik_kernels``; None when it does not
    use that kernel (numba off or missing, a planar robot, a leg without a closed form)."""
    chains = [kin.chains[leg] for leg in legs]
    if not legs or kin.planar or not all(ch.closed_form for ch in chains):
        return None
    if ik_kernels() is None:
        return None
    qidx = np.zeros((len(legs), 3), dtype=np.int64)
    for k, ch in enumerate(chains):
        qidx[k, : ch.n] = ch.q_index
    params = np.array([ch.closed_form_params() for ch in chains], dtype=float)
    return params, qidx


def _shift_samples_compiled(
    kin: CrawlKinematics,
    q_start: np.ndarray,
    q_end: np.ndarray,
    centres: dict[str, np.ndarray],
    profile: np.ndarray,
) -> tuple[list[np.ndarray], np.ndarray] | None:
    """``_shift_samples`` with the IK, the limits and the jumps of every sample in one call of
    ``motion_kernels.shift_samples`` (the base poses and the CoMs here, as there); None when
    the kernel does not apply (``_leg_kernel_params``)."""
    packed = _leg_kernel_params(kin, tuple(centres))
    if packed is None or len(profile) == 0:
        return None
    from planner.crawl import motion_kernels as mk

    p0, r0 = kin.base(q_start)
    p1, r1 = kin.base(q_end)
    w = log_so3(r0.T @ r1)
    n = len(profile)
    bases = np.zeros((n, 7))
    for k, a in enumerate(profile[:-1]):  # the last sample is ``q_end`` itself
        bases[k, :3] = p0 + a * (p1 - p0)
        bases[k, 3:] = quat_from_rotation(r0 @ exp_so3(a * w))
    q0 = np.asarray(q_start, dtype=float)
    targets = np.array([centres[leg] for leg in centres], dtype=float).reshape(-1, 3)
    out = np.empty((n, len(q0)))
    done, fail, value = mk.shift_samples(
        q0, bases, np.asarray(q_end, dtype=float), targets, packed[0], packed[1], kin.lower,
        kin.upper, IK_TOL, JOINT_TOL, MAX_JOINT_STEP, out,
    )  # fmt: skip
    if fail == mk.MISSES:
        raise PlanningFailure(
            f"body shift: a foot leaves its contact or a joint its limits at {profile[done]:.0%} "
            f"of the shift (IK error {value * 1000:.1f} mm)"
        )
    if fail == mk.FLIPS:
        raise PlanningFailure(
            f"body shift: a leg's IK flips its branch at {profile[done]:.0%} of the shift (a "
            f"joint turns {value:.2f} rad in one frame)"
        )
    qs = list(out)
    return qs, np.array([kin.com(q) for q in qs])


def _safe_set_margins(hull: np.ndarray, margin: float, coms: np.ndarray) -> np.ndarray:
    """CoM margins (m) in the region the safe set ``hull`` was shrunk from;
    ``PlanningFailure`` when a CoM leaves the safe set."""
    n = len(coms)
    margins = signed_distance(hull, coms[:, :2]) + margin
    if np.any(margins < margin - 1e-9):
        k = int(np.argmin(margins))
        raise PlanningFailure(
            f"body shift: the CoM leaves the 4-foot safe set at frame {k + 1}/{n} "
            f"(margin {margins[k]:.4f} m)"
        )
    return margins
