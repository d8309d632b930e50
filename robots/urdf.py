"""Reading a user's URDF for ``robots.described``: the joints, links and foot spheres, and the
text handed to Pinocchio with the description's limits written in.

Pinocchio models a ``continuous`` joint with two coordinates (cos, sin); the crawl planner and
the leg IK want one angle a joint, so a continuous joint becomes ``revolute`` with the
``[limits]`` of the description, else one turn (-pi..pi, reported as a placeholder). No mesh
is read. Units: metres, radians, newton metres.
"""

from __future__ import annotations

import difflib
import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from robots.errors import RobotError

__all__ = [
    "PLACEHOLDER_ANGLE",
    "PLACEHOLDER_EFFORT",
    "Sphere",
    "UrdfJoint",
    "UrdfText",
    "close_names",
    "prepare",
]

PLACEHOLDER_ANGLE = 2.0 * math.pi  #: |limit| (rad) from which a limit counts as a placeholder
PLACEHOLDER_EFFORT = 1000.0  #: effort (N m) from which an effort limit counts as a placeholder
MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Sphere:
    """A collision sphere: radius (m) and centre (m) in its link's frame."""

    radius: float
    centre: tuple[float, float, float]


@dataclass(frozen=True)
class UrdfJoint:
    """A URDF joint: type, parent and child link names."""

    name: str
    type: str
    parent: str
    child: str


@dataclass
class UrdfText:
    """A URDF ready for ``pinocchio.buildModelFromXML``, and what was read from it.

    Attributes:
        xml: the URDF text with the limit overrides written in and continuous joints made
            revolute.
        robot_name: the URDF's ``<robot name>``.
        root: the root link (the trunk, or a dummy link fixed to it).
        floating: True when the URDF already has a floating joint at its root.
        joints: joint name -> ``UrdfJoint``; links: link names.
        spheres: link -> its first collision sphere.
        collision_kinds: link -> the geometry kinds of its collision elements.
        continuous: joints converted from continuous to revolute.
        no_effort: joints given a limit element with effort 0 only because the URDF parser
            needs one (their effort limit is unknown: set it to infinity after parsing).
        placeholders: joint -> what looks like a placeholder ("upper 10 rad", ...).
    """

    xml: str
    robot_name: str
    root: str
    floating: bool
    joints: dict[str, UrdfJoint]
    links: list[str]
    spheres: dict[str, Sphere] = field(default_factory=dict)
    collision_kinds: dict[str, list[str]] = field(default_factory=dict)
    continuous: list[str] = field(default_factory=list)
    no_effort: list[str] = field(default_factory=list)
    placeholders: dict[str, str] = field(default_factory=dict)


def _xyz(text: str | None, what: str) -> tuple[float, float, float]:
    if not text:
        return (0.0, 0.0, 0.0)
    try:
        vals = [float(v) for v in text.split()]
    except ValueError:
        raise RobotError(f"{what}: xyz {text!r} is not three numbers") from None
    if len(vals) != 3:
        raise RobotError(f"{what}: xyz {text!r} is not three numbers")
    return (vals[0], vals[1], vals[2])


def _spheres(root: ET.Element, where: str) -> tuple[dict[str, Sphere], dict[str, list[str]]]:
    spheres: dict[str, Sphere] = {}
    kinds: dict[str, list[str]] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        for col in link.findall("collision"):
            geom = col.find("geometry")
            if geom is None or len(geom) == 0:
                continue
            shape = geom[0]
            kinds.setdefault(name, []).append(shape.tag)
            if shape.tag == "sphere" and name not in spheres:
                origin = col.find("origin")
                centre = _xyz(origin.get("xyz") if origin is not None else None, where)
                try:
                    radius = float(shape.get("radius", "nan"))
                except ValueError:
                    radius = math.nan
                if not radius > 0.0:
                    raise RobotError(
                        f"{where}: link {name}: bad sphere radius {shape.get('radius')!r}"
                    )
                spheres[name] = Sphere(radius, centre)
    return spheres, kinds


def _limit_values(limit: ET.Element | None) -> tuple[float | None, float | None, float | None]:
    def num(key: str) -> float | None:
        if limit is None or limit.get(key) is None:
            return None
        try:
            return float(limit.get(key, ""))
        except ValueError:
            return math.nan

    return num("lower"), num("upper"), num("effort")


