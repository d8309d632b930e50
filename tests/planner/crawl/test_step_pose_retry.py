"""The pose retry of ``planner.crawl.step`` (``_clearing_move``): a stance leg's shin put
into a block by the body pose is cleared by the base motion it computes, the feet held. The
judge is the independent dense check of frame_checks (the URDF's collision geometry sampled
against the terrain height), not the capsules the move was computed from."""

from __future__ import annotations

import numpy as np
import pytest
from frame_checks import link_violations
from test_collisions import _knee_and_foot, _shin_point, _terrain

import robots
from planner.crawl.collisions import LegCollisions
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.step import RETRY_MOVE, _clearing_move, _StanceHit
from robots import LEGS


@pytest.mark.parametrize("name", ["a1", "solo12"])
def test_a_shin_sunk_into_a_block_is_cleared_by_the_move(name):
    robot = robots.load(name)
    kin = CrawlKinematics(robot)
    q = robot.q_standing
    leg = "LH"
    centres = kin.centres(q)
    # A riser on the knee's side of the foot (behind it for a1: the staircase map's rim
    # behind a foot), its top 5 mm above a point of the shin 0.4 of the way up to the knee,
    # its face moved towards the shin until the dense check finds the shin inside: a
    # millimetre hit, the kind the retry is for.
    knee, foot = _knee_and_foot(robot, q, leg)
    p = _shin_point(robot, q, leg, 0.4)
    y0, y1 = p[1] - 0.05, p[1] + 0.05
    side = -1.0 if knee[0] < foot[0] else 1.0
    for d in np.arange(-0.01, 0.02, 0.0005):  # the face's distance beyond the point
        face = p[0] - side * d
        far = p[0] + side * 0.3
        b = (min(face, far), y0, max(face, far), y1, p[2] + 0.005)
        t = _terrain(blocks=[b])
        if any(f"({leg})" in v for v in link_violations(robot, t, q, set(LEGS))):
            break
    lc = LegCollisions(robot, t)
    rep = lc.check(q, LEGS, legs=(leg,), base=False)
    assert not rep.ok, rep.describe()
    move = _clearing_move(kin, lc, _StanceHit("", [], q, list(LEGS), leg, rep.clearance), centres)
    assert move is not None and np.linalg.norm(move) <= RETRY_MOVE + 1e-12
    p0, rot = kin.base(q)
    sol = kin.solve_feet(kin.with_base(q, p0 + move, rot), centres)
    assert sol.worst < 1e-5
    after = [v for v in link_violations(robot, t, sol.q, set(LEGS)) if f"({leg})" in v]
    assert after == [], after[:3]
