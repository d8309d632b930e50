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


def _pushed_feet_slide_mm(ratio: float, **contact: float) -> float:
    """a1 standing on flat ground (friction 0.5 at the feet, joints held by a stiff PD), its
    trunk pushed horizontally by ``ratio`` times the friction the feet can hold in all (mu m g);
    the largest foot displacement (mm) over 2 s from 0.5 s after the push has built up (so
    the legs' elastic lean under the push is not counted)."""
    sim = build_mujoco("a1", floor_mu=1e-4, **contact)  # the feet's friction wins (the larger)
    m, d, rob = sim.model, sim.data, sim.robot
    mu = 0.5
    for g in sim.foot_geoms.values():
        m.geom_friction[g][0] = mu
    q0 = np.array(rob.q_standing)
    q0[2] -= min(c[2] - rob.foot_radius[leg] for leg, c in rob.sphere_centres(q0).items()) + 1e-4
    d.qpos[:] = sim.qpos_from_q(q0)
    mujoco.mj_forward(m, d)
    trunk = int(m.jnt_bodyid[0])
    push = ratio * mu * rob.mass * 9.81
    feet = list(sim.foot_geoms.values())
    start = None
    for k in range(3000):  # 1 ms steps: 0.2 s still, the push ramped up over 0.3 s, then held
        q, v = d.qpos[sim.qpos_index], d.qvel[sim.dof_index]
        d.ctrl[sim.actuator_index] = np.clip(
            300.0 * (q0[7:] - q) - 5.0 * v, -sim.effort, sim.effort
        )
        d.xfrc_applied[trunk, 0] = push * min(1.0, max(0.0, (k - 200) / 300))
        if k == 1000:
            start = np.array([d.geom_xpos[g][:2] for g in feet])
        mujoco.mj_step(m, d)
    end = np.array([d.geom_xpos[g][:2] for g in feet])
    return float(np.linalg.norm(end - start, axis=1).max() * 1e3)


def test_feet_stick_below_the_friction_limit_and_slide_above() -> None:
    """Coulomb friction on rigid ground: a foot loaded inside its cone does not move, one
    loaded beyond it slides. Measured: 0.003 to 0.008 mm in 2 s at 0.3 to 0.9 of the
    friction with the model's settings (impratio 100, noslip 20); 1.4 to 4.8 mm with impratio
    10 and no noslip (MuJoCo's soft contacts creep in proportion to the load); 1.7 m at 1.1."""
    for ratio in (0.3, 0.6, 0.9):
        assert _pushed_feet_slide_mm(ratio) < 0.05, ratio
    assert _pushed_feet_slide_mm(1.1) > 100.0
    # the settings before: the same push at 0.6 of the friction creeps millimetres
    assert _pushed_feet_slide_mm(0.6, impratio=10.0, noslip_iterations=0) > 1.0
