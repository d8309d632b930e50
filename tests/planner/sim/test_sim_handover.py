"""Load hand-over at lift-off and touchdown, measured in the simulation (issue "plans that walk":
"load handed over smoothly between stance sets at lift-off and touchdown").

Truth: MuJoCo's own contact forces (``mj_contactForce`` of every foot contact, normal part, after
each step) and the torques sent to its motors, recorded at every 1 ms control step of the plan's
timeline; and the controller's commanded normal forces (``WholeBodyController.compute``). Cases:
a1 and solo12, flat ground and the terrain suite's 20 degree uphill slope, the plan's first two
steps (until the second touchdown's hold is over: two lift-offs, two touchdowns).

Measured on these cases (the same plan files simulated by main before this change and after it;
largest per-step change of any foot's normal force over the timeline, in robot weights per 1 ms
control step, MuJoCo's and the commanded):

| case | MuJoCo before | after | commanded before | after |
|---|---|---|---|---|
| a1, flat | 0.43 | 0.017 | 0.44 | 0.018 |
| a1, slope +20 | 0.62 | 0.023 | 0.64 | 0.024 |
| solo12, flat | 0.22 | 0.012 | 0.23 | 0.012 |
| solo12, slope +20 | 0.52 | 0.022 | 0.54 | 0.023 |

No joint reached its torque limit in these two-step cases, before or after; over the whole 0.6 m
a1 plan up the 20 degree slope 4 of 26120 control steps had a joint at its limit before
(RL_calf_joint 3, RR_calf_joint 1; worst use 100 %), none after (worst 56 %).

Before: the stance set switched one plan frame (0.04 s) after the swing had begun (the plan's
lift-off pose is the last frame with the foot down), when the swing foot's reference was 5 to
13 mm up and moving at 0.3 to 0.8 m/s: the swing task asked for 30 to 80 m/s^2 in one step,
and the stance feet pushed up to 167 N (1.2 weights, a1) against the leg's reaction; the
lifting foot's bound, a ramp of the full 3 weights, bound only in its last 10 to 20 ms. The
spikes hit the knees' limits. After: the schedule is the plan's, the swing foot starts and ends
at rest, and the bound falls from the foot's own load (docs/simulation.md "Lift-off and
touchdown").
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import robots

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("osqp")

from planner.crawl import CrawlPlanner  # noqa: E402
from planner.sim import execute  # noqa: E402
from planner.terrain import terrain_from_spec  # noqa: E402
from stability import GRAVITY  # noqa: E402

#: Largest allowed per-step change of a foot's normal force (robot weights per 1 ms step): a
#: tenth of the weight, four times the largest measured after the fix (0.024), under half the
#: smallest before (0.22).
STEP_CHANGE_MAX = 0.1
CASES = [("a1", "flat"), ("a1", "slope:angle=20"), ("solo12", "flat"), ("solo12", "slope:angle=20")]


def two_step_plan(robot_name: str, spec: str) -> dict[str, Any]:
    """The plan's frames up to the end of the hold after its second touchdown."""
    robot = robots.load(robot_name)
    plan = CrawlPlanner(robot, terrain_from_spec(spec)).plan([0.0, 0.0], [0.25, 0.0]).to_dict()
    frames = plan["frames"]
    landings = [
        i for i in range(1, len(frames)) if len(frames[i]["stance"]) > len(frames[i - 1]["stance"])
    ]
    assert len(landings) >= 2, "the plan has fewer than two steps"
    end = landings[1]
    while end + 1 < len(frames) and frames[end + 1]["phase"] != "shift":
        end += 1  # the touchdown hold (frames with every foot down, at rest)
    plan["frames"] = frames[: end + 3]
    return plan


def measure(plan: dict[str, Any], monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """Run ``plan`` and record, at every control step of the timeline, each foot's commanded
    and MuJoCo normal force (N) and the torques sent (N m)."""
    log: dict[str, list[Any]] = {"cmd": [], "mj": [], "tau": [], "stance": []}
    f6 = np.zeros(6)
    torques, slide = execute.Runner._torques, execute.Runner._slide

    def record_command(self: Any, q: Any, v: Any, sample: Any) -> Any:
        if len(log["mj"]) < len(log["cmd"]):  # the settle phase (no slide call): not recorded
            for key in ("cmd", "tau", "stance"):
                log[key].pop()
        cmd = self.wbc.compute(q, v, sample)
        log["cmd"].append([float(cmd.forces[leg] @ self.wbc.normals[leg]) for leg in robots.LEGS])
        log["tau"].append(np.array(cmd.tau))
        log["stance"].append(sample.stance)
        return torques(self, q, v, sample)

    def record_contacts(self: Any, dt: float, stance: Any, t_plan: float) -> None:
        m, d = self.sim.model, self.sim.data
        fn = np.zeros(4)
        for i in range(d.ncon):
            c = d.contact[i]
            k = max(self._leg_lookup[int(c.geom1)], self._leg_lookup[int(c.geom2)])
            if k >= 0:
                mujoco.mj_contactForce(m, d, i, f6)
                fn[k] += f6[0]
        log["mj"].append(fn)
        slide(self, dt, stance, t_plan)

    monkeypatch.setattr(execute.Runner, "_torques", record_command)
    monkeypatch.setattr(execute.Runner, "_slide", record_contacts)
    report = execute.simulate_plan(plan)
    n = len(log["mj"])
    return {
        "report": report,
        "cmd": np.array(log["cmd"][:n]),
        "mj": np.array(log["mj"]),
        "tau": np.array(log["tau"][:n]),
        "stance": log["stance"][:n],
    }


@pytest.mark.parametrize(("robot_name", "spec"), CASES, ids=[f"{r}-{s}" for r, s in CASES])
def test_load_is_handed_over_without_force_spikes(
    robot_name: str, spec: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    plan = two_step_plan(robot_name, spec)
    got = measure(plan, monkeypatch)
    report = got["report"]
    robot = robots.load(robot_name)
    weight = robot.mass * GRAVITY
    stance = got["stance"]
    changes = [i for i in range(1, len(stance)) if stance[i] != stance[i - 1]]
    assert sum(len(stance[i]) < len(stance[i - 1]) for i in changes) == 2  # two lift-offs
    assert sum(len(stance[i]) > len(stance[i - 1]) for i in changes) == 2  # two touchdowns
    assert not report.fell, report.summary()
    for key in ("mj", "cmd"):
        step = np.abs(np.diff(got[key], axis=0)).max() / weight
        assert step < STEP_CHANGE_MAX, (key, step, report.summary())
    effort = np.array([report.torque_limit_nm[n] for n in robot.joint_names])
    at_limit = (np.abs(got["tau"]) >= execute.SATURATION * effort).any(axis=1)
    assert not at_limit.any(), (int(at_limit.sum()), report.saturated)
    assert report.saturated_fraction == 0.0 and report.saturated_steps == {}
