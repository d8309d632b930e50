"""robots.load: the model against example_robot_data's own full load, standing poses against the
collision geometry, joint chains, limits, base pose helpers, no meshes parsed."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from tests.robots.conftest import ALL, erd_robot

# Base heights that put the lowest foot point on z = 0 (field notes of an earlier session, measured
# independently from the collision geometry).
NOTES_HEIGHTS = {
    "solo12": 0.232,
    "solo8": 0.2389,
    "anymal": 0.4881,
    "anymal_c": 0.5406,
    "hyq": 0.5993,
    "a1": 0.2657,
    "go1": 0.2738,
    "go2": 0.3351,
    "b1": 0.5277,
}
MESH_FEET = {"solo12", "solo8", "go2"}  # foot collision is a mesh, modelled as a sphere
#: mesh feet that are not balls, modelled by the mesh's enclosing ball (robots/catalog.py): the
#: ball touches the ground, the mesh's sole up to ENCLOSED_LIFT above it when standing
ENCLOSED = {"go2"}
ENCLOSED_LIFT = 0.004  #: m; go2: the ball's gap under the mesh is 3.45 mm at most for a shin
#: pitched 0-45 deg (the standing pitch is 37 deg)
ENCLOSE_TOL = 2e-4  #: m, a foot geometry point this far outside its sphere (frame_checks' tol)


def random_q(robot: robots.Robot, rng: np.random.Generator) -> np.ndarray:
    lo, hi = robot.joint_limits
    joints = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
    rpy = rng.uniform(-0.4, 0.4, 3)
    return robot.q_from_base(rng.uniform(-1, 1, 3), rpy, joints)


def test_known_has_the_required_robots() -> None:
    for name in ("solo12", "solo8", "anymal", "anymal_c", "hyq", "a1", "go1", "go2", "b1"):
        assert name in robots.KNOWN


def test_unknown_name_lists_known() -> None:
    with pytest.raises(ValueError, match=r"unknown robot 'laikago'.*solo12.*b1.*b1_z1"):
        robots.load("laikago")


def test_load_is_cached() -> None:
    assert robots.load("solo12") is robots.load("solo12")


def test_loading_builds_no_geometry(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every geometry builder of pinocchio and example_robot_data's load are made to fail."""
    import example_robot_data as erd
    from pinocchio.robot_wrapper import RobotWrapper

    def forbidden(*args, **kwargs):
        raise AssertionError("geometry must not be built when loading for planning")

    for fn in ("buildGeomFromUrdf", "buildModelsFromUrdf", "buildGeomFromUrdfString"):
        if hasattr(pin, fn):
            monkeypatch.setattr(pin, fn, forbidden)
    monkeypatch.setattr(RobotWrapper, "BuildFromURDF", forbidden)
    monkeypatch.setattr(erd, "load", forbidden)
    robots.clear_cache()
    for name in ALL:
        r = robots.load(name)
        assert not hasattr(r, "visual_model") and not hasattr(r, "collision_model")
        assert isinstance(r.model, pin.Model)


def test_against_example_robot_data(robot_name: str) -> None:
    """One test per robot so that erd's slow full load happens once per robot and worker."""
    check_model_matches(robot_name)
    check_standing_feet_touch_the_ground(robot_name)
    check_foot_sphere_encloses_the_foot_geometry(robot_name)


def check_model_matches(robot_name: str) -> None:
    """Mass, reference posture and whole-body CoM against erd's own full load."""
    ours = robots.load(robot_name)
    ref = erd_robot(robot_name)
    assert ours.nq == ref.model.nq and ours.nv == ref.model.nv
    assert list(ours.model.names) == list(ref.model.names)
    ref_mass = pin.computeTotalMass(ref.model)
    assert ours.mass == pytest.approx(ref_mass, rel=1e-12)
    # The SRDF posture: same joints, ours only lowered onto the ground.
    np.testing.assert_allclose(ours.q_standing[7:], ref.q0[7:], atol=1e-12)
    np.testing.assert_allclose(ours.q_standing[:2], ref.q0[:2], atol=1e-12)
    rng = np.random.default_rng(1)
    data = ref.model.createData()
    for _ in range(5):
        q = random_q(ours, rng)
        expected = pin.centerOfMass(ref.model, data, q)
        np.testing.assert_allclose(ours.com(q), expected, atol=1e-12)


