"""Terrain specs: the registry of terrain kinds, the one-line spec parser and its grammar text.

Spec grammar (``terrain_from_spec``; ``Terrain.spec`` prints the canonical form back)::

    spec    := kind [":" option ("," option)*]
    option  := key "=" value ("," value)*      (extra values without '=' continue a list)

Every kind takes ``mu=`` (friction), ``patch=x0,y0,x1,y1,mu`` (repeatable: a rectangle of other
friction; the last patch containing a point wins), ``block=x0,y0,x1,y1,top`` (repeatable: a
raised box, its top at world height ``top``), ``keepout=x0,y0,x1,y1`` (repeatable: no foot and no
part of the robot over it) and ``bounds=xmin,xmax,ymin,ymax``; its own
options, with their defaults, are listed in ``GRAMMAR`` (generated from the kinds'
declarations, printed by the CLI's help). Examples: ``flat``, ``slope:angle=15``,
``stairs:rise=0.08,run=0.25``, ``rough:seed=3,amplitude=0.05``, ``heightmap:path=map.npz``,
``flat:mu=0.8,patch=0.5,-1,1.0,1,0.2`` (a slippery band),
``flat:block=1,-0.3,1.4,0.3,0.3,keepout=2,-1,2.5,-0.5`` (a tall block and a keep-out area).

A new kind: a :class:`~planner.terrain.base.Terrain` subclass declaring ``kind``, ``summary``
and ``options``, listed once in ``KINDS`` below.
"""

from __future__ import annotations

import math
import re
from typing import Any

from planner.terrain.analytic import Flat, Gaps, Slope, Stairs, Stones
from planner.terrain.base import (
    DEFAULT_MU,
    Block,
    Bounds,
    FrictionMap,
    Keepout,
    Option,
    Terrain,
    checked_length,
    format_value,
)
from planner.terrain.maps import Heightmap, Rough
from stability.errors import InputError
from stability.io import real

#: kind name -> its Terrain subclass: the one registry of terrain kinds.
KINDS: dict[str, type[Terrain]] = {
    cls.kind: cls for cls in (Flat, Slope, Stairs, Stones, Gaps, Rough, Heightmap)
}
#: options every kind takes (handled here, not by the kinds).
COMMON = ("mu", "patch", "block", "keepout", "bounds")
#: common options that may be given more than once
REPEATABLE = ("patch", "block", "keepout")
#: longest number accepted in a spec (characters): longer ones are refused, not rounded.
MAX_NUMBER_CHARS = 40

_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(inf|infinity|nan)")


def _option_text(o: Option) -> str:
    if isinstance(o.default, str):
        return f"{o.name}={o.note or 'TEXT'}"
    if _unset(o.default):
        n = len(o.default) if isinstance(o.default, tuple) else 1
        text = f"{o.name}=" + ",".join(["X"] * n)
    else:
        text = f"{o.name}={format_value(o.default)}"
    notes = [n for n in (o.unit if o.unit not in ("", "m") else "", o.note) if n]
    return text + (f" ({', '.join(notes)})" if notes else "")


def _unset(v: float | tuple[float, ...]) -> bool:
    return any(math.isnan(x) for x in (v if isinstance(v, tuple) else (v,)))


def _grammar() -> str:
    width = max(len(k) for k in KINDS) + 2
    lines = [
        "a terrain spec is KIND or KIND:key=value,key=value,... with KIND one of:",
    ]
    for name, cls in KINDS.items():
        opts = " ".join(_option_text(o) for o in cls.options)
        lines.append(f"  {name:<{width}}{cls.summary}: {opts}")
    lines.append(
        f"  {'every kind':<{width}}mu={format_value(DEFAULT_MU)} (friction), "
        "patch=x0,y0,x1,y1,mu (repeatable: a rectangle of other friction), "
        "block=x0,y0,x1,y1,top (repeatable: a raised box, top at world height top), "
        "keepout=x0,y0,x1,y1 (repeatable: no foot, no part of the robot), "
        "bounds=xmin,xmax,ymin,ymax"
    )
    lines.append(
        "  e.g. 'slope:angle=15', 'stairs:rise=0.08,run=0.25', 'rough:seed=3,amplitude=0.05'"
    )
    return "\n".join(lines)


#: The grammar of terrain specs, generated from the kinds' declarations (for help texts).
GRAMMAR = _grammar()
#: One line for error messages.
SUMMARY = (
    f"a terrain spec is KIND or KIND:key=value,... with KIND one of {', '.join(KINDS)} "
    "(every kind accepts mu=, patch=x0,y0,x1,y1,mu, block=x0,y0,x1,y1,top, keepout=x0,y0,x1,y1 "
    "and bounds=xmin,xmax,ymin,ymax)"
)


