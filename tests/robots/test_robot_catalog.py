"""The catalog's foot geometry against the URDF text (collision spheres read with an XML
parser, no Pinocchio), and its documented limits against the URDFs they replace."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import robots
from robots.catalog import SPECS


def urdf_root(name: str) -> ET.Element:
    return ET.parse(robots.model_files(name).urdf).getroot()


def foot_link(root: ET.Element, frame: str) -> ET.Element:
    for link in root.findall("link"):
        if link.get("name") == frame:
            return link
    raise AssertionError(f"no link {frame}")


@pytest.mark.parametrize(
    "name", [n for n in robots.KNOWN + robots.WITH_ARMS if n not in ("solo12", "solo8", "go2")]
)
def test_foot_sphere_matches_urdf(name: str) -> None:
    spec = SPECS[name]
    root = urdf_root(name)
    for frame in spec.foot_frames.values():
        spheres = []
        for col in foot_link(root, frame).findall("collision"):
            geom = col.find("geometry")
            sphere = geom.find("sphere") if geom is not None else None
            if sphere is None:
                continue
            origin = col.find("origin")
            xyz = (
                [0.0, 0.0, 0.0]
                if origin is None
                else [float(v) for v in origin.get("xyz", "0 0 0").split()]
            )
            spheres.append((float(sphere.get("radius")), xyz))
        assert len(spheres) == 1, (name, frame, spheres)
        radius, xyz = spheres[0]
        assert spec.foot_radius == radius
        np.testing.assert_allclose(spec.foot_offset, xyz, atol=0)


@pytest.mark.parametrize("name", ["solo12", "solo8", "go2"])
def test_mesh_feet_are_meshes(name: str) -> None:
    """The robots whose feet the catalog models as spheres do have mesh feet in the URDF."""
    root = urdf_root(name)
    for frame in SPECS[name].foot_frames.values():
        kinds = {
            g.tag
            for col in foot_link(root, frame).findall("collision")
            for g in col.find("geometry")
        }
        assert kinds == {"mesh"}, kinds


@pytest.mark.parametrize("name", robots.KNOWN + robots.WITH_ARMS)
def test_catalog_limits_replace_urdf_placeholders(name: str) -> None:
    """Each replaced limit is narrower than the URDF's, and every leg joint's URDF limit left
    alone is already narrower than a full turn either way (no placeholder survives); arm
    joints keep their URDF limits."""
    root = urdf_root(name)
    urdf = {}
    for joint in root.findall("joint"):
        lim = joint.find("limit")
        if joint.get("type") == "revolute" and lim is not None:
            urdf[joint.get("name")] = (float(lim.get("lower")), float(lim.get("upper")))
    spec = SPECS[name]
    for joint, (lo, hi) in spec.limits.items():
        ulo, uhi = urdf[joint]
        assert ulo <= lo < hi <= uhi, (joint, (lo, hi), (ulo, uhi))
    robot = robots.load(name)
    legs = {j for names in robot.leg_joint_names.values() for j in names}
    lo, hi = robot.joint_limits
    for i, joint in enumerate(robot.joint_names):
        if joint not in spec.limits:
            ulo, uhi = urdf[joint]
            assert (lo[i], hi[i]) == (ulo, uhi)
            if joint in legs:
                assert -2 * np.pi < ulo < uhi < 2 * np.pi, (joint, ulo, uhi)
    assert spec.limits_source


def test_placeholders_were_there() -> None:
    """The reason for the catalog: solo ships +-10 rad, ANYmal B +-9.42 rad."""
    for name, bound in (("solo12", 10.0), ("solo8", 10.0), ("anymal", 9.42)):
        root = urdf_root(name)
        lims = [
            joint.find("limit")
            for joint in root.findall("joint")
            if joint.get("type") == "revolute"
        ]
        assert all(float(lim.get("upper")) == pytest.approx(bound, abs=0.01) for lim in lims)
