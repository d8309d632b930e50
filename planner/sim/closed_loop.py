"""Closed loop with the planner: each step planned from the simulated robot's measured state.

After the settle phase and after every executed step, the robot's measured configuration and
the feet that touch the terrain (MuJoCo's contact points, world frame, m) go to
``planner.state_from(q, contacts_down, goal)``; ``planner.next_step`` plans the next step from
that state, and the step (its body shift, its swing, then ``HOLD_TIME`` with all feet down so
that the landing foot takes its load) is executed as one reference segment. Landing errors
therefore do not accumulate: each step starts from where the feet really are. A foot not in
contact at the measurement (it touched a little late, or bounced) is waited for
(:func:`wait_for_feet`), holding the step's last planned configuration.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

import robots
from planner.sim.reference import Reference
from robots.rotations import exp_so3, log_so3, quat_xyzw_to_matrix
from stability import Contact
from stability.errors import InputError

FloatArray = NDArray[np.float64]

#: Seconds with all feet down after each swing, before the state is measured.
HOLD_TIME = 0.12
#: Seconds of standing at the end of the walk.
FINAL_STAND = 0.5
#: When a foot is not in contact at the measurement, the robot holds the step's last planned
#: configuration in pieces of WAIT_PIECE seconds, at most WAIT_MAX in all, until every foot is.
WAIT_PIECE = 0.04
WAIT_MAX = 0.3
#: Start each step's reference where the previous one ended (``step_frames``' ``q_prev``).
SEAM_BLEND = True


def step_frames(
    q_now: FloatArray,
    step: Any,
    stance: list[str],
    dt: float,
    q_prev: FloatArray | None = None,
    q_start: FloatArray | None = None,
) -> list[dict[str, Any]]:
    """The frames of one planned ``step`` from the measured ``q_now``: the body shift (all of
    ``stance`` down), the swing (the step's leg up), then ``HOLD_TIME`` with every foot down.
    Each frame is ``{"t", "q", "stance"}`` (t from 0, s; q in Pinocchio's order).

    With ``q_prev`` (where the previous segment's reference ended) and ``q_start`` (the
    configuration the planner's shift starts from, ``state.q``), the segment starts at
    ``q_prev`` instead: the offset ``q_prev - q_start`` (base position, attitude, joints) is
    blended out over the shift along a minimum-jerk profile, so the reference and its velocity
    are continuous at the seam and the controller's tracking error carries over rather than
    jumping to zero."""
    rest = [leg for leg in stance if leg != step.leg]
    down = [leg for leg in robots.LEGS if leg in stance or leg == step.leg]
    shift = [np.asarray(q, dtype=float) for q in step.shift_q]
    first = np.asarray(q_now, dtype=float)
    if q_prev is not None and q_start is not None and shift:
        first = np.asarray(q_prev, dtype=float)
        shift = _blend_out(first, np.asarray(q_start, dtype=float), shift)
    qs: list[tuple[FloatArray, list[str]]] = [(first, list(stance))]
    qs += [(q, list(stance)) for q in shift]
    qs += [(np.asarray(q, dtype=float), rest) for q in step.swing_q[1:]]
    last = np.asarray(step.swing_q[-1] if step.swing_q else qs[-1][0], dtype=float)
    qs += [(last, down)] * max(2, round(HOLD_TIME / dt))
    return [{"t": i * dt, "q": q.tolist(), "stance": s} for i, (q, s) in enumerate(qs)]


def _blend_out(
    q_prev: FloatArray, q_start: FloatArray, shift: list[FloatArray]
) -> list[FloatArray]:
    """``shift`` with the offset of ``q_prev`` from ``q_start`` added, weighted from 1 (before
    the first frame) down to 0 (at the last) by a minimum-jerk profile."""
    import pinocchio as pin

    dp = q_prev[:3] - q_start[:3]
    dj = q_prev[7:] - q_start[7:]
    phi = log_so3(quat_xyzw_to_matrix(q_prev[3:7]) @ quat_xyzw_to_matrix(q_start[3:7]).T)
    n = len(shift)
    out = []
    for i, q in enumerate(shift, start=1):
        u = i / n
        w = 1.0 - (10 * u**3 - 15 * u**4 + 6 * u**5)
        qb = q.copy()
        qb[:3] += w * dp
        qb[7:] += w * dj
        quat = pin.Quaternion(exp_so3(w * phi) @ quat_xyzw_to_matrix(q[3:7]))
        quat.normalize()
        qb[3:7] = [quat.x, quat.y, quat.z, quat.w]
        out.append(qb)
    return out


def stand_frames(q: FloatArray, stance: list[str], seconds: float, dt: float) -> list[dict]:
    """Frames holding ``q`` for ``seconds`` (at least two frames)."""
    n = max(2, round(seconds / dt) + 1)
    return [{"t": i * dt, "q": list(map(float, q)), "stance": list(stance)} for i in range(n)]


def run_closed_loop(
    runner: Any,
    planner: Any,
    frames: list[dict[str, Any]],
    goal: FloatArray,
    settle: float,
    bar: Any = None,
) -> None:
    """Drive ``runner`` (:class:`planner.sim.execute.Runner`) step by step with ``planner``
    from the plan's first configuration to ``goal`` (xy, m). A planning failure from the
    measured state ends the walk; its reason goes to ``runner.replan_failure``."""
    from planner.crawl import PlanningFailure

    dt = float(planner.options.dt)
    timestep = float(runner.sim.model.opt.timestep)
    legs = list(frames[0]["stance"])
    first = Reference(runner.robot, stand_frames(np.asarray(frames[0]["q"]), legs, 0.2, dt))
    first.tabulate(timestep)
    runner.start(first)
    t0 = 0.0
    runner.run_segment(first, t0, settle)
    t0 += first.duration
    runner.t_end = t0
    last_q = np.asarray(frames[0]["q"], dtype=float)
    max_steps = int(getattr(planner.options, "max_steps", 200))
    previous: tuple[Any, Any] | None = None
    for _ in range(max_steps):
        if runner.fell:
            break
        down = wait_for_feet(runner, last_q, t0, dt)
        t0 = runner.t_end
        q = runner.measured_q()
        try:
            # MuJoCo's contact points as contacts (the planner projects each on the terrain)
            measured = {leg: Contact(p, (0.0, 0.0, 1.0), 1.0, name=leg) for leg, p in down.items()}
            state = planner.state_from(q, measured, goal)
            if previous is not None:
                state = carry_over(planner, state, *previous)
            step = planner.next_step(state)
        except (PlanningFailure, InputError) as exc:  # no step, or a foot not down
            runner.replan_failure = f"step {runner.replans}: {exc}"
            break
        if step is None:
            break
        previous = (state, step)
        seg_frames = step_frames(q, step, list(down), dt, last_q if SEAM_BLEND else None, state.q)
        seg = Reference(runner.robot, seg_frames)
        seg.tabulate(timestep)
        runner.run_segment(seg, t0)
        t0 += seg.duration
        runner.t_end = t0
        last_q = np.asarray(seg_frames[-1]["q"], dtype=float)
        runner.replans += 1
        if bar is not None:
            bar.update(1)
    if not runner.fell:
        t0 = runner.t_end
        q = runner.measured_q()
        end = Reference(runner.robot, stand_frames(q, list(robots.LEGS), FINAL_STAND, dt))
        end.tabulate(timestep)
        runner.run_segment(end, t0)


def wait_for_feet(runner: Any, q_hold: FloatArray, t0: float, dt: float) -> dict[str, FloatArray]:
    """The feet in contact now (leg -> MuJoCo's contact point, world, m); when one is not
    down yet (a landing foot that touches a little late, or bounced), the robot holds
    ``q_hold`` with every foot planned down, ``WAIT_PIECE`` s at a time and at most
    ``WAIT_MAX`` s in all, until all four are. ``runner.t_end`` is the plan time after it."""
    down = runner.measured_contacts()
    waited = 0.0
    timestep = float(runner.sim.model.opt.timestep)
    while len(down) < len(robots.LEGS) and waited < WAIT_MAX - 1e-9 and not runner.fell:
        hold = Reference(runner.robot, stand_frames(q_hold, list(robots.LEGS), WAIT_PIECE, dt))
        hold.tabulate(timestep)
        runner.run_segment(hold, t0 + waited)
        waited += hold.duration
        runner.waits += 1
        down = runner.measured_contacts()
    runner.t_end = t0 + waited
    return down


def carry_over(planner: Any, measured: Any, previous: Any, step: Any) -> Any:
    """The measured state (its configuration, contacts and safe set) with the walk's own
    bookkeeping: the state the planner expects after ``step`` from ``previous``
    (``planner.apply``: the start, route, reference progress, step count and settled legs).
    Without it every measured state is the first step of a new walk from where the body is
    (step 0, the reference progress a quarter stride ahead of the body, no settled legs): the
    legs were then chosen out of the crawl order (a1, flat, 0.3 m: LH LF RH RF LH RH LH RF LF
    RH LH LH ... against the plan's LH LF RH RF LH LF RH RF) and the walk took several times
    the plan's steps, its stance feet standing, and creeping, for longer."""
    import dataclasses

    expected = planner.apply(previous, step)
    return dataclasses.replace(
        expected, q=measured.q, contacts=measured.contacts, safe_set=measured.safe_set
    )
