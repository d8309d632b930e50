"""``Robot``: a quadruped's kinematics and inertia from example-robot-data, without meshes.

The model is built with ``pinocchio.buildModelFromUrdf`` (free-flyer root) and the SRDF
reference postures; no geometry model (visual or collision) is built, so loading takes
milliseconds. The URDF and SRDF paths come from the path attributes of example_robot_data's
loader classes, whose ``load`` is never called.

Conventions: world frame z up, metres, radians; q = [base position (3), base quaternion
x y z w (4), joint angles (nq - 7)]; roll-pitch-yaw as in ``pinocchio.rpy`` (R = Rz Ry Rx).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from os.path import join
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots import rotations
from robots.catalog import KNOWN, LEGS, SPECS, WITH_ARMS, RobotSpec
from robots.ik import IKResult, LegChain

FloatArray = NDArray[np.float64]

IK_TOLERANCE = 1e-6  #: metres: a foot within this distance of its target has reached it

_F64 = np.dtype(np.float64)
_UP = np.array([0.0, 0.0, 1.0])
_UP.setflags(write=False)
_CACHE: dict[str, Robot] = {}
_LOCK = threading.Lock()


@dataclass(frozen=True)
class ModelFiles:
    urdf: str
    srdf: str
    package_dirs: list[str]
    ref_posture: str


def model_files(name: str) -> ModelFiles:
    """URDF and SRDF paths of a known robot, from its example_robot_data loader class."""
    spec = _spec(name)
    from example_robot_data import robots_loader
    from example_robot_data.utils import getModelPath

    loader = getattr(robots_loader, spec.loader)
    urdf_rel = join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    root = getModelPath(urdf_rel)
    return ModelFiles(
        urdf=join(root, urdf_rel),
        srdf=join(root, loader.path, loader.srdf_subpath, loader.srdf_filename),
        package_dirs=[join(root, "../..")],
        ref_posture=loader.ref_posture,
    )


def _spec(name: str) -> RobotSpec:
    if not isinstance(name, str) or name not in SPECS:
        raise ValueError(
            f"unknown robot {name!r}; known robots: {', '.join(KNOWN)} "
            f"(with an arm: {', '.join(WITH_ARMS)})"
        )
    return SPECS[name]


def load(name: str) -> Robot:
    """The robot ``name`` (one of ``robots.KNOWN`` or ``robots.WITH_ARMS``), built once and
    cached.

    The returned object is shared between callers: treat it as read-only (its ``data``
    buffer is scratch space for its own methods).
    """
    spec = _spec(name)
    with _LOCK:
        robot = _CACHE.get(name)
        if robot is None:
            robot = Robot(spec)
            _CACHE[name] = robot
    return robot


def clear_cache() -> None:
    """Forget every loaded robot (for tests)."""
    with _LOCK:
        _CACHE.clear()


class Robot:
    """A quadruped: Pinocchio model, canonical legs, foot contact geometry, CoM and leg IK."""

    def __init__(self, spec: RobotSpec) -> None:
        import pinocchio as pin

        self._pin = pin
        self.spec = spec
        self.name = spec.name
        files = model_files(spec.name)
        self.urdf_path = files.urdf
        self.srdf_path = files.srdf
        self.package_dirs = files.package_dirs
        model = pin.buildModelFromUrdf(files.urdf, pin.JointModelFreeFlyer())
        pin.loadReferenceConfigurations(model, files.srdf, False)
        if files.ref_posture not in model.referenceConfigurations:
            raise ValueError(f"{spec.name}: the SRDF has no {files.ref_posture!r} posture")
        self.model = model
        self._apply_limits()
        self.data = model.createData()
        self.nq = int(model.nq)
        self.nv = int(model.nv)
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self.foot_frame_names = dict(spec.foot_frames)
        self.foot_frame_ids: dict[str, int] = {}
        for leg, frame in spec.foot_frames.items():
            if not model.existFrame(frame):
                raise ValueError(f"{spec.name}: no foot frame {frame!r} in {files.urdf}")
            self.foot_frame_ids[leg] = int(model.getFrameId(frame))
        self.foot_radius = {leg: spec.foot_radius for leg in LEGS}
        self.foot_offset = {leg: np.array(spec.foot_offset, dtype=float) for leg in LEGS}
        self.leg_joint_indices: dict[str, list[int]] = {}
        self.leg_joint_names: dict[str, list[str]] = {}
        self._leg_joint_ids: dict[str, list[int]] = {}
        self._walk_legs()
        lower = np.array(model.lowerPositionLimit[7:], dtype=float)
        upper = np.array(model.upperPositionLimit[7:], dtype=float)
        self._lower, self._upper = lower, upper
        self.joint_limits_source = spec.limits_source
        self.q_reference = np.array(model.referenceConfigurations[files.ref_posture], dtype=float)
        self.chains = self._build_chains()
        # Contiguous q ranges of the legs (every catalog robot), for the fast IK path.
        self._leg_slices: dict[str, slice | None] = {}
        for leg, idx in self.leg_joint_indices.items():
            contiguous = idx == list(range(idx[0], idx[-1] + 1))
            self._leg_slices[leg] = slice(idx[0], idx[-1] + 1) if contiguous else None
        self.q_standing = self._standing(self.q_reference)
        self.q_standing.setflags(write=False)

    # ----------------------------------------------------------------------------------------
    # Construction helpers
    def _apply_limits(self) -> None:
        model = self.model
        lower = model.lowerPositionLimit.copy()
        upper = model.upperPositionLimit.copy()
        for joint, (lo, hi) in self.spec.limits.items():
            if not model.existJointName(joint):
                raise ValueError(f"{self.name}: catalog limit for unknown joint {joint!r}")
            j = model.getJointId(joint)
            iq = model.joints[j].idx_q
            lower[iq], upper[iq] = lo, hi
        # The free-flyer limits are meaningless for planning: never clip a base against them.
        lower[:7], upper[:7] = -np.inf, np.inf
        model.lowerPositionLimit = lower
        model.upperPositionLimit = upper

    def _walk_legs(self) -> None:
        model = self.model
        for leg in LEGS:
            frame = model.frames[self.foot_frame_ids[leg]]
            chain: list[int] = []
            j = int(frame.parentJoint)
            while j > 1:  # joint 1 is the free flyer, 0 the universe
                chain.append(j)
                j = int(model.parents[j])
            if j != 1:
                raise ValueError(f"{self.name}: leg {leg} does not hang from the free flyer")
            chain.reverse()
            for jid in chain:
                jm = model.joints[jid]
                if jm.nq != 1 or jm.nv != 1 or not jm.shortname().startswith("JointModelR"):
                    raise ValueError(
                        f"{self.name}: leg {leg} joint {model.names[jid]} is a "
                        f"{jm.shortname()}, only 1-dof revolute joints are supported"
                    )
            self._leg_joint_ids[leg] = chain
            self.leg_joint_indices[leg] = [int(model.joints[jid].idx_q) for jid in chain]
            self.leg_joint_names[leg] = [str(model.names[jid]) for jid in chain]

    def _build_chains(self) -> dict[str, LegChain]:
        import pinocchio as pin

        model, data = self.model, self.data
        q0 = pin.neutral(model)
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        chains = {}
        for leg in LEGS:
            ids = self._leg_joint_ids[leg]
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

    def _sphere_centre(self, leg: str) -> FloatArray:
        """Foot sphere centre (world) from the current ``data.oMf``."""
        oMf = self.data.oMf[self.foot_frame_ids[leg]]
        return np.asarray(oMf.rotation @ self.foot_offset[leg] + oMf.translation, dtype=float)

    def _standing(self, q_ref: FloatArray) -> FloatArray:
        q = q_ref.copy()
        pts = self.contact_points(q)
        q[2] -= min(float(p[2]) for p in pts.values())
        return q

    # ----------------------------------------------------------------------------------------
    # Configuration helpers
    def check_q(self, q: ArrayLike, what: str = "q") -> FloatArray:
        """``q`` as a float array of shape (nq,), or ``ValueError``."""
        if type(q) is np.ndarray and q.dtype is _F64 and q.ndim == 1:
            arr = q
        else:
            try:
                arr = np.asarray(q, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise ValueError(f"{what} must be {self.nq} numbers, got {q!r}") from None
        if arr.shape[0] != self.nq:
            raise ValueError(f"{what} must have {self.nq} entries for {self.name}, got {arr.size}")
        vals = arr.tolist()
        if not math.isfinite(sum(vals)):
            raise ValueError(f"{what} must be finite")
        x, y, z, w = vals[3:7]
        quat_norm = math.sqrt(x * x + y * y + z * z + w * w)
        if abs(quat_norm - 1.0) > 1e-6:
            if quat_norm < 1e-9:
                raise ValueError(f"{what}: base quaternion (x y z w) is zero")
            arr = arr.copy()
            arr[3:7] /= quat_norm
        return arr

    @property
    def joint_limits(self) -> tuple[FloatArray, FloatArray]:
        """(lower, upper) joint limits (rad), shape (nq - 7,), in q order."""
        return self._lower.copy(), self._upper.copy()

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
        p = _vec(position, 3, "base position")
        r = _vec(rpy, 3, "base rpy")
        q = np.empty(self.nq)
        q[:3] = p
        q[3:7] = rotations.rpy_to_quat_xyzw(r)
        if joint_q is None:
            q[7:] = self.q_standing[7:]
        else:
            q[7:] = _vec(joint_q, self.nq - 7, "joint_q")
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
                out[leg] = _unit(normals[leg], f"normal of {leg}") if leg in normals else up
            unknown = set(normals) - set(LEGS)
            if unknown:
                raise ValueError(f"normals: unknown legs {sorted(unknown)}; legs are {LEGS}")
            return out
        n = _unit(normals, "normal")
        return {leg: n for leg in LEGS}

    # ----------------------------------------------------------------------------------------
    # Inverse kinematics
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
        if method not in ("auto", "closed-form", "dls"):
            raise ValueError(f"method must be 'auto', 'closed-form' or 'dls', got {method!r}")
        p_base = _vec(base_position, 3, "base position")
        rpy = _vec(base_rpy, 3, "base rpy")
        q_ref = self.q_standing if q_init is None else self.check_q(q_init, "q_init")
        q = np.empty(self.nq)
        q[:3] = p_base
        rt, q[3:7] = rotations.rpy_rotation_t_and_quat(rpy)
        q[7:] = q_ref[7:]
        rot_t = np.array(rt)
        px, py, pz = p_base.tolist()
        ref_all = q_ref.tolist()
        up = _UP
        errors: dict[str, float] = {}
        violations: dict[str, dict[str, float]] = {}
        methods = set()
        fast = method != "dls"
        for leg, target in contact_targets.items():
            chain = self.chains.get(leg)
            if chain is None:
                raise ValueError(f"contact_targets: unknown leg {leg!r}; legs are {LEGS}")
            n = (
                up
                if normals is None or leg not in normals
                else _unit(normals[leg], f"normal of {leg}")
            )
            tx, ty, tz = _vec(target, 3, f"contact target of {leg}").tolist()
            rad = self.foot_radius[leg]
            nx, ny, nz = n.tolist()
            cx, cy, cz = tx + rad * nx, ty + rad * ny, tz + rad * nz
            sl = self._leg_slices[leg]
            if fast and chain.closed_form and sl is not None:
                # The common case in plain floats: the closed form reaches the target exactly.
                dx, dy, dz = cx - px, cy - py, cz - pz
                lx = rt[0][0] * dx + rt[0][1] * dy + rt[0][2] * dz
                ly = rt[1][0] * dx + rt[1][1] * dy + rt[1][2] * dz
                lz = rt[2][0] * dx + rt[2][1] * dy + rt[2][2] * dz
                raw, excess, exact = chain.closed_form_raw(lx, ly, lz, ref_all[sl])
                if exact and excess == 0.0:
                    q[sl] = raw
                    errors[leg] = 0.0
                    methods.add("closed-form")
                    continue
            local = rot_t @ (np.array((cx, cy, cz)) - p_base)
            q_leg, err, viol, used = self._solve_leg(leg, local, q_ref, method, tolerance)
            q[chain.q_index] = q_leg
            errors[leg] = err
            if viol:
                violations[leg] = viol
            methods.add(used)
        if normals is not None:
            unknown = set(normals) - set(LEGS)
            if unknown:
                raise ValueError(f"normals: unknown legs {sorted(unknown)}; legs are {LEGS}")
        failed = [leg for leg, e in errors.items() if e > tolerance or leg in violations]
        parts = []
        for leg in failed:
            text = f"{leg} misses its target by {errors[leg] * 1000:.1f} mm"
            if leg in violations:
                joints = ", ".join(f"{j} by {v:.3f} rad" for j, v in violations[leg].items())
                text += f" (the exact solution exceeds the limits of {joints})"
            parts.append(text)
        message = "all targets reached" if not failed else "; ".join(parts)
        used_method = "+".join(sorted(methods)) or "none"
        return IKResult(q, not failed, errors, violations, message, used_method, tolerance)

    def _solve_leg(
        self, leg: str, local: FloatArray, q_ref: FloatArray, method: str, tolerance: float
    ) -> tuple[FloatArray, float, dict[str, float], str]:
        chain = self.chains[leg]
        ref = q_ref[chain.q_index]
        if method == "dls" or (method == "auto" and not chain.closed_form):
            q_leg = chain.solve_dls(local, ref)
            err = float(np.linalg.norm(chain.fk(q_leg) - local))
            viol: dict[str, float] = {}
            if err > tolerance:
                # Is it the limits? Solve without them and see what the joints would need.
                free = LegChain(
                    leg, chain.joint_names, chain.q_index, chain.v_index, chain.origins,
                    chain.axes, chain.tip, np.full(chain.n, -np.inf), np.full(chain.n, np.inf),
                )  # fmt: skip
                q_free = free.solve_dls(local, q_leg)
                if np.linalg.norm(free.fk(q_free) - local) <= tolerance:
                    viol = _excess(chain, q_free)
            return q_leg, err, viol, "dls"
        if not chain.closed_form:
            raise ValueError(f"{self.name}: leg {leg} has no closed-form IK; use method='dls'")
        raw, excess, exact = chain.closed_form_raw(
            float(local[0]), float(local[1]), float(local[2]), ref.tolist()
        )
        q_leg = np.array(raw)
        err = 0.0 if exact else _dist(chain.closed_form_fk(q_leg), local)
        if err <= tolerance and excess == 0.0:
            return q_leg, err, {}, "closed-form"
        # Unreachable or beyond the limits: the closest in-limit point, polished by DLS.
        viol = _excess(chain, q_leg) if err <= tolerance else {}
        q_leg = chain.solve_dls(local, np.clip(q_leg, chain.lower, chain.upper))
        err = float(np.linalg.norm(chain.fk(q_leg) - local))
        return q_leg, err, viol, "closed-form+dls"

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
        if leg not in self.chains:
            raise ValueError(f"unknown leg {leg!r}; legs are {LEGS}")
        chain = self.chains[leg]
        n = np.array([0.0, 0.0, 1.0]) if normal is None else _unit(normal, "normal")
        rot = rotations.rpy_to_matrix(_vec(base_rpy, 3, "base rpy"))
        centre = _vec(contact_target, 3, "contact target") + self.foot_radius[leg] * n
        local = rot.T @ (centre - _vec(base_position, 3, "base position"))
        ref = (self.q_standing if q_init is None else self.check_q(q_init, "q_init"))[chain.q_index]
        if not chain.closed_form:
            q_leg = chain.solve_dls(local, ref)
            return bool(np.linalg.norm(chain.fk(q_leg) - local) <= tolerance)
        raw, excess, exact = chain.closed_form_raw(
            float(local[0]), float(local[1]), float(local[2]), ref.tolist()
        )
        if excess > 0.0:
            return False
        return exact or _dist(chain.closed_form_fk(np.array(raw)), local) <= tolerance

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

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, mass={self.mass:.3f} kg, nq={self.nq})"

    def summary(self) -> dict[str, Any]:
        """Facts for tables: mass, standing base height, foot radius, limit source."""
        return {
            "name": self.name,
            "mass": self.mass,
            "standing_height": float(self.q_standing[2]),
            "foot_radius": self.spec.foot_radius,
            "nq": self.nq,
            "limits_source": self.joint_limits_source,
        }


def _excess(chain: LegChain, q_leg: FloatArray) -> dict[str, float]:
    out = {}
    for i, name in enumerate(chain.joint_names):
        over = max(float(chain.lower[i]) - float(q_leg[i]), float(q_leg[i]) - float(chain.upper[i]))
        if over > 1e-12:
            out[name] = over
    return out


def _dist(a: FloatArray, b: FloatArray) -> float:
    return math.sqrt(float((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2))


def _vec(value: ArrayLike, n: int, what: str) -> FloatArray:
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be {n} numbers, got {value!r}") from None
    if v.shape != (n,):
        raise ValueError(f"{what} must have {n} components, got {v.size}")
    if not all(map(math.isfinite, v.tolist())):  # cheaper than a numpy reduction for n <= 7
        raise ValueError(f"{what} must be finite, got {v.tolist()}")
    return v


def _unit(value: ArrayLike, what: str) -> FloatArray:
    v = _vec(value, 3, what)
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise ValueError(f"{what} must be nonzero")
    return v / norm
