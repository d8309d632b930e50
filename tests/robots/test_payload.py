"""Payloads: a point mass on the base, its parser and its cache entry.

The truth for mass and CoM: the weighted mean, by hand, of the plain robot's CoM (Pinocchio on
the plain model) and the payload's world position (base pose of q applied to the point).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots import RobotError, parse_payload


@pytest.mark.parametrize("name", ["solo12", "a1", "anymal"])
def test_mass_and_com_are_the_weighted_mean(name: str) -> None:
    plain = robots.load(name)
    mass, point = 3.0, np.array([0.1, -0.02, 0.05])
    carried = plain.with_payload(mass, point)
    assert carried.payload == (3.0, (0.1, -0.02, 0.05))
    assert plain.payload is None
    assert carried.mass == pytest.approx(plain.mass + mass, rel=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = plain.q_from_base(rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3))
        x, y, z, w = q[3:7]
        rot = pin.Quaternion(w, x, y, z).toRotationMatrix()
        world = q[:3] + rot @ point
        expected = (plain.mass * plain.com(q) + mass * world) / (plain.mass + mass)
        np.testing.assert_allclose(carried.com(q), expected, rtol=0, atol=1e-12)
        # the legs' own weight is unchanged: the payload hangs on the base
        lim0 = plain.force_limits(q, ("LF",))["LF"]
        lim1 = carried.force_limits(q, ("LF",))["LF"]
        np.testing.assert_allclose(lim1.gravity_torque, lim0.gravity_torque, atol=1e-12)
        # the total gravity force on the base (RNEA's base rows, world frame) grows by m g
        zero = np.zeros(plain.nv)
        g_plain = pin.rnea(plain.model, plain.model.createData(), q, zero, zero)[:3]
        g_carried = pin.rnea(carried.model, carried.model.createData(), q, zero, zero)[:3]
        np.testing.assert_allclose(
            rot @ (g_carried - g_plain), [0, 0, mass * 9.81], rtol=0, atol=1e-9
        )
    np.testing.assert_array_equal(carried.q_standing, plain.q_standing)
    assert "payload: 3 kg at (0.1, -0.02, 0.05) m" in carried.describe()
    assert carried.summary()["payload"] == "3.0@0.1,-0.02,0.05"
    assert plain.summary()["payload"] is None
    again = carried.with_payload(1.0, [0, 0, 0])  # replaces, does not stack
    assert again.mass == pytest.approx(plain.mass + 1.0, rel=1e-12)


def test_cache_keeps_plain_and_payload_robots_apart() -> None:
    plain = robots.load("solo12")
    carried = robots.load("solo12", payload=(1.5, (0.0, 0.0, 0.02)))
    assert carried is not plain
    assert robots.load("solo12") is plain
    assert plain.payload is None and plain.mass == pytest.approx(carried.mass - 1.5)
    assert robots.load("solo12", payload=(1.5, [0, 0, 0.02])) is carried
    other = robots.load("solo12", payload=(1.5, (0.0, 0.0, 0.03)))
    assert other is not carried


def test_parse_payload() -> None:
    assert parse_payload("3.0@0.1,0,0.05") == (3.0, (0.1, 0.0, 0.05))
    assert parse_payload(" 2 @ -0.1 , 0.2 ,0 ") == (2.0, (-0.1, 0.2, 0.0))
    assert parse_payload(robots.format_payload((0.3, (1e-3, -2.5, 1 / 3)))) == (
        0.3,
        (1e-3, -2.5, 1 / 3),
    )
    for bad, word in [
        ("-1@0,0,0", "-1"),
        ("nan@0,0,0", "nan"),
        ("1@0,nan,0", "nan"),
        ("1@0,inf,0", "inf"),
        ("3.0", "3.0"),
        ("3@0,0", "3@0,0"),
        ("3@0,0,0,0", "3@0,0,0,0"),
        ("x@0,0,0", "'x'"),
        ("3@0,,0", "3@0,,0"),
        ("@0,0,0", "@0,0,0"),
    ]:
        with pytest.raises(RobotError, match=word.replace("@", ".")):
            parse_payload(bad)
    with pytest.raises(RobotError, match="mass"):
        robots.load("solo12").with_payload(-2.0, [0, 0, 0])
    with pytest.raises(RobotError, match="point"):
        robots.load("solo12").with_payload(2.0, [0, math.inf, 0])
    with pytest.raises(RobotError, match="point"):
        robots.load("solo12").with_payload(2.0, [0, 0])
