"""Leg collisions (planner.crawl.collisions) on hand-built configurations, each also judged by
the independent check of frame_checks (the URDF's collision geometry sampled densely against
the terrain height): a shin through a block, over a stair edge, a thigh over a keep-out area are
found, naming the leg and the part; the same poses with the obstacle moved aside are clear; on
random poses the capsules never miss a collision the dense check finds (they are conservative)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from frame_checks import collision_surfaces, link_violations

import robots
from planner.crawl.collisions import LegCollisions, check_frame
from planner.terrain import terrain_from_spec
from robots import LEGS
from stability.errors import InputError


class BlockTerrain:
    """A terrain with raised blocks (x0, y0, x1, y1, top) and keep-out areas (x0, y0, x1, y1)
    on a base terrain: the interface the planner's terrains expose (``height``, ``blocks``,
    ``keepouts``); the terrain's own blocks are used when its spec grammar has them."""

    def __init__(self, blocks=(), keepouts=(), base="flat") -> None:
        self.base = terrain_from_spec(base)
        self.blocks = [tuple(map(float, b)) for b in blocks]
        self.keepouts = [tuple(map(float, k)) for k in keepouts]

    def height(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        h = np.array(self.base.height(x, y), dtype=float)
        for x0, y0, x1, y1, top in self.blocks:
            inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
            h = np.where(inside, np.maximum(h, top), h)
        return h


def _terrain(blocks=(), keepouts=(), base="flat"):
    spec = base
    for b in blocks:
        spec += ("," if ":" in spec else ":") + "block=" + ",".join(f"{v:g}" for v in b)
    for k in keepouts:
        spec += ("," if ":" in spec else ":") + "keepout=" + ",".join(f"{v:g}" for v in k)
    if spec != base:
        try:
            t = terrain_from_spec(spec)
            if len(getattr(t, "blocks", ())) == len(blocks):
                return t
        except InputError:
            pass
    return BlockTerrain(blocks, keepouts, base)


def _knee_and_foot(robot, q, leg):
    """The knee joint's origin and the foot sphere centre (world), from Pinocchio."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    knee = data.oMi[robot.model.getJointId(robot.leg_joint_names[leg][-1])].translation
    pin.updateFramePlacements(robot.model, data)
    m = data.oMf[robot.foot_frame_ids[leg]]
    return np.array(knee), m.rotation @ robot.foot_offset[leg] + m.translation


def _shin_point(robot, q, leg, fraction):
    """A point of the URDF's shin geometry (elements on the knee joint, away from the foot):
    among its surface points between the foot and the knee, the one at ``fraction`` of the
    height from the foot up, nearest the shin's axis in plan."""
    gm, pts, _ = collision_surfaces(robot)
    gd = gm.createData()
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, gm, gd)
    knee_id = robot.model.getJointId(robot.leg_joint_names[leg][-1])
    knee, foot = _knee_and_foot(robot, q, leg)
    rf = robot.foot_radius[leg]
    world = []
    for i, go in enumerate(gm.geometryObjects):
        if go.parentJoint == knee_id:
            m = gd.oMg[i]
            world.append(pts[i] @ m.rotation.T + m.translation)
    w = np.vstack(world)
    w = w[np.linalg.norm(w - foot, axis=1) > 2 * rf]
    z = foot[2] + fraction * (knee[2] - foot[2])
    band = w[np.abs(w[:, 2] - z) < 0.005]
    centre = band[:, :2].mean(axis=0)
    return np.array([*centre, z])


@pytest.mark.parametrize("name", robots.KNOWN)
def test_standing_robots_are_clear(name):
    robot = robots.load(name)
    t = terrain_from_spec("flat")
    rep = check_frame(robot, t, robot.q_standing, LEGS)
    assert rep.ok, rep.describe()
    assert link_violations(robot, t, robot.q_standing, set(LEGS)) == []


