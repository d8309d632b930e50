"""Link capsules (robots.collision) against the URDF's collision geometry, read on its own here
with Pinocchio's geometry model: the capsules of every element hold it (mesh vertices, box
corners, points on cylinder rims and sphere surfaces) at random configurations, placed by
Pinocchio's ``updateGeometryPlacements``; every leg has a foot capsule around its foot sphere
and a shin; trunk plates are not wrapped in one fat capsule."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots.collision import PARTS, fit_capsule, robot_capsules

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "descriptions"
DESCRIBED = ("laikago", "mini_cheetah", "spirit40")


def _load(name: str) -> robots.Robot:
    if name in DESCRIBED:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return robots.load(EXAMPLES / f"{name}.toml")
    return robots.load(name)


def _element_points(geom) -> np.ndarray:
    """Points of a collision element in its own frame: its true surface or vertices."""
    kind = type(geom).__name__
    if kind == "Sphere":
        rng = np.random.default_rng(1)
        d = rng.normal(size=(400, 3))
        return float(geom.radius) * d / np.linalg.norm(d, axis=1, keepdims=True)
    if kind == "Cylinder":
        a = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        r, hl = float(geom.radius), float(geom.halfLength)
        ring = np.column_stack((r * np.cos(a), r * np.sin(a)))
        return np.vstack([np.column_stack((ring, np.full(len(a), z))) for z in (-hl, 0.0, hl)])
    if kind == "Box":
        h = np.asarray(geom.halfSide, dtype=float)
        return np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    return np.asarray(geom.vertices(), dtype=float).reshape(-1, 3)


def _segment_distance(p, a, b):
    ab = b - a
    den = float(ab @ ab)
    s = np.zeros(len(p)) if den < 1e-24 else np.clip((p - a) @ ab / den, 0, 1)
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


@pytest.mark.parametrize("name", robots.KNOWN + DESCRIBED)
def test_capsules_hold_the_urdf_collision_geometry(name: str) -> None:
    robot = _load(name)
    caps = robot_capsules(robot)
    gm = pin.buildGeomFromUrdf(
        robot.model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    assert not caps.notes, caps.notes
    assert set(caps.names) == {str(g.name) for g in gm.geometryObjects}
    rng = np.random.default_rng(7)
    lower, upper = robot.joint_limits
    data = robot.model.createData()
    gd = gm.createData()
    for trial in range(3):
        q = robot.q_standing.copy()
        if trial:
            q[:3] += rng.uniform(-1, 1, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
            q[7:] = rng.uniform(np.maximum(lower, -3), np.minimum(upper, 3))
        pin.forwardKinematics(robot.model, data, q)
        pin.updateGeometryPlacements(robot.model, data, gm, gd)
        a, b = caps.world(robot, q)
        for i, go in enumerate(gm.geometryObjects):
            m = gd.oMg[i]
            pts = _element_points(go.geometry) @ m.rotation.T + m.translation
            if type(go.geometry).__name__ == "Sphere":
                pts = np.vstack((pts, m.translation))
            # A flat element is held by several capsules side by side: by their union.
            ks = [k for k, n in enumerate(caps.names) if n == str(go.name)]
            d = np.min([_segment_distance(pts, a[k], b[k]) - caps.radius[k] for k in ks], axis=0)
            excess = float(d.max())
            assert excess <= 1e-9, f"{name} {go.name}: a point {excess * 1000:.3f} mm outside"


@pytest.mark.parametrize("name", robots.KNOWN + DESCRIBED)
def test_every_leg_has_a_foot_around_its_sphere_and_a_shin(name: str) -> None:
    robot = _load(name)
    caps = robot_capsules(robot)
    a, b = caps.world(robot, robot.q_standing)
    centres = robot.sphere_centres(robot.q_standing)
    assert set(caps.part) <= set(PARTS)
    for leg in robots.LEGS:
        mine = [i for i, c in enumerate(caps.capsules) if c.leg == leg]
        feet = [i for i in mine if caps.part[i] == "foot"]
        assert feet and any(caps.part[i] == "shin" for i in mine), (name, leg)
        # The foot sphere's centre is inside one of the leg's foot capsules.
        inside = [
            float(_segment_distance(centres[leg][None], a[i], b[i])[0]) <= caps.radius[i]
            for i in feet
        ]
        assert any(inside), (name, leg)


def test_fit_encloses_random_clouds_and_is_tight_on_a_segment() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        pts = rng.normal(size=(50, 3)) * rng.uniform(0.01, 0.2, 3)
        a, b, r = fit_capsule(pts)
        assert _segment_distance(pts, a, b).max() <= r + 1e-12
    # Points of a known capsule (radius 0.02 around a 0.3 m segment): the fit finds it.
    t = rng.uniform(0, 1, 2000)
    ang = rng.uniform(0, 2 * np.pi, 2000)
    pts = np.column_stack((0.02 * np.cos(ang), 0.02 * np.sin(ang), 0.3 * t))
    a, b, r = fit_capsule(pts)
    assert r <= 0.0201 and np.linalg.norm(b - a) <= 0.3 + 1e-6


@pytest.mark.parametrize("name", ["solo12", "a1", "spirit40"])
def test_flat_trunks_are_sliced_not_wrapped_in_one_fat_capsule(name: str) -> None:
    """The capsules reach below the trunk's collision element by less than half its height
    (one capsule around a 5 cm plate would reach 8 cm below it)."""
    robot = _load(name)
    caps = robot_capsules(robot)
    gm = pin.buildGeomFromUrdf(
        robot.model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    q = robot.q_standing
    data = robot.model.createData()
    gd = gm.createData()
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, gm, gd)
    a, b = caps.world(robot, q)
    go = max(
        (g for g in gm.geometryObjects if g.parentJoint == 1),
        key=lambda g: np.ptp(_element_points(g.geometry), axis=0).prod(),
    )
    i = [str(g.name) for g in gm.geometryObjects].index(str(go.name))
    m = gd.oMg[i]
    pts = _element_points(go.geometry) @ m.rotation.T + m.translation
    bottom, top = pts[:, 2].min(), pts[:, 2].max()
    ks = [k for k, n in enumerate(caps.names) if n == str(go.name)]
    lowest = min(min(a[k][2], b[k][2]) - caps.radius[k] for k in ks)
    assert bottom - lowest < 0.5 * (top - bottom), (name, bottom - lowest, top - bottom)


@pytest.mark.parametrize("name", robots.KNOWN + DESCRIBED)
def test_no_lower_leg_capsule_reaches_below_the_standing_foot(name: str) -> None:
    """Standing on flat ground, only the foot touches: no shin, thigh or hip capsule reaches
    below the foot sphere's bottom (a capsule fitted to a whole shank mesh that ends inside
    the foot once poked 12.2 mm below it on laikago, 0.9 mm on mini_cheetah; the mesh itself
    stays inside the foot sphere there, checked against the URDF's vertices)."""
    robot = _load(name)
    caps = robot_capsules(robot)
    q = robot.q_standing
    a, b = caps.world(robot, q)
    centres = robot.sphere_centres(q)
    for leg in robots.LEGS:
        bottom = float(centres[leg][2]) - robot.foot_radius[leg]
        mine = [i for i, c in enumerate(caps.capsules) if c.leg == leg and c.part != "foot"]
        lowest = min(min(a[i][2], b[i][2]) - caps.radius[i] for i in mine)
        assert lowest >= bottom, (name, leg, (bottom - lowest) * 1000)


