"""The actuation-aware region against MuJoCo with torque-limited motors.

Solo-12 (2.7 N m per joint) carries 6 kg on its base, standing on flat ground (mu 1). With the
payload over the base's centre the CoM is inside both the frictional and the actuation-aware
region; 18 cm forward it is still 67 mm inside the frictional region but outside the
actuation-aware one. Each posture is held in MuJoCo (``planner.sim.mujoco_model``: the motors
clamp at the effort limits) by joint PD plus the feed-forward torques of the report's witness
forces (the actuation-aware witness when there is one, else the frictional one, which asks more
than the motors give). The first stands (the base 8 mm low, from the soft contacts and the PD
compliance); the second sags to the ground (0.35 m).
"""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner.posture import check_posture, standing_on

mujoco = pytest.importorskip("mujoco")
from planner.sim.mujoco_model import build_mujoco  # noqa: E402

SPEC = "flat:mu=1.0"
PAYLOAD_KG = 6.0
KP, KD = 6.0, 0.15  # N m / rad, N m s / rad
DURATION = 1.5  # s
# Measured: the unloaded robot's base settles 1.3 mm low (soft contacts, PD compliance), with
# the centred payload 8 mm (joints within 0.02 rad); the forward payload falls (0.35 m).
HELD_SAG = 0.015  # m: the base dropped less than this and the joints stayed close: it stood
HELD_JOINTS = 0.05  # rad
SAGGED = 0.05  # m


def hold(robot, q, feedforward):
    """Simulate ``q`` held by PD + ``feedforward`` (N m, Pinocchio's joint order), clamped at
    the effort limits by the actuators; returns (largest base drop m, largest joint error rad,
    largest commanded |tau| / limit before clamping)."""
    sim = build_mujoco(robot, floor_mu=1.0)
    m, d = sim.model, sim.data
    d.qpos[:] = sim.qpos_from_q(q)
    mujoco.mj_forward(m, d)
    z0 = float(d.qpos[2])
    q_ref = np.asarray(q[7:], dtype=float)
    drop, err, ask = 0.0, 0.0, 0.0
    for _ in range(int(DURATION / m.opt.timestep)):
        qj = d.qpos[sim.qpos_index]
        vj = d.qvel[sim.dof_index]
        tau = feedforward + KP * (q_ref - qj) - KD * vj
        ask = max(ask, float(np.max(np.abs(tau) / sim.effort)))
        d.ctrl[:] = sim.torques_to_ctrl(tau)
        mujoco.mj_step(m, d)
        drop = max(drop, z0 - float(d.qpos[2]))
        err = max(err, float(np.max(np.abs(qj - q_ref))))
    return drop, err, ask


def feedforward_torques(robot, report):
    act = report.actuation
    tau = np.zeros(len(robot.joint_names))
    for leg in report.stance:
        for name, t in act.torques[leg].items():
            tau[robot.joint_names.index(name)] = t
    return tau


@pytest.mark.parametrize(("payload_x", "stands"), [(0.0, True), (0.18, False)])
def test_inside_both_stands_outside_the_actuation_region_sags(payload_x, stands):
    robot = robots.load("solo12").with_payload(PAYLOAD_KG, (payload_x, 0.0, 0.0))
    q = standing_on(robot, SPEC, height=0.2)
    rep = check_posture(robot, q, SPEC)
    act = rep.actuation
    assert rep.margin > 0.05  # well inside the frictional region either way
    assert act.inside == stands
    drop, err, ask = hold(robot, q, feedforward_torques(robot, rep))
    if stands:
        assert act.margin > 0.05 and act.use_forces == "actuation"
        assert drop < HELD_SAG and err < HELD_JOINTS, (drop, err, ask)
    else:
        assert act.margin < -0.02 and act.binding == "torque"
        assert ask > 1.0  # the frictional witness asks more than the motors give
        assert drop > SAGGED, (drop, err, ask)
