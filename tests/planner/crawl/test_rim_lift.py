"""The nominal body rises over the rims between the feet (``CrawlOptions.rim_lift``).

The truth is the terrain's construction: where a stair's riser is and how high its nosing
stands above the plane through the feet (closed form), not the search's own numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.crawl.targets import (
    RIM_BODY_CAP,
    RIM_LIFT_CAP,
    RIM_SPACING,
    plane_normal,
    rim_height,
)
from planner.terrain import terrain_from_spec
from stability import Contact
from stability.errors import InputError

RISE, RUN, START = 0.08, 0.3, 0.203  #: m; the riser off the 1 cm sampling lattice


def _feet(terrain, xs=(0.0, 0.4), y=0.17) -> np.ndarray:
    pts = [(x, s * y) for x in xs for s in (1.0, -1.0)]
    return np.array([[x, yy, float(terrain.height(x, yy))] for x, yy in pts])


def test_the_nosing_between_the_feet_is_measured_above_their_plane():
    t = terrain_from_spec(f"stairs:rise={RISE},run={RUN},start={START}")
    feet = _feet(t)  # hind feet on the ground (x = 0), front ones on the first tread (x = 0.4)
    slope = RISE / 0.4  # the plane through them: z = slope x
    n = np.array([-slope, 0.0, 1.0]) / math.hypot(slope, 1.0)
    # The nosing (START, RISE) above the plane z = slope x, measured along its normal.
    want = (RISE - slope * START) / math.hypot(slope, 1.0)
    got = rim_height(t, feet, n)
    # the first sample on the tread lies at most one spacing past the riser, where the plane
    # is higher by at most slope * spacing: never more than the truth, at most that less
    assert want - RIM_SPACING * slope - 1e-9 <= got <= want + 1e-9, (got, want)


@pytest.mark.parametrize(
    "spec",
    ["flat", "slope:angle=20", "rough:seed=1,amplitude=0.03,flat=0.0"],
)
def test_no_rim_no_lift(spec):
    t = terrain_from_spec(spec)
    feet = _feet(t, xs=(0.3, 0.7))
    assert rim_height(t, feet, plane_normal(feet)) == 0.0


def test_the_nominal_base_rises_by_the_rim_on_stairs_only():
    robot = robots.load("a1")
    stairs = terrain_from_spec(f"stairs:rise={RISE},run={RUN},start={START}")
    feet = _feet(stairs)
    contacts = {
        leg: Contact(feet[i], (0.0, 0.0, 1.0), 1.0, name=leg)
        for i, leg in enumerate(("LH", "RH", "LF", "RF"))
    }
    lifted = CrawlPlanner(robot, stairs, CrawlOptions(rim_lift=1.0))
    level = CrawlPlanner(robot, stairs, CrawlOptions(rim_lift=0.0))
    rot = lifted.nominal.rotation(contacts, yaw=0.0)
    up = lifted.nominal.base(contacts, rot) - level.nominal.base(contacts, rot)
    slope = RISE / 0.4
    want = (RISE - slope * START) / math.hypot(slope, 1.0)
    cap = min(RIM_LIFT_CAP, RIM_BODY_CAP - lifted.body_height / lifted.kin.leg_length)
    assert want <= cap * lifted.kin.leg_length  # this case is under the cap
    # the base moved along the feet plane's normal by the rim's height above it
    assert np.allclose(up / np.linalg.norm(up), rot[:, 2], atol=1e-9)
    assert want - RIM_SPACING * slope - 1e-9 <= float(np.linalg.norm(up)) <= want + 1e-9
    flat = terrain_from_spec("flat")
    a = CrawlPlanner(robot, flat, CrawlOptions(rim_lift=1.0)).nominal
    b = CrawlPlanner(robot, flat, CrawlOptions(rim_lift=0.0)).nominal
    on_flat = {leg: Contact((c.position[0], c.position[1], 0.0), (0, 0, 1), 1.0, name=leg)
               for leg, c in contacts.items()}  # fmt: skip
    r = a.rotation(on_flat, yaw=0.0)
    assert np.array_equal(a.base(on_flat, r), b.base(on_flat, r))


def test_rim_lift_option_is_checked():
    with pytest.raises(InputError, match=r"options\.rim_lift"):
        CrawlPlanner(robots.load("solo12"), terrain_from_spec("flat"), CrawlOptions(rim_lift=-1))
