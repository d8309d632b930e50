"""One crawl step once its leg and foothold are chosen: the lift-off body pose, the swing
checked sample by sample, the body shift before lift-off (``solve_step``). World frame,
metres; configurations in Pinocchio's order (quaternion x y z w).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from planner.crawl.body_pose import ComSample, PoseResult, solve_body_pose
from planner.crawl.collisions import LegCollisions
from planner.crawl.dynamic_bounds import checked_frame_dynamics
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.motion import (
    collision_free_swing,
    limit_sample,
    shift_configs,
    swing_configs,
)
from planner.crawl.options import CrawlOptions
from planner.crawl.reasons import motion_failure, pose_failure
from planner.crawl.regions import PlanningRegion
from planner.crawl.state import CrawlState, Failure, PlanningFailure
from planner.crawl.swing import SwingTrajectory
from planner.crawl.timing import (
    MAX_GROWTH,
    MAX_SWING_GROWTH,
    SWING_RESERVE,
    SwingRetiming,
    shift_timing,
    support_height,
    swing_retiming,
)
from planner.plan import Step
from robots import LEGS
from stability import Contact
from stability.geometry import convex_hull

#: Rounds of the lift-off pose and swing: margin adjustments and swing retimings together.
ROUNDS = 8


class Stepper(Protocol):
    """What a step needs of the planner."""

    kin: CrawlKinematics
    options: CrawlOptions
    margin: float
    collisions: LegCollisions | None

    def centres(self, contacts: dict[str, Contact]) -> dict[str, np.ndarray]: ...


#: Retries of the step with its nominal body moved off a stance leg's hit (``solve_step``)
POSE_RETRIES = 3
#: m of clearance a retry aims for beyond the hit's depth (the pose QP then pulls back a little)
RETRY_CLEARANCE = 0.002
RETRY_PROBE = 0.005  #: m the base is moved along each axis to measure the clearance's gradient
RETRY_MOVE = 0.03  #: m: the farthest one retry moves the nominal body


class _StanceHit(PlanningFailure):
    """A body-shift frame (or the lift-off pose) whose stance leg is inside the terrain: the
    configuration, its stance legs, the leg and the clearance (m, negative)."""

    def __init__(self, reason: str, failures: list[Failure], q: np.ndarray,
                 stance: list[str], leg: str, clearance: float) -> None:  # fmt: skip
        super().__init__(reason, failures)
        self.q, self.stance, self.leg, self.clearance = q, stance, leg, clearance


def solve_step(
    p: Stepper,
    state: CrawlState,
    leg: str,
    reg: PlanningRegion,
    planes: tuple[np.ndarray, np.ndarray],
    touchdown: Contact,
    swing: SwingTrajectory,
    p_nom: np.ndarray,
    rot_nom: np.ndarray,
) -> Step:
    """The step lifting ``leg`` onto ``touchdown`` along ``swing``: the lift-off body pose
    (QP over every configuration that must hold: lift-off, mid-swing, touchdown, and any swing
    sample that falls short), the swing checked at every sample, the body shift before it.
    ``planes``: the region's half-planes shrunk by the margin; ``p_nom``, ``rot_nom``: the
    nominal body pose. Raises ``PlanningFailure`` with the one ``Failure``.

    The pose QP knows nothing of the terrain: when the body shift (or the lift-off pose) puts
    a stance leg's link into it, the step is solved again (``POSE_RETRIES`` times at most) with
    the nominal body moved by the base motion that clears that link by ``RETRY_CLEARANCE``
    to first order (the clearance's gradient in the base position, measured with the feet
    held). a1 on the staircase map: RH's shift put the LH calf 0.3 mm into the tread-3 rim
    behind its foot."""
    p_try = np.asarray(p_nom, dtype=float)
    for attempt in range(POSE_RETRIES + 1):
        try:
            return _solve_step(p, state, leg, reg, planes, touchdown, swing, p_try, rot_nom)
        except _StanceHit as hit:
            if p.collisions is None or attempt == POSE_RETRIES:
                raise
            move = _clearing_move(p.kin, p.collisions, hit, p.centres(state.contacts))
            if move is None:
                raise
            p_try = p_try + move
    raise AssertionError("unreachable")


def _clearing_move(
    kin: CrawlKinematics, lc: LegCollisions, hit: _StanceHit, centres: dict[str, np.ndarray]
) -> np.ndarray | None:
    """The base translation (3,) (world, m) that raises ``hit.leg``'s clearance to
    ``RETRY_CLEARANCE`` to first order (the feet held on ``centres``), at most ``RETRY_MOVE``
    long; ``None`` when moving the base does not help."""
    p0, rot = kin.base(hit.q)
    qs = []
    for axis in range(3):
        p1 = p0.copy()
        p1[axis] += RETRY_PROBE
        sol = kin.solve_feet(kin.with_base(hit.q, p1, rot), centres)
        if sol.worst > 1e-4:
            return None
        qs.append(sol.q)
    reports = lc.check_many([hit.q, *qs], hit.stance, legs=(hit.leg,), base=False)
    grad = np.array([(r.clearance - reports[0].clearance) / RETRY_PROBE for r in reports[1:]])
    g2 = float(grad @ grad)
    if not np.isfinite(g2) or g2 < 1e-6:
        return None
    move = grad * (RETRY_CLEARANCE - min(reports[0].clearance, hit.clearance)) / g2
    n = float(np.linalg.norm(move))
    return move * (RETRY_MOVE / n) if n > RETRY_MOVE else move


def _solve_step(
    p: Stepper,
    state: CrawlState,
    leg: str,
    reg: PlanningRegion,
    planes: tuple[np.ndarray, np.ndarray],
    touchdown: Contact,
    swing: SwingTrajectory,
    p_nom: np.ndarray,
    rot_nom: np.ndarray,
) -> Step:
    """``solve_step`` once, with the nominal body at ``p_nom``."""
    kin, opt = p.kin, p.options
    rest_legs = [x for x in LEGS if x != leg]
    where = (float(touchdown.position[0]), float(touchdown.position[1]))
    centres = p.centres(state.contacts)
    held = {x: centres[x] for x in rest_legs}
    eps = 2e-4  # m of extra margin in the QP so that the exact checks pass
    nrm, off = planes[0], planes[1] - eps
    samples = [ComSample(dict(centres), nrm, off, "lift-off")]
    idx_mid = len(swing.s) // 2
    for i, name in ((idx_mid, "mid-swing"), (len(swing.s) - 1, "touchdown")):
        feet = dict(held)
        feet[leg] = swing.centers[i]
        samples.append(ComSample(feet, nrm, off, name))
    in_qp = {round(float(swing.s[idx_mid]), 9), 1.0}  # swing phases the QP holds
    target = reg.centre
    res: PoseResult | None = None
    swing_q: list[np.ndarray] = []
    swing_com = swing_margins = None
    retimer = _SwingTimer(p, state, leg, swing)
    limit_why: str | None = None  # the swing's joint limits, held by the QP for the next round
    for _round in range(ROUNDS):
        limit_why = None
        res = solve_body_pose(kin, state.q, samples, p_nom, rot_nom, opt.pose, com_target=target)
        if not res.success:
            f = pose_failure(leg, where, res.violations, res.message, p.margin)
            raise PlanningFailure(f.text, [f])
        q_branch = _continuous_branch(kin, state.q, res.q, centres)
        if q_branch is not res.q:
            res.q, res.coms[0] = q_branch, kin.com(q_branch)
        # Check the CoM at every swing sample (the CoM moves with the leg).
        if p.collisions is None:
            swing_q, swing_com, why = swing_configs(kin, res.q, leg, swing)
        else:  # the whole leg against the terrain; a hit raises the swing's apex
            swing, swing_q, swing_com, why = collision_free_swing(
                kin, res.q, leg, swing, p.collisions
            )
        if why is not None:
            # A joint limit at a swing sample the pose does not hold yet: hold it there too
            # (the QP holds every sample's joint limits; go2 on stones, a knee 0.3 mrad past
            # its limit at s=0.65 between the mid-swing and touchdown samples).
            i_lim = limit_sample(kin, res.q, leg, swing) if "joint limits" in why else None
            if i_lim is not None and round(float(swing.s[i_lim]), 9) not in in_qp:
                feet = dict(held)
                feet[leg] = swing.centers[i_lim]
                samples.append(ComSample(feet, nrm, off, f"swing s={swing.s[i_lim]:.2f}"))
                in_qp.add(round(float(swing.s[i_lim]), 9))
                limit_why = why
                continue
            f = motion_failure(leg, where, f"swing: {why}", p.margin)
            raise PlanningFailure(f.text, [f])
        swing_margins = reg.region.margin(swing_com[:, :2])
        bad = np.flatnonzero(swing_margins < p.margin)
        if bad.size == 0:
            # Then the frames with their own accelerations: slow the swing, or ask the pose
            # for more margin where slowing is not enough (timing.swing_retiming).
            fix = retimer.check(swing, swing_com, swing_margins)
            if fix is None:
                break
            swing, extra_sample = retimer.apply(fix, swing, swing_margins, held, nrm, off)
            if extra_sample is not None:
                samples.append(extra_sample)
            continue
        # Adjust: hold the offending sample in the QP too, and ask for more margin.
        i = int(bad[np.argmin(swing_margins[bad])])
        if round(float(swing.s[i]), 9) in in_qp:
            off = off - (p.margin - float(swing_margins[i])) - 1e-3
            for smp in samples:
                smp.offsets = off
        else:
            feet = dict(held)
            feet[leg] = swing.centers[i]
            samples.append(ComSample(feet, nrm, off, f"swing s={swing.s[i]:.2f}"))
            in_qp.add(round(float(swing.s[i]), 9))
    else:
        if limit_why is not None:
            f = motion_failure(leg, where, f"swing: {limit_why} after {ROUNDS} adjustments",
                               p.margin)  # fmt: skip
            raise PlanningFailure(f.text, [f])
        assert swing_margins is not None
        if retimer.last is not None and np.all(swing_margins >= p.margin):
            detail = f"{retimer.last} after {ROUNDS} adjustments"
            f = Failure(leg, "swing timing", detail, 0.0, where, text=f"swing: {detail}")
            raise PlanningFailure(f.text, [f])
        i = int(np.argmin(swing_margins))
        m = float(swing_margins[i])
        detail = f"swing CoM margin {m:.3f} < {p.margin:.3f} m at s={swing.s[i]:.2f}"
        f = Failure(leg, "swing CoM margin", detail, p.margin - m, where,
                    text=f"swing: {detail} after {ROUNDS} adjustments")  # fmt: skip
        raise PlanningFailure(f.text, [f])
    assert res is not None and swing_com is not None and swing_margins is not None
    # The body shift from the current pose to the lift-off pose (all feet down).
    safe_after = reg.shrunk(p.margin)
    hull = convex_hull(np.vstack((state.safe_set, safe_after)))
    frames = round(opt.shift_time / opt.dt)
    shift_q, shift_com, shift_margin = shift_configs(
        kin, state.q, res.q, centres, hull, p.margin, frames,
        timing=shift_timing(opt, state.contacts),
    )  # fmt: skip
    if p.collisions is not None:
        _check_collisions(p.collisions, leg, where, shift_q, res.q, rest_legs)
    return Step(
        leg=leg,
        foothold=touchdown.position.copy(),
        normal=touchdown.normal.copy(),
        mu=touchdown.mu,
        lift_off_margin=float(reg.region.margin(res.coms[0][:2])),
        min_swing_margin=float(np.min(swing_margins)),
        region=reg.region,
        shift_region=hull,
        q_lift_off=res.q,
        shift_q=shift_q,
        swing_q=swing_q,
        swing_feet=swing.lowest[swing.frame_index],
        shift_coms=shift_com,
        swing_coms=swing_com[swing.frame_index],
        shift_margins=shift_margin,
        swing_margins=swing_margins[swing.frame_index],
    )


class _SwingTimer:
    """The swing's frames with their own CoM accelerations (``timing.swing_retiming``): the
    three stance contacts, the CoM height, the nominal and the longest frame counts."""

    def __init__(self, p: Stepper, state: CrawlState, leg: str, swing: SwingTrajectory) -> None:
        rest = {x: c for x, c in state.contacts.items() if x != leg}
        self.timing = shift_timing(p.options, rest)
        self.margin = p.margin
        self.nominal = len(swing.frame_index) - 1
        self.last: str | None = None
        self.leg = leg

    def check(
        self, swing: SwingTrajectory, coms: np.ndarray, margins: np.ndarray
    ) -> SwingRetiming | None:
        t = self.timing
        if t is None:
            return None
        frame_coms = coms[swing.frame_index]
        height = support_height(frame_coms[0], t.contacts, np.asarray(frame_coms))
        longest = math.ceil(MAX_SWING_GROWTH * self.nominal)
        need = self.margin + SWING_RESERVE
        # a few regions per swing (dynamic_bounds), the same answer as one per frame
        dyn = checked_frame_dynamics(frame_coms, t.dt, height, t.contacts, t.edges, need)
        fix = swing_retiming(frame_coms, t.dt, height, need, t.zmp_share, t.contacts, t.edges,
                             longest, self.nominal, dynamics=dyn)  # fmt: skip
        if fix is not None:
            self.last = fix.detail
            if fix.frames > MAX_GROWTH * self.nominal:
                raise PlanningFailure(f"swing: {fix.detail}, even {MAX_GROWTH:.0f} times slower")
            if not math.isfinite(fix.extra):  # no region for the frame's acceleration at all
                raise PlanningFailure(f"swing: {fix.detail}")
        return fix

    def apply(
        self,
        fix: SwingRetiming,
        swing: SwingTrajectory,
        margins: np.ndarray,
        held: dict[str, np.ndarray],
        normals: np.ndarray,
        offsets: np.ndarray,
    ) -> tuple[SwingTrajectory, ComSample | None]:
        """The retimed swing and, when a frame needs more margin at rest, the pose sample that
        asks for it (its half-plane offsets lowered by ``fix.extra`` beyond the frame's
        present margin)."""
        sample = None
        if fix.sample is not None:
            i = int(swing.frame_index[fix.sample])
            feet = dict(held)
            feet[self.leg] = swing.centers[i]
            deeper = max(float(margins[i]) - self.margin, 0.0) + fix.extra
            sample = ComSample(feet, normals, offsets - deeper, f"swing s={swing.s[i]:.2f}")
        if fix.frames != len(swing.frame_index) - 1:
            try:
                swing = swing.retimed(fix.frames)
            except PlanningFailure as exc:
                why = f"swing: retimed to {fix.frames} frames: {exc.reason}"
                raise PlanningFailure(why) from exc
        return swing, sample


#: rad: a joint farther than this from where continuity from the current pose takes it is on
#: another IK branch (a knee bent the other way)
BRANCH_JUMP = 0.5


def _continuous_branch(
    kin: CrawlKinematics, q_from: np.ndarray, q: np.ndarray, centres: dict[str, np.ndarray]
) -> np.ndarray:
    """``q`` with its legs on the IK branches the body shift reaches from ``q_from`` (its base
    kept, every foot on its sphere centre): the pose QP may put a knee that bends both ways
    (solo12) on the other branch, which the shift's last frame would jump to in one frame."""
    p1, r1 = kin.base(q)
    sol = kin.solve_feet(kin.with_base(q_from, p1, r1), centres)
    if sol.worst > 1e-5 or kin.joint_excess(sol.q) > 1e-9:
        return q
    if float(np.max(np.abs(sol.q[7:] - q[7:]))) <= BRANCH_JUMP:
        return q
    return sol.q


def _check_collisions(
    lc: LegCollisions,
    leg: str,
    where: tuple[float, float],
    shift_q: list[np.ndarray],
    q_lift_off: np.ndarray,
    rest_legs: list[str],
) -> None:
    """Every shift frame (four feet down) and the stance legs while ``leg`` swings (they do
    not move during the swing) clear the terrain, its blocks and keep-out areas; else
    ``PlanningFailure`` naming the link and the depth."""
    reports = lc.check_many(shift_q, list(LEGS)) if shift_q else []
    reports.append(lc.check_frame(q_lift_off, rest_legs, leg))
    qs = [*shift_q, q_lift_off]
    for k, rep in enumerate(reports):
        if not rep.ok:
            detail = f"body shift: {rep.describe()}"
            f = Failure(leg, "leg collision", detail, max(0.0, -rep.clearance), where, text=detail)
            if rep.leg and (rep.leg != leg or k < len(shift_q)):  # a stance leg's link
                stance = list(LEGS) if k < len(shift_q) else rest_legs
                raise _StanceHit(f.text, [f], qs[k], stance, rep.leg, rep.clearance)
            raise PlanningFailure(f.text, [f])