def check_standing_feet_touch_the_ground(robot_name: str) -> None:
    """The lowest point of each foot's collision geometry (erd's collision model, spheres or
    meshes) is at z = 0 in q_standing, and our contact point is that lowest point."""
    ours = robots.load(robot_name)
    ref = erd_robot(robot_name)
    q = ours.q_standing
    gdata = ref.collision_model.createData()
    pin.forwardKinematics(ref.model, ref.data, q)
    pin.updateGeometryPlacements(ref.model, ref.data, ref.collision_model, gdata)
    contacts = ours.contact_points(q)
    tol = 5e-4 if robot_name in MESH_FEET else 1e-9
    for leg, frame in ours.foot_frame_names.items():
        lowest = None
        for i, g in enumerate(ref.collision_model.geometryObjects):
            if ref.model.frames[g.parentFrame].name != frame:
                continue
            geom, placement = g.geometry, gdata.oMg[i]
            kind = type(geom).__name__
            if kind == "Sphere":
                point = placement.translation - np.array([0, 0, geom.radius])
            elif kind.startswith("BVH") or kind.startswith("Convex"):
                verts = np.asarray(geom.vertices()) * g.meshScale
                world = verts @ placement.rotation.T + placement.translation
                point = world[np.argmin(world[:, 2])]
            else:
                continue  # ANYmal C's shank cylinder ends above the sphere
            if lowest is None or point[2] < lowest[2]:
                lowest = point
        assert lowest is not None, f"{robot_name} {leg}: no foot collision geometry"
        if robot_name in ENCLOSED:  # the ball touches z = 0, the mesh's sole is not below it
            assert -1e-9 <= lowest[2] <= ENCLOSED_LIFT, (leg, lowest)
            assert abs(contacts[leg][2]) <= 1e-9, (leg, contacts[leg])
            continue
        assert abs(lowest[2]) <= tol, (leg, lowest)
        # A mesh's lowest vertex is not a well-defined point horizontally (flat-ish sole):
        # within a centimetre for meshes, exact for spheres.
        atol_xy = 0.01 if robot_name in MESH_FEET else 1e-9
        np.testing.assert_allclose(contacts[leg][:2], lowest[:2], atol=atol_xy)
        assert contacts[leg][2] == pytest.approx(lowest[2], abs=tol)


def _foot_geometries(robot_name: str):
    """(leg, geometry object) of erd's collision geometry attached to each foot frame."""
    ours, ref = robots.load(robot_name), erd_robot(robot_name)
    for leg, frame in ours.foot_frame_names.items():
        for i, g in enumerate(ref.collision_model.geometryObjects):
            if ref.model.frames[g.parentFrame].name == frame:
                yield leg, i, g


def _mesh_points(g) -> np.ndarray | None:
    kind = type(g.geometry).__name__
    if kind.startswith("BVH") or kind.startswith("Convex"):
        return np.asarray(g.geometry.vertices()) * g.meshScale
    return None


def check_foot_sphere_encloses_the_foot_geometry(robot_name: str) -> None:
    """Every foot collision sphere and mesh vertex of erd's model (placed by Pinocchio at a
    random q) lies inside our foot sphere, so no part of the foot reaches below the sphere's
    contact point whatever the shin's pitch. Measured (furthest point beyond the sphere):
    URDF spheres 0 (the same spheres), solo's tessellated ball 0.12 mm, go2's mesh -0.07 mm
    (3.26 mm with the 23 mm sphere on the frame it had before)."""
    ours, ref = robots.load(robot_name), erd_robot(robot_name)
    q = random_q(ours, np.random.default_rng(5))
    data, gdata = ref.model.createData(), ref.collision_model.createData()
    pin.forwardKinematics(ref.model, data, q)
    pin.updateGeometryPlacements(ref.model, data, ref.collision_model, gdata)
    centres, found = ours.sphere_centres(q), set()
    for leg, i, g in _foot_geometries(robot_name):
        placement, radius = gdata.oMg[i], ours.foot_radius[leg]
        pts = _mesh_points(g)
        if type(g.geometry).__name__ == "Sphere":
            out = np.linalg.norm(placement.translation - centres[leg]) + g.geometry.radius
        elif pts is not None:
            world = pts @ placement.rotation.T + placement.translation
            out = float(np.max(np.linalg.norm(world - centres[leg], axis=1)))
        else:
            continue  # ANYmal C's adapter cylinder: the shank above the foot ball
        assert out <= radius + ENCLOSE_TOL, (robot_name, leg, g.name, out, radius)
        found.add(leg)
    assert found == set(robots.LEGS), (robot_name, found)


@pytest.mark.parametrize("robot_name", list(NOTES_HEIGHTS))
def test_standing_height_matches_notes(robot_name: str) -> None:
    """The notes put the lowest point of the foot geometry on z = 0; a foot modelled by its
    enclosing ball stands higher by the mesh's lift above the ground (erd's collision mesh
    at our q_standing)."""
    q = robots.load(robot_name).q_standing
    lift = 0.0
    if robot_name in ENCLOSED:
        ref = erd_robot(robot_name)
        data, gdata = ref.model.createData(), ref.collision_model.createData()
        pin.forwardKinematics(ref.model, data, q)
        pin.updateGeometryPlacements(ref.model, data, ref.collision_model, gdata)
        lift = min(
            float(np.min((pts @ gdata.oMg[i].rotation.T + gdata.oMg[i].translation)[:, 2]))
            for _, i, g in _foot_geometries(robot_name)
            if (pts := _mesh_points(g)) is not None
        )
        assert lift > 0.0
    assert q[2] == pytest.approx(NOTES_HEIGHTS[robot_name] + lift, abs=5e-4)


