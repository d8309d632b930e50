"""The plan's terrain in MuJoCo, as each foot meets it: one tangent plane per foot.

A sphere on a MuJoCo height field gets contact normals up to 24-32 degrees away from the surface's
own normal on smooth slopes and rough ground (measured on a1 plans: 10 deg slope, 3 cm rough
terrain), and the feet then slide by 4 to 17 cm. Instead, every foot sphere collides only with its
own plane (a mocap body), which each control step places tangent to the terrain at the foot's
(x, y): height ``terrain.height``, normal ``terrain.normal``. Every contact then has the terrain's
own height and normal (to second order in the foot radius on curved ground; exactly on planar
pieces such as treads, slopes and stones) and the terrain's friction: MuJoCo takes the larger of
two geoms' coefficients, so the planes get a negligible one and each foot sphere carries
``terrain.friction`` at its (x, y).

Only the feet touch the terrain: shins and knees do not collide with it here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

import robots

FloatArray = NDArray[np.float64]

#: The ground planes' own friction: below every real coefficient, so the feet's wins.
GROUND_MU = 1e-4
#: A foot's plane is moved when the foot has moved this far (m) in x or y since it was placed.
MOVE_TOLERANCE = 2e-4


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
            foot = spec.geom(f"foot_{leg}")
            foot.contype, foot.conaffinity = bit, 0

    return add


class FootGround:
    """Moves each foot's plane under it and gives the foot the terrain's friction there."""

    def __init__(self, model: Any, foot_geoms: dict[str, int], terrain: Any) -> None:
        self.model = model
        self.terrain = terrain
        self.feet = [foot_geoms[leg] for leg in robots.LEGS]
        self._placed = np.full((len(self.feet), 2), np.inf)
        self.normals = np.tile([0.0, 0.0, 1.0], (len(self.feet), 1))
        self.mu = np.ones(len(self.feet))
        self.mocap = [
            int(model.body_mocapid[model.body(f"ground_{leg}").id]) for leg in robots.LEGS
        ]

    def update(self, data: Any, tolerance: float = MOVE_TOLERANCE) -> None:
        """Place the planes for the feet's current positions (call before each step); only the
        feet that moved more than ``tolerance`` (m) since their plane was placed are updated."""
        xy = np.array([data.geom_xpos[g][:2] for g in self.feet])
        moved = np.abs(xy - self._placed).max(axis=1) > tolerance
        if not moved.any():
            return
        idx = np.flatnonzero(moved)
        x, y = xy[idx, 0], xy[idx, 1]
        h = np.asarray(self.terrain.height(x, y), dtype=float).reshape(-1)
        n = np.asarray(self.terrain.normal(x, y), dtype=float).reshape(-1, 3)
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
