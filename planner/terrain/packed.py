"""A terrain packed for the compiled point queries of ``planner.terrain.height_kernels``: the
kind's code and numbers, its blocks and keep-outs as arrays (world frame, z up, metres).

Only the kinds whose methods the kernels copy are packed (flat, slope, stairs, gaps, stones,
rough), and only as the exact class (a subclass may change a method); anything else (height
maps, user terrains) gets None and keeps its numpy methods.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.terrain.analytic import Flat, Gaps, Slope, Stairs, Stones
from planner.terrain.base import FloatArray
from planner.terrain.maps import Rough

__all__ = ["KIND_CODES", "ROUGH", "PackedTerrain", "packed"]

#: kind -> its code in ``height_kernels`` (the same numbers there)
KIND_CODES: dict[type, int] = {Flat: 0, Slope: 1, Stairs: 2, Gaps: 3, Stones: 4, Rough: 5}
ROUGH = KIND_CODES[Rough]


@dataclass(frozen=True)
class PackedTerrain:
    """``code``: the kind; ``prm``: its numbers in the kernels' order; ``blocks`` (nb, 5):
    x0, y0, x1, y1, top; ``keepouts`` (nk, 4): x0, y0, x1, y1 (m)."""

    code: int
    prm: FloatArray
    blocks: FloatArray
    keepouts: FloatArray


def _direction(p: dict[str, Any]) -> list[float]:
    d = math.radians(float(p.get("direction", 0.0)))
    return [math.cos(d), math.sin(d)]


def _numbers(t: Any) -> list[float] | None:
    p = t.params
    kind = type(t)
    if kind is Flat:
        return [float(p["z"])]
    if kind is Slope:
        return [float(p["z"]), t._gx, t._gy, float(p["x0"]), float(p["y0"])]
    if kind is Stairs:
        return [*_direction(p), *(float(p[k]) for k in ("start", "run", "steps", "rise"))]
    if kind is Gaps:
        names = ("start", "spacing", "width", "count", "depth")
        return [*_direction(p), *(float(p[k]) for k in names)]
    if kind is Stones:
        head = [float(p["start"]), float(p["gap"]), t._pitch, float(p["size"]), float(p["z"])]
        return head + [float(p[k]) for k in ("depth", "end", "jitter", "seed")]
    if kind is Rough:
        head = [float(p[k]) for k in ("flat", "wavelength", "x0", "y0")] + [len(t._kx)]
        return head + [float(v) for a in (t._kx, t._ky, t._phase, t._amp) for v in a]
    return None


def packed(terrain: Any) -> PackedTerrain | None:
    """``terrain`` packed for ``height_kernels``, or None when its kind is not compiled."""
    if type(terrain) not in KIND_CODES:
        return None
    prm = _numbers(terrain)
    if prm is None:
        return None
    blocks = np.array([b.values for b in terrain.blocks], dtype=float).reshape(-1, 5)
    keepouts = np.array([k.values for k in terrain.keepouts], dtype=float).reshape(-1, 4)
    return PackedTerrain(KIND_CODES[type(terrain)], np.array(prm, dtype=float), blocks, keepouts)
