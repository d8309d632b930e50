"""Fast kinematics for the crawl planner: feet held on world points, the body pose free.

Built on a ``robots.Robot``: its per-leg chains (closed-form leg IK in the base frame) for the
feet and Pinocchio for the whole-body CoM and its Jacobian. Everything here works with foot
*sphere centres* (world frame, metres); the contact point on a surface of normal ``n`` is
``centre - radius * n``.

Base motion is parameterised like Pinocchio's free flyer: ``dv = (v_lin, w)`` in the base frame,
``p' = p + R v_lin``, ``R' = R exp([w]x)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.linalg import _umath_linalg

from planner.crawl.compiled import kernel_module
from planner.crawl.reach_lattice import disc_spots
from planner.terrain import Terrain
from robots import LEGS, Robot
from robots.rotations import exp_so3, quat_xyzw_to_matrix, skew


@dataclass
class FeetSolution:
    """Joint angles holding every given foot on its target, and how far each one misses."""

    q: np.ndarray
    errors: dict[str, float]
    residuals: dict[str, np.ndarray] = field(default_factory=dict)  #: target - reached (3,)

    @property
    def worst(self) -> float:
        return max(self.errors.values()) if self.errors else 0.0


def quat_from_rotation(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (x y z w, w >= 0) of a rotation matrix."""
    import pinocchio as pin

    qt = pin.Quaternion(np.asarray(rot, dtype=float))
    qt.normalize()
    v = np.array([qt.x, qt.y, qt.z, qt.w])
    return v if v[3] >= 0 else -v


