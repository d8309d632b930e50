"""Smooth terrains: seeded random rough ground (a sum of sinusoids) and height maps from files
(bicubic interpolation over treads, ``planner.terrain.grid``). Both have analytic gradients.

Conventions as in ``planner.terrain.base`` (world frame, z up, metres).
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.terrain.base import LAYERS, MAX_COORDINATE, Bounds, FloatArray, Option, Terrain
from planner.terrain.grid import HeightGrid
from planner.terrain.kernel_codes import HEIGHTMAP, ROUGH
from stability.errors import InputError
from stability.io import real_array


class Rough(Terrain):
    """Random rough ground: ``waves`` sinusoids with wavelengths in
    [0.5, 1.5] * ``wavelength``, random directions and phases (``seed``), amplitudes
    proportional to their wavelengths, scaled so that the height's standard deviation over
    the plane is ``amplitude / 2`` (heights rarely leave +-amplitude). Optionally flat (z = 0)
    within ``flat`` metres of (x0, y0), blended to the rough ground over one wavelength by a
    C1 smoothstep."""

    kind = "rough"
    summary = "seeded random rough ground"
    options = (
        Option("seed", 0.0, "", whole=True, printed=True),
        Option("amplitude", 0.05, "m", printed=True),
        Option("wavelength", 0.6, "m"),
        Option("waves", 16.0, "", "1..1000", whole=True),
        Option("flat", 0.0, "m", "radius of a flat start disc at x0,y0, blended smoothly"),
        Option("x0", 0.0, "m"),
        Option("y0", 0.0, "m"),
    )

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        p = self.params
        if p["amplitude"] < 0:
            raise InputError(f"rough: amplitude must be >= 0 m, got {p['amplitude']}")
        if p["wavelength"] <= 0:
            raise InputError(f"rough: wavelength must be > 0 m, got {p['wavelength']}")
        waves = float(p["waves"])
        if not 1 <= waves <= 1000:
            raise InputError(f"rough: waves must be a whole number in 1..1000, got {p['waves']}")
        if p["flat"] < 0:
            raise InputError(f"rough: flat must be >= 0 m, got {p['flat']}")
        rng = np.random.default_rng(int(p["seed"]))
        n = int(waves)
        lam = float(p["wavelength"]) * rng.uniform(0.5, 1.5, n)
        theta = rng.uniform(0.0, 2.0 * math.pi, n)
        self._phase = rng.uniform(0.0, 2.0 * math.pi, n)
        self._kx = 2.0 * math.pi / lam * np.cos(theta)
        self._ky = 2.0 * math.pi / lam * np.sin(theta)
        # std of sum w_k sin(...) with independent phases = sqrt(sum w_k^2 / 2).
        w = lam
        self._amp = w * (float(p["amplitude"]) / 2.0) / math.sqrt(float(np.sum(w * w)) / 2.0)

    def _arg(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """The phase of every sine at every point (..., k)."""
        return x[..., None] * self._kx + y[..., None] * self._ky + self._phase

    def _raw(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        arg = self._arg(x, y)
        s, c = np.sin(arg), np.cos(arg)
        h = _wave_sum(s, self._amp)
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

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        if type(self) is not Rough:
            return None
        p = self.params
        head = [float(p[k]) for k in ("flat", "wavelength", "x0", "y0")] + [len(self._kx)]
        numbers = np.concatenate((head, self._kx, self._ky, self._phase, self._amp))
        return ROUGH, np.asarray(numbers, dtype=float)

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        fast = self._compiled_height(x, y)
        return fast if fast is not None else self.height_numpy(x, y)

    def height_numpy(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """``_height`` in numpy: the reference of the compiled one and the path without numba
        (m, blocks not included)."""
        arg = self._arg(x, y)
        h = _wave_sum(np.sin(arg, out=arg), self._amp)  # ``_raw``'s h without the gradient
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


def _wave_sum(s: FloatArray, amp: FloatArray) -> FloatArray:
    """``s @ amp`` over the last axis (k waves), added in wave order: the order
    ``height_kernels`` adds them in (a BLAS product's order depends on the library and the
    CPU)."""
    h = s[..., 0] * amp[0]
    for k in range(1, len(amp)):
        h = h + s[..., k] * amp[k]
    return np.asarray(h)


class Heightmap(Terrain):
    """A height grid from a file, as a sensor gives it (``planner.terrain.grid``): NaN cells
    are unknown ground, one-cell jumps of at least ``edge`` metres that stand out of the ground
    around them are edges with flat treads on both sides, and the surface between the cells is
    a C1 bicubic (Catmull-Rom) interpolation over each tread.

    The file is ``.npz`` with arrays ``heights`` (ny, nx) (m; NaN: unknown), ``resolution``
    (m, scalar or (dx, dy)) and ``origin`` (x, y of ``heights[0, 0]``), and optionally the
    per-cell layers ``variance`` (m^2, >= 0) and ``traversability`` (in [0, 1], 1 fully
    traversable), each (ny, nx) (NaN: unknown); or ``.npy`` holding the heights alone, with
    ``resolution=`` (and optionally ``origin=x,y``, default 0,0) in the spec; spec values
    override the file's. Row i is y = origin_y + i * dy, column j is x = origin_x + j * dx.
    Outside the grid the edge heights continue (gradient zero). Heights must be real numbers
    (no booleans or complex values), finite or NaN (no inf), and the grid must lie within
    ``MAX_COORDINATE``. docs/terrain.md describes the format.
    """

    kind = "heightmap"
    summary = (
        "a height grid from a file: .npz with arrays 'heights' (ny, nx; NaN: unknown), "
        "'resolution' (m), 'origin' (x, y of heights[0, 0]) and optional 'variance' and "
        "'traversability' layers; a .npy needs resolution= and origin= in the spec"
    )
    options = (
        Option("path", "", "", "map.npz", printed=True),
        Option("resolution", math.nan, "m", "overrides the file's"),
        Option("origin", (math.nan, math.nan), "m", "x,y; overrides the file's"),
        Option("edge", 0.02, "m", "a one-cell jump at least this high is an edge"),
    )

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        if not str(self.params["path"]):
            raise InputError("heightmap: needs path=FILE (.npz or .npy)")
        if not float(self.params["edge"]) > 0:
            raise InputError(f"heightmap: edge must be > 0 m, got {self.params['edge']}")
        heights, res, origin, layers = read_grid(Path(str(self.params["path"])), self.params)
        for layer in layers.values():
            heights = np.where(np.isfinite(layer), heights, np.nan)
        self.heights = heights
        self.layers = layers
        self.grid = HeightGrid(heights, res, origin, float(self.params["edge"]))
        ny, nx = heights.shape
        self._xs = origin[0] + res[0] * np.arange(nx)
        self._ys = origin[1] + res[1] * np.arange(ny)

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        if type(self) is not Heightmap:
            return None
        return HEIGHTMAP, self.grid.kernel_numbers()

    # The grid's queries compiled (``height_kernels``, bit for bit), else the grid's numpy
    # methods (the reference; numba off or missing, a coordinate not finite, a subclass).
    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        fast = self._compiled_height(x, y)
        return fast if fast is not None else self.grid.height_gradient(x, y)[0]

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return self._height_gradient(x, y)[1]

    def _height_gradient(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray]]:
        fast = self._compiled("map_height_gradients", x, y, 3)
        if fast is None:
            return self.grid.height_gradient(x, y)
        return fast[0], (fast[1], fast[2])

    def _edge_distance(self, x: FloatArray, y: FloatArray) -> FloatArray:
        fast = self._compiled("kind_edges", x, y)
        return fast[0] if fast is not None else self.grid.edge_distance(x, y)

    def _known(self, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        fast = self._compiled("map_known", x, y, dtype=bool)
        return fast[0] if fast is not None else self.grid.is_known(x, y)

    def _layer(self, name: str, x: FloatArray, y: FloatArray) -> FloatArray | None:
        layer = self.layers.get(name)
        return None if layer is None else self.grid.cell_values(layer, x, y)

    def _default_bounds(self) -> Bounds:
        return (
            float(self._xs[0]),
            float(self._xs[-1]),
            float(self._ys[0]),
            float(self._ys[-1]),
        )


def _load(path: Path) -> tuple[Any, Any, Any, dict[str, Any]]:
    """The raw (heights, resolution, origin, layers) arrays of a .npz or .npy file (None or
    absent from ``layers`` if absent)."""
    where = f"heightmap {str(path)!r}"
    if not path.is_file():
        raise InputError(f"heightmap: no such file {str(path)!r}")
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                key = next((k for k in ("heights", "height", "z") if k in data.files), None)
                if key is None:
                    raise InputError(
                        f"{where}: the .npz needs an array 'heights' "
                        f"(has {', '.join(data.files) or 'none'})"
                    )
                res = data["resolution"] if "resolution" in data.files else None
                origin = data["origin"] if "origin" in data.files else None
                layers = {n: data[n] for n in LAYERS if n in data.files}
                return data[key], res, origin, layers
        if path.suffix == ".npy":
            return np.load(path, allow_pickle=False), None, None, {}
    except (OSError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"{where}: not a readable numpy file ({exc})") from None
    except ValueError as exc:  # object arrays (pickles), bad headers
        raise InputError(f"{where}: not a plain numpy array file ({exc})") from None
    raise InputError(f"heightmap: {str(path)!r} must be a .npz or .npy file")


def read_grid(
    path: Path, params: dict[str, Any]
) -> tuple[FloatArray, tuple[float, float], tuple[float, float], dict[str, FloatArray]]:
    """Heights (ny, nx) (m, NaN: unknown), resolution (dx, dy) (m), origin (x, y) (m) and
    layers (name -> (ny, nx)) of a height-map file, spec values (``params['resolution']``,
    ``params['origin']``; NaN: not given) overriding the file's; an ``InputError`` naming the
    file and the field for anything else."""
    where = f"heightmap {str(path)!r}"
    raw, file_res, file_origin, raw_layers = _load(path)
    heights = real_array(raw, f"{where}: heights", finite=False)
    if heights.ndim != 2 or min(heights.shape) < 4:
        raise InputError(
            f"{where}: heights must be a 2-D grid of at least 4 x 4, got shape {heights.shape}"
        )
    if np.any(np.isinf(heights)):
        raise InputError(f"{where}: heights must be finite or NaN (unknown), not inf")
    if not np.any(np.isfinite(heights)):
        raise InputError(f"{where}: heights are all NaN (no cell is known)")
    if float(np.nanmax(np.abs(heights))) > MAX_COORDINATE:
        raise InputError(f"{where}: heights must be within +-{MAX_COORDINATE:g} m")
    res_spec = float(params.get("resolution", math.nan))
    if not math.isnan(res_spec):
        res_v = np.array([res_spec, res_spec])
    elif file_res is not None:
        res_v = real_array(file_res, f"{where}: resolution").reshape(-1)
        if res_v.size == 1:
            res_v = np.repeat(res_v, 2)
        if res_v.shape != (2,):
            raise InputError(
                f"{where}: resolution must be one number or two (dx, dy), got {res_v.size}"
            )
    else:
        raise InputError(
            f"{where}: no resolution: put 'resolution' in the .npz or resolution= in the spec"
        )
    if np.any(res_v <= 0):
        raise InputError(f"{where}: resolution must be > 0 m, got {res_v.tolist()}")
    origin_spec = tuple(float(v) for v in params.get("origin", (math.nan, math.nan)))
    if not any(math.isnan(v) for v in origin_spec):
        origin_v = np.array(origin_spec, dtype=float)
    elif file_origin is not None:
        origin_v = real_array(file_origin, f"{where}: origin").reshape(-1)
        if origin_v.shape != (2,):
            raise InputError(f"{where}: origin must be 2 finite numbers, got {origin_v.size}")
    else:
        origin_v = np.zeros(2)
    far = np.abs(origin_v) + res_v * (np.array(heights.shape[::-1]) - 1)
    if float(np.max(far)) > MAX_COORDINATE:
        raise InputError(
            f"{where}: the grid (origin {origin_v.tolist()}, resolution {res_v.tolist()}) reaches "
            f"beyond +-{MAX_COORDINATE:g} m"
        )
    layers = {name: _layer(raw_layers[name], name, heights.shape, where) for name in raw_layers}
    res_t = (float(res_v[0]), float(res_v[1]))
    return heights, res_t, (float(origin_v[0]), float(origin_v[1])), layers


def _layer(raw: Any, name: str, shape: tuple[int, ...], where: str) -> FloatArray:
    """A per-cell layer checked: the heights' shape, values in range or NaN (unknown)."""
    v = real_array(raw, f"{where}: {name}", finite=False)
    if v.shape != shape:
        raise InputError(f"{where}: {name} must have the heights' shape {shape}, got {v.shape}")
    if np.any(np.isinf(v)):
        raise InputError(f"{where}: {name} must be finite or NaN (unknown), not inf")
    low, high = (0.0, math.inf) if name == "variance" else (0.0, 1.0)
    bad = np.isfinite(v) & ((v < low) | (v > high))
    if bad.any():
        i, j = (int(k[0]) for k in np.nonzero(bad))
        raise InputError(f"{where}: {name}[{i}, {j}] = {v[i, j]:g} is outside [{low:g}, {high:g}]")
    return v
