"""A MuJoCo model of a whole ``robots.Robot``, built from its URDF at run time.

What it holds (checked by ``tests/planner/sim/test_mujoco_model.py``):

- the URDF's links and joints with their masses and inertias exactly as Pinocchio reads them
  (visual and collision geometry dropped, so no mesh is parsed; ``balanceinertia`` and
  ``inertiafromgeom="false"`` so that MuJoCo neither rejects nor recomputes an inertia);
- a free joint on the trunk (MuJoCo's quaternion is w x y z; Pinocchio's x y z w: use
  :meth:`MujocoRobot.qpos_from_q` and :meth:`MujocoRobot.q_from_qpos`);
- joints mapped by name (MuJoCo's order differs from Pinocchio's for some robots);
- one sphere per foot of the robot's foot radius, centred where crawlstance puts the foot sphere
  (so contacts happen where the planner assumed them); the only geoms that touch the terrain;
- a torque motor per leg joint, clamped to the joint's effort limit (N m; the documented value
  where the URDF's is a placeholder: ``robots.Robot.effort_limits``);
- the robot's payload (``Robot.payload``), a point mass on the trunk, as a body of that mass;
- elliptic friction cones, a 1 ms time step, gravity -9.81 m/s^2 along z; friction that
  sticks below the cone's edge (``IMPRATIO``, ``NOSLIP_ITERATIONS``: without them MuJoCo's soft
  contacts let a loaded foot creep at any load, docs/simulation.md "Contact creep").

The terrain is added by the caller (:mod:`planner.sim.terrain_model`) or is a flat plane.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

import robots
from robots import Robot
from stability import GRAVITY

FloatArray = NDArray[np.float64]

#: The compiler options that make every example-robot-data URDF compile with Pinocchio's masses.
_COMPILER = (
    '<mujoco><compiler balanceinertia="true" fusestatic="true" boundmass="1e-6" '
    'boundinertia="1e-9" inertiafromgeom="false" discardvisual="true" strippath="false" '
    'angle="radian"/></mujoco>'
)
#: Friction-to-normal impedance ratio of the elliptic cones, and the noslip post-pass's
#: iterations (MuJoCo's PGS pass that removes the soft constraints' slip of the friction
#: forces inside their cones; it cannot exceed a cone). A foot of a light leg has a large
#: inverse inertia at its contact, so MuJoCo's regulariser (proportional to it) made stance feet
#: creep at a speed proportional to their tangential load, far inside the cone: a1 on 20 deg
#: uphill 1.7 mm/s at 0.63 of the cone with impratio 10 and no noslip. Rigid ground sticks
#: below Coulomb's limit; these are the settings of the lumped-body check
#: (``planner.sim.stance_check``), whose slope threshold is right to 0.03 deg.
IMPRATIO = 100.0
NOSLIP_ITERATIONS = 20
_GEOMETRY = re.compile(r"<(visual|collision)\b.*?</\1\s*>", re.S)


@dataclass
class MujocoRobot:
    """A compiled MuJoCo model of ``robot`` and the maps between the two descriptions.

    ``qpos_index[i]`` is the MuJoCo qpos address of Pinocchio's ``q[7 + i]``;
    ``dof_index[i]`` the qvel address of Pinocchio's ``v[6 + i]``;
    ``actuator_index[i]`` the actuator of that joint; ``effort[i]`` its torque limit (N m).
    """

    robot: Robot
    model: Any  # mujoco.MjModel
    data: Any  # mujoco.MjData
    qpos_index: NDArray[np.int64]
    dof_index: NDArray[np.int64]
    actuator_index: NDArray[np.int64]
    effort: FloatArray
    foot_geoms: dict[str, int] = field(default_factory=dict)

    def qpos_from_q(self, q: FloatArray) -> FloatArray:
        """MuJoCo qpos of Pinocchio's configuration ``q`` (base quaternion x y z w -> w x y z)."""
        q = self.robot.check_q(q)
        qpos = np.zeros(self.model.nq)
        qpos[:3] = q[:3]
        qpos[3] = q[6]
        qpos[4:7] = q[3:6]
        qpos[self.qpos_index] = q[7:]
        return qpos

    def q_from_qpos(self, qpos: FloatArray) -> FloatArray:
        """Pinocchio's q of a MuJoCo qpos."""
        q = np.zeros(self.robot.nq)
        q[:3] = qpos[:3]
        q[3:6] = qpos[4:7]
        q[6] = qpos[3]
        q[7:] = qpos[self.qpos_index]
        return q

    def torques_to_ctrl(self, tau: FloatArray) -> FloatArray:
        """MuJoCo ctrl of joint torques ``tau`` (N m, Pinocchio's joint order), clamped."""
        ctrl = np.zeros(self.model.nu)
        ctrl[self.actuator_index] = np.clip(tau, -self.effort, self.effort)
        return ctrl


def effort_limits(robot: Robot) -> FloatArray:
    """Torque limit of each leg joint (N m), in Pinocchio's joint order: ``robot.effort_limits``
    (the documented value where the URDF's is a placeholder; ``robots.RobotError``, a
    ``ValueError``, naming the joints where none is known)."""
    return robot.effort_limits


