"""Smooth terrains: seeded random rough ground (a sum of sinusoids) and height maps from files
(bicubic spline). Both have analytic gradients, so their normals are well defined everywhere.

Conventions as in ``planner/terrain.py`` (world frame, z up, metres).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from planner.terrain.base import Bounds, FloatArray, Terrain


class Rough(Terrain):
    """Random rough ground: ``waves`` sinusoids with wavelengths in
    [0.5, 1.5] * ``wavelength``, random directions and phases (``seed``), amplitudes
    proportional to their wavelengths, scaled so that the height's standard deviation over
    the plane is ``amplitude / 2`` (heights rarely leave +-amplitude). Optionally flat (z = 0)
    within ``flat`` metres of (x0, y0), blended to the rough ground over one wavelength by a
    C1 smoothstep."""

    kind = "rough"

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        p = params
        seed = float(p["seed"])
        if seed < 0 or not seed.is_integer():
            raise ValueError(f"rough: seed must be a whole number >= 0, got {p['seed']}")
        if p["amplitude"] < 0:
            raise ValueError(f"rough: amplitude must be >= 0 m, got {p['amplitude']}")
        if p["wavelength"] <= 0:
            raise ValueError(f"rough: wavelength must be > 0 m, got {p['wavelength']}")
        waves = float(p["waves"])
        if waves < 1 or not waves.is_integer() or waves > 1000:
            raise ValueError(f"rough: waves must be a whole number in 1..1000, got {p['waves']}")
        if p["flat"] < 0:
            raise ValueError(f"rough: flat must be >= 0 m, got {p['flat']}")
        rng = np.random.default_rng(int(seed))
        n = int(waves)
        lam = float(p["wavelength"]) * rng.uniform(0.5, 1.5, n)
        theta = rng.uniform(0.0, 2.0 * math.pi, n)
        self._phase = rng.uniform(0.0, 2.0 * math.pi, n)
        self._kx = 2.0 * math.pi / lam * np.cos(theta)
        self._ky = 2.0 * math.pi / lam * np.sin(theta)
        # std of sum w_k sin(...) with independent phases = sqrt(sum w_k^2 / 2).
        w = lam
        self._amp = w * (float(p["amplitude"]) / 2.0) / math.sqrt(float(np.sum(w * w)) / 2.0)

    def _raw(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        arg = x[..., None] * self._kx + y[..., None] * self._ky + self._phase
        s, c = np.sin(arg), np.cos(arg)
        h = s @ self._amp
        ac = c * self._amp
        return h, ac @ self._kx, ac @ self._ky

    def _blend(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        p = self.params
        r0 = float(p["flat"])
        if r0 <= 0:
            one = np.ones(x.shape)
            return one, np.zeros(x.shape), np.zeros(x.shape)
        width = float(p["wavelength"])
        dx, dy = x - p["x0"], y - p["y0"]
        r = np.hypot(dx, dy)
        t = np.clip((r - r0) / width, 0.0, 1.0)
        b = t * t * (3.0 - 2.0 * t)
        db_dr = np.where((t > 0) & (t < 1), 6.0 * t * (1.0 - t) / width, 0.0)
        safe = np.where(r > 0, r, 1.0)
        return b, db_dr * dx / safe, db_dr * dy / safe

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        h, _, _ = self._raw(x, y)
        b, _, _ = self._blend(x, y)
        return b * h

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return self._height_gradient(x, y)[1]

    def _height_gradient(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray]]:
        h, hx, hy = self._raw(x, y)
        b, bx, by = self._blend(x, y)
        return b * h, (b * hx + h * bx, b * hy + h * by)


class Heightmap(Terrain):
    """A height grid from a file, interpolated by a bicubic spline (C2: analytic normals).

    The file is ``.npz`` with arrays ``heights`` (ny, nx) (m), ``resolution`` (m, scalar or
    (dx, dy)) and ``origin`` (x, y of ``heights[0, 0]``), or ``.npy`` holding the heights
    alone, with ``resolution=`` (and optionally ``origin=x,y``, default 0,0) in the spec;
    spec values override the file's. Row i is y = origin_y + i * dy, column j is
    x = origin_x + j * dx. Outside the grid the edge heights continue (gradient zero).
    """

    kind = "heightmap"

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        from scipy.interpolate import RectBivariateSpline

        path = Path(str(params["path"]))
        if not str(params["path"]):
            raise ValueError("heightmap: needs path=FILE (.npz or .npy)")
        heights, res, origin = _read_grid(path, params)
        self.heights = heights
        ny, nx = heights.shape
        self._xs = origin[0] + res[0] * np.arange(nx)
        self._ys = origin[1] + res[1] * np.arange(ny)
        self._spline = RectBivariateSpline(self._xs, self._ys, heights.T, kx=3, ky=3, s=0)

    def _clamp(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return (
            np.clip(x, self._xs[0], self._xs[-1]),
            np.clip(y, self._ys[0], self._ys[-1]),
        )

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        cx, cy = self._clamp(x, y)
        return np.asarray(self._spline.ev(cx.ravel(), cy.ravel())).reshape(x.shape)

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        cx, cy = self._clamp(x, y)
        gx = np.asarray(self._spline.ev(cx.ravel(), cy.ravel(), dx=1)).reshape(x.shape)
        gy = np.asarray(self._spline.ev(cx.ravel(), cy.ravel(), dy=1)).reshape(x.shape)
        gx = np.where((x < self._xs[0]) | (x > self._xs[-1]), 0.0, gx)
        gy = np.where((y < self._ys[0]) | (y > self._ys[-1]), 0.0, gy)
        return gx, gy

    def _default_bounds(self) -> Bounds:
        return (
            float(self._xs[0]),
            float(self._xs[-1]),
            float(self._ys[0]),
            float(self._ys[-1]),
        )


def _read_grid(
    path: Path, params: dict[str, Any]
) -> tuple[FloatArray, tuple[float, float], tuple[float, float]]:
    if not path.is_file():
        raise ValueError(f"heightmap: no such file {str(path)!r}")
    res_spec = params.get("resolution", math.nan)
    origin_spec = params.get("origin", (math.nan, math.nan))
    file_res: Any = None
    file_origin: Any = None
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                key = next((k for k in ("heights", "height", "z") if k in data.files), None)
                if key is None:
                    raise ValueError(
                        f"heightmap {str(path)!r}: the .npz needs an array 'heights' "
                        f"(has {', '.join(data.files) or 'none'})"
                    )
                heights = np.asarray(data[key], dtype=float)
                file_res = data["resolution"] if "resolution" in data.files else None
                file_origin = data["origin"] if "origin" in data.files else None
        elif path.suffix == ".npy":
            heights = np.asarray(np.load(path, allow_pickle=False), dtype=float)
        else:
            raise ValueError(f"heightmap: {str(path)!r} must be a .npz or .npy file")
    except (OSError, EOFError) as exc:
        raise ValueError(f"heightmap: cannot read {str(path)!r}: {exc}") from None
    if heights.ndim != 2 or min(heights.shape) < 4:
        raise ValueError(
            f"heightmap {str(path)!r}: heights must be a 2-D grid of at least 4 x 4, "
            f"got shape {heights.shape}"
        )
    if not np.all(np.isfinite(heights)):
        raise ValueError(f"heightmap {str(path)!r}: heights must be finite")
    if not math.isnan(float(res_spec)):
        res_v = np.array([float(res_spec)] * 2)
    elif file_res is not None:
        res_v = np.broadcast_to(np.asarray(file_res, dtype=float).reshape(-1), (2,)).copy()
    else:
        raise ValueError(
            f"heightmap {str(path)!r}: no resolution: put 'resolution' in the .npz or "
            "resolution= in the spec"
        )
    if not np.all(np.isfinite(res_v)) or np.any(res_v <= 0):
        raise ValueError(f"heightmap {str(path)!r}: resolution must be > 0 m, got {res_v}")
    if not any(math.isnan(float(v)) for v in origin_spec):
        origin_v = np.array(origin_spec, dtype=float)
    elif file_origin is not None:
        origin_v = np.asarray(file_origin, dtype=float).reshape(-1)
        if origin_v.shape != (2,) or not np.all(np.isfinite(origin_v)):
            raise ValueError(f"heightmap {str(path)!r}: origin must be 2 finite numbers")
    else:
        origin_v = np.zeros(2)
    return heights, (float(res_v[0]), float(res_v[1])), (float(origin_v[0]), float(origin_v[1]))
