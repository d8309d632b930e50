"""Crawl plans over the terrain suite, every frame checked independently (frame_checks.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from frame_checks import assert_no_collisions, check_frames
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from planner.crawl import CrawlOptions, CrawlPlanner, PlanningFailure
from planner.plan import Plan, Step
from planner.terrain import terrain_from_spec
from stability import Contact
from stability.errors import InputError
from stability.geometry import convex_hull, signed_distance

ROBOTS = ("solo12", "anymal", "a1")
RISE = {"solo12": 0.04, "anymal": 0.08, "a1": 0.05}  #: stair rise (m) per robot size
STONE = {"solo12": (0.15, 0.05), "anymal": (0.25, 0.07), "a1": (0.18, 0.05)}  #: size, gap
#: where stairs and stones begin (m): beyond the standing robot's front feet
START = {"solo12": 0.3, "anymal": 0.5, "a1": 0.35}


def suite(robot: str) -> dict[str, str]:
    size, gap = STONE[robot]
    return {
        "flat": "flat",
        "up10": "slope:angle=10",
        "down10": "slope:angle=10,direction=180",
        "up20": "slope:angle=20",
        "down20": "slope:angle=20,direction=180",
        "stairs": f"stairs:rise={RISE[robot]},run=0.3,start={START[robot]}",
        "stairs-down": f"stairs:rise={-RISE[robot]},run=0.3,start={START[robot]}",
        "stones": f"stones:size={size},gap={gap},start={START[robot]}",
        "rough3": "rough:seed=1,amplitude=0.03,flat=0.3",
        "rough6": "rough:seed=2,amplitude=0.06,flat=0.3",
        # a slippery band on a slope: there the cones do not hold the vertical force
        "lowmu": "slope:angle=12,mu=0.8,patch=0.15,-1,0.4,1,0.18",
    }


CASES = [(r, name) for r in ROBOTS for name in suite(r)]
#: where the legs meet edges: every 4th frame checked against the URDF's collision geometry
EDGY = ("stairs", "stairs-down", "stones")


@pytest.mark.parametrize(("robot_name", "terrain_name"), CASES, ids=[f"{r}-{t}" for r, t in CASES])
def test_suite_plans_reach_the_goal_and_every_frame_holds(robot_name, terrain_name):
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(suite(robot_name)[terrain_name])
    planner = CrawlPlanner(robot, terrain)
    plan = planner.plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    assert len(plan.steps) >= 8
    legs = {s.leg for s in plan.steps}
    assert legs == {"LF", "RF", "LH", "RH"}
    report = check_frames(plan, robot, terrain, every=2)
    assert report.ok, report.violations[:5]
    assert report.min_margin >= plan.margin - 1e-9
    if terrain_name in EDGY:  # leg collisions are checked by default: no shin on an edge
        assert_no_collisions(robot, terrain, plan, every=4)
    # The plan survives its JSON round trip with the robot's nq.
    back = Plan.from_dict(json.loads(plan.to_json()), nq=robot.nq)
    assert len(back.frames) == len(plan.frames)


def test_impossible_trench_fails_with_a_reason_and_a_valid_partial_plan():
    robot = robots.load("solo12")
    terrain = terrain_from_spec("gaps:width=0.45,spacing=1.0,start=0.35,count=1,depth=0.5")
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [1.0, 0.0])
    assert plan.status == "failed"
    assert plan.reason and "no foothold" in plan.reason
    assert "in a gap" in plan.reason  # the trench is named as a gap
    assert plan.frames and plan.steps  # it walked up to the trench
    report = check_frames(plan, robot, terrain, every=3)
    assert report.ok, report.violations[:5]
    # A short reason (the step, the leg, the closest constraint); every attempt in extra.
    assert len(plan.reason) < 300, plan.reason
    failures = plan.extra["failures"]
    assert len(failures) >= 2
    step = len(plan.steps) + 1
    assert plan.reason.startswith(f"step {step}, ")
    for f in failures:
        assert f["step"] == step and f["leg"] in robots.LEGS and f["constraint"] and f["text"]
    # every leg the reason names was tried, and the reason names every leg that was tried
    named = {leg for leg in robots.LEGS if f"{leg}:" in plan.reason}
    assert named == {f["leg"] for f in failures}
    back = Plan.from_dict(json.loads(plan.to_json()), nq=robot.nq)
    assert back.extra["failures"] == failures


#: a stair edge under the nominal front feet; stones under the whole standing robot
#: (robot, terrain, goal x, whether a nominal start foot is on an edge)
STANDING = [
    ("solo12", "stairs:start=0.2", 0.5, True),
    ("a1", "stones:size=0.18,gap=0.05,start=-0.5", 0.4, True),
    ("solo12", "stones:size=0.15,gap=0.05,start=-0.5", 0.4, False),
]


@pytest.mark.parametrize(
    ("robot_name", "spec", "goal_x", "moves"),
    STANDING,
    ids=["solo12-stairs", "a1-stones", "solo12-stones"],
)
def test_standing_on_stairs_or_stones_the_start_feet_move_and_the_walk_reaches(
    robot_name, spec, goal_x, moves
):
    robot = robots.load(robot_name)
    terrain = terrain_from_spec(spec)
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [goal_x, 0.0])
    assert plan.status == "reached", plan.reason
    assert bool(plan.extra.get("start_moved")) == moves
    report = check_frames(plan, robot, terrain, every=2)
    assert report.ok, report.violations[:5]
    assert_no_collisions(robot, terrain, plan, every=4)
    # The start feet stand off every edge by more than the foot's radius (the terrain's own
    # distance to its height jumps).
    for c in plan.frames[0].contacts:
        edge = float(terrain.edge_distance(c.position[0], c.position[1]))
        assert edge > robot.foot_radius[c.leg], (c.leg, edge)


def test_slope_steeper_than_friction_fails_at_the_start():
    robot = robots.load("a1")
    terrain = terrain_from_spec("slope:angle=20,mu=0.3")  # tan 20 deg = 0.36 > 0.3: it slides
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.5, 0.0])
    assert plan.status == "failed" and plan.reason.startswith("start:")
    assert not plan.steps


def test_next_step_interface_and_the_classic_order_on_flat_ground():
    robot = robots.load("solo12")
    terrain = terrain_from_spec("flat")
    planner = CrawlPlanner(robot, terrain, CrawlOptions(margin=0.02))
    state = planner.initial_state([0.0, 0.0], [1.0, 0.0])
    order = []
    for _ in range(4):
        step = planner.next_step(state)
        assert isinstance(step, Step)
        assert step.region is not None and step.lift_off_margin >= 0.02 - 1e-9
        assert step.min_swing_margin >= 0.02 - 1e-9
        assert step.swing_feet is not None and len(step.swing_q) == len(step.swing_feet)
        # the swing is checked at every sample, frames included
        assert np.all(step.swing_margins >= 0.02 - 1e-9)
        order.append(step.leg)
        state = planner.apply(state, step)
    # Symmetric flat ground: the margins tie, so the default crawl order decides.
    assert order == ["LH", "LF", "RH", "RF"]


def test_margin_option_and_defaults_scale_with_the_robot():
    small = CrawlPlanner(robots.load("solo12"), terrain_from_spec("flat"))
    big = CrawlPlanner(robots.load("anymal"), terrain_from_spec("flat"))
    assert 0.01 < small.margin < big.margin < 0.06
    custom = CrawlPlanner(
        robots.load("solo12"), terrain_from_spec("flat"), CrawlOptions(margin=0.03)
    )
    assert custom.margin == 0.03
    with pytest.raises(ValueError, match=r"options\.margin"):
        CrawlPlanner(robots.load("solo12"), terrain_from_spec("flat"), CrawlOptions(margin=-1))
    with pytest.raises(ValueError, match=r"options\.region_method"):
        CrawlPlanner(
            robots.load("solo12"), terrain_from_spec("flat"), CrawlOptions(region_method="x")
        )


def test_a_margin_too_large_for_the_robot_is_an_answer():
    robot = robots.load("solo12")
    planner = CrawlPlanner(robot, terrain_from_spec("flat"), CrawlOptions(margin=0.2))
    plan = planner.plan([0, 0], [0.3, 0])
    assert plan.status == "failed" and "margin" in plan.reason
    with pytest.raises(PlanningFailure):
        planner.initial_state([0, 0], [0.3, 0])


def test_bad_goal_is_a_value_error():
    planner = CrawlPlanner(robots.load("solo12"), terrain_from_spec("flat"))
    with pytest.raises(ValueError, match="goal"):
        planner.plan([0, 0], [np.nan, 0])


@settings(max_examples=4, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    amplitude=st.floats(0.0, 0.06),
    goal_y=st.floats(-0.15, 0.15),
)
def test_random_rough_walks_are_valid_whatever_the_outcome(seed, amplitude, goal_y):
    robot = robots.load("solo12")
    terrain = terrain_from_spec(f"rough:seed={seed},amplitude={amplitude:.4f},flat=0.3")
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.3, goal_y])
    assert plan.status == "reached" or plan.reason  # a failure says why
    report = check_frames(plan, robot, terrain, every=3)
    assert report.ok, report.violations[:5]


# --- hostile input (issue 11) and the step-by-step interface ---------------------------------


def _support_margin(points: np.ndarray, xy: np.ndarray) -> float:
    """Closed form: on level ground every contact's cone holds the vertical, so the feasible
    region of coplanar contacts is their support polygon; the margin of ``xy`` is its distance
    to the nearest edge (positive inside), from scipy's hull, not the planner's."""
    from scipy.spatial import ConvexHull

    hull = points[ConvexHull(points).vertices]  # counter-clockwise
    d = []
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        e = b - a
        n = np.array([-e[1], e[0]]) / np.linalg.norm(e)  # inward for a CCW polygon
        d.append(float((xy - a) @ n))
    return min(d)


def test_high_friction_flat_ground_walks_and_every_frame_holds():
    """mu=12 used to fail with '49 spots, 49 steep' (mu=11 walked)."""
    robot = robots.load("solo12")
    terrain = terrain_from_spec("flat:mu=12")
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.3, 0.0])
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, terrain, every=3)
    assert report.ok, report.violations[:5]


@pytest.mark.parametrize("mu", [1e3, 1e6])
def test_extreme_friction_walks_with_the_support_polygon_margin(mu):
    """Friction up to the terrain's maximum (1e6): the plan reaches the goal and every frame's
    CoM, recomputed by Pinocchio from q, keeps the margin in the support polygon of its stance
    (the exact region on level ground, closed form)."""
    robot = robots.load("solo12")
    terrain = terrain_from_spec(f"flat:mu={mu:g}")
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.3, 0.0])
    assert plan.status == "reached", plan.reason
    for fr in plan.frames:
        com = robot.com(np.asarray(fr.q))
        pts = np.array([c.position[:2] for c in fr.contacts])
        assert _support_margin(pts, com[:2]) >= plan.margin - 1e-6


@pytest.mark.parametrize(
    ("start", "goal", "field"),
    [
        ((1e300, 0.0), (0.3, 0.0), "start"),
        ((0.0, 0.0), (0.3, 2e4), "goal"),
        ((0.0, 0.0), ("0.3", 0.0), "goal"),
        ((True, 0.0), (0.3, 0.0), "start"),
    ],
)
def test_start_and_goal_outside_the_sane_range_are_refused(start, goal, field):
    planner = CrawlPlanner(robots.load("solo12"), terrain_from_spec("flat"))
    with pytest.raises(InputError, match=field):
        planner.plan(start, goal)


def test_next_step_returns_none_when_the_walk_is_done():
    """``next_step`` used to raise StopIteration at the goal; it returns None now, and the steps
    taken to get there equal the whole-walk plan's."""
    robot = robots.load("solo12")
    planner = CrawlPlanner(robot, terrain_from_spec("flat"))
    state = planner.initial_state([0.0, 0.0], [0.2, 0.0])
    legs = []
    for _ in range(60):
        step = planner.next_step(state)
        if step is None:
            break
        legs.append(step.leg)
        state = planner.apply(state, step)
    else:
        pytest.fail("next_step never said the walk was done")
    plan = CrawlPlanner(robot, terrain_from_spec("flat")).plan([0.0, 0.0], [0.2, 0.0])
    assert plan.status == "reached"
    assert legs == [s.leg for s in plan.steps]


