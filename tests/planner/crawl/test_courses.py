"""The navigation course suite (issue 12): every robot on every course of
``planner.crawl.courses``, planned by ``planner.crawl.navigate.plan_route``.

Every frame is verified independently of the planner: ``frame_checks.check_frames`` (CoM from q
with Pinocchio, the exact region recomputed from the terrain, feet fixed, joint limits, swing
feet above the terrain), no point of any link (joint origins, the segments between them, the
foot spheres, from Pinocchio's placements at the frame's q) inside a block or over a keep-out
area (read from the terrain), and the last frame's base pose within 0.05 m and 5 degrees of the
goal pose. The dead end must fail within seconds with a reason naming the wall.
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pinocchio as pin
import pytest
from frame_checks import check_frames

import robots
from planner.crawl.courses import COURSE_NAMES, COURSE_ROBOTS, courses_for
from planner.crawl.navigate import plan_route
from planner.terrain import terrain_from_spec
from tests.sampling import matrix_sample

INSIDE_TOL = 1e-3  #: m: a link point this deep inside a block is a collision
SEGMENT_SAMPLES = 9  #: points along each link segment
DEAD_END_CPU = 5.0  #: s: a dead end fails faster than this

#: (robot, course) -> why it does not reach yet (strict: the test fails once it does)
XFAIL: dict[tuple[str, str], str] = {}

CASES = matrix_sample(COURSE_ROBOTS, COURSE_NAMES, 2)
#: robots whose legs have no abduction joint (planner.crawl.kinematics.CrawlKinematics.planar)
SAGITTAL = ("solo8",)


def _marks(robot: str, course: str) -> list:
    why = XFAIL.get((robot, course))
    return [pytest.mark.xfail(strict=True, reason=why)] if why else []


def _base_pose(q: np.ndarray) -> tuple[np.ndarray, float]:
    rot = pin.Quaternion(np.asarray(q[3:7], dtype=float)).toRotationMatrix()
    return np.asarray(q[:2], dtype=float), math.atan2(rot[1, 0], rot[0, 0])


def _angle(a: float) -> float:
    return abs((a + math.pi) % (2 * math.pi) - math.pi)


def link_points(robot, q: np.ndarray, data) -> np.ndarray:
    """World points (K, 3) along the robot at ``q``: every joint origin, points on the segment
    from each joint to its parent (the base's joint excluded) and from each leg's last joint to
    its foot-sphere centre, and each foot sphere's lowest points (Pinocchio's placements)."""
    model = robot.model
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    s = np.linspace(0.0, 1.0, SEGMENT_SAMPLES)[:, None]
    pts = []
    for j in range(1, model.njoints):
        a = np.asarray(data.oMi[j].translation)
        b = np.asarray(data.oMi[model.parents[j]].translation)
        pts.append(a + s * (b - a) if model.parents[j] > 0 else a[None, :])
    for leg, fid in robot.foot_frame_ids.items():
        oMf = data.oMf[fid]
        centre = oMf.rotation @ np.asarray(robot.foot_offset[leg]) + oMf.translation
        parent = np.asarray(data.oMi[model.frames[fid].parentJoint].translation)
        pts.append(centre + s * (parent - centre))
        r = robot.foot_radius[leg]
        ring = [(r * math.cos(t), r * math.sin(t), 0.0) for t in np.linspace(0, 2 * np.pi, 8)]
        pts.append(centre + np.array([*ring, (0.0, 0.0, -r)]))
    return np.vstack(pts)


def collisions(plan, robot, terrain) -> list[str]:
    """Frames where a link point is inside a block or over a keep-out area."""
    data = robot.model.createData()
    out = []
    blocks = [b.values for b in terrain.blocks]
    keepouts = [k.values for k in terrain.keepouts]
    for i, fr in enumerate(plan.frames):
        p = link_points(robot, np.asarray(fr.q, dtype=float), data)
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        for x0, y0, x1, y1, top in blocks:
            depth = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y, top - z])
            if np.max(depth) > INSIDE_TOL:
                out.append(f"frame {i} ({fr.phase}): a link point {np.max(depth) * 1000:.1f} mm "
                           f"inside the block {x0, y0, x1, y1, top}")  # fmt: skip
        for x0, y0, x1, y1 in keepouts:
            depth = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y])
            if np.max(depth) > INSIDE_TOL:
                out.append(f"frame {i} ({fr.phase}): a link point over the keep-out "
                           f"{x0, y0, x1, y1}")  # fmt: skip
    return out


@pytest.mark.parametrize(
    ("robot_name", "course_name"),
    [pytest.param(r, c, marks=_marks(r, c), id=f"{r}-{c}") for r, c in CASES],
)
def test_course(robot_name: str, course_name: str) -> None:
    robot = robots.load(robot_name)
    course = courses_for(robot)[course_name]
    terrain = terrain_from_spec(course.spec)
    t0 = time.process_time()
    plan = plan_route(robot, terrain, course.start, course.goal)
    cpu = time.process_time() - t0
    if course.turns and robot_name in SAGITTAL:
        # It cannot (test_sagittal_legs_can_neither_turn_nor_sidestep): refused at once.
        assert plan.status == "failed" and not plan.frames, plan.reason
        assert plan.reason is not None and plan.reason.startswith("no route its legs allow")
        assert cpu < DEAD_END_CPU, f"{cpu:.2f} s CPU to refuse it"
        return
    if not course.reachable:
        assert plan.status == "failed"
        assert not plan.frames
        assert plan.reason is not None and plan.reason.startswith("no route"), plan.reason
        assert course.blocked in plan.reason, plan.reason
        assert cpu < DEAD_END_CPU, f"{cpu:.2f} s CPU to find there is no route"
        return
    assert plan.status == "reached", (plan.reason, len(plan.steps))
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:5]
    assert report.min_margin >= plan.margin - 1e-9
    hits = collisions(plan, robot, terrain)
    assert not hits, hits[:5]
    xy, yaw = _base_pose(plan.frames[-1].q)
    err = float(np.linalg.norm(xy - np.asarray(course.goal[:2])))
    assert err <= 0.05, f"base {err:.3f} m from the goal"
    assert _angle(yaw - course.goal[2]) <= math.radians(5.0), math.degrees(yaw)
    route = np.asarray(plan.extra["route"])
    assert route.shape[1] == 3
    assert np.allclose(route[-1, :2], course.goal[:2], atol=1e-6)


@pytest.mark.parametrize("terrain_spec", ["flat", "rough:seed=3,amplitude=0.03"])
def test_sagittal_legs_can_neither_turn_nor_sidestep(terrain_spec: str) -> None:
    """solo8 standing with its four foot-sphere centres fixed in the world (on flat and on
    rough ground, by its own leg IK): every base twist its joints allow, from the null space
    of the feet's Pinocchio Jacobians (base and joint columns together), has no yaw rate and
    no sideways velocity of the feet's line; so no sequence of crawl steps (a swing moves no
    foot that is down, the body holds still) turns it or moves it sideways, whatever the
    feet's spacing. solo12, with abduction, can do both."""
    from planner.posture import standing_on

    terrain = terrain_from_spec(terrain_spec)
    for name, expect_locked in (("solo8", True), ("solo12", False)):
        robot = robots.load(name)
        q = standing_on(robot, terrain, (0.05, 0.02))
        model, data = robot.model, robot.model.createData()
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        rows = []
        for leg, fid in robot.foot_frame_ids.items():
            offset = pin.SE3(np.eye(3), np.asarray(robot.foot_offset[leg], dtype=float))
            frame = model.frames[fid]
            jac = pin.getFrameJacobian(
                model, data, frame.parentJoint, frame.placement * offset, pin.LOCAL_WORLD_ALIGNED
            )
            rows.append(jac[:3])
        _, sv, vt = np.linalg.svd(np.vstack(rows))
        null = vt[int(np.sum(sv > 1e-9 * sv[0])) :]
        base = null[:, :6]  # free-flyer tangent: linear (base frame), angular (base frame)
        rot = pin.Quaternion(np.asarray(q[3:7])).toRotationMatrix()
        omega = base[:, 3:] @ rot.T  # world angular velocity of each null-space motion
        v = base[:, :3] @ rot.T
        yaw = float(np.max(np.abs(omega[:, 2]))) if len(null) else 0.0
        # sideways: the base point under the feet's line moves across it (at the feet height)
        h = float(q[2] - np.mean([c[2] for c in robot.sphere_centres(q).values()]))
        side = v[:, 1] + h * omega[:, 0] if len(null) else np.zeros(0)
        sway = float(np.max(np.abs(side))) if len(null) else 0.0
        if expect_locked:
            assert yaw < 1e-9 and sway < 1e-6, (name, terrain_spec, yaw, sway)
        else:
            assert yaw > 0.01 and sway > 0.01, (name, terrain_spec, yaw, sway)


