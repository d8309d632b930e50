"""The crawl step's checks on their faster paths against independent recomputations: the stance
feet of a collision check placed from their joints (``LegCollisions``) against Pinocchio's frame
placements, the region cache's identity look-up against fresh regions (no stale answer when
contacts die and new ones take their ids), and the small-set convex hull against qhull."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

import robots
from planner.crawl.collisions import LegCollisions
from planner.crawl.regions import RegionCache
from planner.terrain import terrain_from_spec
from robots import LEGS
from stability import Contact
from stability.geometry import convex_hull


@pytest.mark.parametrize("name", ["solo12", "anymal", "a1", "go2"])
def test_stance_feet_from_their_joints_are_pinocchios_frames(name: str) -> None:
    """The foot sphere centres the check measures the lower shins from (placed from the joint
    their frame hangs on) are Pinocchio's ``oMf`` placements of the foot frames, to rounding."""
    robot = robots.load(name)
    lc = LegCollisions(robot, terrain_from_spec("flat"))
    data = robot.model.createData()
    rng = np.random.default_rng(5)
    lower, upper = robot.joint_limits
    qs = []
    for _ in range(6):
        q = robot.q_standing.copy()
        q[:3] += rng.normal(0.0, 0.05, 3)
        quat = np.array([0.0, 0.0, 0.0, 1.0]) + rng.normal(0.0, 0.1, 4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = np.clip(q[7:] + rng.normal(0.0, 0.3, len(q) - 7), lower, upper)
        qs.append(q)
    for legs in (frozenset(LEGS), frozenset(("LF",)), frozenset(("RH",))):
        sel = lc._selection(legs, base=len(legs) == 4)
        _, feet = lc._spheres_and_feet(qs, sel, set(legs))
        assert set(feet) == set(legs)
        for k, q in enumerate(qs):
            pin.forwardKinematics(robot.model, data, q)
            for leg in legs:
                fid = robot.foot_frame_ids[leg]
                pin.updateFramePlacement(robot.model, data, fid)
                mf = data.oMf[fid]
                want = mf.rotation @ robot.foot_offset[leg] + mf.translation
                assert np.allclose(feet[leg][k], want, rtol=0.0, atol=1e-12)


def _stance(rng: np.random.Generator) -> list[Contact]:
    xy = np.array([[0.2, 0.15], [-0.2, 0.15], [-0.2, -0.15]]) + rng.normal(0.0, 0.02, (3, 2))
    return [
        Contact([x, y, 0.01 * rng.normal()], [0.0, 0.0, 1.0], 0.8, name)
        for (x, y), name in zip(xy, ("LF", "LH", "RH"), strict=True)
    ]


def test_region_cache_answers_as_a_fresh_cache_for_new_contacts_on_old_ids() -> None:
    """Stances asked again by the same objects, by equal copies, and new stances created while
    the old contacts are dropped (CPython reuses freed objects' ids): every answer is the region
    a fresh cache computes, and the support triangle's vertices are qhull's."""
    cache = RegionCache("auto", 0.02, 16, 1e-3, 5.0)
    rng = np.random.default_rng(11)
    for _ in range(40):
        contacts = _stance(rng)
        got = cache.region(contacts)
        assert cache.region(contacts) is got  # the same objects: the cached summary
        copies = [Contact(c.position.copy(), c.normal.copy(), c.mu, c.name) for c in contacts]
        assert cache.region(copies) is got  # equal values: the same entry
        fresh = RegionCache("auto", 0.02, 16, 1e-3, 5.0).region(contacts)
        assert np.array_equal(got.region.vertices, fresh.region.vertices)
        assert got.radius == fresh.radius and np.array_equal(got.centre, fresh.centre)
        pts = np.array([c.position[:2] for c in contacts])
        hull = pts[ConvexHull(pts).vertices]
        assert {tuple(p) for p in got.region.vertices.tolist()} == {tuple(p) for p in hull.tolist()}
        del contacts, copies, got, fresh  # freed at once: their ids are free for reuse


@pytest.mark.parametrize("n", [3, 4, 6, 9, 15])
def test_small_hulls_are_qhulls_counter_clockwise(n: int) -> None:
    """The plain-float path of ``convex_hull`` (fewer than 16 points) against qhull: the same
    vertex set, counter-clockwise, on random sets with repeated and grid-aligned points."""
    rng = np.random.default_rng(n)
    for trial in range(200):
        pts = rng.normal(size=(n, 2))
        if trial % 3 == 1:
            pts = np.round(pts, 1)  # ties in x and y, repeated points
        if trial % 3 == 2:
            pts[-1] = pts[0]
        got = convex_hull(pts)
        try:
            want = pts[ConvexHull(pts).vertices]
        except Exception:  # qhull refuses collinear sets
            continue
        assert {tuple(p) for p in got.tolist()} == {tuple(p) for p in want.tolist()}
        x, y = got[:, 0], got[:, 1]
        assert float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) > 0.0


def test_the_look_ahead_rule_does_not_depend_on_the_landed_foot() -> None:
    """``_rerank`` builds the step after's leg-choice rule once for all its candidates: the rule
    ``leg_choice_for`` gives for the state after each candidate foothold (landed feet moved by
    up to 10 cm, on a turning route) is that one, and each candidate's look-ahead radius is the
    one computed with its own rule."""
    from planner.crawl import CrawlOptions, CrawlPlanner

    planner = CrawlPlanner(robots.load("solo12"), terrain_from_spec("flat"), CrawlOptions())
    state = planner.initial_state([0.0, 0.0], [0.6, 0.4, 60.0])
    rng = np.random.default_rng(2)
    for _ in range(4):
        step = planner.next_step(state)
        assert step is not None
        after = planner._ensure_route(dataclasses.replace(state, step_index=state.step_index + 1))
        shared = planner.leg_choice_for(after)
        for _ in range(5):
            moved = Contact(step.foothold + np.r_[rng.uniform(-0.1, 0.1, 2), 0.0], step.normal,
                            step.mu, name=step.leg)  # fmt: skip
            contacts = dict(state.contacts)
            contacts[step.leg] = moved
            own = planner._ensure_route(
                dataclasses.replace(state, contacts=contacts, step_index=state.step_index + 1)
            )
            assert planner.leg_choice_for(own) == shared
            assert planner.future_radius(state, step.leg, moved, shared) == planner.future_radius(
                state, step.leg, moved
            )
        state = planner.apply(state, step)
