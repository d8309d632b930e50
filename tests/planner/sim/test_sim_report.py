"""The simulation report (``simulate_plan`` / ``crawlstance simulate --json``): every field issue
"plans that walk" lists, JSON-clean, and a trajectory whose stance feet are re-checked from q
alone with Pinocchio (independent of MuJoCo). Soft contacts: a loaded foot sinks a few millimetres
(3.2 mm measured on solo12 in a 3-foot stance)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import robots

pytest.importorskip("mujoco")
pytest.importorskip("osqp")

from planner.crawl import CrawlPlanner
from planner.sim.execute import simulate_plan
from planner.sim.terrain_model import CORE_CLEARANCE
from planner.terrain import terrain_from_spec
from tests.planner.sim.sim_suite import stance_gaps

SPEC = "slope:angle=10,mu=0.8,patch=0.12,-1,0.2,1,0.6"


@pytest.fixture(scope="module")
def run():
    robot = robots.load("solo12")
    terrain = terrain_from_spec(SPEC)
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.2, 0.0])
    assert plan.status == "reached", plan.reason
    report = simulate_plan(plan.to_dict())
    return robot, terrain, plan, report, json.loads(json.dumps(report.to_dict()))


def test_the_report_json_holds_what_the_issue_lists(run) -> None:
    robot, _, plan, _report, d = run
    assert isinstance(d["fell"], bool) and d["fall_time"] is None
    assert set(d["max_slip_mm"]) == set(robots.LEGS)
    assert all(v >= 0 for v in d["max_slip_mm"].values())
    for key in ("base_error_max_m", "base_error_final_m", "attitude_error_max_deg"):
        assert d[key] >= 0
    assert d["landing_error_max_m"] == max(x["error_m"] for x in d["landing_errors_m"])
    assert len(d["landing_errors_m"]) == len(plan.steps)
    assert [x["leg"] for x in d["landing_errors_m"]] == [s.leg for s in plan.steps]
    joints = list(robot.joint_names)
    assert list(d["torque_max_nm"]) == joints and list(d["torque_limit_nm"]) == joints
    for j in joints:
        assert 0 <= d["torque_max_nm"][j] <= d["torque_limit_nm"][j]
        assert d["torque_use_max"][j] == pytest.approx(
            d["torque_max_nm"][j] / d["torque_limit_nm"][j]
        )
    assert d["real_time_factor"] > 0 and d["sim_seconds"] > plan.frames[-1].t
    # MuJoCo's foot contacts had the terrain's normal and friction (patch included).
    assert d["contact_checks"] > 4 * len(plan.frames) // 2
    assert d["contact_normal_error_max_deg"] < 0.5
    assert d["contact_friction_error_max"] < 1e-9


def test_the_trajectory_is_at_the_plans_frame_rate_and_its_stance_holds_from_q(run) -> None:
    robot, terrain, plan, _report, d = run
    traj = d["trajectory"]
    assert len(traj) == len(plan.frames)
    np.testing.assert_allclose([s["t"] for s in traj], [f.t for f in plan.frames], atol=1e-9)
    same = 0
    for s, f in zip(traj, plan.frames, strict=True):
        assert len(s["q"]) == robot.nq
        gaps = stance_gaps(robot, terrain, s["q"])
        for leg in robots.LEGS:
            if leg in s["stance"]:  # MuJoCo says touching: the sphere is pressed in, less than
                # the foot core's clearance (deeper, the core would touch the tiles)
                assert -CORE_CLEARANCE < gaps[leg] < 1e-6, (s["t"], leg, gaps[leg])
            else:
                assert gaps[leg] > -1e-6, (s["t"], leg, gaps[leg])
        same += set(s["stance"]) == set(f.stance)
    # The simulated stance is the plan's except around touchdowns and lift-offs.
    assert same >= 0.9 * len(traj), same
