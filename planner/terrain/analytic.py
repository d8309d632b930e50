"""Closed-form terrains: flat ground, a plane slope, stairs, trenches and stepping stones.

Conventions as in ``planner.terrain.base`` (world frame, z up, metres, spec angles in degrees).
The piecewise-flat kinds (stairs, gaps, stones) report their height jumps through
``edge_distance``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from planner.terrain import kernel_codes as codes
from planner.terrain.base import FloatArray, Option, Terrain, broadcast_xy
from stability.errors import InputError


class Flat(Terrain):
    """z = z0 everywhere."""

    kind = "flat"
    summary = "level ground"
    options = (Option("z", 0.0, "m", "height"),)

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        return (codes.FLAT, np.array([float(self.params["z"])])) if type(self) is Flat else None

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        return np.full(x.shape, float(self.params["z"]))

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.zeros(x.shape), np.zeros(x.shape)


class Slope(Terrain):
    """A plane rising at ``angle`` degrees towards the azimuth ``direction`` (degrees from +x),
    with height ``z`` at (x0, y0)."""

    kind = "slope"
    summary = "a plane"
    options = (
        Option("angle", 15.0, "deg", "in (-80, 80)", printed=True),
        Option("direction", 0.0, "deg", "uphill azimuth"),
        Option("z", 0.0, "m", "height at x0,y0"),
        Option("x0", 0.0, "m"),
        Option("y0", 0.0, "m"),
    )

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        angle = float(self.params["angle"])
        if not (-80.0 < angle < 80.0):
            raise InputError(f"slope: angle must be in (-80, 80) degrees, got {angle}")
        d = math.radians(float(self.params["direction"]))
        t = math.tan(math.radians(angle))
        self._gx, self._gy = t * math.cos(d), t * math.sin(d)

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        if type(self) is not Slope:
            return None
        p = self.params
        numbers = [float(p["z"]), self._gx, self._gy, float(p["x0"]), float(p["y0"])]
        return codes.SLOPE, np.array(numbers)

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        fast = self._compiled_height(x, y)
        if fast is not None:
            return fast
        p = self.params
        return p["z"] + self._gx * (x - p["x0"]) + self._gy * (y - p["y0"])

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.full(x.shape, self._gx), np.full(x.shape, self._gy)


class _Directional(Terrain):
    """Helpers for terrains that vary along one horizontal direction."""

    def _direction_numbers(self, *names: str) -> FloatArray:
        """cos, sin of ``direction`` and the options ``names``: a kernel's numbers."""
        d = math.radians(float(self.params.get("direction", 0.0)))
        return np.array([math.cos(d), math.sin(d), *(float(self.params[n]) for n in names)])

    def _along(self, x: FloatArray, y: FloatArray) -> FloatArray:
        d = math.radians(float(self.params.get("direction", 0.0)))
        return x * math.cos(d) + y * math.sin(d)

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.zeros(x.shape), np.zeros(x.shape)


class Stairs(_Directional):
    """Steps of ``rise`` every ``run`` metres along ``direction``, the first riser at
    ``start``; ``steps`` > 0 ends the flight on a landing (negative rise: down)."""

    kind = "stairs"
    summary = "a flight of steps"
    options = (
        Option("rise", 0.08, "m", printed=True),
        Option("run", 0.25, "m", printed=True),
        Option("start", 0.5, "m", "first riser, along direction"),
        Option("steps", 0.0, "", "0: no end", whole=True),
        Option("direction", 0.0, "deg"),
    )

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        if not float(self.params["run"]) > 0:
            raise InputError(f"stairs: run must be > 0 m, got {self.params['run']}")

    def _index(self, s: FloatArray) -> FloatArray:
        p = self.params
        k = np.floor((s - p["start"]) / p["run"]) + 1.0
        k = np.maximum(k, 0.0)
        if p["steps"] > 0:
            k = np.minimum(k, p["steps"])
        return k

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        if type(self) is not Stairs:
            return None
        return codes.STAIRS, self._direction_numbers("start", "run", "steps", "rise")

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        fast = self._compiled_height(x, y)
        if fast is not None:
            return fast
        return self._index(self._along(x, y)) * float(self.params["rise"])

    def _edge_distance(self, x: FloatArray, y: FloatArray) -> FloatArray:
        xa, ya = broadcast_xy(x, y)
        p = self.params
        s = self._along(xa, ya) - p["start"]
        n_edges = p["steps"] if p["steps"] > 0 else np.inf
        k = np.clip(np.round(s / p["run"]), 0, max(n_edges - 1, 0))
        return np.abs(s - k * p["run"])


