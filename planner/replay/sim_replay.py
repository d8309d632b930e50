"""The replay of a simulated run: the simulated robot over a translucent planned one, with a
timeline of tracking error and stance-foot drift (one self-contained HTML file).

``replay_simulation_html(plan, report, path)`` takes the plan and what ``planner.sim.execute.
simulate_plan`` returned (a ``SimReport``, its ``to_dict()`` or its JSON file): the report's
``trajectory`` is a list of ``{"t", "q", "stance"}`` (plan time in s, q in Pinocchio's order,
the legs MuJoCo found in contact). The plan's robot is drawn at ``/crawlstance/planned``
(translucent), the simulated one at ``/crawlstance/robot``; the plan's stances, regions, CoM,
route and footholds as in every replay. The timeline (``timeline``) is recomputed here from q
with Pinocchio, per recorded sample:

- base error: distance (mm) between the simulated and the planned base positions;
- attitude error: angle (deg) of the rotation between the two base orientations;
- stance slip: the largest horizontal sliding (mm) of any stance foot since its touchdown, over
  the feet the plan has down and MuJoCo reports in contact: the material point of the foot at
  the contact, carried from one sample to the next by the foot's rigid motion (its frame's
  placements from q), the horizontal displacements summed over the stance (the report's
  ``max_slip_mm`` is the same integral at the simulation's 1 kHz; rolling is not slip).

The planned values at a sample's time are the plan's frames interpolated linearly (base
position, joints) and by normalised linear interpolation (base quaternion).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.replay.frame import RobotTrack
from planner.replay.html import write_html
from planner.replay.overlays import plan_marks
from planner.replay.plan_frames import check_plan, frames_from_plan
from stability.errors import InputError
from stability.io import read_json, real, real_array

FloatArray = NDArray[np.float64]

#: The planned robot's look beside the simulated one.
GHOST_OPACITY = 0.3
GHOST_TINT = 0x8FB8FF
GHOST_FACE_BUDGET = 15_000


def sim_trajectory(report: Any, nq: int) -> tuple[FloatArray, FloatArray, list[list[str]]]:
    """(times (n,), qs (n, nq), contact legs per sample) of a report's ``trajectory``."""
    if isinstance(report, (str, Path)):
        report = read_json(report, "simulation report")
    traj = report.get("trajectory") if isinstance(report, dict) else report.trajectory
    if not isinstance(traj, list) or not traj:
        raise InputError("report.trajectory: expected a non-empty list of {t, q, stance}")
    times, qs, stance = [], [], []
    for k, e in enumerate(traj):
        if not isinstance(e, dict):
            raise InputError(f"report.trajectory[{k}]: expected an object, got {e!r}")
        times.append(real(e.get("t"), f"report.trajectory[{k}].t"))
        qs.append(real_array(e.get("q"), f"report.trajectory[{k}].q", shape=(nq,)))
        legs = e.get("stance", [])
        if not isinstance(legs, list) or not all(isinstance(x, str) for x in legs):
            raise InputError(f"report.trajectory[{k}].stance: expected a list of legs")
        stance.append(list(legs))
    t = np.array(times)
    if np.any(np.diff(t) < 0):
        raise InputError("report.trajectory: times must be non-decreasing")
    return t, np.array(qs), stance


def planned_at(plan: Any, times: FloatArray) -> tuple[FloatArray, FloatArray, list[tuple]]:
    """The plan at ``times``: base positions (n, 3), base quaternions x y z w (n, 4) and the
    planned stance (legs down) of the frame in force at each time."""
    ft = np.array([f.t for f in plan.frames])
    fq = np.array([f.q for f in plan.frames])
    pos = np.column_stack([np.interp(times, ft, fq[:, k]) for k in range(3)])
    quat = fq[:, 3:7].copy()
    for k in range(1, len(quat)):
        if float(quat[k] @ quat[k - 1]) < 0:
            quat[k] = -quat[k]
    quat = np.column_stack([np.interp(times, ft, quat[:, k]) for k in range(4)])
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    idx = np.clip(np.searchsorted(ft, times, side="right") - 1, 0, len(ft) - 1)
    stance = [tuple(c.leg for c in plan.frames[i].contacts) for i in idx]
    return pos, quat, stance


def timeline(plan: Any, report: Any, robot: Any, terrain: Any) -> dict[str, Any]:
    """Per-sample tracking of a simulated run: ``t`` (s), ``base_error_mm``,
    ``attitude_error_deg``, ``slip_mm`` (see the module docstring)."""
    times, qs, touching = sim_trajectory(report, robot.nq)
    pos, quat, planned = planned_at(plan, times)
    base_err = 1e3 * np.linalg.norm(qs[:, :3] - pos, axis=1)
    q_sim = qs[:, 3:7] / np.linalg.norm(qs[:, 3:7], axis=1, keepdims=True)
    dot = np.clip(np.abs(np.sum(q_sim * quat, axis=1)), 0.0, 1.0)
    att_err = np.degrees(2.0 * np.arccos(dot))
    slip = _stance_slip(
        robot,
        terrain,
        qs,
        [[leg for leg in planned[k] if leg in touching[k]] for k in range(len(qs))],
    )
    return {
        "t": times,
        "base_error_mm": base_err,
        "attitude_error_deg": att_err,
        "slip_mm": slip,
    }


