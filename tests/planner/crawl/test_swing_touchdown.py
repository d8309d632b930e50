"""A swing whose leg is inside the terrain at touchdown, the body held at its lift-off pose.

Every swing shape the collision-free search tries (the arc raised, straight up and down, the
rim shape) ends at the same foot sphere centre with the same body pose, so no apex cures a shin
that lies in an obstacle at touchdown: ``collision_free_swing`` says so at once (a1 on the
issue-12 hurdle map, landing 6.6 cm past a 6 cm bar, had its shin 37 mm inside it and reported
the knee limit its 10 cm higher arc met at the apex instead). The touchdown configuration is
checked here by the robot's own damped least-squares IK (Pinocchio) and the frame checks'
surface points, independent of the planner's closed-form IK and capsules.
"""

from __future__ import annotations

import numpy as np
import pytest
from frame_checks import link_violations

import robots
from planner.crawl.collisions import LegCollisions
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.motion import RAISES, collision_free_swing
from planner.crawl.swing import swing_trajectory
from planner.terrain import terrain_from_spec

#: the bench's a1 hurdle: 8 cm wide, 6 cm tall, its near side 9.4 cm ahead of the RF foot
BAR = "flat:block=0.30,-0.6,0.38,0.6,0.06"
LEGS4 = {"LF", "RF", "LH", "RH"}


def _swing(terrain, land_x: float):
    """a1 standing with its body 5.6 cm forward, its RF foot swung to ``land_x`` (its own y)
    with the planner's clearance."""
    robot = robots.load("a1")
    kin = CrawlKinematics(robot)
    q0 = robot.q_standing
    # the body 5.6 cm forward, the feet where they stood (the bench's lift-off pose)
    p, rot = kin.base(q0)
    q = kin.solve_feet(kin.with_base(q0, p + np.array([0.056, 0.0, 0.0]), rot),
                       kin.centres(q0, tuple(robot.chains))).q  # fmt: skip
    a = robot.contact_points(q)["RF"]
    b = np.array([land_x, a[1], 0.0])
    r = robot.foot_radius["RF"]
    up = np.array([0.0, 0.0, 1.0])
    sw = swing_trajectory(a, up, b, up, terrain.height, r, 0.15 * kin.leg_length, 21, 20)
    return robot, kin, q, b, sw


def _pinocchio_touchdown(robot, q, leg, point):
    """The configuration with ``q``'s base and ``leg``'s contact point on ``point``, by the
    robot's damped least-squares IK (Pinocchio), not the planner's closed form."""
    p, rpy = robot.base_pose(q)
    res = robot.leg_ik(p, rpy, {leg: point}, q_init=q, method="dls")
    assert res.success, res.message
    return res.q


def test_a_shin_in_the_bar_at_touchdown_is_refused_at_touchdown():
    t = terrain_from_spec(BAR)
    robot, kin, q, b, sw = _swing(t, 0.446)
    _, qs, coms, why = collision_free_swing(kin, q, "RF", sw, LegCollisions(robot, t))
    assert why is not None and qs == [] and len(coms) == 0
    assert "RF swing hits at touchdown" in why and "RF shin" in why, why
    assert "tried up to" not in why, why  # no raised arc tried
    # Independently: at touchdown (Pinocchio's IK, the frame checks' surface points) the RF
    # shin is inside the bar, the lower-shin dip of a standing foot allowed.
    q_td = _pinocchio_touchdown(robot, q, "RF", b)
    assert robot.joint_limit_violations(q_td) == {}
    bad = link_violations(robot, t, q_td, LEGS4)
    assert any("RF" in v for v in bad), bad
    # Every shape the search would try ends on that foot centre, the body held.
    shapes = [sw.raised(e, v) for e in (0.0, *RAISES) for v in (False, True)]
    rim = sw.rim_shaped()
    shapes += [rim] if rim is not None else []
    for cand in shapes:
        np.testing.assert_allclose(cand.centers[-1], sw.centers[-1], atol=1e-12)


@pytest.mark.parametrize("spec", ["flat", "flat:block=0.30,-0.6,0.38,0.6,0.02"])
def test_the_same_swing_without_the_bar_in_the_way_is_taken(spec):
    """The counterpart: with no bar (or a 2 cm one the shin passes over) the same swing is
    found, its every frame within the URDF limits and clear of the terrain (Pinocchio)."""
    t = terrain_from_spec(spec)
    robot, kin, q, _, sw = _swing(t, 0.446)
    used, qs, _, why = collision_free_swing(kin, q, "RF", sw, LegCollisions(robot, t))
    assert why is None, why
    lower, upper = robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:]
    for i, qi in enumerate(qs):
        assert np.all(qi[7:] >= lower - 1e-6) and np.all(qi[7:] <= upper + 1e-6), i
        stance = {"LF", "LH", "RH"} | ({"RF"} if i in (0, len(qs) - 1) else set())
        assert link_violations(robot, t, qi, stance) == [], i
    np.testing.assert_allclose(robot.sphere_centres(qs[-1])["RF"], used.centers[-1], atol=1e-6)