class CrawlKinematics:
    """The robot seen by the planner: foot sphere centres, leg IK, CoM and its linearisation."""

    def __init__(self, robot: Robot) -> None:
        import pinocchio as pin

        self.robot = robot
        self.chains = robot.chains
        self.radius = {leg: float(robot.foot_radius[leg]) for leg in LEGS}
        self.frame_ids = {leg: int(robot.foot_frame_ids[leg]) for leg in LEGS}
        self.offset = {leg: np.array(robot.foot_offset[leg], dtype=float) for leg in LEGS}
        # Our own copy of the model with a frame at each foot sphere's centre: its placement
        # and its Jacobian are the centre's, without composing the offset per query.
        self.model = pin.Model(robot.model)
        self.centre_ids = {}
        for leg in LEGS:
            foot = self.model.frames[self.frame_ids[leg]]
            placement = foot.placement * pin.SE3(np.eye(3), self.offset[leg])
            frame = pin.Frame(f"crawlstance_{leg}_centre", foot.parentJoint, self.frame_ids[leg],
                              placement, pin.FrameType.OP_FRAME)  # fmt: skip
            self.centre_ids[leg] = int(self.model.addFrame(frame))
        self.data = pin.Data(self.model)  # our own scratch buffer
        self.nq = int(self.model.nq)
        self.nv = int(self.model.nv)
        self.lower, self.upper = robot.joint_limits
        self._lower_list = [float(v) for v in self.lower]
        self._packed_cache: dict[tuple[str, ...], tuple[Any, np.ndarray, np.ndarray] | None] = {}
        self._upper_list = [float(v) for v in self.upper]
        self.q_standing = np.array(robot.q_standing, dtype=float)
        self.mass = float(robot.mass)
        self.q_index = {leg: np.array(self.chains[leg].q_index) for leg in LEGS}
        self.v_index = {leg: np.array(self.chains[leg].v_index) for leg in LEGS}
        self._damp = {leg: 1e-8 * np.eye(len(self.v_index[leg])) for leg in LEGS}
        # Hip (second joint of the chain: HFE, or the first for 2-joint legs) and leg reach.
        self.hip = {}
        self.reach = {}
        for leg in LEGS:
            ch = self.chains[leg]
            i_hip = 1 if ch.n >= 3 else 0
            self.hip[leg] = np.array(ch.origins[i_hip], dtype=float)
            q = self.q_standing[self.q_index[leg]].copy()
            dists = []
            for k in np.linspace(-np.pi, np.pi, 181):
                q[-1] = k
                dists.append(float(np.linalg.norm(ch.fk(q) - self.hip[leg])))
            self.reach[leg] = (min(dists), max(dists))
        lengths = [self.reach[leg][1] for leg in LEGS]
        self.leg_length = float(np.mean(lengths))  #: hip-to-foot length, leg straight (m)
        #: base-frame unit normal of the plane a leg's foot cannot leave (every joint axis
        #: parallel: a sagittal leg without abduction, e.g. solo8), None for a spatial leg
        self.plane_axis: dict[str, np.ndarray | None] = {
            leg: _plane_axis(self.chains[leg].axes) for leg in LEGS
        }
        self.planar = any(a is not None for a in self.plane_axis.values())
        # A planar robot's pose QP reduces to the null space of its plane rows (an SVD with a
        # relative rank threshold): rounding-level changes there move its poses by 1e-5 and
        # flipped solo8's 4 cm step plan, so it keeps the per-leg arithmetic of the foot
        # frames (``_linearised_legwise``); the others use the sphere-centre frames.
        self._placed = list((self.frame_ids if self.planar else self.centre_ids).values())
        #: a base-frame point of each leg's plane (its foot's centre at zero angles)
        self.plane_point = {leg: np.array(self.chains[leg].tip, dtype=float) for leg in LEGS}

    # --- poses --------------------------------------------------------------------------------
    @staticmethod
    def base(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base position (3,) and rotation (3, 3) of q."""
        return np.array(q[:3], dtype=float), quat_xyzw_to_matrix(q[3:7])

    @staticmethod
    def with_base(q: np.ndarray, p: np.ndarray, rot: np.ndarray) -> np.ndarray:
        out = np.array(q, dtype=float)
        out[:3] = p
        out[3:7] = quat_from_rotation(rot)
        return out

    @staticmethod
    def integrate_base(q: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """q with the base moved by dv = (v_lin, w) in the base frame (joints unchanged)."""
        p, rot = CrawlKinematics.base(q)
        return CrawlKinematics.with_base(q, p + rot @ dv[:3], rot @ exp_so3(dv[3:]))

    # --- feet ---------------------------------------------------------------------------------
    def _fk(self, q: np.ndarray) -> None:
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, q)
        for fid in self._placed:
            pin.updateFramePlacement(self.model, self.data, fid)

    def _centre_now(self, leg: str) -> np.ndarray:
        """The sphere centre (world) of ``leg`` once its frames are placed (a copy: a frame's
        translation is a view into ``self.data``, which the next pass overwrites)."""
        if self.planar:
            oMf = self.data.oMf[self.frame_ids[leg]]
            return oMf.rotation @ self.offset[leg] + oMf.translation
        return np.array(self.data.oMf[self.centre_ids[leg]].translation)

    def centres(self, q: np.ndarray, legs: tuple[str, ...] = LEGS) -> dict[str, np.ndarray]:
        """Foot sphere centres (world) of q."""
        self._fk(q)
        return {leg: self._centre_now(leg) for leg in legs}

    def solve_feet(self, q: np.ndarray, targets: Mapping[str, np.ndarray]) -> FeetSolution:
        """Joint angles putting each given foot's sphere centre on its world target, from the
        base pose of ``q`` (its joint angles pick the branch). Other legs keep their angles.
        ``errors`` (m) are measured with Pinocchio's forward kinematics; for closed-form legs
        of a spatial robot with the compiled kernel, with the closed form's own forward
        kinematics (``robots.ik_kernels.legs_ik_measured``: the same chain, equal to rounding)."""
        legs = tuple(targets)
        packed = None if self.planar else self._packed(legs)
        if packed is not None:
            pts = np.array([targets[leg] for leg in legs], dtype=float).reshape(-1, 3)
            out, res, err = self._kernel.legs_ik_measured(
                np.asarray(q, dtype=float), pts, packed[1], packed[2]
            )
            return FeetSolution(out, dict(zip(legs, err.tolist(), strict=True)),
                                dict(zip(legs, res, strict=True)))  # fmt: skip
        import pinocchio as pin

        out = self._leg_ik(q, targets)
        pin.forwardKinematics(self.model, self.data, out)
        return self._measured(out, targets, all_frames=False)

    def _leg_ik(self, q: np.ndarray, targets: Mapping[str, np.ndarray]) -> np.ndarray:
        """``q`` with the legs of ``targets`` solved by their chains' IK (no measurement).

        Plain floats throughout (the base rotation is ``quat_xyzw_to_matrix``'s arithmetic and
        ``rot.T @ (target - p)`` written out in the order numpy sums it): the same numbers as
        the array expressions, without their per-call cost on these 3-vectors. Closed-form
        legs go through the compiled kernel (``robots.ik_kernels.legs_ik``, the same
        arithmetic) when numba is on."""
        packed = self._packed(tuple(targets))
        if packed is not None:
            pts = np.array([targets[leg] for leg in targets], dtype=float).reshape(-1, 3)
            return packed[0](np.asarray(q, dtype=float), pts, packed[1], packed[2])
        return self.leg_ik_python(q, targets)

    def _packed(self, legs: tuple[str, ...]) -> tuple[Any, np.ndarray, np.ndarray] | None:
        """The compiled kernel, its parameter rows (k, PARAMS) and q indices (k, 3) of
        ``legs``; None when numba is off or missing (``ik_kernels``, looked up once per
        instance) or one of the legs has no closed form (cached)."""
        cache = self._packed_cache
        if legs not in cache:
            if "_kernel" not in self.__dict__:
                self._kernel = ik_kernels()
            chains = [self.chains[leg] for leg in legs]
            if self._kernel is None or not legs or not all(ch.closed_form for ch in chains):
                cache[legs] = None
            else:
                qidx = np.zeros((len(legs), 3), dtype=np.int64)
                for k, ch in enumerate(chains):
                    qidx[k, : ch.n] = ch.q_index
                params = np.array([ch.closed_form_params() for ch in chains])
                cache[legs] = (self._kernel.legs_ik, params, qidx)
        return cache[legs]

    def leg_ik_python(self, q: np.ndarray, targets: Mapping[str, np.ndarray]) -> np.ndarray:
        """``_leg_ik`` in Python (each chain's ``closed_form_raw``): the reference of the
        compiled kernel and the path without numba."""
        x, y, z, w = (float(v) for v in q[3:7])
        r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
        r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
        r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
        px, py, pz = float(q[0]), float(q[1]), float(q[2])
        out = np.array(q, dtype=float)
        for leg, target in targets.items():
            ch = self.chains[leg]
            tx, ty, tz = (float(v) for v in target)
            dx, dy, dz = tx - px, ty - py, tz - pz
            lx = r00 * dx + r10 * dy + r20 * dz
            ly = r01 * dx + r11 * dy + r21 * dz
            lz = r02 * dx + r12 * dy + r22 * dz
            qi = self.q_index[leg]
            if ch.closed_form:
                out[qi] = ch.closed_form_raw(lx, ly, lz, out[qi].tolist())[0]
            else:
                out[qi] = ch.solve_dls(np.array((lx, ly, lz)), out[qi])
        return out

    def _measured(
        self, out: np.ndarray, targets: Mapping[str, np.ndarray], all_frames: bool = True
    ) -> FeetSolution:
        """The solution ``out`` with its feet measured (the joint placements of ``out`` are in
        ``self.data``): the targets' frames placed (every foot's with ``all_frames``),
        residuals and errors."""
        import pinocchio as pin

        model, data = self.model, self.data
        if all_frames or self.planar:
            for fid in self._placed:
                pin.updateFramePlacement(model, data, fid)
        else:
            for leg in targets:
                pin.updateFramePlacement(model, data, self.centre_ids[leg])
        residuals = {}
        errors = {}
        for leg, t in targets.items():
            r = np.asarray(t, dtype=float) - self._centre_now(leg)
            residuals[leg] = r
            # sqrt(r . r): what np.linalg.norm computes for a vector, without its overhead
            rx, ry, rz = r.tolist()
            errors[leg] = math.sqrt(rx * rx + ry * ry + rz * rz)
        return FeetSolution(out, errors, residuals)

    def solve_feet_linearised(
        self, q: np.ndarray, targets: Mapping[str, np.ndarray]
    ) -> tuple[FeetSolution, np.ndarray, np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
        """``solve_feet(q, targets)`` and ``com_linearisation_planes`` at its answer with the
        targets' legs held, from one Pinocchio pass (the joint Jacobians' pass places the
        joints for the measurement too): the same numbers as the two calls."""
        import pinocchio as pin

        out = self._leg_ik(q, targets)
        pin.computeJointJacobians(self.model, self.data, out)
        sol = self._measured(out, targets, all_frames=False)
        com, a, maps, planes = self._linearised(out, tuple(targets))
        return sol, com, a, maps, planes

    def held_kernel(self) -> HeldKernel | None:
        """The compiled ``solve_feet_linearised`` of several samples at once
        (``robots.ik_kernels.held_samples``), or None: numba off or missing, a planar robot
        (its legwise arithmetic, see ``planar``), a leg without the 3-joint closed form, or a
        joint other than a free flyer at the root and revolute joints below it."""
        if "_held" not in self.__dict__:
            self._held = HeldKernel.build(self)
        return self._held

    def joint_excess(self, q: np.ndarray) -> float:
        """Largest joint-limit violation (rad, 0 when within limits)."""
        # plain floats (the same differences and their exact maximum; a NaN angle gives 0
        # like ``max(0, np.maximum(lower - qj, qj - upper).max())``): a third of its cost
        best = 0.0
        for v, lo, hi in zip(q[7:].tolist(), self._lower_list, self._upper_list, strict=True):
            if v != v:
                return 0.0
            e = lo - v
            if e > best:
                best = e
            e = v - hi
            if e > best:
                best = e
        return best

    # --- CoM ----------------------------------------------------------------------------------
    def com(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.centerOfMass(self.model, self.data, q, False))

    def com_linearisation(
        self, q: np.ndarray, held: tuple[str, ...]
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """CoM (3,), d CoM / d dv (3, 6) with the ``held`` feet fixed in the world (the other
        legs keep their joint angles) and the maps d q_leg / d dv (n_leg, 6)."""
        com, a, maps, _ = self.com_linearisation_planes(q, held)
        return com, a, maps

    def com_linearisation_planes(
        self, q: np.ndarray, held: tuple[str, ...]
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
        """``com_linearisation`` and, for every held planar leg, the row ``nu^T J_base`` (1, 6):
        the velocity of its foot along its plane's world normal ``nu`` caused by the base
        motion ``dv`` (its joints cannot move the foot along ``nu``, so a held foot needs
        ``row dv = nu . residual``)."""
        import pinocchio as pin

        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return self._linearised(q, held)

    def _linearised(
        self, q: np.ndarray, held: tuple[str, ...]
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
        """``com_linearisation_planes`` once the joint Jacobians of ``q`` and the held feet's
        frame placements are in ``self.data``. The held legs' damped solves as one stacked
        ``np.linalg.solve`` (legs with as many joints as each other)."""
        import pinocchio as pin

        if self.planar:
            return self._linearised_legwise(q, held)
        model, data = self.model, self.data
        jc = pin.jacobianCenterOfMass(model, data, False)
        com = np.array(data.com[0])
        a = np.array(jc[:, :6])
        maps: dict[str, np.ndarray] = {}
        planes: dict[str, np.ndarray] = {}
        if not held:
            return com, a, maps, planes
        lwa = pin.LOCAL_WORLD_ALIGNED
        # velocity of each sphere centre (world): the linear rows of its frame's Jacobian
        jp = np.array(
            [pin.getFrameJacobian(model, data, self.centre_ids[leg], lwa)[:3] for leg in held]
        )
        if self.planar:
            rot = quat_xyzw_to_matrix(q[3:7])
            for k, leg in enumerate(held):
                axis = self.plane_axis[leg]
                if axis is not None:
                    planes[leg] = (rot @ axis) @ jp[k, :, :6]
        stacked = self._held_index(held)
        if stacked is not None:
            rows, vi = stacked  # (k, 1), (k, n_leg)
            jlt = jp[rows, :, vi]  # (k, n_leg, 3): J_leg transposed
            jl = np.swapaxes(jlt, 1, 2)
            # Foot fixed in the world: J_base dv + J_leg dq = 0; damped least squares, well
            # defined at a straight (singular) knee too.
            ms = -_stacked_solve(jlt @ jl + self._damp[held[0]], jlt @ jp[:, :, :6])
            a += np.einsum("ckn,kns->cs", jc[:, vi], ms)
            maps = dict(zip(held, ms, strict=True))
            return com, a, maps, planes
        vis = [self.v_index[leg] for leg in held]
        for k, leg in enumerate(held):
            jl = jp[k][:, vis[k]]
            m = -np.linalg.solve(jl.T @ jl + self._damp[leg], jl.T @ jp[k, :, :6])
            maps[leg] = m
            a += jc[:, vis[k]] @ m
        return com, a, maps, planes

    def _held_index(self, held: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray] | None:
        """For held legs with as many joints as each other: the row index (k, 1) and the
        legs' v indices (k, n_leg) that gather their Jacobians; None otherwise (cached)."""
        cache = self.__dict__.setdefault("_held_cache", {})
        if held not in cache:
            vis = [self.v_index[leg] for leg in held]
            cache[held] = (
                (np.arange(len(held))[:, None], np.stack(vis))
                if len({len(v) for v in vis}) == 1
                else None
            )
        return cache[held]

    def _linearised_legwise(
        self, q: np.ndarray, held: tuple[str, ...]
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
        """``_linearised`` leg by leg from the foot frames (planar robots)."""
        import pinocchio as pin

        model, data = self.model, self.data
        jc = pin.jacobianCenterOfMass(model, data, False)
        com = np.array(data.com[0])
        a = np.array(jc[:, :6])
        maps = {}
        planes = {}
        rot = quat_xyzw_to_matrix(q[3:7])
        for leg in held:
            fid = self.frame_ids[leg]
            j6 = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            o_w = data.oMf[fid].rotation @ self.offset[leg]
            jp = j6[:3] - skew(o_w) @ j6[3:]  # velocity of the sphere centre (world)
            axis = self.plane_axis[leg]
            if axis is not None:
                planes[leg] = (rot @ axis) @ jp[:, :6]
            vi = self.v_index[leg]
            # Foot fixed in the world: J_base dv + J_leg dq = 0.
            jl = jp[:, vi]
            # Damped least squares: well defined at a straight (singular) knee too.
            m = -np.linalg.solve(jl.T @ jl + self._damp[leg], jl.T @ jp[:, :6])
            maps[leg] = m
            a += jc[:, vi] @ m
        return com, a, maps, planes

    def hip_positions(self, q: np.ndarray) -> dict[str, np.ndarray]:
        p, rot = self.base(q)
        return {leg: p + rot @ self.hip[leg] for leg in LEGS}

    def leg_plane(self, q: np.ndarray, leg: str) -> tuple[np.ndarray, float] | None:
        """The world plane ``nu . c = offset`` the sphere centre ``c`` of a planar leg cannot
        leave at the base pose of ``q`` (``None`` for a spatial leg). The plane is the same at
        every pose that keeps the other feet of a planar robot down: those poses only
        translate the base across ``nu`` and rotate it about ``nu``."""
        axis = self.plane_axis[leg]
        if axis is None:
            return None
        p, rot = self.base(q)
        nu = rot @ axis
        return nu, float(nu @ (p + rot @ self.plane_point[leg]))

    def step_reach(
        self,
        leg: str,
        q_now: np.ndarray,
        base_position: np.ndarray,
        base_rotation: np.ndarray,
        scale: tuple[float, float] = (1.15, 0.88),
    ) -> StepReach:
        """Where the ``leg``'s foot may land when the body stands near ``base_position``,
        ``base_rotation`` (world): hip-to-centre distance within ``scale`` times the leg's
        reach and, for a planar leg, the sphere centre on its plane at ``q_now``."""
        hip = np.asarray(base_position, dtype=float) + np.asarray(base_rotation) @ self.hip[leg]
        lo, hi = self.reach[leg]
        ground = float(self.centres(q_now, (leg,))[leg][2]) - self.radius[leg]
        return StepReach(
            hip, self.radius[leg], lo * scale[0], hi * scale[1], self.leg_plane(q_now, leg), ground
        )


PLANE_TOL = 1e-7  #: m, how far a planar leg's foothold centre may lie off its plane


class StepReach:
    """The set a stepping foot may land in (world frame, metres), for the foothold search.

    Callable as ``reach(contact_point, normal) -> bool``; ``many`` tests (m, 3) arrays;
    ``spots(anchor_xy, step, terrain)`` samples its ground area: a disc around the hip for a
    spatial leg, the line where the leg's plane meets the ground for a planar one (each spot
    moved so that the foot sphere's centre lies on the plane)."""

    def __init__(
        self,
        hip: np.ndarray,
        radius: float,
        lo: float,
        hi: float,
        plane: tuple[np.ndarray, float] | None = None,
        ground: float | None = None,
    ) -> None:
        self.hip = np.asarray(hip, dtype=float)
        #: m, the lowest ground level the area is sized for (the foot's own ground); default a
        #: leg below the hip
        self.ground = float(ground) if ground is not None else float(hip[2]) - float(hi)
        self.radius = float(radius)
        self.lo, self.hi = float(lo), float(hi)
        self.plane = plane

    def many(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Boolean (m,): contact points (m, 3) with unit normals (m, 3) the foot can land on."""
        c = np.asarray(points, dtype=float) + self.radius * np.asarray(normals, dtype=float)
        d = np.linalg.norm(c - self.hip, axis=-1)
        ok = (d >= self.lo) & (d <= self.hi)
        if self.plane is not None:
            nu, off = self.plane
            ok &= np.abs(c @ nu - off) <= PLANE_TOL
        return np.asarray(ok, dtype=bool)

    def __call__(self, point: np.ndarray, normal: np.ndarray) -> bool:
        return bool(self.many(np.reshape(point, (1, 3)), np.reshape(normal, (1, 3)))[0])

    def horizontal_reach(self, ground: float) -> float:
        """Radius (m) of the disc around the hip's xy within reach on ground at ``ground`` m,
        widened for ground higher by up to 0.15 of the reach (steps up)."""
        dz = max(0.0, float(self.hip[2]) - ground - 0.15 * self.hi)
        return float(np.sqrt(max(self.hi**2 - dz**2, 0.0)))

    def spots(
        self, anchor_xy: np.ndarray, step: float, terrain: Terrain, within: float | None = None
    ) -> np.ndarray:
        """Ground points (m, 2) to try, ``step`` m apart, on a lattice through ``anchor_xy``;
        with ``within`` (m), only those within it of ``anchor_xy`` (the search radius)."""
        anchor = np.asarray(anchor_xy, dtype=float).reshape(2)
        centre = self.hip[:2]
        # The ground level: the highest of the foot's own ground and the ground under the
        # nominal point and under the hip (either may be a gap's floor or unknown).
        with np.errstate(invalid="ignore"):
            zs = np.asarray(terrain.height([anchor[0], centre[0]], [anchor[1], centre[1]]))
        r = self.horizontal_reach(max([self.ground, *zs[np.isfinite(zs)].tolist()]))
        if self.plane is None:
            return disc_spots(anchor, centre, r, step, within)
        nu, _ = self.plane
        nxy = nu[:2]
        if float(nxy @ nxy) < 1e-6:
            return np.zeros((0, 2))  # a horizontal leg plane meets the ground nowhere useful
        u = np.array([-nxy[1], nxy[0]]) / float(np.linalg.norm(nxy))
        a0 = self.onto_plane(anchor[None, :], terrain)[0]
        s0 = float((centre - a0) @ u)
        k0, k1 = int(np.floor((s0 - r) / step)), int(np.ceil((s0 + r) / step))
        xy = a0 + np.arange(k0, k1 + 1)[:, None] * step * u
        xy = self.onto_plane(xy, terrain)
        return xy[np.linalg.norm(xy - centre, axis=1) <= r]

    def onto_plane(self, xy: np.ndarray, terrain: Terrain, iterations: int = 6) -> np.ndarray:
        """Ground points moved across the plane until the foot sphere centre resting there
        lies on it (fixed-point steps along the plane normal's horizontal part)."""
        assert self.plane is not None
        nu, off = self.plane
        nxy = nu[:2]
        out = np.array(xy, dtype=float)
        for _ in range(iterations):
            h, n = terrain.surface(out[:, 0], out[:, 1])
            c = np.column_stack((out, h)) + self.radius * n.reshape(-1, 3)
            g = c @ nu - off
            g = np.nan_to_num(g)
            if float(np.max(np.abs(g), initial=0.0)) < 0.1 * PLANE_TOL:
                break
            out -= np.outer(g / float(nxy @ nxy), nxy)
        return out


def ik_kernels() -> Any:
    """:mod:`robots.ik_kernels` (numba, compiled on first use), or None when numba is off
    (``CRAWLSTANCE_NUMBA=off``) or missing: ``CrawlKinematics.leg_ik_python`` then answers,
    the same numbers."""
    return kernel_module("robots.ik_kernels")


def _stacked_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for stacked (k, n, n), (k, n, m) float arrays: the gufunc it
    calls, without its wrapper's checks (a tenth of a pose solve's linearisation); a singular
    matrix (not finite answer) goes through ``np.linalg.solve`` itself, which raises."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        x = _umath_linalg.solve(a, b, signature="dd->d")
    if not np.all(np.isfinite(x)):
        return np.linalg.solve(a, b)
    return np.asarray(x)


def _plane_axis(joint_axes: np.ndarray) -> np.ndarray | None:
    """The common joint axis (base frame) when every joint axis of the leg is parallel."""
    axes = np.asarray(joint_axes, dtype=float).reshape(-1, 3)
    a0 = axes[0] / np.linalg.norm(axes[0])
    for a in axes[1:]:
        if np.linalg.norm(np.cross(a0, a / np.linalg.norm(a))) > 1e-9:
            return None
    return a0


class HeldKernel:
    """The arrays ``robots.ik_kernels.held_samples`` reads, built once from a
    ``CrawlKinematics``: leg rows in ``LEGS`` order (closed-form parameters, q indices, the
    tree joints of each leg, its sphere centre frame) and the kinematic tree (see the kernel
    module). ``leg_row`` maps a leg name to its row."""

    def __init__(self, kern: Any, legs: tuple[np.ndarray, ...], tree: tuple[np.ndarray, ...]):
        self.kern = kern
        self.legs = legs
        self.tree = tree
        self.leg_row = {leg: k for k, leg in enumerate(LEGS)}

    @staticmethod
    def build(kin: CrawlKinematics) -> HeldKernel | None:
        """The kernel's arrays of ``kin`` or None (see ``CrawlKinematics.held_kernel``)."""
        kern = ik_kernels()
        chains = [kin.chains[leg] for leg in LEGS]
        if kern is None or kin.planar or not all(ch.closed_form and ch.n == 3 for ch in chains):
            return None
        model = kin.model
        nj = int(model.njoints)
        kinds = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2,
                 "JointModelRevoluteUnaligned": 3}  # fmt: skip
        if nj < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            return None
        parent = np.array(model.parents, dtype=np.int64)
        axis_id = np.zeros(nj, dtype=np.int64)
        jaxis = np.zeros((nj, 3))
        jq = np.zeros(nj, dtype=np.int64)
        jv = np.zeros(nj, dtype=np.int64)
        jrot = np.zeros((nj, 3, 3))
        jtrans = np.zeros((nj, 3))
        mass = np.zeros(nj)
        lever = np.zeros((nj, 3))
        for i in range(1, nj):
            jm = model.joints[i]
            if i >= 2:
                kind = kinds.get(jm.shortname())
                if kind is None or int(parent[i]) >= i or int(parent[i]) < 1:
                    return None
                axis_id[i], jq[i], jv[i] = kind, jm.idx_q, jm.idx_v
                if kind == 3:
                    jaxis[i] = jm.extract().axis
                    jaxis[i] /= np.linalg.norm(jaxis[i])
                else:
                    jaxis[i, kind] = 1.0
            jrot[i] = model.jointPlacements[i].rotation
            jtrans[i] = model.jointPlacements[i].translation
            mass[i] = model.inertias[i].mass
            lever[i] = model.inertias[i].lever
        by_q = {int(jq[i]): i for i in range(2, nj)}
        ljoint = np.array([[by_q[int(qi)] for qi in ch.q_index] for ch in chains], dtype=np.int64)
        frames = [model.frames[kin.centre_ids[leg]] for leg in LEGS]
        fparent = np.array([f.parentJoint for f in frames], dtype=np.int64)
        ftrans = np.array([f.placement.translation for f in frames], dtype=float)
        params = np.array([ch.closed_form_params() for ch in chains])
        qidx = np.array([ch.q_index for ch in chains], dtype=np.int64)
        return HeldKernel(
            kern,
            (params, qidx, ljoint, fparent, ftrans),
            (parent, axis_id, jaxis, jq, jv, jrot, jtrans, mass, lever),
        )

    def samples(
        self, q: np.ndarray, seeds: np.ndarray, legs: np.ndarray, feet: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``held_samples`` at the base pose of ``q`` (nq,): per sample ``s`` the seed joint
        angles ``seeds[s]``, the legs ``legs[s]`` (rows of ``leg_row``, -1 ends) held on
        ``feet[s]`` (world sphere centres, m). Returns the configurations (S, nq), CoMs (S, 3),
        ``A`` (S, 3, 6), the legs' maps ``d q_leg / d dv`` (S, 4, 3, 6) and foot errors (S, 4,
        m): ``solve_feet_linearised`` sample by sample, to rounding."""
        return self.kern.held_samples(q, seeds, legs, feet, *self.legs, *self.tree, 1e-8)