def test_collision_check_sees_a_leg_in_a_block() -> None:
    """The independent collision check finds a block put around a standing robot's leg."""
    robot = robots.load("a1")
    q = robot.q_standing
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    knee = np.asarray(data.oMi[robot.model.getJointId(robot.leg_joint_names["LF"][-1])].translation)
    x, y = float(knee[0]), float(knee[1])

    class _Plan:
        def __init__(self) -> None:
            self.frames = [type("F", (), {"q": q, "phase": "stand"})()]

    t = terrain_from_spec(f"flat:block={x - 0.02},{y - 0.02},{x + 0.02},{y + 0.02},0.5")
    assert collisions(_Plan(), robot, t)
    far = terrain_from_spec("flat:block=3,3,3.5,3.5,0.5,keepout=-3,-3,-2.5,-2.5")
    assert not collisions(_Plan(), robot, far)
    over = terrain_from_spec(f"flat:keepout={x - 0.02},{y - 0.02},{x + 0.02},{y + 0.02}")
    assert collisions(_Plan(), robot, over)


def test_a_stuck_walk_is_rerouted_and_the_joined_plan_holds() -> None:
    """A step that fails mid-walk (made to fail once, at step 6, as a stuck foothold ahead
    would) is re-routed around the failed foothold from the last frame: the joined plan reaches
    the goal pose and every frame, across the join too, passes the independent checks."""
    from planner.crawl.navigate import Navigator
    from planner.crawl.state import Failure, PlanningFailure

    robot = robots.load("a1")
    terrain = terrain_from_spec("flat")
    nav = Navigator(robot, terrain)
    real_next = nav.planner.next_step
    calls = {"n": 0}

    def next_step(state):
        calls["n"] += 1
        if calls["n"] == 6:
            f = Failure("LF", "no foothold", "made to fail", 0.01, foothold=(0.45, 0.1), step=6)
            raise PlanningFailure("step 6, LF: made to fail", [f])
        return real_next(state)

    nav.planner.next_step = next_step
    goal = (1.3, 0.0, 0.0)
    plan = nav.plan((0.0, 0.0, 0.0), goal)
    assert plan.extra["stats"]["reroutes"] == 1, (plan.reason, len(plan.steps), calls)
    assert plan.extra["avoided"][0][:2] == [0.45, 0.1]
    assert plan.status == "reached", plan.reason
    ts = [f.t for f in plan.frames]
    assert all(b > a for a, b in itertools.pairwise(ts))
    report = check_frames(plan, robot, terrain)
    assert report.ok, report.violations[:5]
    xy, yaw = _base_pose(plan.frames[-1].q)
    assert float(np.linalg.norm(xy - np.asarray(goal[:2]))) <= 0.05
    assert _angle(yaw) <= math.radians(5.0)
    # the new route keeps the footprint's circles out of the avoided disc
    x, y, r = plan.extra["avoided"][0]
    route = np.asarray(plan.extra["route"])
    assert float(np.min(np.hypot(route[:, 0] - x, route[:, 1] - y))) > r


def test_straight_is_clear_where_the_course_has_no_obstacles() -> None:
    from planner.crawl.navigate import straight_is_clear

    robot = robots.load("a1")
    for course in courses_for(robot).values():
        clear = straight_is_clear(robot, terrain_from_spec(course.spec), course.start, course.goal)
        assert clear == (not course.obstacles), course.name


def test_cli_plan_route_flag(tmp_path) -> None:
    """``crawlstance plan`` (default ``--route auto``) searches a route on a terrain with a
    block, ``--route straight`` does not; both reach a goal the block is not in the way of."""
    import json

    from planner.cli.main import main

    spec = "flat:block=1.5,1.5,1.7,1.7,0.8"
    found = {}
    for flag in ("auto", "straight"):
        out = tmp_path / f"{flag}.json"
        code = main(["plan", "--robot", "a1", "--terrain", spec, "--goal", "0.3,0,0", "--route",
                     flag, "--out", str(out), "--quiet"])  # fmt: skip
        d = json.loads(out.read_text())
        assert code == 0, d.get("reason")
        found[flag] = "routes" in d  # the plan's extra fields are top-level keys of its JSON
    assert found == {"auto": True, "straight": False}