class Gaps(_Directional):
    """Flat ground at z = 0 cut by ``count`` trenches ``width`` wide and ``depth`` deep across
    ``direction``, the first starting at ``start``, one every ``spacing`` metres."""

    kind = "gaps"
    summary = "trenches"
    options = (
        Option("width", 0.1, "m", printed=True),
        Option("spacing", 0.4, "m", printed=True),
        Option("start", 0.5, "m"),
        Option("count", 3.0, "", whole=True),
        Option("depth", 0.5, "m"),
        Option("direction", 0.0, "deg"),
    )

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        p = self.params
        if not 0 < p["width"] < p["spacing"]:
            raise InputError(
                f"gaps: need 0 < width < spacing, got width={p['width']}, spacing={p['spacing']}"
            )
        if p["depth"] <= 0:
            raise InputError(f"gaps: depth must be > 0 m, got {p['depth']}")
        if p["count"] < 1:
            raise InputError(f"gaps: count must be a whole number >= 1, got {p['count']}")

    def _phase(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        p = self.params
        s = self._along(x, y) - p["start"]
        k = np.floor(s / p["spacing"])
        return s - k * p["spacing"], k

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        if type(self) is not Gaps:
            return None
        return codes.GAPS, self._direction_numbers("start", "spacing", "width", "count", "depth")

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        fast = self._compiled_height(x, y)
        if fast is not None:
            return fast
        p = self.params
        r, k = self._phase(x, y)
        in_gap = (r > 0) & (r < p["width"]) & (k >= 0) & (k < p["count"])
        return np.where(in_gap, -float(p["depth"]), 0.0)

    def _edge_distance(self, x: FloatArray, y: FloatArray) -> FloatArray:
        xa, ya = broadcast_xy(x, y)
        p = self.params
        s = self._along(xa, ya) - p["start"]
        k = np.floor(s / p["spacing"])
        d = np.full(s.shape, np.inf)
        for dk in (-1.0, 0.0, 1.0):  # the trenches around s: edges at k p and k p + width
            kk = np.clip(k + dk, 0, p["count"] - 1)
            left = kk * p["spacing"]
            d = np.minimum(d, np.minimum(np.abs(s - left), np.abs(s - left - p["width"])))
        return d


class Stones(Terrain):
    """Square stepping stones of side ``size`` on a grid of pitch ``size + gap`` with tops at
    ``z`` (+- ``jitter``, seeded), the gaps ``depth`` below; solid ground at ``z`` for
    x < ``start`` and x > ``end``. Stone (i, j) spans x in start + [i p + gap, i p + gap + size],
    y in [j p - size / 2, j p + size / 2] with p the pitch."""

    kind = "stones"
    summary = "square stepping stones on a grid"
    options = (
        Option("size", 0.2, "m", printed=True),
        Option("gap", 0.08, "m", printed=True),
        Option("z", 0.0, "m"),
        Option("depth", 0.5, "m", "gap floor below z"),
        Option("jitter", 0.0, "m", "random stone heights, uniform +-"),
        Option("seed", 0.0, "", whole=True),
        Option("start", 0.4, "m", "solid ground for x < start"),
        Option("end", math.inf, "m", "solid ground beyond"),
    )

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        p = self.params
        if p["size"] <= 0 or p["gap"] < 0:
            raise InputError(f"stones: need size > 0 and gap >= 0, got {p['size']}, {p['gap']}")
        if p["depth"] <= 0:
            raise InputError(f"stones: depth must be > 0 m, got {p['depth']}")
        if p["jitter"] < 0:
            raise InputError(f"stones: jitter must be >= 0 m, got {p['jitter']}")
        self._pitch = float(p["size"] + p["gap"])

    def _cells(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, ...]:
        p = self.params
        u = x - p["start"] - p["gap"]
        i = np.floor(u / self._pitch)
        ru = u - i * self._pitch  # in [0, pitch): stone for ru <= size
        v = y + p["size"] / 2.0
        j = np.floor(v / self._pitch)
        rv = v - j * self._pitch
        return i, j, ru, rv

    def _stone_height(self, i: FloatArray, j: FloatArray) -> FloatArray:
        p = self.params
        if p["jitter"] == 0:
            return np.full(np.shape(i), float(p["z"]))
        # A hash of (seed, i, j) mapped to [-1, 1]: no state, any stone on demand.
        h = np.sin(i * 12.9898 + j * 78.233 + p["seed"] * 37.719) * 43758.5453
        frac = h - np.floor(h)
        return p["z"] + p["jitter"] * (2.0 * frac - 1.0)

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        if type(self) is not Stones:
            return None
        p = self.params
        head = [float(p["start"]), float(p["gap"]), self._pitch, float(p["size"]), float(p["z"])]
        numbers = head + [float(p[k]) for k in ("depth", "end", "jitter", "seed")]
        return codes.STONES, np.array(numbers)

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        fast = self._compiled_height(x, y)
        if fast is not None:
            return fast
        p = self.params
        i, j, ru, rv = self._cells(x, y)
        on_stone = (ru <= p["size"]) & (rv <= p["size"])
        z = np.where(on_stone, self._stone_height(i, j), p["z"] - p["depth"])
        solid = (x < p["start"]) | (x > p["end"])
        return np.where(solid, float(p["z"]), z)

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.zeros(x.shape), np.zeros(x.shape)

    def _edge_distance(self, x: FloatArray, y: FloatArray) -> FloatArray:
        xa, ya = broadcast_xy(x, y)
        p = self.params
        _, _, ru, rv = self._cells(xa, ya)
        s, pitch = float(p["size"]), self._pitch
        du = np.minimum(np.abs(ru), np.abs(ru - s))
        du = np.minimum(du, np.abs(ru - pitch))
        dv = np.minimum(np.abs(rv), np.abs(rv - s))
        dv = np.minimum(dv, np.abs(rv - pitch))
        on_stone = (ru <= s) & (rv <= s)
        # On a stone: the nearest side; in a gap: the distance to the nearest stone.
        d_in = np.minimum(du, dv)
        d_out = np.hypot(np.where(ru <= s, 0.0, du), np.where(rv <= s, 0.0, dv))
        d = np.where(on_stone, d_in, d_out)
        # The solid ground's borders count as edges too (a lower bound when a stone abuts).
        d = np.where(xa < p["start"], np.abs(xa - p["start"]), d)
        d = np.minimum(d, np.abs(xa - p["start"]))
        return np.minimum(d, np.abs(xa - p["end"]))
