"""``robots.load``: a robot by catalog name or by robot description file, built once and cached.

Catalog robots come from example-robot-data: the model is built with
``pinocchio.buildModelFromUrdf`` (free-flyer root) and the SRDF reference postures; the URDF
and SRDF paths come from the path attributes of example_robot_data's loader classes, whose
``load`` is never called. No geometry model (visual or collision) is built, so loading takes
milliseconds. A path to a ``.toml`` description file goes to ``robots.described``.
"""

from __future__ import annotations

import os
import threading
import warnings
from dataclasses import dataclass
from os.path import join
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from robots.catalog import KNOWN, LEGS, SPECS, WITH_ARMS, RobotSpec
from robots.described import from_description
from robots.errors import RobotError, RobotWarning
from robots.model import Robot, RobotParts
from robots.payload import check_payload

__all__ = ["ModelFiles", "build", "clear_cache", "is_description_path", "load", "model_files"]

_CACHE: dict[object, Robot] = {}
_LOCK = threading.Lock()


@dataclass(frozen=True)
class ModelFiles:
    """A catalog robot's files: URDF, SRDF, mesh package folders, SRDF posture name."""

    urdf: str
    srdf: str
    package_dirs: list[str]
    ref_posture: str


def catalog_spec(name: object) -> RobotSpec:
    """The catalog entry of ``name``, or ``RobotError`` listing the known robots."""
    if not isinstance(name, str) or name not in SPECS:
        raise RobotError(
            f"unknown robot {name!r}; known robots: {', '.join(KNOWN)} "
            f"(with an arm: {', '.join(WITH_ARMS)}), or a path to a robot description "
            "file (.toml)"
        )
    return SPECS[name]


def model_files(name: str) -> ModelFiles:
    """URDF and SRDF paths of a catalog robot, from its example_robot_data loader class."""
    spec = catalog_spec(name)
    from example_robot_data import robots_loader
    from example_robot_data.utils import getModelPath

    loader = getattr(robots_loader, spec.loader)
    urdf_rel = join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    root = getModelPath(urdf_rel)
    return ModelFiles(
        urdf=join(root, urdf_rel),
        srdf=join(root, loader.path, loader.srdf_subpath, loader.srdf_filename),
        package_dirs=[join(root, "../..")],
        ref_posture=loader.ref_posture,
    )


def is_description_path(name: str | os.PathLike[str]) -> bool:
    """True when ``name`` names a description file rather than a catalog robot: a path
    object, a string ending in ``.toml`` or one holding a path separator."""
    if isinstance(name, os.PathLike):
        return True
    return isinstance(name, str) and (name.endswith(".toml") or os.sep in name or "/" in name)


def build_catalog(name: str) -> Robot:
    """A new ``Robot`` for the catalog robot ``name`` (not cached)."""
    import pinocchio as pin

    spec = catalog_spec(name)
    files = model_files(name)
    model = pin.buildModelFromUrdf(files.urdf, pin.JointModelFreeFlyer())
    pin.loadReferenceConfigurations(model, files.srdf, False)
    if files.ref_posture not in model.referenceConfigurations:
        raise RobotError(f"{name}: the SRDF has no {files.ref_posture!r} posture")
    lower = model.lowerPositionLimit.copy()
    upper = model.upperPositionLimit.copy()
    for joint, (lo, hi) in spec.limits.items():
        if not model.existJointName(joint):
            raise RobotError(f"{name}: catalog limit for unknown joint {joint!r}")
        iq = model.joints[model.getJointId(joint)].idx_q
        lower[iq], upper[iq] = lo, hi
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    parts = RobotParts(
        spec=spec,
        model=model,
        source=name,
        urdf_path=files.urdf,
        srdf_path=files.srdf,
        package_dirs=files.package_dirs,
        foot_radius={leg: spec.foot_radius for leg in LEGS},
        foot_offset={leg: np.array(spec.foot_offset, dtype=float) for leg in LEGS},
        q_reference=np.array(model.referenceConfigurations[files.ref_posture], dtype=float),
    )
    return Robot(parts)


def build(name: str | os.PathLike[str]) -> Robot:
    """A new ``Robot`` (not cached): a catalog name or a description file path."""
    if is_description_path(name):
        return from_description(name)
    return build_catalog(str(name))


def _key(name: str | os.PathLike[str]) -> object:
    if not is_description_path(name):
        return name
    path = Path(name).expanduser().resolve()
    try:
        st = path.stat()
    except OSError as exc:
        why = exc.strerror
        raise RobotError(f"robot: no robot description file {str(name)!r} ({why})") from None
    return (str(path), st.st_mtime_ns, st.st_size)


def load(
    name: str | os.PathLike[str],
    *,
    payload: tuple[float, ArrayLike] | None = None,
) -> Robot:
    """The robot ``name``: one of ``robots.KNOWN`` or ``robots.WITH_ARMS``, or the path of a
    robot description file (``.toml``, see ``robots.described``); built once and cached
    (a description file again when it changes). ``payload`` ``(kg, (x, y, z) m)``, base
    frame, gives the robot carrying that point mass (``Robot.with_payload``), cached apart
    from the plain robot.

    The returned object is shared between callers: treat it as read-only (its ``data``
    buffer is scratch space for its own methods). Raises ``RobotError`` for an unknown name
    or a bad description file; a description's placeholders are issued as ``RobotWarning``
    on the first load.
    """
    if not is_description_path(name):
        catalog_spec(name)
    if payload is not None:
        mass, point = payload
        checked = check_payload(mass, np.asarray(point, dtype=float).reshape(-1).tolist())
        pkey = (_key(name), checked)
        with _LOCK:
            carried = _CACHE.get(pkey)
        if carried is None:
            carried = load(name).with_payload(*checked)
            with _LOCK:
                carried = _CACHE.setdefault(pkey, carried)
        return carried
    key = _key(name)
    with _LOCK:
        robot = _CACHE.get(key)
    if robot is None:
        robot = build(name)
        for text in robot.warnings:
            warnings.warn(f"{robot.name}: {text}", RobotWarning, stacklevel=2)
        with _LOCK:
            robot = _CACHE.setdefault(key, robot)
    return robot


def clear_cache() -> None:
    """Forget every loaded robot (for tests)."""
    with _LOCK:
        _CACHE.clear()
