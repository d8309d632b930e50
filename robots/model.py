"""``Robot``: a quadruped's kinematics and inertia (FK, CoM, foot contact points), without meshes.

A ``Robot`` is made from ``RobotParts`` (a Pinocchio model with a free-flyer root and its
limits set, the foot frames and spheres, a reference posture or none) by ``robots.loading``
(catalog robots, from example-robot-data) or ``robots.described`` (any URDF with a robot
description file). From the parts it walks the legs' joint chains from the feet up to the
base, builds their IK chains (``robots.ik``) and the standing configuration.

Conventions: world frame z up, metres, radians; q = [base position (3), base quaternion
x y z w (4), joint angles (nq - 7)]; roll-pitch-yaw as in ``pinocchio.rpy`` (R = Rz Ry Rx).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots import force_polytope, rotations
from robots import leg_ik as leg_ik_module
from robots.catalog import RobotSpec
from robots.efforts import joint_efforts, missing_efforts
from robots.errors import RobotError
from robots.force_polytope import LegForceLimits
from robots.ik import IKResult, LegChain
from robots.legs import LEGS
from robots.payload import Payload, add_payload, check_payload, format_payload
from robots.standing import derive_standing
from robots.values import unit, vec

__all__ = ["IK_TOLERANCE", "Robot", "RobotParts"]

FloatArray = NDArray[np.float64]

IK_TOLERANCE = leg_ik_module.IK_TOLERANCE

_F64 = np.dtype(np.float64)


@dataclass
class RobotParts:
    """What a ``Robot`` is made of.

    Attributes:
        spec: name, foot frames, foot sphere and limit overrides (a ``RobotSpec``; for a
            described robot ``loader`` is empty).
        model: Pinocchio model, free-flyer root (joint 1), joint limits already set; every
            other joint 1-dof.
        source: where the robot comes from: its catalog name, or the absolute path of its
            description file.
        urdf_path, srdf_path: the files read ("" when there is no SRDF).
        package_dirs: where mesh ``package://`` paths resolve (for replays).
        foot_radius, foot_offset: leg -> sphere radius (m) and centre in the foot frame (m).
        q_reference: (nq,) reference posture, or None to derive a standing one.
        knees: knee direction of a derived standing configuration (``standing.KNEES``).
        derivations: what was derived, one sentence each (the robot adds the legs' chains,
            IK and standing configuration).
        warnings: placeholders found (also issued as ``RobotWarning`` by the loader).
        payload: a point mass ``(kg, (x, y, z) m in the base frame)`` added to the base body
            (``robots.payload``), or None.
    """

    spec: RobotSpec
    model: Any
    source: str
    urdf_path: str
    srdf_path: str
    package_dirs: list[str]
    foot_radius: dict[str, float]
    foot_offset: dict[str, FloatArray]
    q_reference: FloatArray | None
    knees: str = "backward"
    derivations: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    payload: Payload | None = None


class Robot:
    """A quadruped: Pinocchio model, canonical legs, foot contact geometry, CoM and leg IK.

    Attributes (read-only): ``name``, ``source`` (catalog name or absolute description path),
    ``spec``, ``model``/``data`` (Pinocchio; ``data`` is scratch space for the methods),
    ``nq``/``nv``, ``mass`` (kg), ``foot_frame_names``/``foot_frame_ids``, ``foot_radius``
    and ``foot_offset`` (leg -> m), ``leg_joint_names``/``leg_joint_indices`` (base to
    foot), ``chains`` (leg -> ``LegChain``), ``q_reference`` and ``q_standing`` (nq,),
    ``joint_limits_source``, ``derivations`` and ``warnings`` (sentences), ``payload``
    (None or ``(kg, (x, y, z) m)`` in the base frame: ``with_payload``).
    """

    def __init__(self, parts: RobotParts) -> None:
        import pinocchio as pin

        self._pin = pin
        self._parts = parts
        spec = parts.spec
        self.spec = spec
        self.name = spec.name
        self.source = parts.source
        self.urdf_path = parts.urdf_path
        self.srdf_path = parts.srdf_path
        self.package_dirs = list(parts.package_dirs)
        self.derivations: list[str] = list(parts.derivations)
        self.warnings: list[str] = list(parts.warnings)
        model = parts.model
        self.payload: Payload | None = None
        if parts.payload is not None:
            self.payload = check_payload(*parts.payload)
            model = add_payload(model, self.payload)
        # The free-flyer limits are meaningless for planning: never clip a base against them.
        lower_all = model.lowerPositionLimit.copy()
        upper_all = model.upperPositionLimit.copy()
        lower_all[:7], upper_all[:7] = -np.inf, np.inf
        model.lowerPositionLimit, model.upperPositionLimit = lower_all, upper_all
        self.model = model
        self.data = model.createData()
        self.nq = int(model.nq)
        self.nv = int(model.nv)
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self.foot_frame_names = dict(spec.foot_frames)
        self.foot_frame_ids: dict[str, int] = {}
        for leg, frame in spec.foot_frames.items():
            if not model.existFrame(frame):
                raise RobotError(f"feet.{leg}: no frame {frame!r} in {self.urdf_path}")
            self.foot_frame_ids[leg] = int(model.getFrameId(frame))
        self.foot_radius = {leg: float(parts.foot_radius[leg]) for leg in LEGS}
        self.foot_offset = {
            leg: np.array(parts.foot_offset[leg], dtype=float).reshape(3) for leg in LEGS
        }
        self._lower = np.array(model.lowerPositionLimit[7:], dtype=float)
        self._upper = np.array(model.upperPositionLimit[7:], dtype=float)
        self.joint_limits_source = spec.limits_source
        self._efforts = joint_efforts(spec, model)
        self._efforts.setflags(write=False)
        joint_ids = self._walk_legs()
        self.leg_joint_indices = {
            leg: [int(model.joints[j].idx_q) for j in ids] for leg, ids in joint_ids.items()
        }
        self.leg_joint_names = {
            leg: [str(model.names[j]) for j in ids] for leg, ids in joint_ids.items()
        }
        self.chains = self._build_chains(joint_ids)
        #: leg -> contiguous q range of its joints (None when not contiguous): the IK fast path.
        self.leg_q_slices: dict[str, slice | None] = {}
        for leg, idx in self.leg_joint_indices.items():
            contiguous = idx == list(range(idx[0], idx[-1] + 1))
            self.leg_q_slices[leg] = slice(idx[0], idx[-1] + 1) if contiguous else None
        self._say_legs()
        if parts.q_reference is None:
            standing = derive_standing(
                self.chains, self.foot_radius, self.nq, self._lower, self._upper, parts.knees
            )
            self.q_reference = standing.q
            self.derivations.append(standing.text)
        else:
            self.q_reference = self.check_q(parts.q_reference, "q_reference").copy()
        self.q_standing = self._lowered(self.q_reference)
        self.q_standing.setflags(write=False)

    # ----------------------------------------------------------------------------------------
    # Construction helpers
    def _walk_legs(self) -> dict[str, list[int]]:
        """leg -> joint ids from the base down to the foot; ``RobotError`` when a foot does not
        hang from the free flyer by 1-dof revolute joints of its own."""
        model = self.model
        out: dict[str, list[int]] = {}
        owner: dict[int, str] = {}
        for leg in LEGS:
            frame = model.frames[self.foot_frame_ids[leg]]
            where = f"feet.{leg} = {self.foot_frame_names[leg]!r}"
            chain: list[int] = []
            j = int(frame.parentJoint)
            while j > 1:  # joint 1 is the free flyer, 0 the universe
                chain.append(j)
                j = int(model.parents[j])
            if j != 1:
                raise RobotError(f"{where}: the leg does not hang from the floating base")
            if not chain:
                raise RobotError(
                    f"{where}: the frame is on the trunk itself: no joint between it and the "
                    "floating base (name the foot link or the joint at the foot)"
                )
            chain.reverse()
            for jid in chain:
                jm = model.joints[jid]
                if jm.nq != 1 or jm.nv != 1 or not jm.shortname().startswith("JointModelR"):
                    raise RobotError(
                        f"{where}: joint {model.names[jid]} of the leg is a "
                        f"{jm.shortname()}, only 1-dof revolute joints are supported "
                        "(hold it fixed with [lock])"
                    )
                if jid in owner:
                    raise RobotError(
                        f"{where}: joint {model.names[jid]} is also in leg {owner[jid]}'s "
                        "chain: each foot needs its own chain up to the trunk"
                    )
                owner[jid] = leg
            out[leg] = chain
        return out

    def _build_chains(self, joint_ids: dict[str, list[int]]) -> dict[str, LegChain]:
        pin = self._pin
        model, data = self.model, self.data
        q0 = pin.neutral(model)
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        chains = {}
        for leg in LEGS:
            ids = joint_ids[leg]
            origins = np.array([data.oMi[j].translation for j in ids])
            axes = []
            for j in ids:
                local = pin.computeJointJacobian(model, data, q0, j)[3:, model.joints[j].idx_v]
                axes.append(data.oMi[j].rotation @ local)
            tip = self._sphere_centre(leg)
            qi = self.leg_joint_indices[leg]
            chains[leg] = LegChain(
                leg=leg,
                joint_names=self.leg_joint_names[leg],
                q_index=qi,
                v_index=[int(model.joints[j].idx_v) for j in ids],
                origins=origins,
                axes=np.array(axes),
                tip=tip,
                lower=self._lower[np.array(qi) - 7],
                upper=self._upper[np.array(qi) - 7],
            )
        return chains

    def _say_legs(self) -> None:
        for leg in LEGS:
            chain = self.chains[leg]
            ik = (
                "closed-form IK (abduction, then hip and knee on parallel axes)"
                if chain.closed_form and chain.n == 3
                else "closed-form IK (hip and knee on parallel axes)"
                if chain.closed_form
                else "damped least squares IK (not an abduction-hip-knee chain)"
            )
            self.derivations.append(
                f"leg {leg}: {' > '.join(chain.joint_names)} (trunk to foot "
                f"{self.foot_frame_names[leg]}), {ik}"
            )

    def _sphere_centre(self, leg: str) -> FloatArray:
        """Foot sphere centre (world) from the current ``data.oMf``."""
        oMf = self.data.oMf[self.foot_frame_ids[leg]]
        return np.asarray(oMf.rotation @ self.foot_offset[leg] + oMf.translation, dtype=float)

    def _lowered(self, q_ref: FloatArray) -> FloatArray:
        q = q_ref.copy()
        pts = self.contact_points(q)
        q[2] -= min(float(p[2]) for p in pts.values())
        return q

    # ----------------------------------------------------------------------------------------
    # Configuration helpers
    def check_q(self, q: ArrayLike, what: str = "q") -> FloatArray:
        """``q`` as a float array of shape (nq,), or ``RobotError`` (a ``ValueError``)."""
        if type(q) is np.ndarray and q.dtype is _F64 and q.ndim == 1:
            arr = q
        else:
            try:
                arr = np.asarray(q, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise RobotError(f"{what} must be {self.nq} numbers, got {q!r}") from None
        if arr.shape[0] != self.nq:
            raise RobotError(f"{what} must have {self.nq} entries for {self.name}, got {arr.size}")
        vals = arr.tolist()
        if not math.isfinite(sum(vals)):
            bad = [i for i, v in enumerate(vals) if not math.isfinite(v)]
            raise RobotError(f"{what} must be finite, got {[vals[i] for i in bad]} at {bad}")
        x, y, z, w = vals[3:7]
        quat_norm = math.sqrt(x * x + y * y + z * z + w * w)
        if abs(quat_norm - 1.0) > 1e-6:
            if quat_norm < 1e-9:
                raise RobotError(f"{what}: base quaternion (x y z w) is zero")
            arr = arr.copy()
            arr[3:7] /= quat_norm
        return arr

    @property
    def joint_limits(self) -> tuple[FloatArray, FloatArray]:
        """(lower, upper) joint limits (rad), shape (nq - 7,), in q order."""
        return self._lower.copy(), self._upper.copy()

    @property
    def effort_limits(self) -> FloatArray:
        """Torque limit (N m) of every actuated joint, in Pinocchio's v order (= q order here,
        shape (nv - 6,)): the documented value where the URDF's is a placeholder
        (``robots.efforts``); ``RobotError`` naming the joints where neither is known."""
        missing_efforts(self.name, self.joint_names, self._efforts)
        return self._efforts.copy()

    def known_effort_limits(self) -> FloatArray:
        """``effort_limits`` with NaN where no limit is known (never raises)."""
        return self._efforts.copy()

    @property
    def joint_names(self) -> list[str]:
        """Joint names in q order (without the free flyer)."""
        return [str(n) for n in self.model.names[2:]]

    def base_pose(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Base position (3,) and roll-pitch-yaw (3,) of q."""
        import pinocchio as pin

        qq = self.check_q(q)
        x, y, z, w = qq[3:7]
        rot = pin.Quaternion(w, x, y, z).toRotationMatrix()
        return qq[:3].copy(), np.asarray(pin.rpy.matrixToRpy(rot), dtype=float)

    def q_from_base(
        self, position: ArrayLike, rpy: ArrayLike, joint_q: ArrayLike | None = None
    ) -> FloatArray:
        """Configuration with the given base pose; joints from ``joint_q`` (nq - 7,) or standing."""
        p = vec(position, 3, "base position")
        r = vec(rpy, 3, "base rpy")
        q = np.empty(self.nq)
        q[:3] = p
        q[3:7] = rotations.rpy_to_quat_xyzw(r)
        if joint_q is None:
            q[7:] = self.q_standing[7:]
        else:
            q[7:] = vec(joint_q, self.nq - 7, "joint_q")
        return q

    # ----------------------------------------------------------------------------------------
    # Kinematics and inertia
    def com(self, q: ArrayLike) -> FloatArray:
        """Whole-body centre of mass (3,), world frame, metres."""
        return self._pin.centerOfMass(self.model, self.data, self.check_q(q), False).copy()

    def com_jacobian(self, q: ArrayLike) -> FloatArray:
        """d com / d v (3, nv), world frame (base velocity in the base frame, as Pinocchio)."""
        return np.array(
            self._pin.jacobianCenterOfMass(self.model, self.data, self.check_q(q), False)
        )

    def _fk(self, q: FloatArray) -> None:
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q)
        for fid in self.foot_frame_ids.values():
            pin.updateFramePlacement(self.model, self.data, fid)

    def foot_frames_positions(self, q: ArrayLike) -> dict[str, FloatArray]:
        """Foot frame origins (world), leg -> (3,)."""
        self._fk(self.check_q(q))
        return {
            leg: np.array(self.data.oMf[fid].translation)
            for leg, fid in self.foot_frame_ids.items()
        }

    def sphere_centres(self, q: ArrayLike) -> dict[str, FloatArray]:
        """Foot sphere centres (world), leg -> (3,)."""
        self._fk(self.check_q(q))
        return {leg: self._sphere_centre(leg) for leg in LEGS}

    def contact_points(
        self, q: ArrayLike, normals: Mapping[str, ArrayLike] | ArrayLike | None = None
    ) -> dict[str, FloatArray]:
        """Where each foot touches a surface of unit normal n (default +z): centre - r n."""
        centres = self.sphere_centres(q)
        ns = self._normals(normals)
        return {leg: centres[leg] - self.foot_radius[leg] * ns[leg] for leg in LEGS}

    def _normals(
        self, normals: Mapping[str, ArrayLike] | ArrayLike | None
    ) -> dict[str, FloatArray]:
        up = np.array([0.0, 0.0, 1.0])
        if normals is None:
            return {leg: up for leg in LEGS}
        if isinstance(normals, Mapping):
            out = {}
            for leg in LEGS:
                out[leg] = unit(normals[leg], f"normal of {leg}") if leg in normals else up
            unknown = set(normals) - set(LEGS)
            if unknown:
                raise RobotError(f"normals: unknown legs {sorted(unknown)}; legs are {LEGS}")
            return out
        n = unit(normals, "normal")
        return {leg: n for leg in LEGS}

    # ----------------------------------------------------------------------------------------
    # Inverse kinematics (robots.leg_ik)
    def leg_ik(
        self,
        base_position: ArrayLike,
        base_rpy: ArrayLike,
        contact_targets: Mapping[str, ArrayLike],
        normals: Mapping[str, ArrayLike] | None = None,
        q_init: ArrayLike | None = None,
        method: str = "auto",
        tolerance: float = IK_TOLERANCE,
    ) -> IKResult:
        """Joint angles that put each given foot's contact point on its target (world frame).

        Args:
            base_position, base_rpy: base pose (m, rad).
            contact_targets: leg -> contact point (3,) in the world; legs not given keep the
                joint angles of ``q_init`` (or of the standing pose).
            normals: leg -> unit surface normal at the target (default +z): the sphere centre
                goes to ``target + radius * normal``.
            q_init: (nq,) configuration whose joint angles choose the branch (knee direction)
                and start the DLS; default the standing pose.
            method: "auto" (closed form where the leg allows, else DLS), "closed-form" or
                "dls".
            tolerance: distance (m) under which a foot counts as on its target.

        Returns:
            ``IKResult``; when a target cannot be reached within the joint limits,
            ``success`` is False, ``errors[leg]`` says by how much (m) the closest
            in-limit configuration misses it and ``limit_violations[leg]`` which joints the
            exact solution would push beyond their limits, by how many radians.
        """
        return leg_ik_module.leg_ik(
            self, base_position, base_rpy, contact_targets, normals, q_init, method, tolerance
        )

    def reachable(
        self,
        leg: str,
        base_position: ArrayLike,
        base_rpy: ArrayLike,
        contact_target: ArrayLike,
        normal: ArrayLike | None = None,
        q_init: ArrayLike | None = None,
        tolerance: float = IK_TOLERANCE,
    ) -> bool:
        """True when ``leg`` can put its contact point on ``contact_target`` (world) within
        the joint limits from this base pose. Closed form only: a few microseconds."""
        return leg_ik_module.reachable(
            self, leg, base_position, base_rpy, contact_target, normal, q_init, tolerance
        )

    def force_limits(
        self,
        q: ArrayLike,
        legs: Iterable[str] = LEGS,
        *,
        effort_scale: float = 1.0,
        normals: Mapping[str, ArrayLike] | None = None,
    ) -> dict[str, LegForceLimits]:
        """leg -> the foot forces (on the robot, world frame, N) the leg's motors can hold at
        ``q``, as ``A f <= b`` (``robots.force_polytope.leg_force_limits``)."""
        return force_polytope.force_limits(
            self, q, legs, effort_scale=effort_scale, normals=normals
        )

    def joint_limit_violations(self, q: ArrayLike, tol: float = 1e-9) -> dict[str, float]:
        """Joint name -> radians beyond its limit (signed: negative below the lower one)."""
        qq = self.check_q(q)[7:]
        out = {}
        for i, name in enumerate(self.joint_names):
            if qq[i] < self._lower[i] - tol:
                out[name] = float(qq[i] - self._lower[i])
            elif qq[i] > self._upper[i] + tol:
                out[name] = float(qq[i] - self._upper[i])
        return out

    def with_payload(self, mass: float, point: ArrayLike) -> Robot:
        """A new ``Robot`` carrying a point mass of ``mass`` kg at ``point`` (3,) (m, base
        frame: the free-flyer joint's, i.e. the URDF root link's); it replaces any payload of
        this robot. Its model's base body holds the mass, so ``com``, ``com_jacobian``,
        ``mass``, RNEA and the force polytopes include it. Not cached (``robots.load(name,
        payload=...)`` caches). ``RobotError`` for a negative or non-finite mass or point."""
        payload = check_payload(mass, np.asarray(point, dtype=float).reshape(-1).tolist())
        return Robot(replace(self._parts, payload=payload))

    def __repr__(self) -> str:
        extra = "" if self.payload is None else f", payload={format_payload(self.payload)}"
        return f"Robot({self.name!r}, mass={self.mass:.3f} kg, nq={self.nq}{extra})"

    def summary(self) -> dict[str, Any]:
        """Facts for tables: mass, standing base height, foot radius, limit source, source."""
        return {
            "name": self.name,
            "source": self.source,
            "mass": self.mass,
            "standing_height": float(self.q_standing[2]),
            "foot_radius": self.spec.foot_radius,
            "nq": self.nq,
            "limits_source": self.joint_limits_source,
            "payload": None if self.payload is None else format_payload(self.payload),
        }

    def describe(self) -> str:
        """A few lines for a person: what the robot is, where it came from, what was derived
        and what looks like a placeholder."""
        radius = ", ".join(f"{leg} {self.foot_radius[leg]:.4f}" for leg in LEGS)
        lines = [
            f"{self.name}: {self.mass:.3f} kg, nq = {self.nq}, standing base height "
            f"{float(self.q_standing[2]):.3f} m",
            f"  source: {self.source}",
            f"  urdf: {self.urdf_path}",
            f"  feet: {', '.join(f'{leg} = {self.foot_frame_names[leg]}' for leg in LEGS)}",
            f"  foot radius (m): {radius}",
            f"  joint limits: {self.joint_limits_source}",
            f"  torque limits: {self.spec.efforts_source}",
        ]
        if self.payload is not None:
            m, p = self.payload
            lines.append(
                f"  payload: {m:g} kg at ({p[0]:g}, {p[1]:g}, {p[2]:g}) m in the base frame "
                "(included in the mass above)"
            )
        lines += [f"  derived: {text}" for text in self.derivations]
        lines += [f"  warning: {text}" for text in self.warnings]
        return "\n".join(lines)
