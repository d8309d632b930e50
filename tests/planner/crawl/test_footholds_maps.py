"""Foothold search on maps: staircase and stepping-stone height maps at 4 cm cells (built here),
holes of unknown ground, trenches, a terrain's foothold penalty and a planar leg's line.

The truth is the construction of each map (where the rims, stones and holes are), not the
search's own numbers."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from frame_checks import check_frames

import robots
from planner.crawl import CrawlPlanner
from planner.crawl.footholds import search_footholds
from planner.crawl.kinematics import CrawlKinematics, StepReach
from planner.terrain import Terrain, terrain_from_spec
from planner.terrain.analytic import Flat

HEADING = np.array([1.0, 0.0])
RES = 0.04  #: m, map cells
RISE = 0.10  #: m, staircase step height
TREADS = (0.20, 0.12, 0.16, 0.10, 0.20)  #: m
STAIRS_START = 0.40
FOOT = 0.016  #: m, foot radius
LEG = 0.32  #: m, leg length (solo12's)
EDGE_CLEAR = FOOT + 0.012  #: the search's default edge radius


NEEDS_MAP_EDGES = pytest.mark.skipif(
    not hasattr(Terrain, "known"),
    reason="needs the height maps that recognise one-cell jumps (the terrain branch)",
)


def _always(p, n):
    return True


def _grid() -> tuple[np.ndarray, np.ndarray]:
    return -0.6 + RES * np.arange(75), -0.8 + RES * np.arange(41)


def _save(path, heights: np.ndarray) -> None:
    xs, ys = _grid()
    np.savez(path, heights=heights, resolution=RES, origin=[xs[0], ys[0]])


def staircase(path, treads=TREADS, rise=RISE, start=STAIRS_START) -> np.ndarray:
    """A staircase map (.npz) rising ``rise`` at each rim (treads rounded to whole cells);
    returns the rims' x (m): half-way between the last node of a tread and the first of the
    next, where the map's heights jump."""
    xs, ys = _grid()
    cells = np.rint((start + np.concatenate(([0.0], np.cumsum(treads))) - xs[0]) / RES)
    k = np.searchsorted(cells, np.arange(len(xs)), side="right")
    _save(path, np.tile(rise * k, (len(ys), 1)))
    return xs[0] + (cells - 0.5) * RES


def stones(path, size=4, gap=2, start=0.40, depth=0.30) -> tuple[float, float, float, float]:
    """Square stones of ``size`` cells on a grid of pitch ``size + gap`` cells beyond
    ``start``, the gaps ``depth`` deep, solid ground before ``start``. Returns (pitch, side,
    rim x, rim y) in metres: stone (i, j) spans x in rim x + i pitch + [0, side] and y in
    rim y + j pitch + [0, side], its rims half a cell beyond its outer nodes."""
    xs, ys = _grid()
    i0 = int(np.rint((start - xs[0]) / RES))
    j0 = int(np.rint(-ys[0] / RES)) - size // 2  # a row of stones about y = 0
    ix, iy = np.meshgrid(np.arange(len(xs)), np.arange(len(ys)))
    on = ((ix - i0) % (size + gap) < size) & ((iy - j0) % (size + gap) < size)
    _save(path, np.where((ix < i0) | on, 0.0, -depth))
    return (size + gap) * RES, size * RES, xs[0] + (i0 - 0.5) * RES, ys[0] + (j0 - 0.5) * RES


def _tread_of(x: float, rims: np.ndarray) -> int:
    return int(np.searchsorted(rims, x, side="right"))


def _on_stone_clear(p: np.ndarray, pitch: float, side: float, rim0: float, ys0: float) -> bool:
    """The disc of ``EDGE_CLEAR`` around ``p`` lies on one stone (the construction's rims)."""
    u = (p[0] - rim0) % pitch
    v = (p[1] - ys0) % pitch
    return bool(
        EDGE_CLEAR - 1e-9 <= u <= side - EDGE_CLEAR + 1e-9
        and EDGE_CLEAR - 1e-9 <= v <= side - EDGE_CLEAR + 1e-9
    )


def test_staircase_candidates_lie_on_treads_away_from_the_rims(tmp_path):
    rims = staircase(tmp_path / "stairs.npz")
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'stairs.npz'}")
    found = 0
    for x in np.arange(0.30, 1.20, 0.03):
        res = search_footholds(t, np.array([x, 0.0]), HEADING, FOOT, LEG, _always)
        for c in res.candidates:
            # Off every rim by the edge radius, at the height of the tread it is on.
            assert np.min(np.abs(rims - c.position[0])) >= EDGE_CLEAR - 1e-9, (x, c.position)
            assert abs(c.position[2] - RISE * _tread_of(c.position[0], rims)) < 0.01
        found += bool(res.candidates)
        # A one-cell jump is an edge with flat ground on both sides, never a slope.
        assert res.rejected["steep"] <= 0.05 * res.considered, res.describe_rejections()
    assert found >= 20