def _stance_slip(robot: Any, terrain: Any, qs: FloatArray, down: list[list[str]]) -> FloatArray:
    """Per sample, the largest accumulated horizontal slip (mm) of the feet down there."""
    import pinocchio as pin

    model, data = robot.model, robot.model.createData()
    out = np.zeros(len(qs))
    acc: dict[str, FloatArray] = {}
    prev: dict[str, tuple[FloatArray, FloatArray]] = {}  # leg -> (foot placement, contact pt)
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(model, data, q)
        now: dict[str, tuple[FloatArray, FloatArray]] = {}
        worst = 0.0
        for leg in down[k]:
            M = np.asarray(data.oMf[robot.foot_frame_ids[leg]].homogeneous)
            c = robot.sphere_centres(q)[leg]
            n = np.asarray(terrain.normal(c[0], c[1]), dtype=float).reshape(3)
            now[leg] = (M, c - robot.foot_radius[leg] * n)
            if leg in prev:
                M0, p0 = prev[leg]
                moved = (M @ np.linalg.solve(M0, np.append(p0, 1.0)))[:3]
                acc[leg] = acc.get(leg, np.zeros(2)) + (moved - p0)[:2]
            else:
                acc[leg] = np.zeros(2)
            worst = max(worst, float(np.linalg.norm(acc[leg])))
        prev = now
        for leg in list(acc):
            if leg not in now:
                del acc[leg]
        out[k] = 1e3 * worst
    return out


def _chart(data: dict[str, Any]) -> dict[str, Any]:
    def r(a: FloatArray, digits: int) -> list[float]:
        return [round(float(x), digits) for x in a]

    return {
        "t": r(data["t"], 3),
        "series": [
            {"label": "base error", "unit": "mm", "color": "#ffb000",
             "values": r(data["base_error_mm"], 2)},
            {"label": "stance slip", "unit": "mm", "color": "#ff4d6d",
             "values": r(data["slip_mm"], 2)},
            {"label": "attitude error", "unit": "deg", "color": "#7fd1ff",
             "values": r(data["attitude_error_deg"], 3)},
        ],
    }  # fmt: skip


def _summary(report: Any) -> str:
    def get(name: str, default: Any = None) -> Any:
        if isinstance(report, dict):
            return report.get(name, default)
        return getattr(report, name, default)

    if get("fell") is None:
        return "simulated"
    slip = get("max_slip_mm") or {}
    head = f"fell at t={get('fall_time'):.2f} s" if get("fell") else "walked"
    worst = max(slip.values(), default=0.0)
    return (
        f"simulated ({get('controller', '?')}): {head}, slip {worst:.1f} mm, base error max "
        f"{100 * float(get('base_error_max_m', 0.0)):.1f} cm"
    )


def replay_simulation_html(plan: Any, report: Any, path: str | Path, **kwargs: Any) -> Path:
    """Write the HTML replay of a simulated run of ``plan`` (a dict, ``Plan`` or plan JSON
    path): the simulated robot over the translucent planned one, with the timeline chart.
    ``report``: a ``SimReport``, its ``to_dict()`` or a path to its JSON. Keyword arguments go
    to ``planner.replay.html.write_html``."""
    from planner.plan import load_plan, plan_robot
    from planner.terrain import terrain_from_spec

    if isinstance(report, (str, Path)):
        report = read_json(report, "simulation report")
    p = load_plan(plan)
    robot = plan_robot(p)
    check_plan(p, robot)
    frames = frames_from_plan(p)
    times, qs, _ = sim_trajectory(report, robot.nq)
    terrain = terrain_from_spec(p.terrain)
    tracks = [
        RobotTrack("robot", times, qs),
        RobotTrack(
            "planned",
            [f.t for f in frames],
            np.array([np.asarray(f.q, dtype=float) for f in frames]),
            opacity=GHOST_OPACITY,
            tint=GHOST_TINT,
            face_budget=GHOST_FACE_BUDGET,
        ),
    ]
    chart = _chart(timeline(p, report, robot, terrain))
    caption = kwargs.pop(
        "caption",
        f"{p.robot} | {p.terrain} | {len(frames)} planned frames\n{_summary(report)} | "
        "translucent: the plan",
    )
    kwargs.setdefault("marks", plan_marks(p))
    return write_html(
        p.robot, terrain, frames, path, caption=caption, tracks=tracks, chart=chart, **kwargs
    )
