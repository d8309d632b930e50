"""The terrain in MuJoCo against the Terrain itself: heights and friction of the height-field
tiles (MuJoCo's own ray casts), the feet's contact normals and friction (MuJoCo's contacts
against ``terrain.normal`` and ``terrain.friction`` at each contact point), and the legs' other
geoms meeting the real terrain (a shin in the ground, a foot cutting into a riser)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import robots

mujoco = pytest.importorskip("mujoco")

from planner.crawl import CrawlPlanner  # noqa: E402
from planner.sim.mujoco_model import build_mujoco  # noqa: E402
from planner.sim.terrain_model import (  # noqa: E402
    CELL,
    CORE_CLEARANCE,
    FootGround,
    terrain_hook,
    terrain_tiles,
)
from planner.terrain import terrain_from_spec  # noqa: E402

AREA = (-0.6, 1.2, -0.6, 0.6)
#: the low-friction band of the terrain suite and the support-triangle comparison's terrain
PATCHED = [
    "slope:angle=12,mu=0.8,patch=0.15,-1,0.4,1,0.18",
    "slope:angle=22,direction=90,mu=0.8,patch=-1,-1,3,0,0.2",
]


def _ray(m, d, x: float, y: float) -> tuple[float, int]:
    gid = np.array([-1], dtype=np.int32)
    groups = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)  # not the feet's planes (group 3)
    dist = mujoco.mj_ray(
        m, d, np.array([x, y, 10.0]), np.array([0.0, 0.0, -1.0]), groups, 1, -1, gid
    )
    return 10.0 - dist, int(gid[0])


@pytest.mark.parametrize(
    "spec", [*PATCHED, "rough:seed=2,amplitude=0.06,flat=0.3", "stairs:rise=0.05,run=0.3"]
)
def test_tiles_have_the_terrain_height_and_the_friction_maps_coefficient(spec: str) -> None:
    terrain = terrain_from_spec(spec)
    robot = robots.load("a1")
    sim = build_mujoco(robot, floor=False, spec_hook=terrain_hook(robot, terrain, AREA))
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    rng = np.random.default_rng(3)
    pts = rng.uniform([AREA[0] + 0.01, AREA[2] + 0.01], [AREA[1] - 0.01, AREA[3] - 0.01], (300, 2))
    edges = np.asarray(terrain.edge_distance(pts[:, 0], pts[:, 1]))
    worst_h = 0.0
    for (x, y), e in zip(pts, edges, strict=True):
        z, gid = _ray(m, d, x, y)
        assert m.geom(gid).name.startswith("terrain_"), m.geom(gid).name
        assert m.geom_friction[gid][0] == pytest.approx(float(terrain.friction(x, y)))
        if e > CELL:  # a height jump is a ramp one cell wide in the tiles
            worst_h = max(worst_h, abs(z - float(terrain.height(x, y))))
    # Linear interpolation of a smooth surface over 1 cm cells: well under a millimetre.
    assert worst_h < 5e-4, worst_h


@pytest.mark.parametrize(
    ("name", "spec"),
    [
        ("a1", PATCHED[0]),
        ("solo12", PATCHED[1]),
        ("go2", "rough:seed=2,amplitude=0.06"),
        ("anymal", "stairs:rise=0.08,run=0.3,start=0.3"),
        ("a1", "slope:angle=20,direction=180"),
    ],
)
def test_foot_contacts_have_the_terrains_normal_and_friction(name: str, spec: str) -> None:
    """The robot standing where the planner puts it, pressed 1 mm into the ground: each foot's
    MuJoCo contact has the terrain's normal and friction at the contact point."""
    robot = robots.load(name)
    terrain = terrain_from_spec(spec)
    checked = 0
    for state in _standing_states(robot, terrain, 3):
        sim = build_mujoco(robot, floor=False, spec_hook=terrain_hook(robot, terrain, AREA))
        m, d = sim.model, sim.data
        q = np.array(state.q)
        q[2] -= 1e-3
        d.qpos[:] = sim.qpos_from_q(q)
        ground = FootGround(m, sim.foot_geoms, terrain)
        mujoco.mj_forward(m, d)
        ground.update(d)
        mujoco.mj_forward(m, d)
        feet = {sim.foot_geoms[leg]: leg for leg in robots.LEGS}
        seen = set()
        for i in range(d.ncon):
            c = d.contact[i]
            foot = int(c.geom2) if int(c.geom2) in feet else int(c.geom1)
            if foot not in feet:
                raise AssertionError(f"a non-foot contact: {m.geom(c.geom1).name}")
            sign = 1.0 if foot == int(c.geom2) else -1.0
            n_mj = sign * np.array(c.frame[:3])
            n_t = terrain.normal(c.pos[0], c.pos[1]).reshape(3)
            angle = math.degrees(math.acos(min(1.0, float(n_mj @ n_t))))
            assert angle < 0.5, (feet[foot], angle)
            assert c.friction[0] == pytest.approx(float(terrain.friction(c.pos[0], c.pos[1])))
            seen.add(feet[foot])
        assert seen == set(robots.LEGS)
        checked += len(seen)
    assert checked == 12


def _standing_states(robot, terrain, count: int) -> list:
    """The first ``count`` starts on a grid where the planner can stand the robot (not on a
    stone's rim)."""
    from planner.crawl import PlanningFailure

    out = []
    for x in np.arange(0.0, 0.5, 0.037):
        for y in (0.0, 0.07, -0.11):
            try:
                out.append(CrawlPlanner(robot, terrain).initial_state([x, y], [x + 1.0, y]))
            except PlanningFailure:
                continue
            if len(out) == count:
                return out
    raise AssertionError("no standing start found")


