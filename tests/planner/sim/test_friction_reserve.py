"""The plan's friction reserve (``CrawlOptions.friction_reserve``) and the controller's cone.

Truth: an independent SOCP (``tests/planner/sim/dynamic_checks.py``, clarabel, the true Coulomb
cones, no code shared with the planner or ``stability``): at every frame of a plan, forces
inside the cones of the terrain's friction *times the reserve* produce the frame's CoM
acceleration with no change of angular momentum. And the whole-body controller's pyramid
(``planner.sim.wbc.Gains``) contains those cones, so the forces the plan relies on are forces the
controller may apply.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.terrain import terrain_from_spec
from stability.errors import InputError
from tests.planner.sim.dynamic_checks import plan_dynamics


@pytest.mark.parametrize("value", [0.0, -0.5, 1.5, float("nan"), "0.8"])
def test_a_bad_friction_reserve_is_an_input_error(value: object) -> None:
    with pytest.raises(InputError, match="friction_reserve"):
        CrawlOptions(friction_reserve=value).validate()  # type: ignore[arg-type]


def test_the_controllers_pyramid_holds_the_cone_it_claims() -> None:
    """Every force of the cone ``|f_t| <= held_friction mu f_n`` satisfies the controller's
    pyramid rows (those it builds, ``stability.cones.halfspace_rows`` of its contact, ``A f <=
    0``), and a force 1 % beyond that cone at the middle of a pyramid face does not: the claim
    is tight."""
    pytest.importorskip("mujoco")
    from planner.sim.wbc import Gains
    from stability import Contact
    from stability.cones import halfspace_rows

    g = Gains()
    held = g.held_friction
    assert held == pytest.approx(0.95 * math.cos(math.pi / 16))
    for normal in ([0.0, 0.0, 1.0], [0.0, math.sin(0.4), math.cos(0.4)]):
        n = np.asarray(normal)
        for mu in (0.2, 0.6, 1.0):
            rows = halfspace_rows(
                Contact(np.zeros(3), n, g.friction_fraction * mu), g.pyramid_edges
            )
            t1 = np.cross(n, [1.0, 0.0, 0.0])
            t1 /= np.linalg.norm(t1)
            t2 = np.cross(n, t1)
            for a in np.linspace(0.0, 2 * np.pi, 97):
                f = n + held * mu * (math.cos(a) * t1 + math.sin(a) * t2)
                assert np.all(rows @ f <= 1e-12), (mu, a)
            worst = max(
                float(np.max(rows @ (n + 1.01 * held * mu * (math.cos(a) * t1 + math.sin(a) * t2))))
                for a in np.linspace(0.0, 2 * np.pi, 720)
            )
            assert worst > 0.0, mu


def test_every_frame_holds_with_its_acceleration_in_the_reserved_cones() -> None:
    """go2 across the suite's slippery band (mu 0.18 on a 12 degree slope), planned with the
    reserve the controller holds (``Gains().held_friction``): forces inside the cones of
    reserve * mu hold every frame with its own acceleration, so inside the controller's pyramid."""
    pytest.importorskip("mujoco")
    from planner.sim.wbc import Gains

    robot = robots.load("go2")
    terrain = terrain_from_spec("slope:angle=12,mu=0.8,patch=0.15,-1,0.4,1,0.18")
    options = CrawlOptions(friction_reserve=Gains().held_friction)
    plan = CrawlPlanner(robot, terrain, options).plan([0.0, 0.0], [0.6, 0.0])
    assert plan.status == "reached", plan.reason
    d = plan.to_dict()
    for f in d["frames"]:
        for c in f["contacts"]:
            c["mu"] = c["mu"] * options.friction_reserve
    rows = plan_dynamics(d, robot.mass, disc=False)
    worst = min(rows, key=lambda r: r["cone_margin"])
    assert worst["cone_margin"] >= -1e-6, worst