def _placeholder(lo: float | None, hi: float | None, effort: float | None) -> str:
    bad = []
    for label, v in (("lower", lo), ("upper", hi)):
        if v is None:
            bad.append(f"no {label} limit")
        elif not abs(v) < PLACEHOLDER_ANGLE:
            bad.append(f"{label} {v:g} rad")
    if effort is None or effort == 0.0:
        bad.append("no effort limit")
    elif not effort < PLACEHOLDER_EFFORT:
        bad.append(f"effort {effort:g} N m")
    return ", ".join(bad)


def prepare(
    path: Path,
    limits: dict[str, tuple[float, float, float]],
    locked: set[str],
) -> UrdfText:
    """Read the URDF ``path``, write ``limits`` (joint -> (lower, upper, effort)) into it and
    turn its continuous joints into revolute ones (one turn unless ``limits`` say).

    ``locked`` joints are left out of the placeholder report. Raises ``RobotError`` when the
    file is not a URDF or a limit names a joint it lacks.
    """
    where = f"urdf {str(path)!r}"
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotError(f"{where}: does not parse as XML: {exc}") from None
    except OSError as exc:
        raise RobotError(f"{where}: cannot read it ({exc.strerror})") from None
    if root.tag != "robot":
        raise RobotError(f"{where}: the root element is <{root.tag}>, not <robot>")
    links = [link.get("name", "") for link in root.findall("link")]
    if not links:
        raise RobotError(f"{where}: no <link> element")
    joints: dict[str, UrdfJoint] = {}
    children: set[str] = set()
    out = UrdfText("", root.get("name", ""), "", False, joints, links)
    for elem in root.findall("joint"):
        name = elem.get("name", "")
        parent, child = elem.find("parent"), elem.find("child")
        if parent is None or child is None:
            raise RobotError(f"{where}: joint {name!r} has no <parent> or <child>")
        joint = UrdfJoint(name, elem.get("type", ""), parent.get("link", ""), child.get("link", ""))
        joints[name] = joint
        children.add(joint.child)
        if joint.type not in MOVABLE:
            continue
        limit = elem.find("limit")
        if name in limits:
            lo, hi, effort = limits[name]
            if limit is None:
                limit = ET.SubElement(elem, "limit", {"velocity": "0", "effort": "0"})
            limit.set("lower", repr(lo))
            limit.set("upper", repr(hi))
            limit.set("effort", repr(effort))
        if limit is not None:
            for key in ("effort", "velocity"):  # the URDF parser needs both
                if limit.get(key) is None:
                    limit.set(key, "0")
                    if key == "effort":
                        out.no_effort.append(name)
        if joint.type == "continuous":
            elem.set("type", "revolute")
            out.continuous.append(name)
            if limit is None:
                limit = ET.SubElement(elem, "limit", {"velocity": "0", "effort": "0"})
                out.no_effort.append(name)
            if name not in limits:
                limit.set("lower", repr(-math.pi))
                limit.set("upper", repr(math.pi))
                if name not in locked:
                    text = "continuous joint: no angle limits (held to one turn, -pi..pi)"
                    extra = _placeholder(-1.0, 1.0, _limit_values(limit)[2])
                    out.placeholders[name] = text + (f", {extra}" if extra else "")
                continue
        if name not in limits and name not in locked:
            text = _placeholder(*_limit_values(limit))
            if text:
                out.placeholders[name] = text
    unknown = sorted(set(limits) - set(joints))
    if unknown:
        raise RobotError(
            f"limits: no joint {unknown[0]!r} in {path}{close_names(unknown[0], joints)}"
        )
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        raise RobotError(f"{where}: {len(roots)} root links {roots[:5]}, a URDF has one")
    out.root = roots[0]
    out.floating = any(j.type == "floating" and j.parent == out.root for j in joints.values())
    out.spheres, out.collision_kinds = _spheres(root, where)
    out.xml = ET.tostring(root, encoding="unicode")
    return out


def close_names(name: str, options: Iterable[str], kind: str = "joints") -> str:
    """For error messages: '; closest: a, b' (difflib) and the first names of ``options``."""
    names = sorted(set(options))
    close = difflib.get_close_matches(name, names, n=5, cutoff=0.4)
    listed = ", ".join(names[:60]) + (", ..." if len(names) > 60 else "")
    text = f"; closest: {', '.join(close)}" if close else ""
    return f"{text}; {kind}: {listed}"
