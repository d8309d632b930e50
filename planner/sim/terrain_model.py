"""The plan's terrain in MuJoCo: a tangent plane under each foot, height-field tiles for the rest.

Two models of the same ``Terrain``, each used where it is right:

- **Feet on planes.** A sphere on a MuJoCo height field gets contact normals up to 24-32
  degrees away from the surface's own normal on smooth slopes and rough ground (measured on a1
  plans: 10 deg slope, 3 cm rough terrain), and the feet then slide by 4 to 17 cm. So every
  foot sphere collides only with its own plane (a mocap body), which each control step places
  tangent to the terrain under the foot's contact point (the sphere centre minus the radius
  along the normal): height ``terrain.height``, normal ``terrain.normal``. Every foot contact
  then has the terrain's own normal (exactly on planar pieces: treads, slopes, stones; to
  second order in the foot radius on curved ground) and the terrain's friction: MuJoCo takes
  the larger of two geoms' coefficients, so the planes get a negligible one and each foot
  sphere carries ``terrain.friction`` at its contact point (patches exactly).
- **Everything else on height-field tiles.** The terrain sampled on a grid of about 1 cm,
  split into tiles at every friction-patch edge so that each tile has one friction coefficient
  (the map's, exactly). The legs' shins and thighs (capsules along the links, see
  :func:`leg_geoms_hook`) and a *core* sphere in each foot (the foot sphere less
  ``CORE_CLEARANCE``) collide with the tiles only: a shin on a stair edge, or a swinging foot
  that cuts more than ``CORE_CLEARANCE`` into a riser or a stone's side, meets real terrain
  (with the height field's normals, which is right at an edge and only there).

Not modelled: the trunk and hips do not collide with anything (a trunk on the ground is a fall
anyway); a height jump (stair riser, stone side) is a ramp one grid cell wide in the tiles.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import robots

FloatArray = NDArray[np.float64]

#: The ground planes' own friction: below every real coefficient, so the feet's wins.
GROUND_MU = 1e-4
#: A foot's plane is moved when the foot has moved this far (m) in x or y since it was placed.
MOVE_TOLERANCE = 2e-4
#: Height-field grid step (m).
CELL = 0.01
#: The foot's core sphere is this much smaller than the foot sphere (m): it touches the tiles
#: only where the foot cuts this deep into the real terrain (an edge, a riser). More than a
#: loaded foot sinks into its plane (MuJoCo's soft contacts: 1 to 2 mm standing, measured on
#: solo12 and anymal; 3 mm was touched in steps on flat ground).
CORE_CLEARANCE = 0.005
#: Geom groups: the feet's planes and the legs' terrain geoms are kept out of group 0 (the
#: tiles'), so that a ray cast on groups 0-2 sees the terrain only.
PLANE_GROUP = 3
LEG_GEOM_GROUP = 4
#: Shin and thigh capsules' radius, as a fraction of the foot radius.
LINK_RADIUS_FRACTION = 0.75
#: Collision bit of the height-field tiles (bits 1..4 are the four feet's planes).
TERRAIN_BIT = 1 << 5
#: The height-field tiles' base thickness below their lowest point (m).
BASE_DEPTH = 0.1


def foot_planes_hook(robot: Any) -> Callable[[Any], None]:
    """A ``spec_hook`` for :func:`planner.sim.mujoco_model.build_mujoco`: a mocap plane per foot,
    with collision bits that pair each foot with its own plane only."""

    def add(spec: Any) -> None:
        import mujoco

        for i, leg in enumerate(robots.LEGS):
            bit = 1 << (i + 1)
            body = spec.worldbody.add_body()
            body.name = f"ground_{leg}"
            body.mocap = True
            g = body.add_geom()
            g.name = f"ground_{leg}"
            g.type = mujoco.mjtGeom.mjGEOM_PLANE
            g.size = [0.0, 0.0, 0.05]
            g.friction = [GROUND_MU, 0.0, 0.0]
            g.contype, g.conaffinity = 0, bit
            g.group = PLANE_GROUP
            foot = spec.geom(f"foot_{leg}")
            foot.contype, foot.conaffinity = bit, 0

    return add


@dataclass(frozen=True)
class Tile:
    """One height-field tile: x in [x0, x1], y in [y0, y1] (m), one friction coefficient."""

    x0: float
    x1: float
    y0: float
    y1: float
    mu: float
    heights: FloatArray  #: (nrow, ncol), row 0 at y0, column 0 at x0 (m)


def tile_breaks(lo: float, hi: float, edges: Sequence[float]) -> list[float]:
    """``[lo, ..., hi]`` with every edge strictly inside (lo, hi) as a break (sorted, unique)."""
    inner = sorted({float(e) for e in edges if lo < e < hi})
    return [lo, *inner, hi]


def terrain_tiles(
    terrain: Any, area: tuple[float, float, float, float], cell: float = CELL
) -> list[Tile]:
    """The terrain over ``area`` = (xmin, xmax, ymin, ymax) as tiles split at every friction
    patch edge (so each tile has one coefficient: the map's at its centre), each sampled on a
    grid of at most ``cell`` (m); neighbouring tiles share their border samples."""
    xmin, xmax, ymin, ymax = area
    patches = terrain.friction_map.patches
    xs = tile_breaks(xmin, xmax, [p[0] for p in patches] + [p[2] for p in patches])
    ys = tile_breaks(ymin, ymax, [p[1] for p in patches] + [p[3] for p in patches])
    tiles = []
    for xa, xb in itertools.pairwise(xs):
        for ya, yb in itertools.pairwise(ys):
            nc = max(2, int(np.ceil((xb - xa) / cell - 1e-9)) + 1)
            nr = max(2, int(np.ceil((yb - ya) / cell - 1e-9)) + 1)
            gx, gy = np.meshgrid(np.linspace(xa, xb, nc), np.linspace(ya, yb, nr))
            h = np.asarray(terrain.height(gx, gy), dtype=float).reshape(nr, nc)
            mu = float(terrain.friction(0.5 * (xa + xb), 0.5 * (ya + yb)))
            tiles.append(Tile(xa, xb, ya, yb, mu, h))
    return tiles


def tiles_hook(tiles: list[Tile]) -> Callable[[Any], None]:
    """A ``spec_hook`` adding each tile as a height-field geom that only the legs' terrain geoms
    (``TERRAIN_BIT``) collide with."""

    def add(spec: Any) -> None:
        import mujoco

        for i, t in enumerate(tiles):
            lo, hi = float(t.heights.min()), float(t.heights.max())
            span = max(hi - lo, 1e-6)
            hf = spec.add_hfield()
            hf.name = f"terrain_{i}"
            hf.nrow, hf.ncol = t.heights.shape
            hf.size = [0.5 * (t.x1 - t.x0), 0.5 * (t.y1 - t.y0), span, BASE_DEPTH]
            data = (t.heights - lo) / span
            if hi - lo < 1e-9:
                data = np.zeros_like(data)
                data[0, 0] = 1.0  # MuJoCo normalises the data to [0, 1]: keep the span 1e-6 m
            hf.userdata = [float(v) for v in data.ravel()]
            g = spec.worldbody.add_geom()
            g.name = f"terrain_{i}"
            g.type = mujoco.mjtGeom.mjGEOM_HFIELD
            g.hfieldname = hf.name
            g.pos = [0.5 * (t.x0 + t.x1), 0.5 * (t.y0 + t.y1), lo]
            g.friction = [t.mu, 0.005, 0.0001]
            g.contype, g.conaffinity = 0, TERRAIN_BIT
            g.condim = 3

    return add


def leg_geoms_hook(robot: Any) -> Callable[[Any], None]:
    """A ``spec_hook`` adding what of each leg, besides its foot sphere, can touch the terrain:
    a capsule along each link from a leg joint to the next (the last one, the shin, ends one
    foot radius short of the foot sphere's centre), of ``LINK_RADIUS_FRACTION`` times the foot
    radius, and the foot's core sphere (radius less ``CORE_CLEARANCE``). They collide with the
    height-field tiles only, with a negligible friction of their own (the tile's wins)."""

    def add(spec: Any) -> None:
        import mujoco
        import pinocchio as pin

        model, data = robot.model, robot.model.createData()
        q = np.array(robot.q_standing)
        pin.forwardKinematics(model, data, q)
        centres = robot.sphere_centres(q)
        names = _joint_bodies(spec, model)
        for leg in robots.LEGS:
            r = float(robot.foot_radius[leg])
            chain = _leg_chain(model, robot.foot_frame_ids[leg])
            points = [np.array(data.oMi[j].translation) for j in chain] + [
                np.asarray(centres[leg], dtype=float)
            ]
            for k, jid in enumerate(chain):
                a, b = points[k], points[k + 1]
                if k == len(chain) - 1:  # the shin: stop short of the foot sphere
                    d = b - a
                    length = float(np.linalg.norm(d))
                    if length <= 2 * r:
                        continue
                    b = a + d * (1.0 - r / length)
                if np.linalg.norm(b - a) < 1e-3:
                    continue
                body = spec.body(names[jid])
                pa = data.oMi[jid].actInv(a)
                pb = data.oMi[jid].actInv(b)
                g = body.add_geom()
                g.name = f"link_{leg}_{k}"
                g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
                g.fromto = [*map(float, pa), *map(float, pb)]
                g.size = [LINK_RADIUS_FRACTION * r, 0.0, 0.0]
                _terrain_only(g)
            foot = spec.geom(f"foot_{leg}")
            core = spec.body(names[chain[-1]]).add_geom()  # the foot sphere's body
            core.name = f"core_{leg}"
            core.type = mujoco.mjtGeom.mjGEOM_SPHERE
            core.pos = list(foot.pos)
            core.size = [r - CORE_CLEARANCE, 0.0, 0.0]
            _terrain_only(core)

    return add


def _terrain_only(g: Any) -> None:
    g.mass = 0.0
    g.contype, g.conaffinity = TERRAIN_BIT, 0
    g.condim = 3
    g.friction = [GROUND_MU, 0.0, 0.0]
    g.rgba = [0.6, 0.6, 0.6, 0.3]
    g.group = LEG_GEOM_GROUP


def _leg_chain(model: Any, foot_frame: int) -> list[int]:
    """Pinocchio joint ids from the leg's first joint to the foot's joint."""
    j = int(model.frames[foot_frame].parentJoint)
    chain = []
    while j > 1:  # joint 1 is the free flyer
        chain.append(j)
        j = int(model.parents[j])
    return chain[::-1]


def _joint_bodies(spec: Any, model: Any) -> dict[int, str]:
    """Pinocchio joint id -> the MuJoCo body that joint moves (named after the joint's child
    link, whose frame is the joint frame)."""
    import pinocchio as pin

    out: dict[int, str] = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and int(f.parentJoint) not in out:
            if np.allclose(f.placement.homogeneous, np.eye(4), atol=1e-12):
                if spec.body(str(f.name)) is not None:
                    out[int(f.parentJoint)] = str(f.name)
    return out


def terrain_hook(
    robot: Any, terrain: Any, area: tuple[float, float, float, float], cell: float = CELL
) -> Callable[[Any], None]:
    """The whole terrain model as one ``spec_hook``: feet planes, tiles, the legs' other geoms."""
    hooks = [foot_planes_hook(robot), tiles_hook(terrain_tiles(terrain, area, cell))]
    hooks.append(leg_geoms_hook(robot))

    def add(spec: Any) -> None:
        for h in hooks:
            h(spec)

    return add


class FootGround:
    """Moves each foot's plane under it and gives the foot the terrain's friction there."""

    def __init__(self, model: Any, foot_geoms: dict[str, int], terrain: Any) -> None:
        self.model = model
        self.terrain = terrain
        self.feet = [foot_geoms[leg] for leg in robots.LEGS]
        self.radius = np.array([float(model.geom_size[g][0]) for g in self.feet])
        self._placed = np.full((len(self.feet), 2), np.inf)
        self.normals = np.tile([0.0, 0.0, 1.0], (len(self.feet), 1))
        self.mu = np.ones(len(self.feet))
        self.mocap = [
            int(model.body_mocapid[model.body(f"ground_{leg}").id]) for leg in robots.LEGS
        ]

    def update(self, data: Any, tolerance: float = MOVE_TOLERANCE) -> None:
        """Place the planes for the feet's current positions (call before each step); only the
        feet that moved more than ``tolerance`` (m) since their plane was placed are updated.
        A plane is tangent at the foot's contact point: the sphere centre less the radius along
        the normal there (one fixed-point pass from the normal under the centre)."""
        xy = np.array([data.geom_xpos[g][:2] for g in self.feet])
        moved = np.abs(xy - self._placed).max(axis=1) > tolerance
        if not moved.any():
            return
        idx = np.flatnonzero(moved)
        n0 = np.asarray(self.terrain.normal(xy[idx, 0], xy[idx, 1]), dtype=float).reshape(-1, 3)
        c = xy[idx] - self.radius[idx, None] * n0[:, :2]
        x, y = c[:, 0], c[:, 1]
        h, n = self.terrain.surface(x, y)
        h = np.asarray(h, dtype=float).reshape(-1)
        n = np.asarray(n, dtype=float).reshape(-1, 3)
        mu = np.asarray(self.terrain.friction(x, y), dtype=float).reshape(-1)
        for j, k in enumerate(idx):
            m = self.mocap[k]
            data.mocap_pos[m] = (x[j], y[j], h[j])
            data.mocap_quat[m] = _quat_z_to(n[j])
            self.model.geom_friction[self.feet[k]][0] = mu[j]
            self.normals[k], self.mu[k] = n[j], mu[j]
            self._placed[k] = xy[k]


def _quat_z_to(n: FloatArray) -> FloatArray:
    """Unit quaternion (w x y z, MuJoCo's order) of the shortest rotation taking +z to ``n``."""
    w = 1.0 + n[2]
    if w < 1e-9:
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -n[1], n[0], 0.0])
    return q / np.linalg.norm(q)
