"""One crawl step once its leg and foothold are chosen: the lift-off body pose, the swing
checked sample by sample, the body shift before lift-off (``solve_step``). World frame,
metres; configurations in Pinocchio's order (quaternion x y z w).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from planner.crawl.body_pose import ComSample, PoseResult, solve_body_pose
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.motion import shift_configs, swing_configs
from planner.crawl.options import CrawlOptions
from planner.crawl.reasons import motion_failure, pose_failure
from planner.crawl.regions import PlanningRegion
from planner.crawl.state import CrawlState, Failure, PlanningFailure
from planner.crawl.swing import SwingTrajectory
from planner.plan import Step
from robots import LEGS
from stability import Contact
from stability.geometry import convex_hull


class Stepper(Protocol):
    """What a step needs of the planner."""

    kin: CrawlKinematics
    options: CrawlOptions
    margin: float

    def centres(self, contacts: dict[str, Contact]) -> dict[str, np.ndarray]: ...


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
    nominal body pose. Raises ``PlanningFailure`` with the one ``Failure``."""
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
    swing_idx = [idx_mid, len(swing.s) - 1]
    target = reg.centre
    res: PoseResult | None = None
    swing_q: list[np.ndarray] = []
    swing_com = swing_margins = None
    for _round in range(4):
        res = solve_body_pose(kin, state.q, samples, p_nom, rot_nom, opt.pose, com_target=target)
        if not res.success:
            f = pose_failure(leg, where, res.violations, res.message, p.margin)
            raise PlanningFailure(f.text, [f])
        # Check the CoM at every swing sample (the CoM moves with the leg).
        swing_q, swing_com, why = swing_configs(kin, res.q, leg, swing)
        if why is not None:
            f = motion_failure(leg, where, f"swing: {why}", p.margin)
            raise PlanningFailure(f.text, [f])
        swing_margins = reg.region.margin(swing_com[:, :2])
        bad = np.flatnonzero(swing_margins < p.margin)
        if bad.size == 0:
            break
        # Adjust: hold the offending sample in the QP too, and ask for more margin.
        i = int(bad[np.argmin(swing_margins[bad])])
        if i in swing_idx:
            off = off - (p.margin - float(swing_margins[i])) - 1e-3
            for smp in samples:
                smp.offsets = off
        else:
            feet = dict(held)
            feet[leg] = swing.centers[i]
            samples.append(ComSample(feet, nrm, off, f"swing s={swing.s[i]:.2f}"))
            swing_idx.append(i)
    else:
        assert swing_margins is not None
        i = int(np.argmin(swing_margins))
        m = float(swing_margins[i])
        detail = f"swing CoM margin {m:.3f} < {p.margin:.3f} m at s={swing.s[i]:.2f}"
        f = Failure(leg, "swing CoM margin", detail, p.margin - m, where,
                    text=f"swing: {detail} after 4 adjustments")  # fmt: skip
        raise PlanningFailure(f.text, [f])
    assert res is not None and swing_com is not None and swing_margins is not None
    # The body shift from the current pose to the lift-off pose (all feet down).
    safe_after = reg.shrunk(p.margin)
    hull = convex_hull(np.vstack((state.safe_set, safe_after)))
    frames = round(opt.shift_time / opt.dt)
    shift_q, shift_com, shift_margin = shift_configs(
        kin, state.q, res.q, centres, hull, p.margin, frames
    )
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
