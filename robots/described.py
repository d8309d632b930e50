"""A ``Robot`` from a robot description file (``robots.description``) and any quadruped URDF.

What the file does not say is derived and said in ``Robot.derivations``: the floating base
(a free-flyer joint at the URDF's root link: URDFs of walking robots have a fixed base), the
foot spheres (from the foot links' collision spheres), the legs' joint chains from the feet up
to the trunk and their IK (``robots.model``), and, without an SRDF, a standing configuration
(``robots.standing``). Joint limits that look like placeholders (``robots.urdf``) are listed
in ``Robot.warnings`` with the ``[limits]`` line that overrides them. Meshes are not read.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from robots.catalog import RobotSpec
from robots.description import RobotDescription, read_description
from robots.errors import RobotError
from robots.legs import LEGS
from robots.model import Robot, RobotParts
from robots.urdf import UrdfText, close_names, prepare

__all__ = ["build_model", "foot_spheres", "from_description"]


def from_description(path: str | os.PathLike[str] | RobotDescription) -> Robot:
    """A new ``Robot`` (not cached; ``robots.load(path)`` caches) from a description file.

    Raises:
        RobotError: the file or its URDF is bad; the message names the field and the value.
    """
    desc = path if isinstance(path, RobotDescription) else read_description(path)
    where = str(desc.path)
    text = prepare(desc.urdf, desc.limits, set(desc.lock))
    derivations: list[str] = []
    model = build_model(desc, text, derivations)
    radius, offset, foot_text = foot_spheres(desc, text, model)
    derivations += foot_text
    q_ref = None
    srdf = ""
    if desc.srdf is not None:
        q_ref = _srdf_posture(desc, model)
        srdf = str(desc.srdf)
    overridden = [j for j in desc.limits if model.existJointName(j)]
    limits_source = f"the URDF ({desc.urdf.name})"
    if overridden:
        limits_source += f"; [limits] of {where} for {', '.join(overridden)}"
    groups: dict[str, list[str]] = {}
    for joint, why in text.placeholders.items():
        if model.existJointName(joint):
            groups.setdefault(why, []).append(joint)
    warnings = []
    if groups:
        listed = "; ".join(f"{why}: {', '.join(joints)}" for why, joints in groups.items())
        warnings.append(
            f"placeholder joint limits ({listed}); set the real ones in {where} as [limits] "
            '"joint" = [lower, upper, effort] (rad, rad, N m)'
        )
        limits_source += " (placeholders: see warnings)"
    spec = RobotSpec(
        name=desc.name,
        loader="",
        foot_frames=dict(desc.feet),
        foot_radius=radius["LF"],
        foot_offset=(float(offset["LF"][0]), float(offset["LF"][1]), float(offset["LF"][2])),
        limits={j: (lo, hi) for j, (lo, hi, _) in desc.limits.items()},
        limits_source=limits_source,
        foot_source="; ".join(foot_text) if foot_text else f"foot_radius of {where}",
        efforts={j: e for j, (_, _, e) in desc.limits.items() if model.existJointName(j)},
        efforts_source=limits_source,
    )
    parts = RobotParts(
        spec=spec,
        model=model,
        source=where,
        urdf_path=str(desc.urdf),
        srdf_path=srdf,
        package_dirs=[str(desc.urdf.parent)],
        foot_radius=radius,
        foot_offset=offset,
        q_reference=q_ref,
        knees=desc.knees,
        derivations=derivations,
        warnings=warnings,
    )
    return Robot(parts)


def build_model(desc: RobotDescription, text: UrdfText, derivations: list[str]) -> Any:
    """The Pinocchio model (free-flyer root, locked joints removed, limits set)."""
    import pinocchio as pin

    try:
        if text.floating:
            model = pin.buildModelFromXML(text.xml)
        else:
            model = pin.buildModelFromXML(text.xml, pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise RobotError(f"urdf {str(desc.urdf)!r}: Pinocchio cannot build it: {exc}") from None
    effort = model.effortLimit.copy()
    for joint in text.no_effort:
        effort[model.joints[model.getJointId(joint)].idx_v] = np.inf
    model.effortLimit = effort
    if text.floating:
        derivations.append(f"floating base: the URDF's own floating joint at {text.root!r}")
    else:
        derivations.append(
            f"floating base: a free-flyer joint added at the root link {text.root!r} (the URDF "
            "has a fixed base)"
        )
    if model.njoints < 2 or not model.joints[1].shortname().startswith("JointModelFreeFlyer"):
        raise RobotError(f"urdf {str(desc.urdf)!r}: its root joint is not a free flyer")
    for leg in LEGS:
        frame = desc.feet[leg]
        if not model.existFrame(frame):
            frames = [str(f.name) for f in model.frames if str(f.name) != "universe"]
            raise RobotError(
                f"{desc.path}: feet.{leg}: no frame {frame!r} in {desc.urdf.name}"
                f"{close_names(frame, frames, 'frames (links and joints)')}"
            )
    if not desc.lock:
        return model
    q = pin.neutral(model)
    ids = []
    for joint, angle in desc.lock.items():
        if not model.existJointName(joint):
            names = [str(n) for n in model.names[2:]]
            raise RobotError(
                f"{desc.path}: lock.{joint}: no movable joint {joint!r} in {desc.urdf.name}"
                f"{close_names(joint, names)}"
            )
        jid = int(model.getJointId(joint))
        jm = model.joints[jid]
        if jm.nq != 1:
            raise RobotError(f"{desc.path}: lock.{joint}: a {jm.shortname()}, not a 1-dof joint")
        q[jm.idx_q] = angle
        ids.append(jid)
    return pin.buildReducedModel(model, ids, q)


def _foot_link(text: UrdfText, frame: str) -> str:
    """The link at a foot frame: the frame itself when it is a link, else the joint's child."""
    if frame in text.links:
        return frame
    joint = text.joints.get(frame)
    return joint.child if joint is not None else frame