@pytest.mark.parametrize("name", ["solo12", "a1", "anymal", "go2", "hyq"])
def test_a_block_through_a_shin_is_found_and_one_beside_it_is_not(name):
    robot = robots.load(name)
    q = robot.q_standing
    knee, foot = _knee_and_foot(robot, q, "LF")
    # A 2 cm square block around the shin 40 % of the way up from the foot, its top 1 cm above.
    p = _shin_point(robot, q, "LF", 0.4)
    block = (p[0] - 0.01, p[1] - 0.01, p[0] + 0.01, p[1] + 0.01, p[2] + 0.01)
    t = _terrain(blocks=[block])
    rep = LegCollisions(robot, t).check_frame(q, LEGS)
    assert not rep.ok and rep.leg == "LF" and rep.part == "shin", rep.describe()
    assert "block" in rep.against or rep.against == "terrain"
    assert link_violations(robot, t, q, set(LEGS)), "the dense check sees no collision"
    # The same block moved outwards (away from the body) until it clears the shin by 2 cm.
    caps = LegCollisions(robot, t).capsules
    shin_r = max(c.radius for c in caps.capsules if c.leg == "LF" and c.part == "shin")
    dy = 0.01 + shin_r + 0.03 + abs(foot[1] - knee[1])
    beside = (block[0], block[1] + dy, block[2], block[3] + dy, block[4])
    t2 = _terrain(blocks=[beside])
    rep2 = LegCollisions(robot, t2).check_frame(q, LEGS)
    assert rep2.ok, rep2.describe()
    assert link_violations(robot, t2, q, set(LEGS)) == []


@pytest.mark.parametrize("name", ["solo12", "a1", "anymal_c"])
def test_a_stair_edge_under_the_shin_is_found(name):
    robot = robots.load(name)
    q = robot.q_standing
    _, foot = _knee_and_foot(robot, q, "LF")
    # Stairs rising from the foot towards the shin (the URDF's shin geometry halfway up), the
    # riser halfway there, the tread 3/4 of the way up: the foot stays on the lower tread.
    p = _shin_point(robot, q, "LF", 0.5)
    d = p[:2] - foot[:2]
    assert np.linalg.norm(d) > 0.01, "the shin is vertical: no stair between foot and shin"
    heading = float(np.degrees(np.arctan2(d[1], d[0])))
    u = d / np.linalg.norm(d)
    start = float(foot[:2] @ u + 0.5 * np.linalg.norm(d))
    rise = float(foot[2] + 0.75 * (p[2] - foot[2]))
    t = terrain_from_spec(f"stairs:rise={rise:.4f},run=1,start={start:.4f},direction={heading:.3f}")
    assert float(t.height(*foot[:2])) == 0.0
    # The stairs run under the other legs too: check the LF leg alone.
    rep = LegCollisions(robot, t).check(q, LEGS, legs=("LF",), base=False)
    assert not rep.ok and rep.leg == "LF" and rep.part in ("shin", "thigh"), rep.describe()
    assert any(v.split()[1] == "(LF)" for v in link_violations(robot, t, q, set(LEGS)))
    # A riser one leg length ahead of the robot is clear.
    t2 = terrain_from_spec(f"stairs:rise={rise:.4f},run=1,start=1.5")
    assert check_frame(robot, t2, q, LEGS).ok


def test_a_keepout_under_a_thigh_is_found_and_a_far_one_is_not():
    robot = robots.load("a1")
    q = robot.q_standing
    knee, _ = _knee_and_foot(robot, q, "RH")
    t = _terrain(keepouts=[(knee[0] - 0.01, knee[1] - 0.01, knee[0] + 0.01, knee[1] + 0.01)])
    rep = check_frame(robot, t, q, LEGS)
    assert not rep.ok and rep.leg == "RH" and rep.against == "keep-out 0", rep.describe()
    assert any("keep-out" in v for v in link_violations(robot, t, q, set(LEGS)))
    far = _terrain(keepouts=[(1.0, 1.0, 1.5, 1.5)])
    assert check_frame(robot, far, q, LEGS).ok
    assert link_violations(robot, far, q, set(LEGS)) == []


@pytest.mark.parametrize("name", ["solo12", "a1", "anymal", "go2"])
def test_capsules_never_miss_what_the_dense_check_finds(name):
    """Random poses sunk into stairs, blocks and rough ground: every pose the dense check finds
    colliding has a negative capsule clearance (no foot counted as standing)."""
    robot = robots.load(name)
    rng = np.random.default_rng(11)
    lower, upper = robot.joint_limits
    terrains = [
        terrain_from_spec("stairs:rise=0.08,run=0.2,start=-0.1"),
        terrain_from_spec("rough:seed=4,amplitude=0.06"),
        _terrain(blocks=[(-0.1, -0.3, 0.05, 0.3, 0.12), (0.15, -0.05, 0.3, 0.05, 0.2)]),
    ]
    seen = found = 0
    false_alarms = []
    for t in terrains:
        lc = LegCollisions(robot, t)
        for _ in range(12):
            q = robot.q_standing.copy()
            q[:2] += rng.uniform(-0.1, 0.1, 2)
            q[2] *= rng.uniform(0.6, 1.1)
            q[7:] = np.clip(q[7:] + rng.normal(0, 0.3, len(q) - 7), lower, upper)
            dense = link_violations(robot, t, q, set())
            rep = lc.check_frame(q, ())
            if dense:
                seen += 1
                found += not rep.ok
                assert not rep.ok, f"capsules miss: {dense[0]} (capsules: {rep.describe()})"
            elif not rep.ok:
                false_alarms.append(rep.clearance)
    assert seen >= 5, f"only {seen} colliding poses drawn"
    # Conservative but not wildly so: false alarms are shallow (the capsules' extra volume).
    assert all(c > -0.03 for c in false_alarms), sorted(false_alarms)[:3]