@NEEDS_MAP_EDGES
def test_every_staircase_tread_gets_footholds_at_its_middle(tmp_path):
    """With the map's jumps read as edges, each tread (10 to 20 cm) holds footholds near its
    middle, at its own height; the risers are rejected as edges."""
    rims = staircase(tmp_path / "stairs.npz")
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'stairs.npz'}")
    for k, (a, b) in enumerate(itertools.pairwise(rims)):
        res = search_footholds(t, np.array([(a + b) / 2, 0.0]), HEADING, FOOT, LEG, _always)
        assert res.candidates, res.describe_rejections()
        best = res.candidates[0].position
        assert a + EDGE_CLEAR <= best[0] <= b - EDGE_CLEAR
        assert abs(best[2] - RISE * (k + 1)) < 1e-6
        assert res.rejected["edge"] > 0 and res.rejected["steep"] == 0


@NEEDS_MAP_EDGES
def test_stepping_stones_candidates_are_on_stones_and_gaps_are_named(tmp_path):
    pitch, side, rim0, ys0 = stones(tmp_path / "stones.npz")
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'stones.npz'}")
    named = 0
    for x in np.arange(0.45, 1.30, 0.05):
        for y in (-0.12, 0.0, 0.12):
            res = search_footholds(t, np.array([x, y]), HEADING, FOOT, LEG, _always)
            named += res.rejected["gap"] > 0 and "in a gap" in res.describe_rejections()
            for c in res.candidates:
                if c.position[0] < rim0 - EDGE_CLEAR:
                    continue  # the solid ground before the field
                assert _on_stone_clear(c.position, pitch, side, rim0, ys0), (x, y, c.position)
                assert abs(c.position[2]) < 0.01
    assert named > 10


def test_a_trench_is_named_a_gap():
    t = terrain_from_spec("gaps:width=0.30,spacing=1.0,start=0.4,count=1,depth=0.5")
    res = search_footholds(t, np.array([0.55, 0.0]), HEADING, FOOT, LEG, _always)
    assert res.rejected["gap"] > 0 and "in a gap" in res.describe_rejections()
    for c in res.candidates:
        assert not 0.4 - EDGE_CLEAR < c.position[0] < 0.7 + EDGE_CLEAR


class _Holed(Flat):
    """Flat ground with a disc of unknown ground (NaN heights), as a measured map has."""

    def _height(self, x, y):
        return np.where(np.hypot(x - 0.3, y) < 0.05, np.nan, 0.0 * x)

    def _gradient(self, x, y):
        nan = np.where(np.hypot(x - 0.3, y) < 0.05, np.nan, 0.0 * x)
        return nan, nan


def test_unknown_ground_is_never_stepped_on_nor_next_to():
    t = _Holed({})
    res = search_footholds(t, np.array([0.3, 0.0]), HEADING, FOOT, LEG, _always)
    assert res.rejected["unknown"] > 0 and "on unknown ground" in res.describe_rejections()
    assert res.candidates
    for c in res.candidates:
        assert np.hypot(c.position[0] - 0.3, c.position[1]) >= 0.05 + FOOT - 0.01
        assert np.all(np.isfinite(c.position))


class _Penalised(Flat):
    """Flat ground whose map penalises y > 0 and forbids x > 0.5 (infinite penalty)."""

    def foothold_penalty(self, x, y):
        return np.where(np.asarray(x) > 0.5, np.inf, np.where(np.asarray(y) > 0, 5.0, 0.0))


def test_the_terrain_penalty_ranks_and_forbids():
    t = _Penalised({})
    res = search_footholds(t, np.array([0.45, 0.0]), HEADING, FOOT, LEG, _always)
    assert res.candidates
    for c in res.candidates:
        assert c.position[0] <= 0.5 and c.position[1] <= 0.0
    assert res.rejected["unknown"] > 0