class _Fixed:
    """A leg-choice rule for the test: a fixed preference, whatever the progress."""

    def __init__(self, stride, crawl_order):
        self.prefer = ("RF", "LH", "LF", "RH")

    def order(self, lags, radius):
        yield from sorted(lags, key=self.prefer.index)


def test_one_leg_choice_rule_drives_the_step_and_the_look_ahead(monkeypatch):
    """A rule registered in LEG_CHOICES decides the lift-off order of next_step and the leg the
    foothold look-ahead expects to lift next; the look-ahead radius equals the closed-form
    margin of that stance's support-triangle centroid (level ground)."""
    import planner.crawl.leg_choice as leg_choice

    monkeypatch.setitem(leg_choice.LEG_CHOICES, "fixed", _Fixed)
    robot = robots.load("solo12")
    planner = CrawlPlanner(robot, terrain_from_spec("flat"), CrawlOptions(leg_choice="fixed"))
    state = planner.initial_state([0.0, 0.0], [1.0, 0.0])
    step = planner.next_step(state)
    assert step is not None and step.leg == "RF"
    fh = Contact(step.foothold, step.normal, step.mu, name="RF")
    after = dict(state.contacts)
    after["RF"] = fh
    lags = planner.remaining_legs(planner.apply(state, step))
    nxt = next(leg for leg in _Fixed(0, ()).prefer if leg in lags)
    tri = np.array([after[x].position[:2] for x in robots.LEGS if x != nxt])
    expected = _support_margin(tri, tri.mean(axis=0))
    assert planner.future_radius(state, "RF", fh) == pytest.approx(expected, abs=1e-9)


