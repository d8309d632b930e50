"""Terrains: height, unit normal and friction at any (x, y), from a one-line spec.

World frame, z up, metres; angles in a spec are degrees. Every method is vectorised: ``x`` and
``y`` broadcast together, ``height`` and ``friction`` return arrays of the broadcast shape and
``normal`` an array of that shape plus a trailing 3. The normal is the unit upward normal of
the surface z = h(x, y): ``(-dh/dx, -dh/dy, 1) / norm``. On the vertical faces of stairs and
stones (height jumps) the normal is that of the tread: a point on an edge belongs to the
higher side.

Spec grammar (``terrain_from_spec``; ``Terrain.spec`` prints the canonical form back)::

    spec    := kind [":" option ("," option)*]
    option  := key "=" value ("," value)*      (extra values without '=' continue a list)

    flat        z=0
    slope       angle=15 (deg) direction=0 (deg, uphill azimuth) z=0 (height at x0,y0) x0=0 y0=0
    stairs      rise=0.08 run=0.25 start=0.5 (first riser, m along direction) steps=0 (0: no
                end) direction=0 (deg)
    stones      size=0.2 gap=0.08 (square stones on a grid) z=0 depth=0.5 (gap floor below z)
                jitter=0 (m, random stone heights, uniform +-) seed=0 start=0.4 (solid ground for
                x < start) end=inf (solid ground beyond)
    gaps        width=0.1 spacing=0.4 start=0.5 count=3 depth=0.5 direction=0 (trenches)
    rough       seed=0 amplitude=0.05 wavelength=0.6 waves=16 flat=0 (radius of a flat start
                disc at x0,y0, blended smoothly) x0=0 y0=0
    heightmap   path=map.npz (arrays 'heights' (ny, nx), 'resolution' (m), 'origin' (x, y) of
                heights[0, 0]; a .npy needs resolution= and origin= in the spec)

    every kind  mu=0.6 (friction) patch=x0,y0,x1,y1,mu (repeatable: a rectangle of other
                friction; the last patch containing a point wins) bounds=xmin,xmax,ymin,ymax

Examples: ``flat``, ``slope:angle=15``, ``stairs:rise=0.08,run=0.25``,
``rough:seed=3,amplitude=0.05``, ``heightmap:path=map.npz``,
``flat:mu=0.8,patch=0.5,-1,1.0,1,0.2`` (a slippery band).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stability import Contact

FloatArray = NDArray[np.float64]
Bounds = tuple[float, float, float, float]

DEFAULT_MU = 0.6
DEFAULT_BOUNDS: Bounds = (-1.0, 3.0, -1.5, 1.5)

GRAMMAR = (
    "a terrain spec is KIND or KIND:key=value,key=value,... with KIND one of "
    "flat, slope, stairs, stones, gaps, rough, heightmap; every kind accepts mu=, "
    "patch=x0,y0,x1,y1,mu and bounds=xmin,xmax,ymin,ymax "
    "(e.g. 'slope:angle=15', 'stairs:rise=0.08,run=0.25', 'rough:seed=3,amplitude=0.05')"
)


# --------------------------------------------------------------------------------------------
# Friction


class FrictionMap:
    """Coulomb coefficient over the plane: a base value and axis-aligned rectangular patches.

    ``patches`` holds ``(x0, y0, x1, y1, mu)`` with x0 < x1, y0 < y1 (metres); the last patch
    containing a point (closed rectangle) decides its friction.
    """

    def __init__(self, mu: float = DEFAULT_MU, patches: tuple[tuple[float, ...], ...] = ()) -> None:
        self.mu = _positive(mu, "mu")
        checked = []
        for i, p in enumerate(patches):
            if len(p) != 5:
                raise ValueError(
                    f"patch {i + 1}: expected x0,y0,x1,y1,mu (5 numbers), got {len(p)}"
                )
            x0, y0, x1, y1, pmu = (float(v) for v in p)
            if not (x0 < x1 and y0 < y1):
                raise ValueError(f"patch {i + 1}: need x0 < x1 and y0 < y1, got {p}")
            checked.append((x0, y0, x1, y1, _positive(pmu, f"patch {i + 1} mu")))
        self.patches = tuple(checked)

    def __call__(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        mu = np.full(xa.shape, self.mu)
        for x0, y0, x1, y1, pmu in self.patches:
            inside = (xa >= x0) & (xa <= x1) & (ya >= y0) & (ya <= y1)
            mu = np.where(inside, pmu, mu)
        return mu


# --------------------------------------------------------------------------------------------
# The interface


class Terrain(ABC):
    """A height field z = h(x, y) with friction (see the module docstring for conventions)."""

    kind: str = ""

    def __init__(
        self,
        params: dict[str, Any],
        friction: FrictionMap | None = None,
        bounds: Bounds | None = None,
    ) -> None:
        self.params = dict(params)
        self.friction_map = friction if friction is not None else FrictionMap()
        self._bounds = bounds

    # Subclasses implement the height and its gradient.
    @abstractmethod
    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray: ...

    @abstractmethod
    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]: ...

    def _default_bounds(self) -> Bounds:
        return DEFAULT_BOUNDS

    # Public, vectorised.
    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Surface height (m) at (x, y)."""
        xa, ya = _xy(x, y)
        return self._height(xa, ya)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(dh/dx, dh/dy) at (x, y) (zero on the treads of piecewise-flat terrains)."""
        xa, ya = _xy(x, y)
        return self._gradient(xa, ya)

    def normal(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Unit upward surface normal, shape (..., 3)."""
        gx, gy = self.gradient(x, y)
        n = np.stack((-gx, -gy, np.ones_like(gx)), axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def surface(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(height(x, y), normal(x, y))`` in one call (cheaper where they share work)."""
        xa, ya = _xy(x, y)
        h, (gx, gy) = self._height_gradient(xa, ya)
        n = np.stack((-gx, -gy, np.ones_like(gx)), axis=-1)
        return h, n / np.linalg.norm(n, axis=-1, keepdims=True)

    def _height_gradient(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray]]:
        return self._height(x, y), self._gradient(x, y)

    def friction(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Coulomb friction coefficient at (x, y)."""
        xa, ya = _xy(x, y)
        return self.friction_map(xa, ya)

    def edge_distance(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Horizontal distance (m) to the nearest height discontinuity (inf when smooth).

        Never more than the true distance (the height is constant within it); it may be less
        where a terrain counts a border as an edge (the ends of a stone field)."""
        xa, _ = _xy(x, y)
        return np.full(xa.shape, np.inf)

    @property
    def bounds(self) -> Bounds:
        """(xmin, xmax, ymin, ymax) of the area meant for planning and display (m)."""
        return self._bounds if self._bounds is not None else self._default_bounds()

    def contact(self, x: float, y: float, name: str = "") -> Contact:
        """The frictional contact at the surface point above (x, y)."""
        xf, yf = float(x), float(y)
        if not (math.isfinite(xf) and math.isfinite(yf)):
            raise ValueError(f"contact: x and y must be finite, got {x!r}, {y!r}")
        z = float(self.height(xf, yf))
        n = self.normal(xf, yf).reshape(3)
        mu = float(self.friction(xf, yf))
        return Contact((xf, yf, z), n, mu, name)

    def mesh(self, resolution: float = 0.02) -> tuple[FloatArray, NDArray[np.int64]]:
        """Triangle mesh of the surface over ``bounds`` for display: vertices (N, 3), faces
        (M, 3) int, counter-clockwise seen from above. Height jumps appear as steep faces one
        ``resolution`` wide."""
        res = float(resolution)
        if not (res > 0 and math.isfinite(res)):
            raise ValueError(f"mesh resolution must be > 0 m, got {resolution!r}")
        xmin, xmax, ymin, ymax = self.bounds
        nx = max(2, math.ceil((xmax - xmin) / res) + 1)
        ny = max(2, math.ceil((ymax - ymin) / res) + 1)
        if nx * ny > 4_000_000:
            raise ValueError(
                f"mesh resolution {res} m gives {nx * ny} vertices over {self.bounds}: too many"
            )
        xs = np.linspace(xmin, xmax, nx)
        ys = np.linspace(ymin, ymax, ny)
        gx, gy = np.meshgrid(xs, ys)  # (ny, nx)
        gz = self.height(gx, gy)
        verts = np.column_stack((gx.ravel(), gy.ravel(), gz.ravel()))
        idx = np.arange(nx * ny).reshape(ny, nx)
        a = idx[:-1, :-1].ravel()
        b = idx[:-1, 1:].ravel()
        c = idx[1:, 1:].ravel()
        d = idx[1:, :-1].ravel()
        faces = np.concatenate((np.column_stack((a, b, c)), np.column_stack((a, c, d))))
        return verts, faces.astype(np.int64)

    # Spec.
    @property
    def spec(self) -> str:
        """The canonical one-line spec; ``terrain_from_spec(t.spec)`` rebuilds this terrain."""
        defaults = _KINDS.load()[self.kind][1]
        primary = _PRIMARY.get(self.kind, ())
        opts = []
        for key, default in defaults.items():
            value = self.params.get(key, default)
            if _same(value, default) and key not in primary:
                continue
            opts.append(f"{key}={_fmt(value)}")
        if not _same(self.friction_map.mu, DEFAULT_MU):
            opts.append(f"mu={_fmt(self.friction_map.mu)}")
        for patch in self.friction_map.patches:
            opts.append("patch=" + ",".join(_fmt(v) for v in patch))
        if self._bounds is not None:
            opts.append("bounds=" + ",".join(_fmt(v) for v in self._bounds))
        return self.kind + (":" + ",".join(opts) if opts else "")

    def __repr__(self) -> str:
        return f"terrain_from_spec({self.spec!r})"


# --------------------------------------------------------------------------------------------
# Simple shapes


class Flat(Terrain):
    """z = z0 everywhere."""

    kind = "flat"

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        return np.full(x.shape, float(self.params["z"]))

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.zeros(x.shape), np.zeros(x.shape)


class Slope(Terrain):
    """A plane rising at ``angle`` degrees towards the azimuth ``direction`` (degrees from +x),
    with height ``z`` at (x0, y0)."""

    kind = "slope"

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        angle = float(params["angle"])
        if not (-80.0 < angle < 80.0):
            raise ValueError(f"slope: angle must be in (-80, 80) degrees, got {angle}")
        d = math.radians(float(params["direction"]))
        t = math.tan(math.radians(angle))
        self._gx, self._gy = t * math.cos(d), t * math.sin(d)

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        p = self.params
        return p["z"] + self._gx * (x - p["x0"]) + self._gy * (y - p["y0"])

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.full(x.shape, self._gx), np.full(x.shape, self._gy)


class _Directional(Terrain):
    """Helpers for terrains that vary along one horizontal direction."""

    def _along(self, x: FloatArray, y: FloatArray) -> FloatArray:
        d = math.radians(float(self.params.get("direction", 0.0)))
        return x * math.cos(d) + y * math.sin(d)

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.zeros(x.shape), np.zeros(x.shape)


class Stairs(_Directional):
    """Steps of ``rise`` every ``run`` metres along ``direction``, the first riser at
    ``start``; ``steps`` > 0 ends the flight on a landing (negative rise: down)."""

    kind = "stairs"

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        if not float(params["run"]) > 0:
            raise ValueError(f"stairs: run must be > 0 m, got {params['run']}")
        steps = float(params["steps"])
        if steps < 0 or not steps.is_integer():
            raise ValueError(f"stairs: steps must be a whole number >= 0, got {params['steps']}")

    def _index(self, s: FloatArray) -> FloatArray:
        p = self.params
        k = np.floor((s - p["start"]) / p["run"]) + 1.0
        k = np.maximum(k, 0.0)
        if p["steps"] > 0:
            k = np.minimum(k, p["steps"])
        return k

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        return self._index(self._along(x, y)) * float(self.params["rise"])

    def edge_distance(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        xa, ya = _xy(x, y)
        p = self.params
        s = self._along(xa, ya) - p["start"]
        n_edges = p["steps"] if p["steps"] > 0 else np.inf
        k = np.clip(np.round(s / p["run"]), 0, max(n_edges - 1, 0))
        return np.abs(s - k * p["run"])


class Gaps(_Directional):
    """Flat ground at z = 0 cut by ``count`` trenches ``width`` wide and ``depth`` deep across
    ``direction``, the first starting at ``start``, one every ``spacing`` metres."""

    kind = "gaps"

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        p = params
        if not 0 < p["width"] < p["spacing"]:
            raise ValueError(
                f"gaps: need 0 < width < spacing, got width={p['width']}, spacing={p['spacing']}"
            )
        if p["depth"] <= 0:
            raise ValueError(f"gaps: depth must be > 0 m, got {p['depth']}")
        if p["count"] < 1 or not float(p["count"]).is_integer():
            raise ValueError(f"gaps: count must be a whole number >= 1, got {p['count']}")

    def _phase(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        p = self.params
        s = self._along(x, y) - p["start"]
        k = np.floor(s / p["spacing"])
        return s - k * p["spacing"], k

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        p = self.params
        r, k = self._phase(x, y)
        in_gap = (r > 0) & (r < p["width"]) & (k >= 0) & (k < p["count"])
        return np.where(in_gap, -float(p["depth"]), 0.0)

    def edge_distance(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        xa, ya = _xy(x, y)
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

    def __init__(self, params: dict[str, Any], **kw: Any) -> None:
        super().__init__(params, **kw)
        p = params
        if p["size"] <= 0 or p["gap"] < 0:
            raise ValueError(f"stones: need size > 0 and gap >= 0, got {p['size']}, {p['gap']}")
        if p["depth"] <= 0:
            raise ValueError(f"stones: depth must be > 0 m, got {p['depth']}")
        if p["jitter"] < 0:
            raise ValueError(f"stones: jitter must be >= 0 m, got {p['jitter']}")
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

    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray:
        p = self.params
        i, j, ru, rv = self._cells(x, y)
        on_stone = (ru <= p["size"]) & (rv <= p["size"])
        z = np.where(on_stone, self._stone_height(i, j), p["z"] - p["depth"])
        solid = (x < p["start"]) | (x > p["end"])
        return np.where(solid, float(p["z"]), z)

    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.zeros(x.shape), np.zeros(x.shape)

    def edge_distance(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        xa, ya = _xy(x, y)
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


# --------------------------------------------------------------------------------------------
# The spec


def _kinds() -> dict[str, tuple[Callable[..., Terrain], dict[str, Any]]]:
    from planner.terrain.maps import Heightmap, Rough

    return {
        "flat": (Flat, {"z": 0.0}),
        "slope": (Slope, {"angle": 15.0, "direction": 0.0, "z": 0.0, "x0": 0.0, "y0": 0.0}),
        "stairs": (
            Stairs,
            {"rise": 0.08, "run": 0.25, "start": 0.5, "steps": 0.0, "direction": 0.0},
        ),
        "stones": (
            Stones,
            {
                "size": 0.2,
                "gap": 0.08,
                "z": 0.0,
                "depth": 0.5,
                "jitter": 0.0,
                "seed": 0.0,
                "start": 0.4,
                "end": math.inf,
            },
        ),
        "gaps": (
            Gaps,
            {
                "width": 0.1,
                "spacing": 0.4,
                "start": 0.5,
                "count": 3.0,
                "depth": 0.5,
                "direction": 0.0,
            },
        ),
        "rough": (
            Rough,
            {
                "seed": 0.0,
                "amplitude": 0.05,
                "wavelength": 0.6,
                "waves": 16.0,
                "flat": 0.0,
                "x0": 0.0,
                "y0": 0.0,
            },
        ),
        "heightmap": (
            Heightmap,
            {"path": "", "resolution": math.nan, "origin": (math.nan, math.nan)},
        ),
    }


class _LazyKinds(dict):
    """kind -> (class, defaults), filled on first use (terrain_maps imports this module)."""

    def load(self) -> _LazyKinds:
        if not self:
            self.update(_kinds())
        return self


_KINDS = _LazyKinds()
# Options printed by ``Terrain.spec`` even at their defaults (they say what the terrain is).
_PRIMARY = {
    "slope": ("angle",),
    "stairs": ("rise", "run"),
    "stones": ("size", "gap"),
    "gaps": ("width", "spacing"),
    "rough": ("seed", "amplitude"),
    "heightmap": ("path",),
}
_TEXT_KEYS = {"path"}
_LIST_KEYS = {"origin": 2}
_COMMON = {"mu", "patch", "bounds"}


def terrain_from_spec(spec: str) -> Terrain:
    """Build a terrain from its one-line spec (grammar in the module docstring).

    Raises ``ValueError`` saying what is accepted when the spec is malformed.
    """
    if isinstance(spec, Terrain):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"terrain spec must be a non-empty string; {GRAMMAR}")
    kinds = _KINDS.load()
    text = spec.strip()
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in kinds:
        raise ValueError(f"terrain spec {spec!r}: unknown kind {kind!r}; {GRAMMAR}")
    cls, defaults = kinds[kind]
    options = _parse_options(rest, spec) if rest.strip() else []
    params: dict[str, Any] = dict(defaults)
    mu = DEFAULT_MU
    patches: list[tuple[float, ...]] = []
    bounds: Bounds | None = None
    seen: set[str] = set()
    accepted = ", ".join([*defaults, "mu", "patch", "bounds"])
    for key, values in options:
        if key not in defaults and key not in _COMMON:
            raise ValueError(
                f"terrain spec {spec!r}: {kind} has no option {key!r}; accepted: {accepted}"
            )
        if key in seen and key != "patch":
            raise ValueError(f"terrain spec {spec!r}: option {key!r} given twice")
        seen.add(key)
        if key == "patch":
            patches.append(tuple(_numbers(values, spec, key, 5)))
        elif key == "bounds":
            b = _numbers(values, spec, key, 4)
            if not (b[0] < b[1] and b[2] < b[3]):
                raise ValueError(
                    f"terrain spec {spec!r}: bounds must be xmin<xmax,ymin<ymax, got {values}"
                )
            bounds = (b[0], b[1], b[2], b[3])
        elif key == "mu":
            mu = _numbers(values, spec, key, 1)[0]
        elif key in _TEXT_KEYS:
            if len(values) != 1 or not values[0]:
                raise ValueError(f"terrain spec {spec!r}: {key} needs one value")
            params[key] = values[0]
        elif key in _LIST_KEYS:
            params[key] = tuple(_numbers(values, spec, key, _LIST_KEYS[key]))
        else:
            params[key] = _numbers(values, spec, key, 1)[0]
    try:
        friction = FrictionMap(mu, tuple(patches))
        return cls(params, friction=friction, bounds=bounds)
    except ValueError as exc:
        raise ValueError(f"terrain spec {spec!r}: {exc}") from None


def _parse_options(rest: str, spec: str) -> list[tuple[str, list[str]]]:
    options: list[tuple[str, list[str]]] = []
    for token in rest.split(","):
        token = token.strip()
        if "=" in token:
            key, _, value = token.partition("=")
            key = key.strip().lower()
            if not key:
                raise ValueError(f"terrain spec {spec!r}: empty option name; {GRAMMAR}")
            options.append((key, [value.strip()]))
        elif options and token:
            options[-1][1].append(token)
        else:
            raise ValueError(f"terrain spec {spec!r}: expected key=value, got {token!r}; {GRAMMAR}")
    return options


def _numbers(values: list[str], spec: str, key: str, count: int) -> list[float]:
    if len(values) != count:
        raise ValueError(
            f"terrain spec {spec!r}: {key} needs {count} number(s), got {len(values)}: "
            f"{','.join(values)!r}"
        )
    out = []
    for v in values:
        try:
            f = float(v)
        except ValueError:
            raise ValueError(f"terrain spec {spec!r}: {key}={v!r} is not a number") from None
        if math.isnan(f) or (math.isinf(f) and key not in ("end",)):
            raise ValueError(f"terrain spec {spec!r}: {key}={v!r} must be finite")
        out.append(f)
    return out


def _positive(value: float, what: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{what} must be finite and > 0, got {value!r}")
    return v


def _xy(x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return xa, ya


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    aa, bb = np.atleast_1d(np.asarray(a, dtype=float)), np.atleast_1d(np.asarray(b, dtype=float))
    return aa.shape == bb.shape and bool(np.all((aa == bb) | (np.isnan(aa) & np.isnan(bb))))


def _fmt(value: Any) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, tuple):
        return ",".join(_fmt(v) for v in value)
    f = float(value)
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    if f.is_integer() and abs(f) < 1e15:
        return str(int(f))
    return repr(f)