def test_a_planar_leg_gets_footholds_on_its_plane_only():
    """solo8's sagittal leg: the candidates' sphere centres lie on the leg's plane (its
    joints' common axis through the foot), on slopes and rough ground too."""
    robot = robots.load("solo8")
    kin = CrawlKinematics(robot)
    q = robot.q_standing
    for spec in ("flat", "slope:angle=10", "rough:seed=3,amplitude=0.03"):
        t = terrain_from_spec(spec)
        reach = kin.step_reach("LF", q, q[:3] + np.array([0.03, 0, 0]), np.eye(3))
        assert isinstance(reach, StepReach) and reach.plane is not None
        res = search_footholds(t, np.array([0.25, 0.15]), HEADING, FOOT, LEG, reach)
        assert res.candidates, (spec, res.describe_rejections())
        axis = np.asarray(robot.chains["LF"].axes[0])  # base frame = world at q_standing
        foot0 = kin.centres(q, ("LF",))["LF"]
        for c in res.candidates:
            centre = c.position + kin.radius["LF"] * c.normal
            assert abs(axis @ (centre - foot0)) < 1e-6
            assert abs(c.position[2] - float(t.height(*c.position[:2]))) < 1e-12


@pytest.mark.parametrize("kind", ["analytic", pytest.param("map", marks=NEEDS_MAP_EDGES)])
def test_a_longer_or_shorter_step_lands_on_a_stone(tmp_path, kind):
    """The nominal point in a gap: the search lengthens or shortens the step onto a stone."""
    size, gap = 0.16, 0.08
    if kind == "map":
        _, _, rim0, _ = stones(tmp_path / "stones.npz", size=4, gap=2)
        t = terrain_from_spec(f"heightmap:path={tmp_path / 'stones.npz'}")
    else:  # stone (i, j) spans x in start + [i p + gap, i p + gap + size]
        rim0 = 0.40
        t = terrain_from_spec(f"stones:size={size},gap={gap},start={rim0 - gap},depth=0.3")
    gap_x = rim0 + size + 0.5 * gap  # the middle of the first gap
    res = search_footholds(t, np.array([gap_x, 0.0]), HEADING, FOOT, LEG, _always)
    assert res.candidates, res.describe_rejections()
    best = res.candidates[0].position
    assert abs(best[0] - gap_x) >= 0.5 * gap + EDGE_CLEAR - 1e-9
    assert abs(best[2]) < 1e-6
    assert res.rejected["gap"] > 0


@NEEDS_MAP_EDGES
@pytest.mark.parametrize(
    "robot_name",
    ["solo12", "a1"],
)
def test_plans_cross_a_stepping_stone_map(tmp_path, robot_name):
    stones(tmp_path / "stones.npz")
    robot = robots.load(robot_name)
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'stones.npz'}")
    plan = CrawlPlanner(robot, t).plan([0.0, 0.0], [0.8, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, t, every=3)
    assert report.ok, report.violations[:5]
    on_field = [s.foothold for s in plan.steps if s.foothold[0] > 0.45]
    assert on_field and all(abs(p[2]) < 0.01 for p in on_field)  # on stones, not in gaps


@NEEDS_MAP_EDGES
def test_the_goal_stance_on_stones_keeps_the_feet_centred(tmp_path):
    """a1 (feet 0.26 m apart across) at x = 0.8 on the stone map (pitch 0.24 m): its nominal
    goal feet fall in gaps or on rims; the goal stance puts each foot on a stone clear of its
    rims (the construction's) and balances the offsets: by hand, a left foot 4.1 cm out and
    a right one 8.1 cm out (other stone rows) leave the centre 2 cm off, where each foot's
    nearest spot alone (both pushed +y) leaves it 5 cm off."""
    from planner.crawl.route import Route

    pitch, side, rim0, ys0 = stones(tmp_path / "stones.npz")
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'stones.npz'}")
    planner = CrawlPlanner(robots.load("a1"), t)
    route = Route.from_poses([[0.0, 0.0, 0.0], [0.8, 0.0, 0.0]], planner.turn_radius)
    nominal = planner.nominal.feet_for_pose(route.goal, t)
    feet = planner.route_targets.goal_feet(route)
    for leg, p in feet.items():
        assert _on_stone_clear(np.array([p[0], p[1], 0.0]), pitch, side, rim0, ys0), (leg, p)
    centre = np.mean([feet[leg] - nominal[leg] for leg in feet], axis=0)
    assert np.linalg.norm(centre) <= 0.03, centre
    # On flat ground the goal stance is the nominal one.
    flat = CrawlPlanner(robots.load("a1"), Flat({}))
    nominal = flat.nominal.feet_for_pose(route.goal, flat.terrain)
    got = flat.route_targets.goal_feet(route)
    assert all(np.array_equal(got[leg], nominal[leg]) for leg in nominal)


