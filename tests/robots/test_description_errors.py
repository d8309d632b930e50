"""Bad description files and URDFs: each error names the field and the value at fault; the
optional fields ([lock], [limits], foot_radius) do what the file says."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots import RobotError, RobotWarning

ALIENGO = """
name = "aliengo"
urdf = "pkg://pybullet_data/aliengo/aliengo.urdf"
{extra}
[feet]
LF = "{lf}"
RF = "FR_toe"
LH = "RL_toe"
RH = "RR_toe"
{tables}
"""


def write(tmp_path: Path, text: str, name: str = "robot.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def aliengo(tmp_path: Path, lf: str = "FL_toe", extra: str = "", tables: str = "") -> Path:
    return write(tmp_path, ALIENGO.format(lf=lf, extra=extra, tables=tables))


def build(path: Path) -> robots.Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotWarning)
        return robots.from_description(path)


def test_a_missing_frame_lists_the_closest_frames(tmp_path: Path) -> None:
    with pytest.raises(RobotError, match=r"feet\.LF: no frame 'FL_toe_link'.*closest: FL_toe"):
        build(aliengo(tmp_path, lf="FL_toe_link"))


def test_a_foot_on_the_trunk_does_not_reach_the_trunk_through_a_leg(tmp_path: Path) -> None:
    with pytest.raises(RobotError, match=r"feet\.LF = 'imu_link'.*on the trunk"):
        build(aliengo(tmp_path, lf="imu_link", extra="foot_radius = 0.02"))


def test_two_legs_on_one_chain_are_refused(tmp_path: Path) -> None:
    with pytest.raises(RobotError, match=r"feet\.RF = 'FR_toe'.*also in leg LF"):
        build(aliengo(tmp_path, lf="FR_lower", extra="foot_radius = 0.02"))


def test_a_lock_on_an_unknown_joint_names_it(tmp_path: Path) -> None:
    path = aliengo(tmp_path, tables='[lock]\n"FR_hip" = 0.0\n')
    with pytest.raises(RobotError, match=r"lock\.FR_hip: no movable joint 'FR_hip'.*FR_hip_joint"):
        build(path)


def test_a_urdf_that_does_not_parse(tmp_path: Path) -> None:
    (tmp_path / "bad.urdf").write_text("<robot name='x'><link name='a'></robot>")
    path = write(tmp_path, ALIENGO.format(lf="FL_toe", extra="", tables="").replace(
        "pkg://pybullet_data/aliengo/aliengo.urdf", "bad.urdf"))  # fmt: skip
    with pytest.raises(RobotError, match=r"bad\.urdf.*does not parse as XML"):
        build(path)


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        ("foot_radius = true", r"foot_radius must be a number, got True"),
        ("foot_radius = -0.02", r"foot_radius must be > 0, got -0.02"),
        ('foot_radius = "0.02"', r"foot_radius must be a number, got '0.02'"),
        ('knees = "sideways"', r"knees must be one of backward.*'sideways'"),
        ("foot_offset = [0, 0]", r"foot_offset must be \[x, y, z\]"),
        ("radius = 0.02", r"unknown fields \['radius'\]"),
    ],
)
def test_bad_values_name_the_field(tmp_path: Path, extra: str, match: str) -> None:
    with pytest.raises(RobotError, match=match):
        build(aliengo(tmp_path, extra=extra))


@pytest.mark.parametrize(
    ("tables", "match"),
    [
        ('[limits]\n"FR_hip_joint" = [0.5, -0.5, 30]\n', r"limits\.FR_hip_joint: lower 0\.5"),
        ('[limits]\n"FR_hip_joint" = [-0.5, 0.5]\n', r"limits\.FR_hip_joint must be \[lower"),
        ('[limits]\n"FR_hip_joint" = [-0.5, 0.5, 0]\n', r"limits\.FR_hip_joint effort must be"),
        ('[limits]\n"FR_hipjoint" = [-0.5, 0.5, 30]\n', r"limits: no joint 'FR_hipjoint'.*FR_hip"),
        ('[lock]\n"FR_hip_joint" = "zero"\n', r"lock\.FR_hip_joint must be a number"),
        ("[feet2]\n", r"unknown fields \['feet2'\]"),
    ],
)
def test_bad_tables_name_the_field(tmp_path: Path, tables: str, match: str) -> None:
    with pytest.raises(RobotError, match=match):
        build(aliengo(tmp_path, tables=tables))


def test_bad_files(tmp_path: Path) -> None:
    with pytest.raises(RobotError, match=r"not a valid TOML file.*line 1"):
        build(write(tmp_path, "name = \n"))
    with pytest.raises(RobotError, match=r"missing field 'urdf'"):
        build(write(tmp_path, 'name = "x"\n[feet]\nLF = "a"\n'))
    with pytest.raises(RobotError, match=r"feet: no frame for legs \['LH', 'RH'\]"):
        build(write(tmp_path, 'name = "x"\nurdf = "/etc/hostname"\n[feet]\nLF = "a"\nRF = "b"\n'))
    with pytest.raises(RobotError, match=r"feet: unknown legs \['FL'\]"):
        build(write(tmp_path, 'name = "x"\nurdf = "/etc/hostname"\n[feet]\nFL = "a"\n'))
    with pytest.raises(RobotError, match=r"urdf: no file 'nowhere\.urdf'"):
        build(write(tmp_path, 'name = "x"\nurdf = "nowhere.urdf"\n[feet]\n'))
    with pytest.raises(RobotError, match=r"package 'no_such_package_xyz' is not installed"):
        build(write(tmp_path, 'name = "x"\nurdf = "pkg://no_such_package_xyz/a.urdf"\n[feet]\n'))
    with pytest.raises(RobotError, match=r"no robot description file"):
        robots.load(tmp_path / "absent.toml")
    with pytest.raises(RobotError, match=r"unknown robot 'laikago'.*description file"):
        robots.load("laikago")


def test_foot_radius_is_required_without_a_sphere(tmp_path: Path) -> None:
    # FL_lower's collision is a box: the foot frame there has no sphere to take a radius from.
    with pytest.raises(RobotError, match=r"foot_radius is missing.*'FL_lower'.*box"):
        build(aliengo(tmp_path, lf="FL_lower", tables=""))


def test_lock_holds_a_joint_and_the_mass_and_com_stay_pinocchios(tmp_path: Path) -> None:
    robot = build(aliengo(tmp_path, tables='[lock]\n"FR_hip_joint" = 0.1\n'))
    assert robot.nq == 18 and "FR_hip_joint" not in robot.joint_names
    assert robot.leg_joint_names["RF"] == ["FR_upper_joint", "FR_lower_joint"]
    raw = pin.buildModelFromUrdf(robot.urdf_path, pin.JointModelFreeFlyer())
    q_raw = pin.neutral(raw)
    q_raw[:7] = robot.q_standing[:7]
    for j in range(2, raw.njoints):
        jm, name = raw.joints[j], raw.names[j]
        angle = 0.1 if name == "FR_hip_joint" else robot.q_standing[
            robot.model.joints[robot.model.getJointId(name)].idx_q]  # fmt: skip
        if jm.nq == 2:
            q_raw[jm.idx_q : jm.idx_q + 2] = (math.cos(angle), math.sin(angle))
        else:
            q_raw[jm.idx_q] = angle
    expected = pin.centerOfMass(raw, raw.createData(), q_raw, False)
    np.testing.assert_allclose(robot.com(robot.q_standing), expected, atol=1e-12)
    assert robot.mass == pytest.approx(pin.computeTotalMass(raw), abs=1e-12)
    contacts = robot.contact_points(robot.q_standing)
    assert max(abs(float(p[2])) for p in contacts.values()) < 1e-9


def test_limits_override_the_urdf_and_silence_the_placeholder(tmp_path: Path) -> None:
    lines = "".join(
        f'"{leg}_upper_joint" = [-1.5, 3.5, 44.4]\n' for leg in ("FL", "FR", "RL", "RR")
    )
    path = aliengo(tmp_path, tables="[limits]\n" + lines)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RobotWarning)
        robot = robots.load(path)
    lower, upper = robot.joint_limits
    i = robot.joint_names.index("FL_upper_joint")
    assert (lower[i], upper[i]) == (-1.5, 3.5)
    assert (
        robot.model.effortLimit[robot.model.joints[robot.model.getJointId("FL_upper_joint")].idx_v]
        == 44.4
    )
    assert robot.warnings == [] and "[limits]" in robot.joint_limits_source


def test_foot_radius_given_wins_over_the_sphere(tmp_path: Path) -> None:
    robot = build(aliengo(tmp_path, extra="foot_radius = 0.03"))
    assert set(robot.foot_radius.values()) == {0.03}
    assert min(
        float(p[2]) for p in robot.contact_points(robot.q_standing).values()
    ) == pytest.approx(0.0, abs=1e-12)


def test_a_catalog_robot_described_is_the_catalog_robot(tmp_path: Path) -> None:
    """solo12's own URDF and SRDF through a description file give the catalog's solo12."""
    ref = robots.load("solo12")
    files = robots.model_files("solo12")
    spec = robots.SPECS["solo12"]
    limits = "".join(f'"{j}" = [{lo}, {hi}, 2.7]\n' for j, (lo, hi) in spec.limits.items())
    feet = "".join(f'{leg} = "{frame}"\n' for leg, frame in spec.foot_frames.items())
    path = write(
        tmp_path,
        f'name = "my_solo"\nurdf = "{files.urdf}"\nsrdf = "{files.srdf}"\n'
        f'posture = "{files.ref_posture}"\nfoot_radius = {spec.foot_radius}\n'
        f"[feet]\n{feet}[limits]\n{limits}",
    )
    robot = build(path)
    assert robot.nq == ref.nq and robot.mass == ref.mass
    np.testing.assert_allclose(robot.q_standing, ref.q_standing, atol=1e-12)
    for a, b in zip(robot.joint_limits, ref.joint_limits, strict=True):
        np.testing.assert_array_equal(a, b)
    q = ref.q_from_base([0.1, -0.2, 0.3], [0.1, 0.2, -0.3], ref.q_standing[7:] + 0.1)
    np.testing.assert_allclose(robot.com(q), ref.com(q), atol=1e-12)
    for leg, p in ref.contact_points(q).items():
        np.testing.assert_allclose(robot.contact_points(q)[leg], p, atol=1e-12)
    assert not any("standing configuration" in d for d in robot.derivations)
    with pytest.raises(RobotError, match=r"posture: the SRDF has no 'sitting' posture"):
        build(write(tmp_path, path.read_text().replace(files.ref_posture, "sitting"), "b.toml"))


def test_a_leg_that_is_not_abduction_hip_knee_uses_damped_least_squares(tmp_path: Path) -> None:
    """Aliengo with its left front toe on a fourth revolute joint: DLS for that leg, and the
    derived standing pose and the IK still put every foot on its target."""
    import pybullet_data

    urdf = Path(pybullet_data.getDataPath()) / "aliengo" / "aliengo.urdf"
    text = urdf.read_text()
    old = '<joint name="FL_toe_fixed" type="fixed">'
    assert old in text
    text = text.replace(
        old,
        '<joint name="FL_toe_fixed" type="revolute"><axis xyz="0 0 1"/>'
        '<limit effort="10" lower="-0.5" upper="0.5" velocity="1"/>',
    )
    (tmp_path / "aliengo4.urdf").write_text(text)
    robot = build(write(tmp_path, ALIENGO.format(lf="FL_toe", extra="", tables="").replace(
        "pkg://pybullet_data/aliengo/aliengo.urdf", "aliengo4.urdf")))  # fmt: skip
    assert robot.chains["LF"].n == 4 and not robot.chains["LF"].closed_form
    assert any("LF" in d and "damped least squares" in d for d in robot.derivations)
    heights = [float(p[2]) for p in robot.contact_points(robot.q_standing).values()]
    assert max(abs(h) for h in heights) < 1e-7
    base = robot.q_standing[:3] + np.array([0.02, 0.01, -0.03])
    targets = robot.contact_points(robot.q_standing)
    res = robot.leg_ik(base, [0.02, -0.03, 0.05], targets)
    assert res.success, res.message
    for leg, p in robot.contact_points(res.q).items():  # FK of the solution: on target
        np.testing.assert_allclose(p, targets[leg], atol=1e-6)


@pytest.mark.parametrize("kind", ["fixed", "floating"])
def test_a_world_link_at_the_root(tmp_path: Path, kind: str) -> None:
    """A URDF fixed to a 'world' link gets a free flyer there; one with its own floating joint
    keeps it. Either way the robot is the plain URDF's (mass, standing pose, CoM)."""
    import pybullet_data

    urdf = Path(pybullet_data.getDataPath()) / "aliengo" / "aliengo.urdf"
    text = urdf.read_text()
    head = text.index('<link name="trunk">')
    world = (
        f'<link name="world"/><joint name="world_to_trunk" type="{kind}">'
        '<parent link="world"/><child link="trunk"/></joint>'
    )
    (tmp_path / "world.urdf").write_text(text[:head] + world + text[head:])
    plain = build(aliengo(tmp_path))
    robot = build(write(tmp_path, ALIENGO.format(lf="FL_toe", extra="", tables="").replace(
        "pkg://pybullet_data/aliengo/aliengo.urdf", "world.urdf"), "world.toml"))  # fmt: skip
    said = robot.derivations[0]
    assert ("own floating joint" in said) if kind == "floating" else ("'world'" in said)
    assert robot.nq == plain.nq and robot.mass == pytest.approx(plain.mass, abs=1e-12)
    np.testing.assert_allclose(robot.q_standing, plain.q_standing, atol=1e-12)
    np.testing.assert_allclose(robot.com(plain.q_standing), plain.com(plain.q_standing), atol=1e-12)