def _touching(m, d, prefix: str) -> set[str]:
    out = set()
    for i in range(d.ncon):
        c = d.contact[i]
        names = (m.geom(c.geom1).name, m.geom(c.geom2).name)
        if any(n.startswith("terrain_") for n in names):
            out.update(n for n in names if n.startswith(prefix))
    return out


def test_shins_touch_the_height_field_and_a_foot_cutting_into_a_riser_hits_it() -> None:
    robot = robots.load("a1")
    flat = terrain_from_spec("flat")
    sim = build_mujoco(robot, floor=False, spec_hook=terrain_hook(robot, flat, AREA))
    m, d = sim.model, sim.data
    q = np.array(robot.q_standing)
    r = robot.foot_radius["LF"]
    q[2] -= float(min(p[2] for p in robot.sphere_centres(q).values())) - r  # feet on the ground
    d.qpos[:] = sim.qpos_from_q(q)
    mujoco.mj_forward(m, d)
    assert not _touching(m, d, "link_") and not _touching(m, d, "core_")  # standing: feet only
    q_low = q.copy()
    q_low[2] -= 0.12  # the body sunk 12 cm: shins in the ground
    d.qpos[:] = sim.qpos_from_q(q_low)
    mujoco.mj_forward(m, d)
    assert {f"link_{leg}_2" for leg in robots.LEGS} <= _touching(m, d, "link_")
    # A riser 2 mm deeper inside the front feet's spheres than the core clearance: the cores
    # touch it; a riser one cell and 1 mm beyond the feet (the tiles' riser is a ramp that may
    # begin one cell early): they do not.
    centres = robot.sphere_centres(q)
    front = max(float(centres[leg][0]) for leg in ("LF", "RF"))
    for inside, hit in ((CORE_CLEARANCE + 0.002, True), (-CELL - 0.001, False)):
        stairs = terrain_from_spec(f"stairs:rise=0.1,run=0.3,start={front + r - inside:.4f}")
        sim = build_mujoco(robot, floor=False, spec_hook=terrain_hook(robot, stairs, AREA))
        sim.data.qpos[:] = sim.qpos_from_q(q)
        mujoco.mj_forward(sim.model, sim.data)
        cores = _touching(sim.model, sim.data, "core_")
        assert (cores == {"core_LF", "core_RF"}) if hit else not cores, (inside, cores)


def test_tiles_split_at_every_patch_edge() -> None:
    terrain = terrain_from_spec("flat:patch=0.1,-0.2,0.3,0.2,0.3,patch=0.2,0.0,0.5,0.5,0.5")
    tiles = terrain_tiles(terrain, AREA)
    xs = sorted({t.x0 for t in tiles} | {t.x1 for t in tiles})
    ys = sorted({t.y0 for t in tiles} | {t.y1 for t in tiles})
    assert xs == pytest.approx([AREA[0], 0.1, 0.2, 0.3, 0.5, AREA[1]])
    assert ys == pytest.approx([AREA[2], -0.2, 0.0, 0.2, 0.5, AREA[3]])
    rng = np.random.default_rng(0)
    for t in tiles:  # one coefficient per tile: the map's everywhere inside it
        x = rng.uniform(t.x0, t.x1, 50) * 0.999 + 0.0005 * (t.x0 + t.x1)
        y = rng.uniform(t.y0, t.y1, 50) * 0.999 + 0.0005 * (t.y0 + t.y1)
        assert np.all(terrain.friction(x, y) == t.mu)
        assert (t.x1 - t.x0) / (t.heights.shape[1] - 1) <= CELL + 1e-12


def test_why_feet_have_planes_a_sphere_on_the_height_field_gets_tilted_normals() -> None:
    """A foot-sized sphere pressed 1 mm into the tiles of a plain 10 degree slope: MuJoCo gives
    it several contacts whose normals are off the slope's by 10 degrees (median) and more,
    where the feet's tangent planes give the slope's own (the test above). If this ever stops
    being true, the tiles could carry the feet too."""
    from planner.sim.terrain_model import TERRAIN_BIT, tiles_hook

    terrain = terrain_from_spec("slope:angle=10")
    spec = mujoco.MjSpec()
    tiles_hook(terrain_tiles(terrain, (-0.3, 0.3, -0.3, 0.3)))(spec)
    body = spec.worldbody.add_body()
    body.add_freejoint()
    g = body.add_geom()
    g.type = mujoco.mjtGeom.mjGEOM_SPHERE
    g.size = [0.02, 0.0, 0.0]
    g.contype = TERRAIN_BIT
    m = spec.compile()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    errors = []
    for x, y in rng.uniform(-0.2, 0.2, (50, 2)):
        n = terrain.normal(x, y).reshape(3)
        d.qpos[:3] = np.array([x, y, float(terrain.height(x, y))]) + 0.019 * n
        d.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        mujoco.mj_forward(m, d)
        for i in range(d.ncon):
            nm = np.array(d.contact[i].frame[:3])
            nm = nm if nm[2] > 0 else -nm
            errors.append(math.degrees(math.acos(min(1.0, float(nm @ n)))))
    assert len(errors) > 50
    assert np.median(errors) > 5.0 and max(errors) > 10.0, (np.median(errors), max(errors))