@pytest.mark.parametrize("name", ["solo8", "go2"])
def test_capsules_hold_the_mesh_faces_between_the_vertices(name: str) -> None:
    """Points spread over every triangle of each mesh element (random barycentric points, not
    only its vertices), in the frame of the joint that carries it: each lies in the union of
    that element's capsules. A shank cut into slabs along its length (solo's lower leg: five
    slabs, 10.3 to 15.0 mm, instead of one of 15.0 mm) must still hold its faces where they
    cross from one slab into the next."""
    robot = _load(name)
    caps = robot_capsules(robot)
    gm = pin.buildGeomFromUrdf(
        robot.model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    rng = np.random.default_rng(11)
    checked = 0
    for go in gm.geometryObjects:
        geom = go.geometry
        if not int(getattr(geom, "num_tris", 0) or 0):
            continue
        v = np.asarray(geom.vertices(), dtype=float) @ go.placement.rotation.T
        v = v + go.placement.translation
        tris = np.array([[geom.tri_indices(i)[k] for k in range(3)] for i in range(geom.num_tris)])
        w = rng.dirichlet(np.ones(3), size=(len(tris), 4))  # 4 points a triangle
        pts = np.einsum("tkc,tcd->tkd", w, v[tris]).reshape(-1, 3)
        ks = [k for k, n in enumerate(caps.names) if n == str(go.name)]
        d = np.min(
            [_segment_distance(pts, caps.a_local[k], caps.b_local[k]) - caps.radius[k] for k in ks],
            axis=0,
        )
        assert float(d.max()) <= 1e-9, f"{name} {go.name}: {float(d.max()) * 1e3:.3f} mm outside"
        checked += 1
    assert checked >= 8
