"""A robot's visual geometry for meshcat, small enough for a self-contained HTML page.

The visual model comes from the robot's URDF through pinocchio (``GeometryType.VISUAL``); the
hidden collision model is never loaded or embedded (pinocchio's own ``MeshcatVisualizer`` would
embed it unless handed an empty ``GeometryModel``; this module does not use it). Meshes (the
triangles pinocchio loaded from the .stl/.obj/.dae files, every material's submesh welded
together) are decimated by vertex clustering to a face budget; URDF primitives (box, sphere,
cylinder, capsule) become small triangle meshes. Placements are world-frame 4x4 matrices: the
parent joint's placement times the geometry's local placement.
"""

from __future__ import annotations

import functools
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.replay.meshes import decimate

FloatArray = NDArray[np.float64]

#: Total triangle budget of a robot's visual meshes (about 25 bytes per face in the HTML).
FACE_BUDGET = 60_000

_BODY_GREY = (0.32, 0.34, 0.37, 1.0)


@dataclass(frozen=True)
class VisualPart:
    """One visual geometry object: a triangle mesh in its geometry frame (metres)."""

    name: str
    index: int  # index in the pinocchio GeometryModel
    vertices: FloatArray
    faces: NDArray[np.int64]
    color: tuple[float, float, float, float]
    joint: int  # parent joint index in the pinocchio Model
    local: FloatArray  # 4x4 placement of the geometry in its parent joint's frame


@dataclass
class RobotVisual:
    """A robot's kinematic model and its display meshes (from the pinocchio VISUAL model)."""

    name: str
    model: Any  # pinocchio.Model
    parts: list[VisualPart]
    q_standing: FloatArray
    mass: float

    def placements(self, q: FloatArray) -> list[FloatArray]:
        """World placements (4x4) of every part at configuration ``q`` (nq,): the parent
        joint's placement times the geometry's local placement (pinocchio's
        ``updateGeometryPlacements``, without the meshes)."""
        import pinocchio as pin

        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.model.nq,):
            raise ValueError(f"q: expected {self.model.nq} values for {self.name}, got {q.size}")
        data = self.model.createData()
        pin.forwardKinematics(self.model, data, q)
        return [np.asarray(data.oMi[p.joint].homogeneous) @ p.local for p in self.parts]


def _robot_source(name: str) -> tuple[Any, str, list[str], FloatArray, float]:
    """(pinocchio model, urdf path, package dirs, standing q, mass) of ``robots.load(name)``."""
    import robots

    robot = robots.load(name)
    dirs = robot.package_dirs
    dirs = [dirs] if isinstance(dirs, str) else list(dirs)
    return robot.model, str(robot.urdf_path), dirs, np.asarray(robot.q_standing), robot.mass


@functools.lru_cache(maxsize=8)
def load_robot_visual(name: str, face_budget: int = FACE_BUDGET) -> RobotVisual:
    """Load ``name``'s visual model and decimate its meshes to about ``face_budget`` faces.

    Pinocchio's mesh loading takes up to ~15 s for the big Unitree meshes, so the decimated
    parts are cached on disk (``$CRAWLSTANCE_CACHE`` or ``~/.cache/crawlstance``), keyed by the
    URDF's path, size and time stamp, the budget and this module's cache version.
    """
    model, urdf, dirs, q0, mass = _robot_source(name)
    cache = _cache_file(name, urdf, face_budget)
    parts = _read_cache(cache)
    if parts is None:
        parts = _build_parts(name, model, urdf, dirs, face_budget)
        _write_cache(cache, parts)
    return RobotVisual(name, model, parts, q0, float(mass))


def _build_parts(name: str, model: Any, urdf: str, dirs: list[str], face_budget: int):
    import pinocchio as pin

    geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.VISUAL, package_dirs=dirs)
    raw = []
    for i, go in enumerate(geom.geometryObjects):
        mesh = _geometry_mesh(go.geometry)
        if mesh is None:
            continue
        color = tuple(float(c) for c in go.meshColor)
        local = np.asarray(go.placement.homogeneous, dtype=float)
        raw.append((go.name, i, mesh[0], mesh[1], color, int(go.parentJoint), local))
    if not raw:
        raise ValueError(f"robot {name!r}: its URDF has no visual geometry")
    allv = np.vstack([r[2] for r in raw])
    size = float(np.linalg.norm(allv.max(axis=0) - allv.min(axis=0)))
    return _decimate_to_budget(raw, max(size, 1e-3), face_budget)


