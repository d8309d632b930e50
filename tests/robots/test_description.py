"""Robots from description files (examples/descriptions/*.toml, URDFs of the pybullet wheel).

aliengo, mini_cheetah, vision60 and spirit40 are not in example-robot-data; laikago is (without
a standing posture in its SRDF, so not in the catalog) and comes here from pybullet_data's
z-up variant with toe spheres.

Each example is checked against what Pinocchio makes of the raw URDF (built here on its own,
with the URDF's continuous joints as Pinocchio models them), against the URDF's own collision
spheres and joint placements, against the posture check on flat and rough ground, and by a
1 m crawl whose every frame ``frame_checks.check_frames`` verifies as for the catalog robots.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots import RobotWarning

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "descriptions"
#: example -> its URDF inside pybullet_data, as the file says (checked independently below)
URDFS = {
    "laikago": "laikago/laikago_toes_zup.urdf",
    "aliengo": "aliengo/aliengo.urdf",
    "mini_cheetah": "mini_cheetah/mini_cheetah.urdf",
    "vision60": "quadruped/vision60.urdf",
    "spirit40": "quadruped/spirit40.urdf",
}
#: examples whose URDF has continuous joints or no effort limits (placeholders to report)
PLACEHOLDERS = {"laikago": True, "aliengo": True, "mini_cheetah": True, "vision60": False,
                "spirit40": True}  # fmt: skip
NAMES = tuple(URDFS)


def _frame_checks():
    """tests/planner's frame_checks module, wherever the planner's tests keep it."""
    found = sorted((ROOT / "tests").rglob("frame_checks.py"))
    assert found, "tests/**/frame_checks.py not found"
    spec = importlib.util.spec_from_file_location("frame_checks", found[0])
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("frame_checks", mod)
    spec.loader.exec_module(mod)
    return mod


def _urdf(name: str) -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / URDFS[name]


def _load(name: str) -> robots.Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotWarning)
        return robots.load(EXAMPLES / f"{name}.toml")


def _raw_q(robot: robots.Robot, raw, q: np.ndarray, locked: dict[str, float] | None = None):
    """``q`` of our model as a configuration of the raw Pinocchio model (by joint names;
    continuous joints there are (cos, sin) pairs)."""
    locked = locked or {}
    out = pin.neutral(raw)
    out[:7] = q[:7]
    for j in range(2, raw.njoints):
        name = raw.names[j]
        angle = (
            locked[name]
            if name in locked
            else q[robot.model.joints[robot.model.getJointId(name)].idx_q]
        )
        jm = raw.joints[j]
        if jm.nq == 2:
            out[jm.idx_q : jm.idx_q + 2] = (math.cos(angle), math.sin(angle))
        else:
            out[jm.idx_q] = angle
    return out


@pytest.mark.parametrize("name", NAMES)
def test_example_loads_from_its_file_and_says_what_it_derived(name: str) -> None:
    path = EXAMPLES / f"{name}.toml"
    robots.clear_cache()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RobotWarning)
        robot = robots.load(str(path))
    said = [str(w.message) for w in caught if issubclass(w.category, RobotWarning)]
    if PLACEHOLDERS[name]:
        assert len(said) == 1 and "placeholder joint limits" in said[0] and "[limits]" in said[0]
        assert robot.warnings and robot.warnings[0] in said[0]
    else:
        assert said == [] and robot.warnings == []
    assert robot is robots.load(path)  # str and Path: one cached robot
    assert robot.source == str(path.resolve())
    assert robot.name == name
    assert robot.urdf_path == str(_urdf(name).resolve())
    again = robots.from_description(path)
    np.testing.assert_array_equal(again.q_standing, robot.q_standing)
    derived = "\n".join(robot.derivations)
    assert "floating base" in derived and "standing configuration" in derived
    for leg in robots.LEGS:
        assert f"leg {leg}:" in derived and "closed-form IK" in derived
        assert robot.chains[leg].closed_form  # abduction, hip, knee: detected from the axes
    assert robot.describe().count("derived:") == len(robot.derivations)


@pytest.mark.parametrize("name", NAMES)
def test_mass_and_com_equal_pinocchio_on_the_raw_urdf(name: str) -> None:
    robot = _load(name)
    raw = pin.buildModelFromUrdf(str(_urdf(name)), pin.JointModelFreeFlyer())
    data = raw.createData()
    assert robot.mass == pytest.approx(pin.computeTotalMass(raw), abs=1e-12)
    rng = np.random.default_rng(4)
    lower, upper = robot.joint_limits
    qs = [np.array(robot.q_standing)]
    for _ in range(5):
        qs.append(robot.q_from_base(rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3),
                                    rng.uniform(lower, upper)))  # fmt: skip
    for q in qs:
        expected = pin.centerOfMass(raw, data, _raw_q(robot, raw, q), False)
        np.testing.assert_allclose(robot.com(q), expected, atol=1e-12)


def _spheres(urdf: Path) -> dict[str, float]:
    out = {}
    for link in ET.parse(urdf).getroot().findall("link"):
        for shape in link.iter("sphere"):
            out[link.get("name")] = float(shape.get("radius"))
    return out


@pytest.mark.parametrize("name", NAMES)
def test_standing_feet_touch_the_ground_under_the_hips(name: str) -> None:
    robot = _load(name)
    raw = pin.buildModelFromUrdf(str(_urdf(name)), pin.JointModelFreeFlyer())
    data = raw.createData()
    q_raw = _raw_q(robot, raw, np.array(robot.q_standing))
    pin.framesForwardKinematics(raw, data, q_raw)
    radius = _spheres(_urdf(name))
    for leg in robots.LEGS:
        frame = robot.foot_frame_names[leg]
        centre = data.oMf[raw.getFrameId(frame)].translation
        assert centre[2] - radius[frame] == pytest.approx(0.0, abs=1e-9), leg
        hip = data.oMi[raw.getJointId(robot.leg_joint_names[leg][1])].translation
        assert centre[0] == pytest.approx(hip[0], abs=1e-7), leg  # under the hip pitch joint
        assert robot.foot_radius[leg] == radius[frame]
    assert robot.joint_limit_violations(robot.q_standing) == {}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("terrain_spec", ["flat", "rough:seed=3,amplitude=0.03"])
def test_stands_on_flat_and_rough_ground(name: str, terrain_spec: str) -> None:
    from planner.posture import check_posture, standing_on
    from planner.terrain import terrain_from_spec

    robot = _load(name)
    terrain = terrain_from_spec(terrain_spec)
    q = standing_on(robot, terrain, base=(0.0, 0.0))
    report = check_posture(robot, q, terrain)
    assert report.feasible, report
    for c in report.contacts:
        assert c.position[2] == pytest.approx(terrain.height(*c.position[:2]), abs=1e-6)


@pytest.fixture(scope="module")
def warm_kernels() -> None:
    """Compile the exact-region kernels before the frame checks time their regions (a cold
    numba cache takes 30-60 s on the first region, beyond the checks' time budget)."""
    from stability import Contact, feasible_region

    feet = [(0.2, 0.12, 0.0), (0.2, -0.12, 0.0), (-0.2, -0.12, 0.0)]
    feasible_region([Contact(p, (0, 0, 1), 0.6) for p in feet], "exact")


def _crawl_cases() -> list:
    # With leg collisions on (the default), laikago and mini_cheetah on 3 cm rough ground once
    # failed at step 1: their lower-leg capsules, fitted to the whole shank mesh, poked out past
    # the foot sphere (12.2 and 0.9 mm below its bottom standing). The shank's part inside the
    # foot sphere is now held by that sphere (robots.collision.clip_outside_sphere).
    return [
        pytest.param(spec, name, id=f"{spec}-{name}")
        for spec in ("flat", "rough:seed=3,amplitude=0.03")
        for name in NAMES
    ]


@pytest.mark.slow
@pytest.mark.parametrize(("terrain_spec", "name"), _crawl_cases())
def test_plans_a_1m_crawl_every_frame_verified(
    name: str, terrain_spec: str, warm_kernels: None
) -> None:
    from planner.crawl import CrawlPlanner
    from planner.terrain import terrain_from_spec

    check_frames = _frame_checks().check_frames
    robot = _load(name)
    terrain = terrain_from_spec(terrain_spec)
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [1.0, 0.0])
    assert plan.status == "reached", plan.reason
    assert {s.leg for s in plan.steps} == set(robots.LEGS)
    report = check_frames(plan, robot, terrain, every=2)
    assert report.ok, report.violations[:5]
    assert report.min_margin >= plan.margin - 1e-9
