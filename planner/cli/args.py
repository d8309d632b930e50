"""Argument parsing shared by every ``crawlstance`` sub-command.

One reader a kind of input: ``read_q`` (configuration files), ``floats`` (comma-separated numbers,
negative ones included), ``load_robot`` (a robot name or description, through ``robots.load``),
``add_payload_argument`` and ``payload`` (``--payload M@X,Y,Z``), ``load_terrain`` (a terrain
spec) and ``Outputs`` (the files a command writes, checked before any work is done). Every
error is a :class:`stability.errors.InputError` naming the flag and the value.
"""

from __future__ import annotations

import argparse
import math
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stability.errors import InputError
from stability.io import read_json, read_text, real_array

FloatArray = NDArray[np.float64]

#: Flags whose value is a list of numbers that may start with a minus sign (``--goal -0.4,0``).
NUMERIC_FLAGS = ("--goal", "--start", "--base", "--at", "--payload")


def numeric_argv(argv: Sequence[str]) -> list[str]:
    """``argv`` with ``--goal -0.4,0`` joined into ``--goal=-0.4,0`` so that argparse does not take
    a negative number for an option."""
    out: list[str] = []
    args = list(argv)
    i = 0
    while i < len(args):
        a = args[i]
        if a in NUMERIC_FLAGS and i + 1 < len(args) and re.match(r"^-[\d.]", args[i + 1]):
            out.append(f"{a}={args[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def floats(text: str, flag: str, counts: Iterable[int] | None = None) -> list[float]:
    """Comma-separated finite numbers (``"-0.4,0"``); ``counts`` are the accepted lengths."""
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{flag}: expected comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise InputError(f"{flag}: numbers must be finite, got {text!r}")
    allowed = tuple(counts) if counts is not None else None
    if allowed is not None and len(vals) not in allowed:
        names = [str(n) for n in allowed]
        want = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]
        raise InputError(f"{flag}: expected {want} comma-separated numbers, got {text!r}")
    return vals


def point(text: str) -> tuple[float, float]:
    """argparse ``type`` for an ``X,Y`` point in metres (negative coordinates welcome)."""
    try:
        x, y = floats(text, "point", (2,))
    except InputError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    return x, y


def pose(text: str) -> tuple[float, ...]:
    """argparse ``type`` for ``X,Y`` (m) or ``X,Y,YAW`` (m, m, degrees; world frame, z up),
    negative values welcome; returned as ``(x, y)`` or ``(x, y, yaw)`` with the yaw in radians
    (the planner's API)."""
    try:
        vals = floats(text, "pose", (2, 3))
    except InputError:
        raise argparse.ArgumentTypeError(
            f"expected X,Y (m) or X,Y,YAW (m, m, degrees), got {text!r}"
        ) from None
    if len(vals) == 3:
        if abs(vals[2]) > 36000.0:
            raise argparse.ArgumentTypeError(f"yaw {vals[2]!r} degrees is not an angle")
        return vals[0], vals[1], math.radians(vals[2])
    return vals[0], vals[1]


def edges_list(text: str, flag: str = "--edges") -> tuple[int, ...]:
    """Comma-separated pyramid sizes, each an integer >= 3 (``"4,8,16"``)."""
    try:
        out = tuple(int(e) for e in text.split(",") if e.strip())
    except ValueError:
        raise InputError(f"{flag}: expected integers like 8 or 4,8,16, got {text!r}") from None
    if any(e < 3 for e in out):
        raise InputError(f"{flag}: pyramid sizes must be >= 3, got {text!r}")
    return out


def legs(text: str | None, flag: str = "--stance") -> list[str] | None:
    """Leg names from ``"LF,RF,LH"`` (upper-cased), or None when the flag was not given."""
    if text is None:
        return None
    out = [s.strip().upper() for s in text.split(",") if s.strip()]
    if not out:
        raise InputError(f"{flag}: give legs like LF,RF,LH")
    return out


