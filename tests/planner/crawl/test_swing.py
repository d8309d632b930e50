"""Swing arcs: ends on the footholds, clearance over obstacles checked against the terrain
height sampled densely here (not with the module's own sampler); stair climbs whose whole leg
is checked on the URDF's collision geometry (frame_checks); the apex raised on a hit."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from frame_checks import link_violations
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from planner.crawl.collisions import LegCollisions
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.motion import collision_free_swing, swing_configs
from planner.crawl.swing import swing_trajectory
from planner.terrain import terrain_from_spec


def _dense_gap(terrain, centres, radius):
    """Smallest gap between the foot spheres and the terrain on a fine polar grid."""
    r = np.linspace(0, radius, 9)
    a = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    rr, aa = np.meshgrid(r, a)
    off = np.column_stack(((rr * np.cos(aa)).ravel(), (rr * np.sin(aa)).ravel()))
    depth = np.sqrt(np.maximum(radius**2 - (off**2).sum(axis=1), 0))
    gaps = []
    for c in centres:
        pts = c[:2] + off
        gaps.append(np.min(c[2] - depth - terrain.height(pts[:, 0], pts[:, 1])))
    return np.array(gaps)


def _contact(t, x, y):
    c = t.contact(x, y)
    return c.position, c.normal


def test_step_up_a_stair_clears_the_riser():
    t = terrain_from_spec("stairs:rise=0.06,run=0.3,start=0.1")
    a, na = _contact(t, 0.0, 0.0)
    b, nb = _contact(t, 0.2, 0.0)
    sw = swing_trajectory(a, na, b, nb, t.height, 0.016, clearance=0.04, samples=41)
    # Ends: the sphere rests on the footholds.
    np.testing.assert_allclose(sw.centers[0], a + 0.016 * na, atol=1e-12)
    np.testing.assert_allclose(sw.centers[-1], b + 0.016 * nb, atol=1e-12)
    gaps = _dense_gap(t, sw.centers, 0.016)
    assert gaps.min() > -1e-6
    # Over the riser (x in 0.08..0.12) the foot has at least half the clearance.
    over = np.abs(sw.centers[:, 0] - 0.1) < 0.02
    assert over.any() and gaps[over].min() >= 0.02 - 1e-9
    assert sw.apex >= 0.06 + 0.04


def test_frame_samples_are_included():
    t = terrain_from_spec("flat")
    a, na = _contact(t, 0, 0)
    b, nb = _contact(t, 0.1, 0.0)
    sw = swing_trajectory(a, na, b, nb, t.height, 0.02, samples=21, frame_samples=7)
    np.testing.assert_allclose(sw.s[sw.frame_index], np.arange(8) / 7, atol=1e-12)


def test_bad_arguments():
    t = terrain_from_spec("flat")
    with pytest.raises(ValueError, match="samples"):
        swing_trajectory(np.zeros(3), [0, 0, 1], np.ones(3), [0, 0, 1], t.height, 0.01, samples=3)
    with pytest.raises(ValueError, match="clearance"):
        swing_trajectory(np.zeros(3), [0, 0, 1], np.ones(3), [0, 0, 1], t.height, 0.01, -1.0)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 50),
    amp=st.floats(0.0, 0.06),
    x0=st.floats(-0.3, 0.3),
    y0=st.floats(-0.3, 0.3),
    dx=st.floats(0.02, 0.2),
    dy=st.floats(-0.05, 0.05),
    radius=st.floats(0.0, 0.03),
)
def test_random_rough_swings_never_touch_the_terrain(seed, amp, x0, y0, dx, dy, radius):
    t = terrain_from_spec(f"rough:seed={seed},amplitude={amp}")
    a, na = _contact(t, x0, y0)
    b, nb = _contact(t, x0 + dx, y0 + dy)
    sw = swing_trajectory(a, na, b, nb, t.height, radius, clearance=0.03, samples=31)
    gaps = _dense_gap(t, sw.centers[1:-1], max(radius, 1e-6))
    # A sphere resting on curved ground touches it: allow the sampling tolerance only.
    assert gaps.min() > -2e-4


# ---------------------------------------------------------------------------------------------
# The whole leg: a 12 cm step climbed by solo12 and a1, every sample checked on the URDF's
# collision geometry sampled densely (frame_checks.link_violations, no planner code).


def _lift_off_pose(robot, kin, dz, dx):
    """The standing robot with its base raised by ``dz`` and moved forward by ``dx`` (m), the
    feet kept on their standing contacts (leg IK)."""
    feet = robot.contact_points(robot.q_standing)
    q = robot.q_standing.copy()
    q[0] += dx
    q[2] += dz
    up = np.array([0.0, 0.0, 1.0])
    sol = kin.solve_feet(q, {leg: feet[leg] + robot.foot_radius[leg] * up for leg in feet})
    assert sol.worst < 1e-6 and kin.joint_excess(sol.q) == 0.0
    return sol.q, feet


def _step_swing(name, dz, dx, after, rise=0.12):
    """A LF swing onto a step of ``rise`` whose riser stands the foot radius + 15 mm ahead of
    the LF foot, landing ``after`` metres past the riser, from the pose ``_lift_off_pose``."""
    robot = robots.load(name)
    kin = CrawlKinematics(robot)
    q, feet = _lift_off_pose(robot, kin, dz, dx)
    rf = robot.foot_radius["LF"]
    xf, yf = feet["LF"][:2]
    riser = xf + rf + 0.015
    t = terrain_from_spec(f"stairs:rise={rise},run=1.0,start={riser:.5f},steps=1")
    a, na = _contact(t, xf, yf)
    b, nb = _contact(t, riser + after, yf)
    clearance = 0.15 * kin.leg_length  # the planner's default
    sw = swing_trajectory(a, na, b, nb, t.height, rf, clearance, samples=21, frame_samples=20)
    return robot, kin, t, q, sw, riser


def _dense_hits(robot, t, qs):
    """Dense-check violations at every swing sample; the swing foot counts as standing at
    lift-off and touchdown only."""
    hits = []
    for i, qi in enumerate(qs):
        stance = {"RF", "LH", "RH"} | ({"LF"} if i in (0, len(qs) - 1) else set())
        hits += [f"s-sample {i}: {v}" for v in link_violations(robot, t, qi, stance)]
    return hits


@pytest.mark.parametrize("name", ["solo12", "a1"])
def test_a_12cm_step_is_climbed_with_the_whole_leg_clear(name):
    # The body raised by 6 cm and 4 cm forward: the lift-off pose a step this tall needs.
    robot, kin, t, q, sw, riser = _step_swing(name, 0.06, 0.04, 0.06)
    used, qs, coms, why = collision_free_swing(kin, q, "LF", sw, LegCollisions(robot, t))
    assert why is None, why
    assert len(qs) == 21 and coms.shape == (len(used.s), 3)
    assert _dense_hits(robot, t, qs) == []
    # The foot sphere (from q, Pinocchio) clears the stair nosing (the line x = riser,
    # z = rise) by the clearance c, ramping up from zero straight above the footholds to c at
    # r + c/2 from them horizontally (the swing's promise); at least 90 % of c over the edge.
    r, c = robot.foot_radius["LF"], used.clearance
    centres = np.array([robot.sphere_centres(qi)["LF"] for qi in qs])
    d_nose = np.hypot(centres[:, 0] - riser, centres[:, 2] - 0.12) - r
    ends = np.array([centres[0, :2], centres[-1, :2]])
    d_h = np.min(np.linalg.norm(centres[:, None, :2] - ends[None], axis=2), axis=1)
    need = c * np.minimum(1.0, d_h / (r + c / 2))
    assert np.all(d_nose[1:-1] >= need[1:-1] - 2e-4), (d_nose - need).min()
    over = np.abs(centres[:, 0] - riser) < 0.01
    assert over.any() and d_nose[over].min() >= 0.9 * c


@pytest.mark.parametrize(
    ("name", "dz", "dx", "after"), [("solo12", 0.0, 0.0, 0.06), ("a1", 0.03, 0.0, 0.09)]
)
def test_a_shin_hitting_the_step_is_refused_naming_the_link(name, dz, dx, after):
    """From a lower pose the foot's own arc clears the step but the shin does not (the dense
    check says so): the whole-leg check refuses the swing, naming the leg's link and depth.
    Here the shin is in the step even at touchdown (the dense check of the last frame, the
    foot standing), where every raised arc ends too: refused as such, no raise tried."""
    robot, kin, t, q, sw, _ = _step_swing(name, dz, dx, after)
    qs, _, why = swing_configs(kin, q, "LF", sw)  # the foot alone
    assert why is None
    assert _dense_hits(robot, t, qs), "expected the plain swing to hit"
    _, qs2, _, why2 = collision_free_swing(kin, q, "LF", sw, LegCollisions(robot, t))
    assert why2 is not None and qs2 == []
    assert "LF shin" in why2 or "LF thigh" in why2, why2
    assert link_violations(robot, t, qs[-1], {"LF", "RF", "LH", "RH"}), (
        "expected a hit at touchdown"
    )
    assert " mm inside " in why2 and "hits at touchdown" in why2, why2
    assert "tried up to" not in why2, why2


class _HitBelow:
    """A stand-in for ``LegCollisions``: the leg hits while its foot sphere centre is within
    3 cm of ``xy`` horizontally and below ``z`` (an obstacle the foot alone does not see)."""

    def __init__(self, kin, xy, z):
        self.kin, self.xy, self.z = kin, np.asarray(xy), z

    def check_leg(self, q, leg):
        c = self.kin.centres(q, (leg,))[leg]
        hit = np.linalg.norm(c[:2] - self.xy) < 0.03 and c[2] < self.z
        return SimpleNamespace(ok=not hit, describe=lambda: "the LF shin (stand-in) is 1 mm inside")

    def check_many(self, qs, stance_legs=(), legs=None, base=None):
        (leg,) = legs
        return [self.check_leg(q, leg) for q in qs]


def test_a_hit_mid_swing_raises_the_apex_until_it_clears():
    robot = robots.load("a1")
    kin = CrawlKinematics(robot)
    t = terrain_from_spec("flat")
    q = robot.q_standing
    feet = robot.contact_points(q)
    a = feet["LF"]
    b = a + np.array([0.12, 0.0, 0.0])
    sw = swing_trajectory(a, [0, 0, 1], b, [0, 0, 1], t.height, 0.02, 0.03, 21, 20)
    mid = 0.5 * (a[:2] + b[:2])
    need = sw.apex + 0.035  # a 2 cm raise is not enough, 5 cm is
    used, qs, _, why = collision_free_swing(kin, q, "LF", sw, _HitBelow(kin, mid, need))
    assert why is None and used.clearance == pytest.approx(sw.clearance + 0.05)
    assert used.apex >= need and len(qs) == 21
    # Too high an obstacle: refused, saying what was tried.
    _, qs, _, why = collision_free_swing(kin, q, "LF", sw, _HitBelow(kin, mid, sw.apex + 0.5))
    assert qs == [] and "LF swing hits" in why and "tried up to" in why
