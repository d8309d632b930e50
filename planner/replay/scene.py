"""Drawing a stance scene into any meshcat Visualizer (live server or ``HtmlRecorder``).

World frame, z up, metres. Scene tree under ``/crawlstance``:

- ``terrain``: the terrain surface, vertex-coloured by height or by friction coefficient;
- ``robot/<part>``: the robot's visual meshes (``viz_robot``);
- ``stance/c<j>/<leg>``: contact j's point and friction cone (each distinct contact once,
  visible while the frame's stance has it);
- ``region/r<k>``: region k's translucent vertical prism (the paper's R), its exact
  cross-section outline (white) and its polyhedral outlines (orange, one per pyramid size);
- ``actuation/a<k>``: actuation-aware region k (the legs' torque limits at the frame's q) as
  its own translucent prism (``prism``, orange-red) with its outline (``outline``) a little
  above the exact one: the part of the frictional prism the motors can hold;
- ``forces/<leg>``: force-witness arrows (a unit shaft scaled along z, a head moved to the tip);
- ``com``: the CoM sphere (``inside`` green, ``outside`` red) and its vertical line to the ground;
- ``swing``: the swing-foot target.

Only meshcat and numpy are used here; the caller decides what is shown when.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import meshcat.geometry as mg
import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.replay.meshes import arrow_shaft, cone, prism, rotation_z_to, tube

FloatArray = NDArray[np.float64]
ROOT = "crawlstance"

GREEN = 0x2EC45A
RED = 0xE23B3B
PRISM = 0x4FA3FF
EXACT = 0xFFFFFF
POLY = 0xFF9F1C
CONE = 0xFFD166
CONTACT = 0x1B1B1B
FORCE = 0xC03AE0
SWING = 0x00D0FF
ACTUATION = 0xFF5A36  #: the actuation-aware prism and outline


class CompactMesh(mg.Geometry):
    """meshcat's ``TriangularMeshGeometry`` in fewer bytes, the same picture: 16-bit indices
    when the mesh has under 65536 vertices, vertex colours as 8-bit normalised RGB (a colour
    needs no more), positions float32 as meshcat sends them."""

    def __init__(self, vertices: ArrayLike, faces: ArrayLike, color: ArrayLike | None = None):
        super().__init__()
        self.vertices = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
        self.faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        self.color = None if color is None else np.asarray(color, dtype=float).reshape(-1, 3)

    def lower(self, object_data: Any) -> dict[str, Any]:
        attrs: dict[str, Any] = {"position": mg.pack_numpy_array(self.vertices.T)}
        if self.color is not None:
            rgb = np.round(255 * np.clip(self.color, 0.0, 1.0)).astype(np.uint8)
            attrs["color"] = _typed(rgb, "Uint8Array", 0x12, normalized=True)
        if len(self.vertices) < 65536:
            index = _typed(self.faces.astype(np.uint16), "Uint16Array", 0x14)
        else:
            index = _typed(self.faces.astype(np.uint32), "Uint32Array", 0x16)
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {"attributes": attrs, "index": index},
        }


def _typed(a: np.ndarray, name: str, code: int, normalized: bool = False) -> dict[str, Any]:
    """A three.js buffer attribute as meshcat packs one (msgpack ext ``code`` = the typed
    array the viewer's msgpack decoder makes)."""
    import umsgpack

    return {
        "itemSize": int(a.shape[1]),
        "type": name,
        "array": umsgpack.Ext(code, np.ascontiguousarray(a).tobytes()),
        "normalized": normalized,
    }


def mesh_object(verts: ArrayLike, faces: ArrayLike, color: int, opacity: float = 1.0, **kw: Any):
    geom = CompactMesh(verts, faces)
    mat = mg.MeshLambertMaterial(color=color, opacity=opacity, **kw)
    if opacity < 1.0:
        mat.properties["depthWrite"] = False
    return geom, mat


def rgb_int(rgba: Sequence[float]) -> int:
    r, g, b = (round(255 * min(max(float(c), 0.0), 1.0)) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def terrain_colors(values: FloatArray, kind: str) -> FloatArray:
    """(N, 3) RGB in [0, 1] for heights (metres; relative ramp) or friction coefficients."""
    v = np.asarray(values, dtype=float).reshape(-1)
    if kind == "friction":
        # mu 0.1 (icy blue) ... 1.2 (warm brown): absolute, so two scenes compare.
        s = np.clip((v - 0.1) / 1.1, 0.0, 1.0)
        stops = np.array([[0.55, 0.80, 0.95], [0.80, 0.78, 0.62], [0.55, 0.36, 0.22]])
    elif kind == "height":
        span = float(np.ptp(v)) if v.size else 0.0
        s = (v - v.min()) / span if span > 1e-9 else np.full_like(v, 0.5)
        stops = np.array([[0.30, 0.38, 0.26], [0.56, 0.55, 0.38], [0.86, 0.80, 0.64]])
    else:
        raise ValueError(f"color_by must be 'height' or 'friction', got {kind!r}")
    x = s * (len(stops) - 1)
    i = np.minimum(np.floor(x).astype(int), len(stops) - 2)
    w = (x - i)[:, None]
    return (1 - w) * stops[i] + w * stops[i + 1]


def terrain_grid(terrain: Any, window: tuple[float, float, float, float], cells: int = 160):
    """A height-field mesh of ``terrain`` over ``window`` = (xmin, xmax, ymin, ymax), at most
    ``cells`` cells along the longer side and at least 1 cm per cell. Returns vertices, faces."""
    xmin, xmax, ymin, ymax = window
    step = max(0.01, max(xmax - xmin, ymax - ymin) / cells)
    xs = np.arange(xmin, xmax + 0.5 * step, step)
    ys = np.arange(ymin, ymax + 0.5 * step, step)
    gx, gy = np.meshgrid(xs, ys, indexing="xy")
    gz = np.asarray(terrain.height(gx, gy), dtype=float).reshape(gx.shape)
    verts = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    nx = len(xs)
    r, c = np.meshgrid(np.arange(len(ys) - 1), np.arange(nx - 1), indexing="ij")
    a = (r * nx + c).ravel()
    faces = np.vstack(
        [np.column_stack([a, a + 1, a + nx + 1]), np.column_stack([a, a + nx + 1, a + nx])]
    )
    return verts, faces.astype(np.int64)


def draw_terrain(vis, terrain: Any, window, color_by: str = "height") -> None:
    verts, faces = terrain_grid(terrain, window)
    if color_by == "friction":
        vals = np.asarray(terrain.friction(verts[:, 0], verts[:, 1]), dtype=float)
    else:
        vals = verts[:, 2]
    colors = terrain_colors(vals, color_by)
    # A faint 10 cm checker gives flat ground a sense of scale and distance.
    checker = (np.floor(verts[:, 0] / 0.1) + np.floor(verts[:, 1] / 0.1)) % 2
    colors = colors * (1.0 - 0.08 * checker)[:, None]
    geom = CompactMesh(verts, faces, color=colors)
    vis[f"{ROOT}/terrain"].set_object(geom, mg.MeshLambertMaterial(vertexColors=True))


def draw_robot(
    vis, robot_visual, path: str = "robot", opacity: float | None = None, tint: int | None = None
) -> None:
    """The robot's parts under ``ROOT/path``; ``opacity`` and ``tint`` (0xRRGGBB) override the
    URDF's colours (a translucent ghost of the plan beside the simulated robot)."""
    for part in robot_visual.parts:
        geom = CompactMesh(part.vertices, part.faces)
        alpha = float(part.color[3]) if opacity is None else float(opacity)
        # Flat shading: the decimated CAD meshes have sharp edges that smooth vertex normals
        # (computed by the viewer) would round off.
        mat = mg.MeshPhongMaterial(
            color=rgb_int(part.color) if tint is None else tint, opacity=alpha, shininess=25,
            flatShading=True,
        )  # fmt: skip
        if alpha < 1.0:
            mat.properties["depthWrite"] = False
        vis[f"{ROOT}/{path}/{part.name}"].set_object(geom, mat)


def set_robot_pose(vis, robot_visual, q: FloatArray, path: str = "robot") -> None:
    for part, placement in zip(robot_visual.parts, robot_visual.placements(q), strict=True):
        vis[f"{ROOT}/{path}/{part.name}"].set_transform(placement)


def draw_stance(vis, path: str, contacts: Sequence[Any], cone_height: float, radius: float) -> None:
    """Contact spheres and friction cones (apex at the contact, opening along the normal)."""
    for i, c in enumerate(contacts):
        name = c.name or f"c{i}"
        p = np.asarray(c.position, dtype=float)
        sphere = mg.Sphere(radius)
        node = vis[f"{path}/{name}/point"]
        node.set_object(sphere, mg.MeshLambertMaterial(color=CONTACT))
        node.set_transform(_translation(p))
        v, f = cone(p, c.normal, float(np.arctan(c.mu)), cone_height)
        geom, mat = mesh_object(v, f, CONE, 0.35)
        vis[f"{path}/{name}/cone"].set_object(geom, mat)


def draw_region(
    vis,
    path: str,
    region_xy: FloatArray | None,
    polyhedral: dict[int, FloatArray],
    z_bottom: float,
    z_top: float,
    z_outline: float,
    tube_radius: float,
) -> None:
    """The feasible prism from z_bottom to z_top and its outlines at height z_outline."""
    if region_xy is not None and len(region_xy) >= 3:
        v, f = prism(region_xy, z_bottom, z_top)
        geom, mat = mesh_object(v, f, PRISM, 0.22)
        vis[f"{path}/prism"].set_object(geom, mat)
        _outline(vis, f"{path}/exact", region_xy, z_outline, tube_radius, EXACT)
        _outline(vis, f"{path}/exact_top", region_xy, z_top, 0.6 * tube_radius, EXACT)
    for edges, poly in polyhedral.items():
        if len(poly) >= 3:
            _outline(
                vis, f"{path}/polyhedral{edges}", poly, z_outline + tube_radius, tube_radius, POLY
            )


def draw_actuation_region(
    vis,
    path: str,
    region_xy: FloatArray,
    z_bottom: float,
    z_top: float,
    z_outline: float,
    tube_radius: float,
) -> None:
    """The actuation-aware prism (``path/prism``, ``ACTUATION``) from z_bottom to z_top, a bit
    more opaque than the frictional one it sits in, and its outline (``path/outline``) at
    z_outline."""
    if len(region_xy) < 3:
        return
    v, f = prism(region_xy, z_bottom, z_top)
    geom, mat = mesh_object(v, f, ACTUATION, 0.3)
    vis[f"{path}/prism"].set_object(geom, mat)
    _outline(vis, f"{path}/outline", region_xy, z_outline, tube_radius, ACTUATION)


def _outline(vis, path: str, xy: FloatArray, z: float, radius: float, color: int) -> None:
    pts = np.column_stack([xy, np.full(len(xy), z)])
    v, f = tube(pts, radius, closed=True)
    geom, mat = mesh_object(v, f, color)
    vis[path].set_object(geom, mat)


def draw_force_arrow(vis, path: str, radius: float) -> None:
    """An arrow along its node's +z: ``shaft`` (unit length, scaled along z) and ``head``."""
    v, f = arrow_shaft(radius)
    geom, mat = mesh_object(v, f, FORCE)
    vis[f"{path}/shaft"].set_object(geom, mat)
    v, f = cone([0.0, 0.0, 3.5 * radius], [0, 0, -1], np.arctan(0.6), 3.5 * radius)
    geom, mat = mesh_object(v, f, FORCE)
    vis[f"{path}/head"].set_object(geom, mat)


def arrow_pose(origin: FloatArray, force: FloatArray, scale: float) -> tuple[FloatArray, float]:
    """(4x4 node placement, shaft length in metres) of an arrow for ``force`` at ``origin``."""
    f = np.asarray(force, dtype=float)
    norm = float(np.linalg.norm(f))
    T = np.eye(4)
    T[:3, 3] = origin
    if norm > 1e-12:
        T[:3, :3] = rotation_z_to(f)
    return T, max(norm * scale, 1e-4)


def draw_com(vis, radius: float) -> None:
    """CoM markers: ``com/inside`` (green), ``com/outside`` (red) and ``com/line`` (a unit
    shaft pointing down, scaled along z to reach the ground)."""
    # Drawn in the transparent pass without depth test: the CoM is inside the body and must
    # show through it.
    on_top = {"depthTest": False}
    for name, color in (("inside", GREEN), ("outside", RED)):
        mat = mg.MeshLambertMaterial(color=color, opacity=0.95, **on_top)
        vis[f"{ROOT}/com/{name}"].set_object(mg.Sphere(radius), mat)
    v, f = arrow_shaft(0.25 * radius)
    v = v * [1.0, 1.0, -1.0]
    geom_in, mat_in = mesh_object(v, f, GREEN, 0.95, **on_top)
    geom_out, mat_out = mesh_object(v, f, RED, 0.95, **on_top)
    vis[f"{ROOT}/com/line_inside"].set_object(geom_in, mat_in)
    vis[f"{ROOT}/com/line_outside"].set_object(geom_out, mat_out)


def draw_swing(vis, radius: float) -> None:
    vis[f"{ROOT}/swing"].set_object(mg.Sphere(radius), mg.MeshLambertMaterial(color=SWING))


def setup_view(vis, target: FloatArray, distance: float) -> None:
    """Hide meshcat's grid and axes (they cut through the terrain) and aim the camera at
    ``target`` (world, m) from the front, to one side and above, at ``distance`` metres.

    meshcat 0.3's orbit controls always look at the viewer's origin (moving
    ``/Cameras/default`` moves the camera, not the point it looks at), so the whole
    ``/meshcat/crawlstance`` tree is shifted by ``-target`` instead; every transform below it
    stays in world coordinates.
    """
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis[ROOT].set_transform(_translation(-np.asarray(target, dtype=float)))
    d = distance * np.array([0.72, 0.62, 0.42])  # world offset (x, y, z) from the target
    # The camera lives in meshcat's y-up "rotated" frame: (x, y, z)_world -> (x, z, -y).
    vis["/Cameras/default/rotated/<object>"].set_property("position", [d[0], d[2], -d[1]])


def _translation(p: ArrayLike) -> FloatArray:
    T = np.eye(4)
    T[:3, 3] = np.asarray(p, dtype=float)
    return T
