"""The MuJoCo model of each robot against Pinocchio (mass, CoM, joint map, foot spheres, motors)."""

from __future__ import annotations

import numpy as np
import pytest

import robots

mujoco = pytest.importorskip("mujoco")
from planner.sim.mujoco_model import build_mujoco, effort_limits  # noqa: E402


@pytest.mark.parametrize("name", robots.KNOWN)
def test_mass_com_and_feet_equal_pinocchio(name: str) -> None:
    sim = build_mujoco(name)
    robot = sim.robot
    rng = np.random.default_rng(7)
    lo, hi = robot.joint_limits
    q = np.array(robot.q_standing)
    q[7:] += rng.uniform(-0.3, 0.3, robot.nq - 7)  # not only the standing pose
    q[7:] = np.clip(q[7:], lo, hi)
    sim.data.qpos[:] = sim.qpos_from_q(q)
    mujoco.mj_forward(sim.model, sim.data)
    mass = float(sim.model.body_mass.sum())
    assert abs(mass - robot.mass) <= 1e-6 * robot.mass
    np.testing.assert_allclose(sim.data.subtree_com[0], robot.com(q), atol=1e-6 * 1.0)
    centres = robot.sphere_centres(q)
    for leg in robots.LEGS:
        gid = sim.foot_geoms[leg]
        np.testing.assert_allclose(sim.data.geom_xpos[gid], centres[leg], atol=1e-9)
        assert sim.model.geom_size[gid][0] == pytest.approx(robot.foot_radius[leg])
    np.testing.assert_allclose(sim.q_from_qpos(sim.data.qpos), q, atol=1e-12)


@pytest.mark.parametrize("name", ["go1", "anymal", "solo12"])
def test_motors_are_clamped_torques_in_pinocchio_order(name: str) -> None:
    sim = build_mujoco(name)
    limits = effort_limits(sim.robot)
    assert np.all(limits > 0) and np.all(limits < 1000)
    tau = np.linspace(-2.0, 2.0, len(limits)) * limits  # half of them beyond the limit
    ctrl = sim.torques_to_ctrl(tau)
    for i, joint in enumerate(sim.robot.joint_names):
        act = sim.model.actuator(f"motor_{joint}")
        assert mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_JOINT, act.trnid[0]) == joint
        assert ctrl[act.id] == pytest.approx(np.clip(tau[i], -limits[i], limits[i]))
    # Gravity torques at rest: MuJoCo's qfrc_bias equals Pinocchio's generalized gravity.
    import pinocchio as pin

    q = np.array(sim.robot.q_standing)
    sim.data.qpos[:] = sim.qpos_from_q(q)
    sim.data.qvel[:] = 0.0
    mujoco.mj_forward(sim.model, sim.data)
    g_pin = pin.computeGeneralizedGravity(sim.robot.model, sim.robot.model.createData(), q)
    np.testing.assert_allclose(sim.data.qfrc_bias[sim.dof_index], g_pin[6:], atol=1e-6)


@pytest.mark.parametrize("name", ["a1", "solo12"])
def test_payload_mass_and_com_equal_pinocchio(name: str) -> None:
    robot = robots.load(name, payload=(2.0, (0.08, -0.03, 0.06)))
    sim = build_mujoco(robot)
    q = robot.q_from_base([0.1, 0.2, 0.3], [0.2, -0.1, 0.4])
    sim.data.qpos[:] = sim.qpos_from_q(q)
    mujoco.mj_forward(sim.model, sim.data)
    mass = float(sim.model.body_mass.sum())
    assert abs(mass - robot.mass) <= 1e-6 * robot.mass
    assert abs(mass - robots.load(name).mass - 2.0) <= 1e-6 * robot.mass
    np.testing.assert_allclose(sim.data.subtree_com[0], robot.com(q), atol=1e-6 * 1.0)
