"""The swing shaped to the rim (planner/crawl/rim_swing.py): its hull against a brute-force
least concave majorant, its clearance over a stair nosing measured on the nosing line itself
and on a dense terrain grid (not with the module's samplers), and solo12's LF climbing a 10 cm
riser from behind its hip, where the arc folds the knee out of its branch, every sample's whole
leg checked on the URDF's collision geometry (frame_checks.link_violations)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from frame_checks import link_violations
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from test_swing import _contact, _dense_gap, _lift_off_pose

import robots
from planner.crawl.collisions import LegCollisions
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.motion import MAX_JOINT_STEP, collision_free_swing, swing_configs
from planner.crawl.rim_swing import RIM, upper_hull
from planner.crawl.state import PlanningFailure
from planner.crawl.swing import swing_trajectory
from planner.terrain import terrain_from_spec


def _majorant(t: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The least concave majorant at each t_i, by brute force: the highest chord over t_i
    between two points on either side of it (or the point itself)."""
    out = z.astype(float).copy()
    for i in range(len(t)):
        for j in range(i + 1):
            for k in range(i, len(t)):
                if k > j:
                    w = (t[i] - t[j]) / (t[k] - t[j])
                    out[i] = max(out[i], (1 - w) * z[j] + w * z[k])
    return out


@pytest.mark.parametrize("seed", range(6))
def test_the_hull_is_the_least_concave_majorant(seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 1, 25))
    z = rng.normal(size=25) * rng.uniform(0.1, 2.0)
    np.testing.assert_allclose(upper_hull(t, z), _majorant(t, z), atol=1e-12)


def _nosing_clearance(centres, r, c, riser, rise):
    """Distance (m) of each sphere from the nosing line (x = riser, z = rise) and the need
    (the swing's promise: c ramping up from zero over the footholds to c at r + c/2 from them
    horizontally), both from the centres alone."""
    d = np.hypot(centres[:, 0] - riser, centres[:, 2] - rise) - r
    ends = np.array([centres[0, :2], centres[-1, :2]])
    d_h = np.min(np.linalg.norm(centres[:, None, :2] - ends[None], axis=2), axis=1)
    return d, c * np.minimum(1.0, d_h / (r + c / 2))


@pytest.mark.parametrize(("before", "after"), [(0.12, 0.06), (0.03, 0.12), (0.10, 0.03)])
def test_a_rim_shaped_swing_clears_the_nosing_with_its_top_over_it(before, after):
    """A 10 cm riser ``before`` m ahead of the lift-off, the touchdown ``after`` m past it."""
    rise, r, c, riser = 0.10, 0.016, 0.048, 0.3
    t = terrain_from_spec(f"stairs:rise={rise},run=1.0,start={riser},steps=1")
    a, na = _contact(t, riser - before, 0.0)
    b, nb = _contact(t, riser + after, 0.0)
    sw = swing_trajectory(a, na, b, nb, t.height, r, c, samples=41, overlaps=(RIM,))
    assert sw.overlap == RIM
    np.testing.assert_allclose(sw.centers[0], a + r * na, atol=1e-12)
    np.testing.assert_allclose(sw.centers[-1], b + r * nb, atol=1e-12)
    assert np.all(np.diff(sw.centers[:, 0]) >= -1e-12)  # forward only
    assert _dense_gap(t, sw.centers, r).min() > -1e-6
    d, need = _nosing_clearance(sw.centers, r, c, riser, rise)
    assert np.all(d[1:-1] >= need[1:-1] - 1e-4), (d - need).min()
    # Its top is over the rim (within the clearance ball around the nosing), not mid-swing,
    # and no higher than the nosing's clearance asks plus 1 cm.
    top = int(np.argmax(sw.centers[:, 2]))
    assert abs(sw.centers[top, 0] - riser) <= r + c
    assert sw.apex <= rise + r + c + 0.01


