"""A terrain packed for the compiled point queries of ``planner.terrain.height_kernels``: the
kind's code and numbers, its blocks and keep-outs as arrays (world frame, z up, metres).

Only the kinds whose methods the kernels copy are packed (flat, slope, stairs, gaps, stones,
rough, height maps: a map's grid travels in ``prm``), and only as the exact class (a subclass
may change a method); anything else (user terrains) gets None and keeps its numpy methods.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.terrain import kernel_codes as codes
from planner.terrain.analytic import Flat, Gaps, Slope, Stairs, Stones
from planner.terrain.base import FloatArray
from planner.terrain.maps import Heightmap, Rough

__all__ = ["HEIGHTMAP", "KIND_CODES", "ROUGH", "PackedTerrain", "packed"]

#: kind -> its code in ``height_kernels`` (the same numbers there)
KIND_CODES: dict[type, int] = {
    Flat: codes.FLAT,
    Slope: codes.SLOPE,
    Stairs: codes.STAIRS,
    Gaps: codes.GAPS,
    Stones: codes.STONES,
    Rough: codes.ROUGH,
    Heightmap: codes.HEIGHTMAP,
}
ROUGH = codes.ROUGH
HEIGHTMAP = codes.HEIGHTMAP


@dataclass(frozen=True)
class PackedTerrain:
    """``code``: the kind; ``prm``: its numbers in the kernels' order; ``blocks`` (nb, 5):
    x0, y0, x1, y1, top; ``keepouts`` (nk, 4): x0, y0, x1, y1 (m)."""

    code: int
    prm: FloatArray
    blocks: FloatArray
    keepouts: FloatArray


def packed(terrain: Any) -> PackedTerrain | None:
    """``terrain`` packed for ``height_kernels``, or None when its kind is not compiled."""
    if type(terrain) not in KIND_CODES:
        return None
    found = terrain.kernel_numbers()
    if found is None:
        return None
    blocks = np.array([b.values for b in terrain.blocks], dtype=float).reshape(-1, 5)
    keepouts = np.array([k.values for k in terrain.keepouts], dtype=float).reshape(-1, 4)
    return PackedTerrain(found[0], np.asarray(found[1], dtype=float), blocks, keepouts)
