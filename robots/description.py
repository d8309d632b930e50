"""Robot description files: a short TOML file that makes any quadruped URDF a ``Robot``.

    name = "my_robot"
    urdf = "my_robot.urdf"        # relative to this file, absolute, or pkg://package/path
    foot_radius = 0.02            # m; optional when the foot's collision geometry is a sphere
    foot_offset = [0, 0, 0]       # m, sphere centre in the foot frame; optional (the sphere's)
    srdf = "my_robot.srdf"        # optional, with posture = "standing" (its name)
    knees = "backward"            # optional: backward, forward, inward, outward
    [feet]                        # leg -> the URDF frame (link or joint) at the foot
    LF = "FL_toe"
    RF = "FR_toe"
    LH = "RL_toe"
    RH = "RR_toe"
    [lock]                        # optional: joints held fixed, rad
    "FL_toe_joint" = 0.0
    [limits]                      # optional overrides: joint = [lower, upper, effort] (rad, N m)
    "FL_hip_joint" = [-0.8, 0.8, 30.0]

``pkg://package/path`` is a file inside an installed Python package (found with importlib,
without importing it), so a description can point at a URDF that a pip package ships. This
module only reads and checks the file (``read_description``); ``robots.described`` builds the
robot. Every error is a ``RobotError`` naming the file, the field and the value.
"""

from __future__ import annotations

import importlib.util
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robots.errors import RobotError
from robots.legs import LEGS
from robots.standing import KNEES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["FIELDS", "PKG_SCHEME", "RobotDescription", "read_description", "resolve_path"]

PKG_SCHEME = "pkg://"
#: Top-level fields of a description file (anything else is an error: a typo must not pass).
FIELDS: tuple[str, ...] = (
    "name", "urdf", "foot_radius", "foot_offset", "srdf", "posture", "knees",
    "feet", "lock", "limits",
)  # fmt: skip


@dataclass(frozen=True)
class RobotDescription:
    """A checked robot description file.

    Attributes:
        path: the description file (absolute).
        name: robot name.
        urdf: the URDF file (absolute, resolved); urdf_field: the value as written.
        feet: leg -> URDF frame name (link or joint), for every leg of ``LEGS``.
        foot_radius: foot sphere radius (m), or None to take the collision sphere's.
        foot_offset: sphere centre in the foot frame (m), or None (the collision sphere's
            centre, else the frame origin).
        srdf: SRDF file (absolute) or None; posture: its posture name.
        knees: knee direction of a derived standing configuration.
        lock: joint -> angle (rad) held fixed.
        limits: joint -> (lower, upper, effort) (rad, rad, N m).
    """

    path: Path
    name: str
    urdf: Path
    urdf_field: str
    feet: dict[str, str]
    foot_radius: float | None = None
    foot_offset: tuple[float, float, float] | None = None
    srdf: Path | None = None
    posture: str = "standing"
    knees: str = "backward"
    lock: dict[str, float] = field(default_factory=dict)
    limits: dict[str, tuple[float, float, float]] = field(default_factory=dict)


def resolve_path(value: str, base: Path, what: str) -> Path:
    """``value`` (a ``pkg://package/path``, an absolute path or one relative to ``base``) as
    an absolute path to an existing file, or ``RobotError`` naming ``what``."""
    if value.startswith(PKG_SCHEME):
        rest = value[len(PKG_SCHEME) :]
        package, _, inner = rest.partition("/")
        if not package or not inner:
            raise RobotError(f"{what}: {value!r} must be pkg://<package>/<path inside it>")
        try:
            spec = importlib.util.find_spec(package)
        except (ImportError, ValueError):
            spec = None
        if spec is None or not spec.submodule_search_locations:
            raise RobotError(
                f"{what}: {value!r}: the Python package {package!r} is not installed "
                f"(pip install the package that ships it; for pybullet_data: pip install "
                f"pybullet)"
            )
        path = Path(next(iter(spec.submodule_search_locations))) / inner
    else:
        path = Path(os.path.expandvars(value)).expanduser()
        if not path.is_absolute():
            path = base / path
    path = path.resolve()
    if not path.is_file():
        raise RobotError(f"{what}: no file {value!r} (looked for {path})")
    return path