def test_assert_no_collisions_passes_a_stair_plan_and_catches_a_sunk_frame():
    """The shared plan check: a solo12 stair walk passes; the same plan with one frame's base
    lowered 4 cm (legs unchanged: the feet and shins sink into the tread) fails, naming it."""
    from frame_checks import assert_no_collisions

    from planner.crawl import CrawlPlanner

    robot = robots.load("solo12")
    t = terrain_from_spec("stairs:rise=0.04,run=0.3,start=0.3")
    plan = CrawlPlanner(robot, t).plan([0.0, 0.0], [0.3, 0.0])
    assert plan.status == "reached", plan.reason
    assert_no_collisions(robot, t, plan, every=3)
    k = len(plan.frames) // 2 - (len(plan.frames) // 2) % 3
    plan.frames[k].q = plan.frames[k].q.copy()
    plan.frames[k].q[2] -= 0.04
    with pytest.raises(AssertionError, match=f"frame {k} "):
        assert_no_collisions(robot, t, plan, every=3)


def test_a_swing_leg_foot_touching_at_lift_off_is_left_to_the_swing():
    """At lift-off the swing foot still rests on the ground: counted as a swing leg its foot is
    not a collision; its shin through a block still is."""
    robot = robots.load("solo12")
    q = robot.q_standing
    rest = ("RF", "LH", "RH")
    t = terrain_from_spec("flat")
    lc = LegCollisions(robot, t)
    assert lc.check_frame(q, rest, swing_leg="LF").ok
    assert lc.check_frame(q, rest).clearance <= 1e-3  # the resting foot, not exempt
    p = _shin_point(robot, q, "LF", 0.4)
    block = (p[0] - 0.01, p[1] - 0.01, p[0] + 0.01, p[1] + 0.01, p[2] + 0.01)
    rep = LegCollisions(robot, _terrain(blocks=[block])).check_frame(q, rest, swing_leg="LF")
    assert not rep.ok and rep.leg == "LF" and rep.part == "shin", rep.describe()


def test_check_many_answers_as_one_check_per_configuration():
    robot = robots.load("a1")
    rng = np.random.default_rng(5)
    t = _terrain(blocks=[(0.1, 0.0, 0.3, 0.2, 0.1)], keepouts=[(-0.3, -0.3, -0.2, -0.1)])
    lc = LegCollisions(robot, t)
    lower, upper = robot.joint_limits
    qs = []
    for _ in range(6):
        q = robot.q_standing.copy()
        q[:2] += rng.uniform(-0.1, 0.1, 2)
        q[7:] = np.clip(q[7:] + rng.normal(0, 0.3, len(q) - 7), lower, upper)
        qs.append(q)
    for stance in ((), ("LF", "RH"), LEGS):
        many = lc.check_many(qs, stance)
        for q, rep in zip(qs, many, strict=True):
            one = lc.check_frame(q, stance)
            assert (rep.clearance, rep.capsule, rep.against) == (
                one.clearance,
                one.capsule,
                one.against,
            )
            assert rep.clearances == one.clearances


