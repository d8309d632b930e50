"""Leg (and trunk) collisions against the terrain and its keep-out areas, frame by frame.

The robot's links are the capsules of ``robots.collision`` (from the URDF's collision
geometry). Each capsule is sampled as spheres along its axis (spacing at most half its radius;
the slivers the spheres leave of the capsule are subtracted from every clearance, so the
answer is conservative) and each sphere is checked against

    * the terrain's height ``terrain.height(x, y)`` (blocks included): the vertical gap between
      the sphere's lower surface and the terrain under it, sampled on rings of the sphere's
      footprint; negative when the terrain is inside the sphere;
    * each block of ``terrain.blocks`` (x0, y0, x1, y1, top: a box from the ground to ``top``),
      exactly: the signed distance of the sphere centre to the box, minus the radius (catches
      the block's edges and corners between the height samples);
    * each keep-out area of ``terrain.keepouts`` (x0, y0, x1, y1): the horizontal signed
      distance of the sphere's shadow to the rectangle; negative when any part of the robot is
      over it (feet included).

A foot that stands on the terrain touches it: the foot capsules of the legs in contact are not
checked against the terrain (only against keep-outs), and their lower shins (within two foot
radii of the foot sphere centre) may dip ``STANCE_TOLERANCE`` foot radii into it. Clearances are
in metres (world frame, z up); the worst one names the capsule, its leg and part, and the world
point.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.crawl.compiled import kernel_module
from planner.terrain.packed import packed
from robots import LEGS, Robot
from robots.collision import RobotCapsules, robot_capsules

__all__ = ["STANCE_TOLERANCE", "CollisionReport", "LegCollisions", "check_frame"]

STANCE_TOLERANCE = 0.5  #: foot radii a stance leg's lower shin may dip into the terrain
_LOWER_SHIN = 2.0  #: foot radii around a stance foot's sphere centre that count as lower shin
FAR_ABS = 0.01  #: m; a sphere this far above its coarse terrain samples (plus FAR_REL radii)...
FAR_REL = 0.25  #: ...on smooth or locally flat ground skips the fine footprint sampling


@dataclass(frozen=True)
class CollisionReport:
    """The worst clearance of a configuration.

    Attributes:
        clearance: smallest signed clearance (m) over the checked capsules; negative when a link
            is inside the terrain or a block, or over a keep-out area; ``inf`` when nothing was
            checked.
        capsule: the URDF collision element of the worst capsule ("" when none).
        leg: its leg ("" for the trunk); part: foot, shin, thigh, hip or base.
        point: world point (3,) of the worst sphere's centre.
        against: "terrain", "block i" or "keep-out i".
        clearances: capsule name -> its clearance (m), for every capsule checked.
    """

    clearance: float
    capsule: str
    leg: str
    part: str
    point: np.ndarray
    against: str
    clearances: dict[str, float]

    @property
    def ok(self) -> bool:
        return bool(self.clearance >= 0.0)

    def describe(self) -> str:
        """One short sentence: which link hits what, by how much and where."""
        if not self.capsule:
            return "no link checked"
        who = f"the {self.leg} {self.part}" if self.leg else "the trunk"
        x, y, z = (float(v) for v in self.point)
        where = f"({x:.3f}, {y:.3f}, {z:.3f})"
        if self.clearance >= 0.0:
            mm = self.clearance * 1000
            return f"{who} ({self.capsule}) clears the {self.against} by {mm:.1f} mm at {where}"
        depth = -self.clearance * 1000
        if self.against.startswith("keep-out"):
            return f"{who} ({self.capsule}) is {depth:.1f} mm over {self.against} at {where}"
        return f"{who} ({self.capsule}) is {depth:.1f} mm inside the {self.against} at {where}"


def _disc(rings: int, per_ring: int) -> np.ndarray:
    """Offsets (m, 2) on the unit disc: the centre and ``rings`` rings, the last on the rim."""
    out = [np.zeros((1, 2))]
    for k in range(1, rings + 1):
        a = np.linspace(0.0, 2 * np.pi, per_ring, endpoint=False) + 0.37 * k
        out.append(k / rings * np.column_stack((np.cos(a), np.sin(a))))
    return np.vstack(out)


class LegCollisions:
    """Clearances of a robot's capsules against one terrain.

    Args:
        robot: a ``robots.Robot``.
        terrain: anything with a vectorised ``height(x, y)``; optional ``blocks`` and
            ``keepouts`` lists (see the module docstring).
        rings, per_ring: the footprint sampling of each sphere against the height.
        base: check the trunk's capsules too.
    """

    def __init__(
        self, robot: Robot, terrain: Any, rings: int = 3, per_ring: int = 16, base: bool = True
    ) -> None:
        import pinocchio as pin

        self.robot = robot
        self.terrain = terrain
        self.capsules: RobotCapsules = robot_capsules(robot)
        self.data = pin.Data(robot.model)
        self.base = base
        self.blocks = np.array(
            [_numbers(b, ("x0", "y0", "x1", "y1", "top")) for b in getattr(terrain, "blocks", ())],
            dtype=float,
        ).reshape(-1, 5)
        self.keepouts = np.array(
            [_numbers(k, ("x0", "y0", "x1", "y1")) for k in getattr(terrain, "keepouts", ())],
            dtype=float,
        ).reshape(-1, 4)
        self._disc = _disc(rings, per_ring)
        self._coarse = _disc(1, 8)
        self._drop = np.sqrt(np.maximum(1.0 - np.sum(self._disc**2, axis=1), 0.0))
        caps = self.capsules
        length = np.linalg.norm(caps.b_local - caps.a_local, axis=1)
        cap_id, t, sliver = [], [], []
        for i, (ln, r) in enumerate(zip(length, caps.radius, strict=True)):
            step = max(0.5 * float(r), 1e-3)
            n = max(1, math.ceil(float(ln) / step))
            cap_id.append(np.full(n + 1, i))
            t.append(np.linspace(0.0, 1.0, n + 1))
            h = 0.5 * float(ln) / n
            sliver.append(np.full(n + 1, float(r) - math.sqrt(max(float(r) ** 2 - h * h, 0.0))))
        self._cap = np.concatenate(cap_id) if cap_id else np.zeros(0, int)
        self._t = np.concatenate(t) if t else np.zeros(0)
        self._sliver = np.concatenate(sliver) if sliver else np.zeros(0)
        self._r = caps.radius[self._cap]
        self._is_foot = caps.part[self._cap] == "foot"
        self._leg = caps.leg[self._cap].astype(str)
        self._leg_mask = {lg: self._leg == lg for lg in (*LEGS, "")}
        self._foot_radius = np.array(
            [robot.foot_radius.get(leg, 0.0) if leg else 0.0 for leg in self._leg], dtype=float
        )
        self._slot = np.searchsorted(caps.joints, caps.joint)  # capsule -> its joint's slot
        self._selections: dict[tuple[frozenset[str], bool], _Selection] = {}
        self._packed = packed(terrain)

    def _kernels(self) -> Any:
        """``planner.crawl.collision_kernels`` (numba, compiled on first use) when the terrain
        is packed (``planner.terrain.packed``); None when it is not, when numba is off
        (``CRAWLSTANCE_NUMBA=off``) or missing: the numpy path then answers."""
        if self._packed is None:
            return None
        return kernel_module("planner.crawl.collision_kernels")

    # ----------------------------------------------------------------------------------------
    def sample_spheres(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centres (m, 3) and radii (m,) of every capsule's spheres for ``q`` (world)."""
        a, b = self.capsules.world(self.robot, q, self.data)
        t = self._t[:, None]
        return a[self._cap] * (1.0 - t) + b[self._cap] * t, self._r

    def check(
        self,
        q: np.ndarray,
        stance_legs: Iterable[str] = (),
        legs: Iterable[str] | None = None,
        base: bool | None = None,
    ) -> CollisionReport:
        """The clearances of ``legs`` (all when None; the trunk too when ``base``, default as
        built) for ``q``, the feet of ``stance_legs`` standing on the terrain."""
        return self.check_many([q], stance_legs, legs, base)[0]

    def check_many(
        self,
        qs: Sequence[np.ndarray],
        stance_legs: Iterable[str] = (),
        legs: Iterable[str] | None = None,
        base: bool | None = None,
    ) -> list[CollisionReport]:
        """``check`` for many configurations at once (one terrain query for all of them: the
        cheap way to check a whole step's frames); one report per configuration."""
        stance = set(stance_legs)
        # The same array object more than once (a shift's rest frames): checked once.
        first: dict[int, int] = {}
        where = [first.setdefault(id(q), len(first)) for q in qs]
        if len(first) < len(where):
            unique = list({id(q): q for q in qs}.values())
            reports = self.check_many(unique, stance, legs, base)
            return [reports[k] for k in where]
        use_base = self.base if base is None else base
        sel = self._selection(frozenset(LEGS if legs is None else legs), use_base)
        idx = sel.idx
        n_q = len(qs)
        if idx.size == 0 or n_q == 0:
            return [CollisionReport(math.inf, "", "", "", np.zeros(3), "terrain", {})] * n_q
        m = idx.size
        c, feet = self._spheres_and_feet(qs, sel, stance)
        r = np.broadcast_to(self._r[idx], (n_q, m))
        sliver = self._sliver[idx]
        leg = self._leg[idx]
        is_foot = self._is_foot[idx]
        skip_terrain = sel.stance_feet(frozenset(stance), leg, is_foot)
        # Lower shin of a stance foot: within _LOWER_SHIN foot radii of the foot sphere centre
        # (only that leg's spheres other than its foot's are measured).
        allow = np.zeros((n_q, m))
        rf = self._foot_radius[idx]
        for lg, fc in feet.items():
            mine = sel.leg_columns(lg, leg, is_foot)
            if not mine.size:
                continue
            d = c[:, mine] - fc[:, None, :]
            near = np.sqrt(np.einsum("qmi,qmi->qm", d, d)) <= _LOWER_SHIN * rf[mine] + r[:, mine]
            allow[:, mine] = np.where(near, STANCE_TOLERANCE * rf[mine], 0.0)
        kern = self._kernels()
        pk = self._packed
        if kern is not None and pk is not None:
            best = np.empty((n_q, m))
            against = np.empty((n_q, m), dtype=np.int64)
            kern.clearances(
                pk.code, pk.prm, pk.blocks, self.blocks, self.keepouts, np.ascontiguousarray(c),
                self._r[idx], sliver, allow, skip_terrain, self._coarse[1:], self._disc[1:],
                self._drop[1:], FAR_ABS, FAR_REL, best, against,
            )  # fmt: skip
        else:
            best, against = self._clearances_numpy(c, r, sliver, allow, skip_terrain)
        return self._reports(sel, c, best, against)

    def _clearances_numpy(
        self,
        c: np.ndarray,
        r: np.ndarray,
        sliver: np.ndarray,
        allow: np.ndarray,
        skip_terrain: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The clearance (m) of every sphere (n_q, m) and what it is against (0 the terrain,
        k > 0 block k - 1, k < 0 keep-out -k - 1): the numpy reference of
        ``collision_kernels.clearances``."""
        n_q, m = allow.shape
        # The feet standing on the terrain are not checked against it: no terrain query.
        gap = np.full((n_q, m), math.inf)
        ask = ~skip_terrain
        if ask.any():
            gap[:, ask] = self._height_gap(c[:, ask].reshape(-1, 3), r[:, ask].reshape(-1)).reshape(
                n_q, -1
            )
        best = np.where(skip_terrain, math.inf, gap - sliver + allow)
        flat_c = c.reshape(-1, 3)
        against = np.zeros((n_q, m), dtype=int)  # 0 terrain, k > 0 block k-1, k < 0 keep-out
        for k, (x0, y0, x1, y1, top) in enumerate(self.blocks):
            d = _box_distance(flat_c, x0, y0, x1, y1, top).reshape(n_q, m) - r - sliver + allow
            d = np.where(skip_terrain, math.inf, d)
            better = d < best
            best = np.where(better, d, best)
            against = np.where(better, k + 1, against)
        for k, (x0, y0, x1, y1) in enumerate(self.keepouts):
            d = _rect_distance(flat_c[:, :2], x0, y0, x1, y1).reshape(n_q, m) - r - sliver
            better = d < best
            best = np.where(better, d, best)
            against = np.where(better, -(k + 1), against)
        return best, against

    def _reports(
        self, sel: _Selection, c: np.ndarray, best: np.ndarray, against: np.ndarray
    ) -> list[CollisionReport]:
        """One report per configuration from the sphere clearances ``best`` (n_q, m)."""
        n_q = len(best)
        # Per capsule: its spheres are contiguous (sorted by capsule), one reduction each.
        per = sel.per_name_rows(np.minimum.reduceat(best, sel.starts, axis=1))
        worst = np.argmin(best, axis=1)
        out = []
        for k in range(n_q):
            i = int(worst[k])
            cap = self.capsules.capsules[int(sel.caps[i])]
            a = int(against[k, i])
            what = "terrain" if a == 0 else f"block {a - 1}" if a > 0 else f"keep-out {-a - 1}"
            out.append(
                CollisionReport(
                    float(best[k, i]), cap.name, cap.leg, cap.part, c[k, i].copy(), what,
                    dict(zip(sel.unique, per[k], strict=True)),
                )
            )  # fmt: skip
        return out

    def _selection(self, legs: frozenset[str], base: bool) -> _Selection:
        """The spheres of ``legs`` (and of the trunk when ``base``), built once per choice."""
        key = (legs, base)
        sel = self._selections.get(key)
        if sel is None:
            keep = np.zeros(len(self._leg), dtype=bool)
            for lg in legs:
                keep |= self._leg_mask[lg]
            if base:
                keep |= self._leg_mask[""]
            sel = _Selection(np.flatnonzero(keep), self._cap, self.capsules, self._slot)
            sel.t = self._t[sel.idx]
            sel.foot_slot = self._foot_slots(sel.joints)
            self._selections[key] = sel
        return sel

    def _foot_slots(self, joints: list[int]) -> dict[str, tuple[int, np.ndarray]]:
        """Leg -> (slot among ``joints`` of the joint its foot frame hangs on, the foot sphere
        centre in that joint's frame), for the legs whose foot joint is among ``joints``."""
        out = {}
        model = self.robot.model
        for lg, fid in self.robot.foot_frame_ids.items():
            frame = model.frames[fid]
            if frame.parentJoint in joints:
                m = frame.placement
                local = m.rotation @ self.robot.foot_offset[lg] + m.translation
                out[lg] = (joints.index(frame.parentJoint), np.asarray(local, dtype=float))
        return out

    def _spheres_and_feet(
        self, qs: Sequence[np.ndarray], sel: _Selection, stance: set[str]
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Sphere centres (n_q, m, 3) of the selection and the stance feet's sphere centres
        (n_q, 3) each, from one Pinocchio forward kinematics per configuration."""
        import pinocchio as pin

        robot, data, model = self.robot, self.data, self.robot.model
        joints = sel.joints  # only the joints the selection's capsules hang on
        n_q = len(qs)
        hom = np.empty((n_q, len(joints), 4, 4))
        # a stance foot whose frame hangs on one of these joints: its centre from that joint's
        # placement (after the loop, for all configurations at once); the others through
        # Pinocchio's frame placement
        held = {lg: sel.foot_slot[lg] for lg in stance if lg in sel.foot_slot}
        feet = {lg: np.empty((n_q, 3)) for lg in stance if lg not in held}
        fids = {lg: robot.foot_frame_ids[lg] for lg in feet}
        for k, q in enumerate(qs):
            pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
            oMi = data.oMi.tolist()  # one conversion: indexing the vector costs as much per joint
            hom[k] = [oMi[j].homogeneous for j in joints]
            for lg, fid in fids.items():
                pin.updateFramePlacement(model, data, fid)
                mf = data.oMf[fid]
                feet[lg][k] = mf.rotation @ robot.foot_offset[lg] + mf.translation
        for lg, (slot, local) in held.items():
            feet[lg] = np.einsum("qij,j->qi", hom[:, slot, :3, :3], local) + hom[:, slot, :3, 3]
        kern = self._kernels()
        if kern is not None:
            out = np.empty((n_q, len(sel.local), 3))
            kern.sphere_centres(hom, sel.slot, sel.a_local, sel.b_local, sel.local, sel.t, out)
            return out, feet
        per_cap = hom[:, sel.slot]  # (n_q, capsules, 4, 4)
        rot, pos = per_cap[:, :, :3, :3], per_cap[:, :, :3, 3]
        a, b = _placed(rot, pos, sel.a_local), _placed(rot, pos, sel.b_local)
        t = sel.t[None, :, None]
        return a[:, sel.local] * (1.0 - t) + b[:, sel.local] * t, feet

    def _height_gap(self, c: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Vertical gap (m) between each sphere's lower surface and the terrain under it.

        First a coarse look (the centre and 8 rim points): a sphere whose bottom is more than
        ``FAR`` above all of them, with no height jump within its radius (``edge_distance``:
        the height is constant up to a jump on piecewise-flat terrains), is far above the
        terrain and its coarse gap is kept; the others get the fine footprint sampling."""
        edge = getattr(self.terrain, "edge_distance", None)
        h0 = np.asarray(self.terrain.height(c[:, 0], c[:, 1]), dtype=float).reshape(-1)
        gap = c[:, 2] - r - h0
        # Very far above the centre's height (a 56 degree slope within the radius would not
        # reach): the centre sample is the answer's lower bound.
        if edge is None:
            todo = np.ones(len(c), dtype=bool)
        else:
            todo = gap <= 2 * FAR_ABS + 1.5 * r
            rest = ~todo
            if rest.any():
                d = np.asarray(edge(c[rest, 0], c[rest, 1]), dtype=float).reshape(-1)
                todo[rest] = d <= r[rest]
        near = np.zeros(len(c), dtype=bool)
        if todo.any():
            # the coarse disc's centre is the sample above: its rim only
            hc = self._heights_around(c[todo], r[todo], self._coarse[1:])
            gap[todo] = c[todo, 2] - r[todo] - np.maximum(h0[todo], hc.max(axis=1))
            if edge is None:
                near = todo
            else:
                near[todo] = gap[todo] <= FAR_ABS + FAR_REL * r[todo]
                far = todo & ~near
                if far.any():
                    d = np.asarray(edge(c[far, 0], c[far, 1]), dtype=float).reshape(-1)
                    near[far] = d <= r[far]
        if near.any():
            # the fine disc's centre gives the centre gap, never below the coarse one: its rings
            h = self._heights_around(c[near], r[near], self._disc[1:])
            fine = np.min(c[near, 2:3] - r[near, None] * self._drop[None, 1:] - h, axis=1)
            gap[near] = np.minimum(gap[near], fine)
        return np.asarray(gap, dtype=float)

    def _heights_around(self, c: np.ndarray, r: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """Terrain heights (n, k) at the unit-disc ``offsets`` (k, 2) scaled by each sphere's
        radius around its centre (n, 3)."""
        pts = c[:, None, :2] + r[:, None, None] * offsets[None, :, :]
        h = self.terrain.height(pts[..., 0].ravel(), pts[..., 1].ravel())
        return np.asarray(h, dtype=float).reshape(pts.shape[:2])

    def check_frame(
        self, q: np.ndarray, stance_legs: Iterable[str], swing_leg: str | None = None
    ) -> CollisionReport:
        """Every capsule of the robot (legs and trunk) for ``q``, the feet of ``stance_legs``
        standing on the terrain. A ``swing_leg``'s foot is left to the swing trajectory (it
        checks the foot sphere itself, touching the terrain at lift-off and touchdown) and its
        lower shin gets the stance tolerance; the rest of that leg is checked."""
        legs = set(stance_legs)
        if swing_leg is not None:
            legs.add(swing_leg)
        return self.check(q, legs)

    def check_leg(self, q: np.ndarray, leg: str, touching: bool = True) -> CollisionReport:
        """The capsules of ``leg`` alone (a swing); ``touching``: its foot may touch the
        terrain (checked by the swing trajectory itself), its lower shin gets the stance
        tolerance."""
        return self.check(q, (leg,) if touching else (), legs=(leg,), base=False)


class _Selection:
    """The spheres of some legs (and maybe the trunk): indices ``idx`` into every sphere, their
    capsules ``caps`` (sorted: each capsule's spheres contiguous, starting at ``starts``), the
    capsules' joint slots and local end points, each sphere's capsule among them (``local``)
    and place ``t`` along it."""

    def __init__(
        self, idx: np.ndarray, cap: np.ndarray, capsules: RobotCapsules, slot: np.ndarray
    ) -> None:
        self.idx = idx
        self.caps = cap[idx]
        found = np.unique(self.caps, return_index=True, return_inverse=True)
        ucaps, self.starts, self.local = found
        # the joints these capsules hang on, and each capsule's slot among them
        slots, self.slot = np.unique(slot[ucaps], return_inverse=True)
        self.joints = [int(capsules.joints[int(k)]) for k in slots]
        self.a_local = capsules.a_local[ucaps]
        self.b_local = capsules.b_local[ucaps]
        self.t = np.zeros(0)
        #: leg -> (slot in ``joints`` of its foot frame's joint, the foot centre in it)
        self.foot_slot: dict[str, tuple[int, np.ndarray]] = {}
        self._stance_feet: dict[frozenset[str], np.ndarray] = {}
        self._leg_columns: dict[str, np.ndarray] = {}
        self.names = [capsules.names[int(i)] for i in ucaps]
        self.unique_names = len(set(self.names)) == len(self.names)
        #: the capsule names in first-seen order; the capsules grouped by name (stable) and
        #: where each name's group starts
        self.unique = list(dict.fromkeys(self.names))
        rank = {name: i for i, name in enumerate(self.unique)}
        keys = np.array([rank[name] for name in self.names], dtype=int)
        self._by_name = np.argsort(keys, kind="stable")
        self._name_starts = np.searchsorted(keys[self._by_name], np.arange(len(self.unique)))

    def stance_feet(
        self, stance: frozenset[str], leg: np.ndarray, is_foot: np.ndarray
    ) -> np.ndarray:
        """Which spheres (``leg``, ``is_foot``: this selection's) are feet of ``stance`` legs
        (built once per stance)."""
        hit = self._stance_feet.get(stance)
        if hit is None:
            hit = np.isin(leg, list(stance)) & is_foot
            self._stance_feet[stance] = hit
        return hit

    def leg_columns(self, lg: str, leg: np.ndarray, is_foot: np.ndarray) -> np.ndarray:
        """Indices of the spheres of leg ``lg`` other than its foot's (built once per leg)."""
        hit = self._leg_columns.get(lg)
        if hit is None:
            hit = np.flatnonzero((leg == lg) & ~is_foot)
            self._leg_columns[lg] = hit
        return hit

    def per_name_rows(self, values: np.ndarray) -> list[list[float]]:
        """Per row of ``values`` (n, capsules): the smallest value of each name of ``unique``
        (the names in first-seen order), as plain floats (``per_name`` row by row)."""
        if self.unique_names:
            return values.tolist()
        return np.minimum.reduceat(values[:, self._by_name], self._name_starts, axis=1).tolist()

    def per_name(self, values: np.ndarray) -> dict[str, float]:
        """Capsule name -> the smallest of its capsules' ``values`` (one per capsule)."""
        if self.unique_names:
            return dict(zip(self.names, values.tolist(), strict=True))
        out: dict[str, float] = {}
        for name, v in zip(self.names, values.tolist(), strict=True):
            out[name] = min(out.get(name, math.inf), v)
        return out


def _placed(rot: np.ndarray, pos: np.ndarray, local: np.ndarray) -> np.ndarray:
    """``rot @ local + pos`` for rotations (n_q, n, 3, 3), positions (n_q, n, 3) and points
    (n, 3), the products summed in column order (as ``collision_kernels.sphere_centres``;
    ``einsum``'s order depends on the CPU's vector width)."""
    x, y, z = local[:, None, 0], local[:, None, 1], local[:, None, 2]
    return rot[..., 0] * x + rot[..., 1] * y + rot[..., 2] * z + pos


def _box_distance(
    p: np.ndarray, x0: float, y0: float, x1: float, y1: float, top: float
) -> np.ndarray:
    """Signed distance (m) of points (n, 3) to the box [x0, x1] x [y0, y1] x (-inf, top]."""
    lo = np.array([x0, y0, -math.inf])
    hi = np.array([x1, y1, top])
    q = np.maximum(lo - p, p - hi)  # per axis: > 0 outside that slab
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    inside = np.minimum(np.max(q, axis=1), 0.0)
    return np.asarray(outside + inside, dtype=float)


def _rect_distance(p: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """Signed horizontal distance (m) of points (n, 2) to the rectangle [x0, x1] x [y0, y1]."""
    q = np.maximum(np.array([x0, y0]) - p, p - np.array([x1, y1]))
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    inside = np.minimum(np.max(q, axis=1), 0.0)
    return np.asarray(outside + inside, dtype=float)


def check_frame(
    robot: Robot, terrain: Any, q: np.ndarray, stance_legs: Iterable[str]
) -> CollisionReport:
    """``LegCollisions(robot, terrain).check_frame(q, stance_legs)`` for a single call (build a
    ``LegCollisions`` once to check many frames)."""
    return LegCollisions(robot, terrain).check_frame(q, stance_legs)


def _numbers(obj: Any, names: tuple[str, ...]) -> tuple[float, ...]:
    """A block's or keep-out's numbers: from the terrain's ``Block``/``Keepout`` attributes,
    or from a plain sequence in the same order."""
    if all(hasattr(obj, n) for n in names):
        return tuple(float(getattr(obj, n)) for n in names)
    return tuple(float(v) for v in obj[: len(names)])