def urdf_for_mujoco(urdf_text: str) -> str:
    """The URDF without visual and collision elements and with the compiler options injected."""
    text = _GEOMETRY.sub("", urdf_text)
    text = re.sub(r"<collision\b[^>]*/>", "", text)
    text = re.sub(r"<visual\b[^>]*/>", "", text)
    head = re.search(r"<robot\b[^>]*>", text)
    if head is None:
        raise ValueError("not a URDF: no <robot> element")
    return text[: head.end()] + _COMPILER + text[head.end() :]


def build_mujoco(
    robot: Robot | str,
    *,
    timestep: float = 1e-3,
    floor: bool = True,
    floor_mu: float = 1.0,
    spec_hook: Any = None,
    impratio: float = IMPRATIO,
    noslip_iterations: int = NOSLIP_ITERATIONS,
) -> MujocoRobot:
    """Compile ``robot`` (a ``robots.Robot`` or a name for ``robots.load``) for MuJoCo.

    ``floor`` adds a plane at z = 0 with friction ``floor_mu``; pass ``floor=False`` and a
    ``spec_hook(spec)`` that adds the terrain otherwise (it runs before compilation).
    ``impratio`` and ``noslip_iterations``: MuJoCo's friction settings (the defaults stick below
    the cone's edge; impratio 10 and 0 were the settings before, which creep).
    """
    import mujoco

    rob = robots.load(robot) if isinstance(robot, str) else robot
    with open(rob.urdf_path, encoding="utf-8") as fh:
        spec = mujoco.MjSpec.from_string(urdf_for_mujoco(fh.read()))
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -GRAVITY]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = float(impratio)
    spec.option.noslip_iterations = int(noslip_iterations)
    trunk = spec.worldbody.first_body()
    trunk.add_freejoint()
    _add_feet(spec, rob)
    _add_payload(trunk, rob)
    effort = effort_limits(rob)
    names = rob.joint_names
    for name, tau in zip(names, effort, strict=True):
        act = spec.add_actuator()
        act.name = f"motor_{name}"
        act.target = name
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.ctrllimited = 1
        act.ctrlrange = [-float(tau), float(tau)]
        act.gainprm[0] = 1.0
    if floor:
        g = spec.worldbody.add_geom()
        g.name = "floor"
        g.type = mujoco.mjtGeom.mjGEOM_PLANE
        g.size = [0.0, 0.0, 0.05]
        g.friction = [floor_mu, 0.005, 0.0001]
        g.contype, g.conaffinity = 1, 1
    if spec_hook is not None:
        spec_hook(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    qpos_index = np.array([model.jnt_qposadr[model.joint(n).id] for n in names], dtype=np.int64)
    dof_index = np.array([model.jnt_dofadr[model.joint(n).id] for n in names], dtype=np.int64)
    act_index = np.array([model.actuator(f"motor_{n}").id for n in names], dtype=np.int64)
    feet = {leg: int(model.geom(f"foot_{leg}").id) for leg in robots.LEGS}
    return MujocoRobot(rob, model, data, qpos_index, dof_index, act_index, effort, feet)


def _add_payload(trunk: Any, rob: Robot) -> None:
    """The robot's payload (``Robot.payload``) as a body welded to the trunk: its mass at its
    point of the base frame (the URDF root link's frame, the trunk body's frame here), with a
    negligible rotational inertia (Pinocchio's point mass has none; MuJoCo needs > 0)."""
    if rob.payload is None or rob.payload[0] == 0.0:
        return
    mass, point = rob.payload
    body = trunk.add_body()
    body.name = "payload"
    body.pos = [float(a) for a in point]
    body.mass = float(mass)
    body.ipos = [0.0, 0.0, 0.0]
    body.inertia = [1e-9, 1e-9, 1e-9]
    body.explicitinertial = True


def _add_feet(spec: Any, rob: Robot) -> None:
    """One sphere per foot at crawlstance's sphere centre, in the body of the foot's last joint
    (fused static links move their frames into that body, which MuJoCo names after the child
    link of that joint, whose frame is the Pinocchio joint frame)."""
    import mujoco
    import pinocchio as pin

    model, data = rob.model, rob.model.createData()
    q = np.array(rob.q_standing)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    centres = rob.sphere_centres(q)
    child_link = _child_links(model)
    for leg in robots.LEGS:
        fid = rob.foot_frame_ids[leg]
        jid = int(model.frames[fid].parentJoint)
        body = spec.body(child_link[jid])
        if body is None:
            raise ValueError(f"{rob.name}: no MuJoCo body {child_link[jid]!r} for the {leg} foot")
        local = data.oMi[jid].actInv(pin.SE3(np.eye(3), np.asarray(centres[leg]))).translation
        g = body.add_geom()
        g.name = f"foot_{leg}"
        g.type = mujoco.mjtGeom.mjGEOM_SPHERE
        g.size = [rob.foot_radius[leg], 0.0, 0.0]
        g.pos = [float(a) for a in local]
        g.mass = 0.0
        g.contype, g.conaffinity = 1, 1
        g.condim = 3
        g.friction = [1.0, 0.005, 0.0001]


def _child_links(model: Any) -> dict[int, str]:
    """Pinocchio joint id -> the name of the URDF link whose frame is the joint frame."""
    import pinocchio as pin

    out: dict[int, str] = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and int(f.parentJoint) not in out:
            if np.allclose(f.placement.homogeneous, np.eye(4), atol=1e-12):
                out[int(f.parentJoint)] = str(f.name)
    return out