def test_a_foothold_whose_shin_will_cross_the_rim_behind_it_is_tried_last():
    """a1's shins trail behind its feet: a hind foot just past a rim (the tread behind 5 cm
    higher) clears it while the body stands, and its shin crosses the rim once the body sways
    back half a stride; ``clear_first`` puts that foothold after one 15 cm past the rim. The
    configurations are judged by the independent check of frame_checks too."""
    from planner.crawl.kinematics import CrawlKinematics
    from planner.crawl.stance_ahead import clear_first

    robot = robots.load("a1")
    kin = CrawlKinematics(robot)
    q = robot.q_standing.copy()
    foot = kin.centres(q, ("LH",))["LH"]
    r = kin.radius["LH"]
    near, far = float(foot[0]) - 0.03, float(foot[0]) - 0.15  # the rim behind the foot
    base, rot = kin.base(q)
    back = np.array([-0.08, 0.0])  # half a stride (a1: 0.16 m) back
    verdict = {}
    for name, rim in (("near", near), ("far", far)):
        t = terrain_from_spec(f"stairs:rise=0.05,run=5,start={-rim:.4f},direction=180")
        lc = LegCollisions(robot, t)
        point = foot - np.array([0.0, 0.0, r])
        _, n_clear = clear_first(kin, lc, q, "LH", [(point, np.array([0.0, 0.0, 1.0]))],
                                     base, rot, np.array([1.0, 0.0]), 0.16)  # fmt: skip
        p = base.copy()
        p[:2] += back
        sol = kin.solve_feet(kin.with_base(q, p, rot), {"LH": foot})
        assert sol.worst < 1e-5
        hits = [v for v in link_violations(robot, t, sol.q, set(LEGS)) if "(LH)" in v]
        verdict[name] = (n_clear, bool(hits))
    assert verdict["near"] == (0, True), verdict  # the dense check sees the shin in the rim
    assert verdict["far"] == (1, False), verdict


@pytest.mark.parametrize("name", ["anymal", "go2"])
def test_fast_clearances_agree_with_a_plain_recomputation_from_pinocchio(name):
    """``check_many`` (all configurations at once, early accepts far above the terrain) against
    a plain recomputation: each capsule's end points placed by Pinocchio (``oMi.act``), its
    spheres (spacing at most half the radius, the slivers subtracted) each sampled over its
    whole footprint with no shortcut. Where the plain clearance is within FAR_ABS the fast one
    is at most it (no near miss skipped); everywhere it is at least the plain flat-bottomed
    bound (the sphere's lowest point against the highest terrain under it), the most the
    coarse looks may lose."""
    from planner.crawl.collisions import FAR_ABS
    from robots.collision import robot_capsules

    robot = robots.load(name)
    caps = robot_capsules(robot)
    data = robot.model.createData()
    rng = np.random.default_rng(7)
    lower, upper = robot.joint_limits
    near = 0
    ang = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    ring = np.column_stack((np.cos(ang), np.sin(ang)))
    disc = np.vstack([np.zeros((1, 2))] + [k / 4 * ring for k in (1, 2, 3, 4)])
    drop = np.sqrt(np.maximum(1.0 - np.sum(disc**2, axis=1), 0.0))
    for spec in ("stairs:rise=0.08,run=0.2,start=-0.1", "rough:seed=4,amplitude=0.06"):
        t = terrain_from_spec(spec)
        lc = LegCollisions(robot, t)
        qs = []
        for _ in range(4):
            q = robot.q_standing.copy()
            q[:2] += rng.uniform(-0.1, 0.1, 2)
            q[2] *= rng.uniform(0.7, 1.05)
            q[7:] = np.clip(q[7:] + rng.normal(0, 0.3, len(q) - 7), lower, upper)
            qs.append(q)
        for q, rep in zip(qs, lc.check_many(qs, ()), strict=True):
            pin.forwardKinematics(robot.model, data, q)
            plain, flat = {}, {}
            for c in caps.capsules:
                m = data.oMi[int(c.joint)]
                a, b = m.act(np.asarray(c.a, float)), m.act(np.asarray(c.b, float))
                r, ln = float(c.radius), float(np.linalg.norm(b - a))
                n = max(1, int(np.ceil(ln / max(0.5 * r, 1e-3))))
                h = 0.5 * ln / n
                sliver = r - np.sqrt(max(r * r - h * h, 0.0))
                best = low = np.inf
                for s in np.linspace(0.0, 1.0, n + 1):
                    p = a + s * (b - a)
                    xy = p[:2] + r * disc
                    z = t.height(xy[:, 0], xy[:, 1])
                    best = min(best, float(np.min(p[2] - r * drop - z)) - sliver)
                    low = min(low, float(p[2] - r - np.max(z)) - sliver)
                plain[c.name] = min(plain.get(c.name, np.inf), best)
                flat[c.name] = min(flat.get(c.name, np.inf), low)
            assert set(rep.clearances) == set(plain)
            for k, v in plain.items():
                got = rep.clearances[k]
                # 2 mm: the two footprint samplings differ
                assert got >= flat[k] - 2e-3, (k, got, flat[k])
                if v < FAR_ABS:
                    near += 1
                    assert got <= v + 2e-3, (k, got, v)
            assert rep.clearance == min(rep.clearances.values())
    assert near >= 10, f"only {near} capsules near the terrain drawn"