def _real(value: Any, what: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotError(f"{what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise RobotError(f"{what} must be finite, got {value!r}")
    if positive and v <= 0.0:
        raise RobotError(f"{what} must be > 0, got {value!r}")
    return v


def _text(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise RobotError(f"{what} must be a non-empty string, got {value!r}")
    return value


def _table(value: Any, what: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise RobotError(f"{what} must be a table ([{what}] with key = value lines), got {value!r}")
    return value


def _feet(value: Any, where: str) -> dict[str, str]:
    feet = _table(value, f"{where}: feet")
    unknown = sorted(set(feet) - set(LEGS))
    if unknown:
        raise RobotError(
            f"{where}: feet: unknown legs {unknown}; the legs are {', '.join(LEGS)} (left "
            "front, right front, left hind, right hind)"
        )
    missing = [leg for leg in LEGS if leg not in feet]
    if missing:
        raise RobotError(f"{where}: feet: no frame for legs {missing}; give all of {LEGS}")
    return {leg: _text(feet[leg], f"{where}: feet.{leg}") for leg in LEGS}


def _limits(value: Any, where: str) -> dict[str, tuple[float, float, float]]:
    out = {}
    for joint, lim in _table(value, f"{where}: limits").items():
        what = f"{where}: limits.{joint}"
        if not isinstance(lim, list) or len(lim) != 3:
            raise RobotError(f"{what} must be [lower, upper, effort] (rad, rad, N m), got {lim!r}")
        lo = _real(lim[0], f"{what} lower")
        hi = _real(lim[1], f"{what} upper")
        effort = _real(lim[2], f"{what} effort", positive=True)
        if not lo < hi:
            raise RobotError(f"{what}: lower {lo} must be below upper {hi}")
        out[str(joint)] = (lo, hi, effort)
    return out


def read_description(path: str | os.PathLike[str]) -> RobotDescription:
    """Read and check the robot description file ``path`` (TOML); files it names must exist.

    Raises:
        RobotError: the file is missing or is not TOML (with the line), a field is unknown,
            missing or of the wrong type or range, or a file it names does not exist.
    """
    file = Path(path).expanduser().resolve()
    where = str(file)
    try:
        raw = file.read_bytes()
    except OSError as exc:
        why = exc.strerror
        raise RobotError(f"robot description {str(path)!r}: cannot read it ({why})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise RobotError(f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise RobotError(f"{where}: not a valid TOML file: {exc}") from None
    unknown = sorted(set(data) - set(FIELDS))
    if unknown:
        raise RobotError(f"{where}: unknown fields {unknown}; the fields are {', '.join(FIELDS)}")
    for required in ("name", "urdf", "feet"):
        if required not in data:
            raise RobotError(f"{where}: missing field {required!r} (required: name, urdf, [feet])")
    base = file.parent
    urdf_field = _text(data["urdf"], f"{where}: urdf")
    urdf = resolve_path(urdf_field, base, f"{where}: urdf")
    radius = data.get("foot_radius")
    offset = data.get("foot_offset")
    if offset is not None:
        if not isinstance(offset, list) or len(offset) != 3:
            raise RobotError(f"{where}: foot_offset must be [x, y, z] (m), got {offset!r}")
        offset = tuple(_real(v, f"{where}: foot_offset[{i}]") for i, v in enumerate(offset))
    srdf = data.get("srdf")
    knees = data.get("knees", "backward")
    if knees not in KNEES:
        raise RobotError(f"{where}: knees must be one of {', '.join(KNEES)}, got {knees!r}")
    lock = {
        str(joint): _real(angle, f"{where}: lock.{joint}")
        for joint, angle in _table(data.get("lock", {}), f"{where}: lock").items()
    }
    return RobotDescription(
        path=file,
        name=_text(data["name"], f"{where}: name"),
        urdf=urdf,
        urdf_field=urdf_field,
        feet=_feet(data["feet"], where),
        foot_radius=None if radius is None else _real(radius, f"{where}: foot_radius", True),
        foot_offset=offset,
        srdf=None if srdf is None else resolve_path(_text(srdf, f"{where}: srdf"), base, "srdf"),
        posture=_text(data.get("posture", "standing"), f"{where}: posture"),
        knees=knees,
        lock=lock,
        limits=_limits(data.get("limits", {}), where),
    )