def test_standing_within_limits(robot: robots.Robot) -> None:
    assert robot.joint_limit_violations(robot.q_standing) == {}


def test_leg_chains_found_by_walking(robot: robots.Robot) -> None:
    """Each leg's joints move its own foot and no other; together they cover every joint but
    an arm's, which moves no foot."""
    all_idx = sorted(i for idx in robot.leg_joint_indices.values() for i in idx)
    assert len(set(all_idx)) == len(all_idx)
    others = sorted(set(range(7, robot.nq)) - set(all_idx))
    assert bool(others) == (robot.name in robots.WITH_ARMS)
    base = robot.foot_frames_positions(robot.q_standing)
    q = robot.q_standing.copy()
    q[others] += 0.3
    moved = robot.foot_frames_positions(q)
    for leg in robots.LEGS:
        np.testing.assert_allclose(moved[leg], base[leg], atol=1e-12)
    for leg, idx in robot.leg_joint_indices.items():
        q = robot.q_standing.copy()
        q[idx] += 0.2
        moved = robot.foot_frames_positions(q)
        for other in robots.LEGS:
            changed = np.linalg.norm(moved[other] - base[other]) > 1e-9
            assert changed == (other == leg), (leg, other)
    # Left legs are on the left (+y), front legs in front (+x), in the standing pose.
    for leg, p in base.items():
        assert (p[1] > 0) == (leg[0] == "L") and (p[0] > 0) == (leg[1] == "F"), (leg, p)


def test_joint_limits_replace_placeholders(robot: robots.Robot) -> None:
    lo, hi = robot.joint_limits
    assert lo.shape == hi.shape == (robot.nq - 7,)
    legs = np.array([i for idx in robot.leg_joint_indices.values() for i in idx]) - 7
    assert np.all(hi[legs] - lo[legs] <= 2 * np.pi + 1e-12), "no placeholder leg limits left"
    assert robot.joint_limits_source
    for joint, (jlo, jhi) in robot.spec.limits.items():
        i = robot.joint_names.index(joint)
        assert (lo[i], hi[i]) == (jlo, jhi)


def test_solo12_documented_limits() -> None:
    r = robots.load("solo12")
    lo, hi = r.joint_limits
    np.testing.assert_allclose(hi, np.tile([0.9, 1.45, 2.8], 4))
    np.testing.assert_allclose(lo, -np.tile([0.9, 1.45, 2.8], 4))


def test_base_pose_round_trip_and_quaternion_convention() -> None:
    r = robots.load("a1")
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = rng.uniform(-1, 1, 3)
        rpy = rng.uniform([-3, -1.5, -3], [3, 1.5, 3])
        q = r.q_from_base(p, rpy)
        x, y, z, w = q[3:7]
        np.testing.assert_allclose(
            pin.Quaternion(w, x, y, z).toRotationMatrix(), pin.rpy.rpyToMatrix(*rpy), atol=1e-12
        )
        p2, rpy2 = r.base_pose(q)
        np.testing.assert_allclose(p2, p, atol=1e-12)
        np.testing.assert_allclose(rpy2, rpy, atol=1e-9)


def test_com_jacobian_by_finite_differences(robot: robots.Robot) -> None:
    rng = np.random.default_rng(4)
    q = random_q(robot, rng)
    jac = robot.com_jacobian(q)
    assert jac.shape == (3, robot.nv)
    eps = 1e-6
    for k in range(robot.nv):
        dv = np.zeros(robot.nv)
        dv[k] = eps
        fd = (
            robot.com(pin.integrate(robot.model, q, dv))
            - robot.com(pin.integrate(robot.model, q, -dv))
        ) / (2 * eps)
        np.testing.assert_allclose(jac[:, k], fd, atol=1e-7)


def test_contact_point_moves_with_the_normal() -> None:
    """contact point = sphere centre - radius * n: ANYmal's centre is 2.2 cm above the frame."""
    r = robots.load("anymal")
    q = r.q_standing
    centres = r.sphere_centres(q)
    frames = r.foot_frames_positions(q)
    n = np.array([0.3, 0.0, 1.0]) / np.hypot(0.3, 1.0)
    pts = r.contact_points(q, {"LF": n})
    np.testing.assert_allclose(pts["LF"], centres["LF"] - 0.031 * n, atol=1e-15)
    np.testing.assert_allclose(pts["RF"], centres["RF"] - [0, 0, 0.031], atol=1e-15)
    assert 0.02 < centres["LF"][2] - frames["LF"][2] < 0.0233


def test_bad_inputs() -> None:
    r = robots.load("solo12")
    with pytest.raises(ValueError, match="19 entries"):
        r.com(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        r.com(np.full(19, np.nan))
    with pytest.raises(ValueError, match="unknown leg"):
        r.leg_ik([0, 0, 0.2], [0, 0, 0], {"XX": [0, 0, 0]})
    with pytest.raises(ValueError, match="base rpy"):
        r.q_from_base([0, 0, 0], [0, 0])