def read_q(path: str | Path, nq: int, flag: str = "--q") -> FloatArray:
    """A configuration (nq,) from a file: JSON (a list of numbers or an object with ``q``), a
    ``.npy`` array or plain text of whitespace-separated numbers.

    Read strictly: strings, booleans, complex numbers, nested lists and non-finite values are
    refused, and the base quaternion ``q[3:7]`` (x y z w) must be unit."""
    p = Path(path)
    if p.suffix == ".npy":
        data: Any = _read_npy(p, flag)
    else:
        text = read_text(p, flag)
        if text.lstrip()[:1] in ("[", "{"):
            data = read_json(p, flag)
            if isinstance(data, dict):
                if "q" not in data:
                    raise InputError(f"{flag} {p}: the JSON object has no field 'q'")
                data = data["q"]
        else:
            try:
                data = [float(v) for v in text.split()]
            except ValueError:
                raise InputError(f"{flag} {p}: not JSON and not a list of numbers") from None
    q = real_array(data, f"{flag} {p}", (-1,))
    if q.size != nq:
        raise InputError(
            f"{flag} {p}: expected {nq} numbers for this robot (nq = {nq}), got {q.size}"
        )
    if q.size >= 7:
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > 1e-3:
            raise InputError(
                f"{flag} {p}: base quaternion q[3:7] (x y z w) must be unit, has norm {norm:.6g}"
            )
    return q


def _read_npy(p: Path, flag: str) -> FloatArray:
    if not p.is_file():
        raise InputError(f"{flag} {p}: no such file")
    try:
        arr = np.load(p, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"{flag} {p}: not a numpy file ({exc})") from None
    if not isinstance(arr, np.ndarray) or arr.ndim != 1:
        shape = getattr(arr, "shape", None)
        raise InputError(f"{flag} {p}: expected a 1-D array of numbers, got shape {shape}")
    return arr


def load_robot(name: str, flag: str = "--robot", payload_text: str | None = None) -> Any:
    """``robots.load(name, payload=...)``: the one robot-name rule for every command; its errors
    name the flag. ``payload_text``: the ``--payload`` value (``M@X,Y,Z``) or None."""
    import robots
    from robots.errors import RobotError

    carried = payload(payload_text)
    try:
        return robots.load(name, payload=carried)
    except RobotError as exc:
        raise InputError(f"{flag}: {exc}") from exc


PAYLOAD_HELP = (
    "a point mass the robot carries on its base: M@X,Y,Z (kg @ m in the base frame, the "
    "URDF root link's), e.g. 3.0@0.1,0,0.05; it is in the CoM and the weight everywhere"
)


def add_payload_argument(p: argparse.ArgumentParser, extra_help: str = "") -> None:
    """The ``--payload M@X,Y,Z`` flag."""
    p.add_argument("--payload", default=None, metavar="M@X,Y,Z", help=PAYLOAD_HELP + extra_help)


def payload(text: str | None, flag: str = "--payload") -> Any:
    """``robots.parse_payload(text)`` (None for None); ``InputError`` naming the flag."""
    if text is None:
        return None
    import robots
    from robots.errors import RobotError

    try:
        return robots.parse_payload(text)
    except RobotError as exc:
        raise InputError(f"{flag}: {exc}") from None


def load_terrain(spec: str, flag: str = "--terrain") -> Any:
    """``planner.terrain.terrain_from_spec(spec)``."""
    from planner.terrain import terrain_from_spec

    return terrain_from_spec(spec)


def spec_files(spec: str) -> list[Path]:
    """The files a terrain spec reads (its ``path=`` values)."""
    return [Path(m) for m in re.findall(r"(?:^|[:,])\s*path\s*=\s*([^,]+)", spec)]


class Outputs:
    """The files one command reads and writes, checked before the command does any work.

    ``add(flag, path)`` refuses a directory, a path equal to one of the inputs or to another
    output (resolved paths), and a place that cannot be written; ``InputError`` names the flag.
    """

    def __init__(self, inputs: Iterable[str | Path | None] = ()) -> None:
        self.inputs = {_resolved(p): str(p) for p in inputs if p is not None}
        self.outputs: dict[Path, str] = {}

    def add(self, flag: str, path: str | Path) -> Path:
        p = Path(path)
        r = _resolved(p)
        if r in self.inputs:
            raise InputError(
                f"{flag} {p}: is an input of this command ({self.inputs[r]}); refusing to write "
                "over it"
            )
        if r in self.outputs:
            raise InputError(f"{flag} {p}: is also the output of {self.outputs[r]}")
        check_writable(p, flag)
        self.outputs[r] = flag
        return p


def _resolved(path: str | Path) -> Path:
    return Path(os.path.abspath(Path(path).expanduser())).resolve()


def check_writable(path: Path, flag: str) -> None:
    """An :class:`InputError` unless ``path`` can be written as a file (its missing parent
    directories would be created)."""
    if path.is_dir():
        raise InputError(f"{flag} {path}: is a directory; give a file name")
    if path.exists():
        if not os.access(path, os.W_OK):
            raise InputError(f"{flag} {path}: permission denied")
        return
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{flag} {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{flag} {path}: cannot create a file in {parent} (permission denied)")