def test_a_terrain_with_friction_beyond_the_spec_range_still_walks():
    """A Terrain of the caller's own with mu = 1e8 everywhere: the start used to 'stand on a
    surface too steep' (mu / sqrt(1 + mu^2) rounds to 1). The cones are narrowed to their upward
    part (a sub-cone: conservative); the walk keeps the margin in the support polygon, the
    exact region on level ground."""
    from planner.terrain import Flat

    class Sticky(Flat):
        def friction(self, x, y):
            return np.full(np.broadcast(np.asarray(x), np.asarray(y)).shape, 1e8)

    robot = robots.load("solo12")
    plan = CrawlPlanner(robot, Sticky({"z": 0.0})).plan([0.0, 0.0], [0.3, 0.0])
    assert plan.status == "reached", plan.reason
    for fr in plan.frames:
        com = robot.com(np.asarray(fr.q))
        pts = np.array([c.position[:2] for c in fr.contacts])
        assert _support_margin(pts, com[:2]) >= plan.margin - 1e-6
    assert all(c.mu == 1e8 for fr in plan.frames for c in fr.contacts)  # the terrain's truth


def test_the_hull_of_safe_sets_contains_each_of_them():
    # solo12-lowmu's last step and final stand: corners on x = 0.5753 whose x differ in the
    # last bit; the tolerant monotone chain dropped the corner (0.5753, 0.1496) and returned a
    # non-convex chain that cut the last step's safe set (the stand started without margin).
    # The planner takes the hull of its safe sets with stability.geometry.convex_hull.
    last = np.array(
        [
            [0.24512591306705503, 0.1496104732081454],
            [0.5752999999999999, -0.1275142167336476],
            [0.5752999999999999, 0.1496104732081454],
        ]
    )
    stand = np.array(
        [
            [0.23373368912135598, 0.1496104732081454],
            [0.24477570522828895, -0.14961047320814544],
            [0.5753, -0.14961047320814544],
            [0.5752999999999999, 0.1496104732081454],
        ]
    )
    hull = convex_hull(np.vstack((last, stand)))
    for part in (last, stand):
        assert signed_distance(hull, part).min() >= -1e-12
    com = np.array([0.38388662, 0.03481201])  # the CoM at the last touchdown
    assert signed_distance(hull, com[None])[0] >= signed_distance(last, com[None])[0] - 1e-12