def foot_spheres(
    desc: RobotDescription, text: UrdfText, model: Any
) -> tuple[dict[str, float], dict[str, np.ndarray], list[str]]:
    """leg -> foot radius (m), leg -> sphere centre in the foot frame (m), and what was
    derived (one sentence a leg whose sphere came from the URDF)."""
    radius: dict[str, float] = {}
    offset: dict[str, np.ndarray] = {}
    said = []
    for leg in LEGS:
        link = _foot_link(text, desc.feet[leg])
        sphere = text.spheres.get(link)
        if desc.foot_radius is not None:
            radius[leg] = desc.foot_radius
        elif sphere is not None:
            radius[leg] = sphere.radius
        else:
            kinds = ", ".join(text.collision_kinds.get(link, [])) or "no collision geometry"
            raise RobotError(
                f"{desc.path}: foot_radius is missing and the foot link {link!r} "
                f"(feet.{leg} = {desc.feet[leg]!r}) has {kinds}, not a sphere: set "
                "foot_radius = <m>"
            )
        if desc.foot_offset is not None:
            offset[leg] = np.array(desc.foot_offset, dtype=float)
        elif sphere is not None:
            offset[leg] = np.array(sphere.centre, dtype=float)
        else:
            offset[leg] = np.zeros(3)
        if sphere is not None and (desc.foot_radius is None or desc.foot_offset is None):
            said.append(
                f"foot {leg}: the collision sphere of link {link!r} (radius "
                f"{sphere.radius:.4f} m, centre {list(sphere.centre)} m)"
                + ("" if desc.foot_radius is None else f"; radius {desc.foot_radius} m as given")
            )
    return radius, offset, said


def _srdf_posture(desc: RobotDescription, model: Any) -> np.ndarray:
    import pinocchio as pin

    try:
        pin.loadReferenceConfigurations(model, str(desc.srdf), False)
    except (RuntimeError, ValueError) as exc:
        raise RobotError(f"{desc.path}: srdf {str(desc.srdf)!r} does not load: {exc}") from None
    if desc.posture not in model.referenceConfigurations:
        have = ", ".join(str(e.key()) for e in model.referenceConfigurations) or "none"
        raise RobotError(
            f"{desc.path}: posture: the SRDF has no {desc.posture!r} posture (it has: {have})"
        )
    return np.array(model.referenceConfigurations[desc.posture], dtype=float)