def terrain_from_spec(spec: str | Terrain) -> Terrain:
    """Build a terrain from its one-line spec (grammar in the module docstring).

    Raises ``stability.errors.InputError`` (a ``ValueError``) naming the option and the value
    and saying what is accepted when the spec is malformed or out of range.
    """
    if isinstance(spec, Terrain):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise InputError(f"terrain spec must be a non-empty string; {SUMMARY}")
    shown = _clip(spec.strip(), 80)
    kind, _, rest = spec.strip().partition(":")
    kind = kind.strip().lower()
    if kind not in KINDS:
        raise InputError(f"terrain spec {shown!r}: unknown kind {_clip(kind, 30)!r}; {SUMMARY}")
    cls = KINDS[kind]
    declared = {o.name: o for o in cls.options}
    params: dict[str, Any] = {}
    mu = DEFAULT_MU
    patches: list[tuple[float, ...]] = []
    blocks: list[Block] = []
    keepouts: list[Keepout] = []
    bounds: Bounds | None = None
    seen: set[str] = set()
    accepted = ", ".join([*declared, *COMMON])
    for key, values in _parse_options(rest, shown) if rest.strip() else []:
        where = f"terrain spec {shown!r}: {key}"
        if key not in declared and key not in COMMON:
            raise InputError(
                f"terrain spec {shown!r}: {kind} has no option {_clip(key, 30)!r}; "
                f"accepted: {accepted}"
            )
        if key in seen and key not in REPEATABLE:
            raise InputError(f"terrain spec {shown!r}: option {key!r} given twice")
        seen.add(key)
        if key == "patch":
            patches.append(tuple(_numbers(values, where, 5)))
        elif key == "block":
            where = f"terrain spec {shown!r}: block {len(blocks) + 1}"
            blocks.append(Block.checked(_numbers(values, where, 5), where))
        elif key == "keepout":
            where = f"terrain spec {shown!r}: keepout {len(keepouts) + 1}"
            keepouts.append(Keepout.checked(_numbers(values, where, 4), where))
        elif key == "bounds":
            b = [checked_length(v, where) for v in _numbers(values, where, 4)]
            if not (b[0] < b[1] and b[2] < b[3]):
                raise InputError(f"{where}: bounds must be xmin<xmax,ymin<ymax, got {values}")
            bounds = (b[0], b[1], b[2], b[3])
        elif key == "mu":
            mu = _numbers(values, where, 1)[0]
        else:
            o = declared[key]
            if isinstance(o.default, str):
                if len(values) != 1 or not values[0]:
                    raise InputError(f"{where}: {key} needs one value")
                params[key] = values[0]
            elif isinstance(o.default, tuple):
                params[key] = tuple(_numbers(values, where, len(o.default)))
            else:
                params[key] = _numbers(values, where, 1)[0]
    try:
        friction = FrictionMap(mu, tuple(patches))
        return cls(params, friction=friction, bounds=bounds, blocks=blocks, keepouts=keepouts)
    except InputError as exc:
        raise InputError(f"terrain spec {shown!r}: {exc}") from None


def parse_number(text: str, field: str) -> float:
    """A number written in a spec (decimal, optional exponent, or +-inf), strictly: no
    ``nan``, no over-long literals; an ``InputError`` naming ``field`` and the text."""
    t = text.strip()
    if len(t) > MAX_NUMBER_CHARS:
        raise InputError(
            f"{field}: a number of {len(t)} characters ({_clip(t, 24)!r}) is too long "
            f"(at most {MAX_NUMBER_CHARS})"
        )
    if not _NUMBER.fullmatch(t.lower()):
        raise InputError(f"{field}={_clip(t, 24)!r} is not a number")
    return real(float(t), field, finite=False)


def _parse_options(rest: str, shown: str) -> list[tuple[str, list[str]]]:
    options: list[tuple[str, list[str]]] = []
    for token in rest.split(","):
        token = token.strip()
        if "=" in token:
            key, _, value = token.partition("=")
            key = key.strip().lower()
            if not key:
                raise InputError(f"terrain spec {shown!r}: empty option name; {SUMMARY}")
            options.append((key, [value.strip()]))
        elif options and token:
            options[-1][1].append(token)
        else:
            raise InputError(
                f"terrain spec {shown!r}: expected key=value, got {_clip(token, 30)!r}; {SUMMARY}"
            )
    return options


def _numbers(values: list[str], where: str, count: int) -> list[float]:
    if len(values) != count:
        raise InputError(
            f"{where} needs {count} number(s), got {len(values)}: {_clip(','.join(values), 40)!r}"
        )
    out = [parse_number(v, where) for v in values]
    for t, v in zip(values, out, strict=True):
        if math.isnan(v):
            raise InputError(f"{where}={t!r} must be finite")
    return out


def _clip(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."