def test_solo12_climbs_a_riser_from_behind_its_hip_on_the_rim_shaped_swing():
    """solo12's LF foot 6 cm behind its standing spot (the body moved on, 2 cm higher), a
    10 cm riser 10 cm ahead of it, the foot landing 6 cm past it: lifted straight up behind
    the hip the arc folds the knee out of its branch (a joint turns more than
    ``MAX_JOINT_STEP`` between two samples); the rim-shaped swing keeps the branch and the
    whole leg clear of the stairs, and the foot clears the nosing by the clearance."""
    robot = robots.load("solo12")
    kin = CrawlKinematics(robot)
    q, feet = _lift_off_pose(robot, kin, 0.02, 0.06)
    r = robot.foot_radius["LF"]
    xf, yf = feet["LF"][:2]
    riser, rise = xf + 0.10, 0.10
    t = terrain_from_spec(f"stairs:rise={rise},run=1.0,start={riser:.5f},steps=1")
    a, na = _contact(t, xf, yf)
    b, nb = _contact(t, riser + 0.06, yf)
    c = 0.15 * kin.leg_length  # the planner's default
    arc = swing_trajectory(a, na, b, nb, t.height, r, c, samples=21, frame_samples=20)
    _, _, why = swing_configs(kin, q, "LF", arc)
    assert why is not None and "flip" in why, why
    used, qs, _, why = collision_free_swing(kin, q, "LF", arc, LegCollisions(robot, t))
    assert why is None, why
    assert used.overlap == RIM and len(qs) == 21
    steps = [float(np.max(np.abs(q1[7:] - q0[7:]))) for q0, q1 in itertools.pairwise(qs)]
    assert max(steps) <= MAX_JOINT_STEP, max(steps)
    for i, qi in enumerate(qs):
        stance = {"RF", "LH", "RH"} | ({"LF"} if i in (0, len(qs) - 1) else set())
        assert link_violations(robot, t, qi, stance) == [], i
    centres = np.array([robot.sphere_centres(qi)["LF"] for qi in qs])
    d, need = _nosing_clearance(centres, r, used.clearance, riser, rise)
    assert np.all(d[1:-1] >= need[1:-1] - 2e-4), (d - need).min()


@settings(max_examples=30, deadline=None)
@given(
    rise=st.floats(-0.15, 0.15).filter(lambda v: abs(v) >= 0.02),
    run=st.floats(0.06, 0.3),
    before=st.floats(0.02, 0.2),
    after=st.floats(0.02, 0.35),
    radius=st.floats(0.0, 0.03),
    clearance=st.floats(0.02, 0.07),
)
def test_rim_shaped_swings_up_and_down_stairs_clear_every_nosing(
    rise, run, before, after, radius, clearance
):
    """Up or down one or more steps (``run`` m treads): the sphere stays out of the terrain
    (dense grid) and clear of every nosing line by the ramped clearance, or the swing says it
    cannot (``PlanningFailure``). Both footholds off every riser by the foot radius + 12 mm
    (the foothold search's edge rule)."""
    riser = 0.3
    off = radius + 0.012
    assume(before >= off and all(abs(after - k * run) >= off for k in range(4)))
    t = terrain_from_spec(f"stairs:rise={rise},run={run},start={riser},steps=3")
    a, na = _contact(t, riser - before, 0.0)
    b, nb = _contact(t, riser + after, 0.0)
    try:
        sw = swing_trajectory(a, na, b, nb, t.height, radius, clearance, samples=41,
                              overlaps=(RIM,))  # fmt: skip
    except PlanningFailure:
        return
    assert _dense_gap(t, sw.centers[1:-1], max(radius, 1e-6)).min() > -2e-6
    for k in range(3):  # the nosing of each riser: its upper corner
        x = riser + k * run
        top = max(k * rise, (k + 1) * rise)
        if not riser - before < x < riser + after:
            continue
        d, need = _nosing_clearance(sw.centers, radius, clearance, x, top)
        assert np.all(d[1:-1] >= need[1:-1] - 1e-4), (k, (d - need).min())