@NEEDS_MAP_EDGES
@pytest.mark.parametrize(
    "robot_name",
    [
        pytest.param(
            "solo12",
            marks=pytest.mark.xfail(
                strict=True,
                reason="with the rim-shaped swing, the rim lift, the backtracking, the tread "
                "targets (a foot below a 0.2 L riser aims at the tread above, at most 1.5 strides: "
                "targets.tread_along) and the stance-leg pose retry (step.solve_step): step 28 "
                "(18 s CPU), the front feet on tread 4 (x=0.94), LH on tread 1 (x=0.49), RH still "
                "on the ground at x=0.26 since step 12: its tread-1 target is out of reach at step "
                "14 (x=0.42: 170 spots, 100 on an edge, 70 unreachable, the hip at x=0.16 behind "
                "the foot, LH at x=0.10 holding the body back); at step 18 RH could step onto "
                "tread 1 (x=0.45) but LH goes first (both lag 1.5 strides, the tread cap: the "
                "crawl order breaks the tie), and RH first leaves LH on the ground (x=0.22) "
                "instead, stuck at step 28 too; from step 19 on the pose QP misses RH's step by a "
                "hair (CoM 0-5 mm short of the margin, 1.7 mm of reach, 0.000-0.004 rad), and a "
                "target nearer the rim (x=0.415-0.43) by 0.003-0.012 rad of swing joint range; "
                "LF, RF: no foothold on tread 5 (edges). Tried and dropped: a left-behind leg "
                "first (stuck at step 28), a one-stride target short of the riser when the tread "
                "fails (step 22: LH 5.7 cm before the riser, its shin 1.5-8 mm into the first rim "
                "in RH's body shift, not cleared by the pose retries)",
            ),
        ),
        # a1 reaches the top (frame-checked, every foothold on a tread) with the stance-leg pose
        # retry (step.solve_step) and the touchdown refusal, deeper clear foothold search and
        # left-behind leg choice; it stopped at step 30 (RH's shift put the LH calf 0.3 mm into
        # the tread-3 rim; LF's swing met the tread-4 rim)
        "a1",
    ],
)
def test_plans_climb_a_staircase_map(tmp_path, robot_name):
    """The staircase map (10 cm rises, 10 to 20 cm treads, 4 cm cells) climbed to its top."""
    rims = staircase(tmp_path / "stairs.npz")
    robot = robots.load(robot_name)
    t = terrain_from_spec(f"heightmap:path={tmp_path / 'stairs.npz'}")
    plan = CrawlPlanner(robot, t).plan([0.0, 0.0], [1.0, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, t, every=3)
    assert report.ok, report.violations[:5]
    for s in plan.steps:  # on a tread, at its height, off its rims
        x = s.foothold[0]
        assert np.min(np.abs(rims - x)) >= FOOT, s.foothold
        assert abs(s.foothold[2] - RISE * _tread_of(x, rims)) < 0.01, s.foothold


def _gap_distance(p: np.ndarray, heights: np.ndarray) -> np.ndarray:
    """Horizontal distance (m) from each point (n, 2) to the nearest gap cell's square (cells
    below -0.1 m in the map array ``heights`` of ``_grid``), 0 inside one."""
    xs, ys = _grid()
    ii, jj = np.nonzero(heights < -0.1)
    cx, cy = xs[jj], ys[ii]
    dx = np.maximum(np.abs(p[:, 0:1] - cx[None, :]) - RES / 2, 0.0)
    dy = np.maximum(np.abs(p[:, 1:2] - cy[None, :]) - RES / 2, 0.0)
    return np.min(np.hypot(dx, dy), axis=1)


@NEEDS_MAP_EDGES
def test_one_cell_gaps_leave_the_stone_tops_flat_and_steppable(tmp_path):
    """16 cm stones with one-cell (4 cm) gaps, 30 cm deep (solo12's scaled issue-12 map): each
    rim of a one-cell gap is a jump with flat ground on its outer side (the ground coming
    back up beyond the gap is no slope), so the stone tops are flat up to their rims and
    every spot whose foot disc clears the gap cells by the edge radius (measured on the map
    array) is a foothold; no candidate's foot disc reaches a gap cell. Before the fix the
    interpolation smeared each gap over two cells either side (+21 mm bumps, -68 mm at 1 cm
    from the rim, only a 4 cm band of a stone flat), and every spot near (0.50, 0.17) was
    in a gap or on an edge."""
    path = tmp_path / "stones1.npz"
    stones(path, size=4, gap=1)
    heights = np.load(path)["heights"]
    t = terrain_from_spec(f"heightmap:path={path}")
    # Spots on a 1 cm lattice over the field (stones from x = 0.40, pitch 0.20 m).
    gx, gy = np.meshgrid(np.arange(0.42, 1.20, 0.01), np.arange(-0.30, 0.30, 0.01))
    p = np.column_stack((gx.ravel(), gy.ravel()))
    d = _gap_distance(p, heights)
    clear = d >= EDGE_CLEAR + 1e-9
    assert clear.sum() > 400  # a few hundred interior spots: 8 cm squares on 16 cm stones
    h, n = t.surface(p[clear, 0], p[clear, 1])
    np.testing.assert_allclose(h, 0.0, atol=1e-12)  # flat stone tops, exactly
    np.testing.assert_allclose(np.asarray(n)[:, 2], 1.0, atol=1e-12)
    one = {"search_radius": 0.0}
    from planner.crawl.footholds import FootholdOptions

    for q in p[clear][::7]:
        res = search_footholds(t, q, HEADING, FOOT, LEG, _always, FootholdOptions(**one))
        assert res.candidates, (q, res.describe_rejections())
    # The gap cells' floors are named gaps, and no candidate of a full search stands over one.
    floor = p[d == 0.0]
    for q in floor[::11]:
        res = search_footholds(t, q, HEADING, FOOT, LEG, _always, FootholdOptions(**one))
        assert not res.candidates and res.rejected["gap"] + res.rejected["edge"] == 1, q
    for x, y in itertools.product(np.arange(0.45, 1.10, 0.07), (-0.17, 0.0, 0.17)):
        res = search_footholds(t, np.array([x, y]), HEADING, FOOT, LEG, _always)
        assert res.candidates, ((x, y), res.describe_rejections())
        c = np.array([fh.position[:2] for fh in res.candidates])
        assert np.all(_gap_distance(c, heights) >= EDGE_CLEAR - 1e-9), (x, y)
        assert all(abs(fh.position[2]) < 1e-9 for fh in res.candidates)


@NEEDS_MAP_EDGES
def test_solo12_crosses_one_cell_gap_stones(tmp_path):
    """solo12 over 16 cm stones with one-cell gaps (the map of the failed issue-12 walk:
    before the fix, stuck at step 21 with every hind-foot spot in a gap or on an edge):
    reached, frame-checked, every foothold on a stone, its foot disc clear of the gap cells
    (the map array's)."""
    path = tmp_path / "stones1.npz"
    stones(path, size=4, gap=1)
    heights = np.load(path)["heights"]
    robot = robots.load("solo12")
    t = terrain_from_spec(f"heightmap:path={path}")
    plan = CrawlPlanner(robot, t).plan([0.0, 0.0], [0.8, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, t, every=3)
    assert report.ok, report.violations[:5]
    feet = np.array([s.foothold for s in plan.steps])
    assert np.all(np.abs(feet[:, 2]) < 1e-9)
    assert np.all(_gap_distance(feet[:, :2], heights) >= FOOT)


@NEEDS_MAP_EDGES
def test_the_goal_stance_keeps_feet_out_of_wide_gaps(tmp_path):
    """anymal's goal stance at x = 1.2 on 24 cm stones with 12 cm (three-cell) gaps: its
    nominal goal feet (y = +-0.20) fall in the y gaps; each goal foot must stand on a stone,
    its foot disc clear of the gap cells (the map array's) by the edge radius, the feet's
    centre within half a stride of the nominal centre. Before the fix the goal stance's
    one-spot test used a 1 m lattice step, so its gap test looked 0.58-1 m away only and the
    right feet stayed on a gap floor 30 cm down, their centre then 0.136 m from the goal's."""
    from planner.crawl.route import Route

    path = tmp_path / "stones3.npz"
    stones(path, size=6, gap=3, start=0.48)
    heights = np.load(path)["heights"]
    t = terrain_from_spec(f"heightmap:path={path}")
    planner = CrawlPlanner(robots.load("anymal"), t)
    route = Route.from_poses([[0.0, 0.0, 0.0], [1.2, 0.0, 0.0]], planner.turn_radius)
    nominal = planner.nominal.feet_for_pose(route.goal, t)
    nom = np.array(list(nominal.values()))
    assert np.sum(_gap_distance(nom, heights) == 0.0) >= 2  # the case: nominal feet in gaps
    feet = planner.route_targets.goal_feet(route)
    got = np.array([feet[leg] for leg in nominal])
    edge_r = planner.nominal.kin.radius["LF"] + 0.012
    assert np.all(_gap_distance(got, heights) >= edge_r - 1e-9), got
    assert np.all(np.abs(t.height(got[:, 0], got[:, 1])) < 1e-9)
    assert np.linalg.norm(got.mean(axis=0) - nom.mean(axis=0)) <= 0.5 * planner.stride
