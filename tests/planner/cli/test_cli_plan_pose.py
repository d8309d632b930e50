"""``crawlstance plan`` with poses: X,Y,YAW (degrees) for the start and the goal, negative
values too; the plan JSON records the yaws (radians) and the route; old plan files load."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pinocchio as pin
import pytest

from planner.cli import main
from planner.cli.args import pose
from planner.plan import Plan


def test_plan_command_reaches_a_goal_pose_given_in_degrees(tmp_path, capsys):
    out = tmp_path / "plan.json"
    code = main(
        ["plan", "--robot", "solo12", "--start", "0,0,0", "--goal", "-0.2,-0.1,-30",
         "--out", str(out), "--quiet"]
    )  # fmt: skip
    assert code == 0, capsys.readouterr()
    d = json.loads(out.read_text())
    assert d["start_yaw"] == 0.0 and d["goal_yaw"] == pytest.approx(math.radians(-30))
    assert d["route"][0] == pytest.approx([0, 0, 0])
    assert d["route"][-1] == pytest.approx([-0.2, -0.1, math.radians(-30)])
    plan = Plan.load(out, nq=19)
    q = np.asarray(plan.frames[-1].q)
    rot = pin.Quaternion(q[3:7]).toRotationMatrix()
    yaw = math.atan2(rot[1, 0], rot[0, 0])
    assert abs(yaw - math.radians(-30)) <= math.radians(5)
    assert float(np.linalg.norm(q[:2] - [-0.2, -0.1])) <= 0.05
    assert "from the goal pose" in capsys.readouterr().out


def test_pose_argument_and_its_errors():
    assert pose("1.5,0.4") == (1.5, 0.4)
    x, y, yaw = pose("1.5,-0.4,90")
    assert (x, y) == (1.5, -0.4) and yaw == pytest.approx(math.pi / 2)
    for bad in ("1", "1,2,3,4", "a,b", "1,nan", "0,0,1e9"):
        with pytest.raises(argparse.ArgumentTypeError, match=r"X,Y|yaw"):
            pose(bad)


def test_an_old_plan_file_without_yaws_loads():
    d = {"robot": "solo12", "terrain": "flat", "margin": 0.02, "dt": 0.04, "start": [0, 0],
         "goal": [1, 0], "status": "failed", "reason": "x", "frames": [], "steps": []}  # fmt: skip
    plan = Plan.from_dict(d)
    assert plan.start_yaw is None and plan.goal_yaw is None
    again = Plan.from_dict(json.loads(plan.to_json()))
    assert again.goal_yaw is None and "start_yaw" not in again.extra
