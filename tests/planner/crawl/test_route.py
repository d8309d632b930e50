"""Body routes: lengths with turning, interpolation, projection and the least-turning yaw,
against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.crawl import Route, crawl_order_for
from planner.crawl.route import walk_route, wrap_angle
from stability.errors import InputError


def test_turning_in_place_has_length_turn_radius_times_angle():
    r = Route.straight((0.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2), turn_radius=0.25)
    assert r.length == pytest.approx(0.25 * math.pi / 2, abs=1e-12)
    mid = r.pose_at(0.5 * r.length)
    assert mid == pytest.approx([0.0, 0.0, math.pi / 4], abs=1e-12)


def test_length_of_walking_while_turning_is_the_pythagorean_sum():
    r = Route.from_poses(np.array([[0, 0, 0], [0.3, 0.4, 0.2], [0.3, 0.4, 0.2]]), turn_radius=0.5)
    assert len(r.poses) == 2  # the repeated pose is dropped
    assert r.length == pytest.approx(math.sqrt(0.5**2 + 0.1**2), abs=1e-12)
    assert r.pose_at(-1.0) == pytest.approx([0, 0, 0])
    assert r.pose_at(10.0) == pytest.approx([0.3, 0.4, 0.2])
    assert r.heading_at(0.1) == pytest.approx([0.6, 0.8])


def test_straight_route_turns_the_short_way():
    r = Route.straight((0, 0, math.radians(170)), (1, 0, math.radians(-170)))
    assert r.goal[2] - r.start[2] == pytest.approx(math.radians(20), abs=1e-12)
    r = Route.straight((0, 0, 0.0), (1, 0, math.radians(350)))
    assert r.goal[2] == pytest.approx(math.radians(-10), abs=1e-12)


def test_projection_finds_the_closest_point():
    r = Route.from_poses(np.array([[0, 0, 0], [1, 0, 0], [1, 1, math.pi / 2]]), turn_radius=0.2)
    assert r.project((0.4, 0.3)) == pytest.approx(0.4, abs=1e-12)
    s = r.project((1.2, 0.5))
    p = r.pose_at(s)
    assert p[:2] == pytest.approx([1.0, 0.5], abs=1e-9)
    # a pose: the yaw counts, in the route's metric
    turn = Route.straight((0, 0, 0), (0, 0, math.pi), turn_radius=0.2)
    assert turn.goal[2] == pytest.approx(-math.pi)  # half a turn: the negative way (wrap)
    assert turn.project((0.0, 0.0, -math.pi / 2)) == pytest.approx(0.2 * math.pi / 2, abs=1e-9)
    assert turn.project((0.0, 0.0, 3 * math.pi / 2)) == pytest.approx(0.2 * math.pi / 2, abs=1e-9)


def test_walk_route_faces_the_goal_without_yaws_and_adds_the_ends():
    r = walk_route(np.array([0.0, 0.0]), np.array([-1.0, 1.0]), None, 0.2)
    assert r.start[2] == pytest.approx(3 * math.pi / 4) and r.goal[2] == pytest.approx(r.start[2])
    back = walk_route(np.array([0.0, 0.0, 0.0]), np.array([-0.4, 0.0, 0.0]), None, 0.2)
    assert np.allclose(back.poses[:, 2], 0.0)  # backwards: no turn
    given = Route.from_poses(np.array([[0.5, 0, 0], [1.0, 0.5, 1.0]]))
    r = walk_route(np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.5]), given, 0.3)
    assert r.turn_radius == 0.3 and len(r.poses) == 3
    assert r.poses[0] == pytest.approx([0, 0, 0]) and r.goal == pytest.approx([1.0, 0.5, 1.0])


@pytest.mark.parametrize(
    "poses", [np.zeros((0, 3)), np.zeros((3, 2)), [[0, 0, np.nan]], [[1e9, 0, 0]], "x"]
)
def test_bad_poses_are_input_errors(poses):
    with pytest.raises(InputError, match="route"):
        Route.from_poses(poses)


def test_wrap_angle():
    for a in np.linspace(-20, 20, 41):
        w = wrap_angle(a)
        assert -math.pi <= w < math.pi and math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)


def test_the_crawl_order_follows_the_direction_of_motion():
    forward = ("LH", "LF", "RH", "RF")
    assert crawl_order_for(forward, None) == forward
    assert crawl_order_for(forward, (1.0, 0.0)) == forward
    # backwards: the forward cycle run in reverse (the front legs lead)
    assert crawl_order_for(forward, (-1.0, 0.0)) == ("RF", "RH", "LF", "LH")
    # to the left the right legs are "hind": right-hind leads, then its left neighbour
    assert crawl_order_for(forward, (0.0, 1.0)) == ("RH", "LH", "RF", "LF")
    assert crawl_order_for(forward, (0.0, -1.0)) == ("LF", "RF", "LH", "RH")


def test_wrapped_yaws_are_unwrapped_the_short_way():
    r = Route.from_poses(np.array([[0, 0, 3.0], [1, 0, -3.0]]), turn_radius=1.0)
    assert r.goal[2] - r.start[2] == pytest.approx(2 * math.pi - 6.0, abs=1e-12)
    assert r.length == pytest.approx(math.hypot(1.0, 2 * math.pi - 6.0), abs=1e-12)