CACHE_VERSION = 1


def _cache_file(name: str, urdf: str, budget: int) -> Path:
    import hashlib

    st = os.stat(urdf)
    key = f"{CACHE_VERSION}|{name}|{os.path.realpath(urdf)}|{st.st_size}|{st.st_mtime_ns}|{budget}"
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    root = os.environ.get("CRAWLSTANCE_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "crawlstance"
    )
    # ``name`` may be a robot description's path: keep only a file-name-safe stem, so the cache
    # stays in its folder (the digest already tells robots apart).
    stem = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(name).name)
    return Path(root) / "meshes" / f"{stem}-{digest}.npz"


def _read_cache(path: Path) -> list[VisualPart] | None:
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            return [
                VisualPart(
                    m["name"],
                    m["index"],
                    z[f"v{k}"].astype(float),
                    z[f"f{k}"].astype(np.int64),
                    tuple(m["color"]),
                    m["joint"],
                    z[f"T{k}"].astype(float),
                )
                for k, m in enumerate(meta)
            ]
    except Exception:  # a broken cache file is rebuilt, never trusted
        return None


def _write_cache(path: Path, parts: list[VisualPart]) -> None:
    meta = [
        {"name": p.name, "index": p.index, "color": list(p.color), "joint": p.joint} for p in parts
    ]
    arrays: dict[str, Any] = {"meta": np.array(json.dumps(meta))}
    for k, p in enumerate(parts):
        arrays[f"v{k}"] = p.vertices.astype(np.float32)
        arrays[f"f{k}"] = p.faces.astype(np.int32)
        arrays[f"T{k}"] = p.local
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez_compressed(tmp, **arrays)
        os.replace(tmp, path)
    except OSError:  # read-only home: no cache, still correct
        pass


def _decimate_to_budget(raw, size: float, budget: int) -> list[VisualPart]:
    total = sum(len(r[3]) for r in raw)
    # Start at a cell that keeps small parts recognisable; coarsen until the budget holds.
    cell = size / 400.0
    while True:
        parts = []
        for name, i, v, f, color, joint, local in raw:
            if len(f) > 200:
                v2, f2 = decimate(v, f, cell)
                if len(f2) == 0:  # tiny part: keep its original triangles
                    v2, f2 = v, f
            else:
                v2, f2 = v, f
            parts.append(VisualPart(name, i, v2, f2, _display_color(color), joint, local))
        n = sum(len(p.faces) for p in parts)
        if n <= budget or total <= budget or cell > size / 20:
            return parts
        cell *= 1.4


def _display_color(rgba: tuple[float, ...]) -> tuple[float, float, float, float]:
    # Pinocchio reports (1,1,1,1) (or its 0.9 grey) when the URDF names no colour; a white robot
    # vanishes against the sky, so those get a dark body colour.
    r, g, b, a = (list(rgba) + [1.0] * 4)[:4]
    if min(r, g, b) >= 0.85:
        return _BODY_GREY
    return (r, g, b, a if a > 0 else 1.0)


def _geometry_mesh(shape: Any) -> tuple[FloatArray, NDArray[np.int64]] | None:
    """Triangles of a coal/hppfcl shape in its own frame (meshScale already applied by pinocchio
    when it loaded the mesh), or None for shapes that have no sensible display mesh."""
    import trimesh
    import trimesh.creation as tc

    kind = type(shape).__name__
    if kind.startswith("BVHModel"):
        v = np.array(shape.vertices(), dtype=float).reshape(-1, 3)
        f = np.array(
            [[t[0], t[1], t[2]] for t in (shape.tri_indices(k) for k in range(shape.num_tris))],
            dtype=np.int64,
        ).reshape(-1, 3)
        return v, f
    if kind.startswith("Convex"):
        v = np.array(shape.points(), dtype=float).reshape(-1, 3)
        hull = trimesh.Trimesh(v).convex_hull
        return np.asarray(hull.vertices), np.asarray(hull.faces, dtype=np.int64)
    if kind == "Box":
        m = tc.box(extents=2 * np.asarray(shape.halfSide))
    elif kind == "Sphere":
        m = tc.icosphere(subdivisions=2, radius=float(shape.radius))
    elif kind == "Cylinder":
        m = tc.cylinder(radius=float(shape.radius), height=2 * float(shape.halfLength), sections=20)
    elif kind == "Capsule":
        m = tc.capsule(
            height=2 * float(shape.halfLength), radius=float(shape.radius), count=[12, 12]
        )
    else:
        return None
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)
