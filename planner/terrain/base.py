"""The terrain interface: a height field z = h(x, y) with its unit normal and its friction.

World frame, z up, metres; angles in a spec are degrees. Every method is vectorised: ``x`` and
``y`` broadcast together, ``height`` and ``friction`` return arrays of the broadcast shape and
``normal`` an array of that shape plus a trailing 3. The normal is the unit upward normal of
the surface z = h(x, y): ``(-dh/dx, -dh/dy, 1) / norm``. On the vertical faces of stairs and
stones (height jumps) the normal is that of the tread: a point on an edge belongs to the
higher side.

Obstacles, on every kind (``Terrain(..., blocks=, keepouts=)``, spec ``block=`` and
``keepout=``): a :class:`Block` is a raised box whose top is at world height ``top`` over a
closed rectangle (where the ground is higher the ground wins); its sides are vertical, so they
are height jumps (edges) and no foot stands on them. A :class:`Keepout` is a rectangle where no
foot and no part of the robot may be: its border counts as an edge and ``contact`` refuses it.
Unknown ground (a height map's NaN cells, ``known``) is never stepped on either. See
docs/terrain.md.

A terrain kind is a :class:`Terrain` subclass that declares its spec name (``kind``), its
options (``options``: name, default, unit, note) and a one-line ``summary``; the spec parser and
its grammar text (``planner.terrain.spec``) are generated from those declarations.

Sane range: coordinates, heights and lengths are refused beyond ``MAX_COORDINATE`` metres (far
beyond any walk, and small enough that millimetres stay exact in double precision), friction
beyond ``MAX_FRICTION``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stability import Contact
from stability.errors import InputError
from stability.io import real

FloatArray = NDArray[np.float64]
Bounds = tuple[float, float, float, float]
OptionValue = float | str | tuple[float, ...]

DEFAULT_MU = 0.6
DEFAULT_BOUNDS: Bounds = (-1.0, 3.0, -1.5, 1.5)
#: m: the largest |coordinate|, height or length a terrain takes (10 km). Beyond it a foot's
#: millimetres are no longer exact in double precision next to the coordinate.
MAX_COORDINATE = 1.0e4
#: the largest Coulomb coefficient a terrain takes (the numerical range of the region methods).
MAX_FRICTION = 1.0e6
#: the largest whole-number option (counts, seeds)
MAX_WHOLE = 2**31 - 1
#: per-cell layers a terrain may carry, with their values where it has none
LAYERS: dict[str, float] = {"variance": 0.0, "traversability": 1.0}
#: m: the height standard deviation that costs a foothold as much as an untraversable cell
PENALTY_SIGMA = 0.02


@dataclass(frozen=True)
class Option:
    """One option of a terrain kind's spec.

    Attributes:
        name: the spec key.
        default: a float (a number), a str (text, e.g. a path) or a tuple of floats (a list of
            that many numbers).
        unit: "m" (a length or coordinate: |value| <= MAX_COORDINATE; an infinite default
            allows inf), "deg", or "" (a pure number).
        note: a few words for the grammar text.
        whole: the value must be a whole number >= 0 (counts, seeds).
        printed: ``Terrain.spec`` prints it even at its default (it says what the terrain is).
    """

    name: str
    default: OptionValue
    unit: str = ""
    note: str = ""
    whole: bool = False
    printed: bool = False

    def check(self, value: Any, kind: str) -> OptionValue:
        """``value`` checked against this declaration; an ``InputError`` naming the option."""
        field = f"{kind} {self.name}"
        if isinstance(self.default, str):
            if not isinstance(value, str):
                raise InputError(f"{field}: expected text, got {value!r}")
            return value
        if isinstance(self.default, tuple):
            if not isinstance(value, (tuple, list)) or len(value) != len(self.default):
                raise InputError(f"{field}: expected {len(self.default)} numbers, got {value!r}")
            return tuple(self._number(v, field) for v in value)
        return self._number(value, field)

    def _number(self, value: Any, field: str) -> float:
        unset = isinstance(self.default, float | tuple) and _has_nan(self.default)
        v = real(value, field, finite=False)
        if math.isnan(v) and unset:
            return v  # "not given" (e.g. a heightmap's resolution taken from its file)
        if math.isnan(v) or (math.isinf(v) and not _has_inf(self.default)):
            raise InputError(f"{field}: expected a finite number, got {v}")
        if self.whole:
            if not (0 <= v <= MAX_WHOLE and v.is_integer()):
                raise InputError(
                    f"{field} must be a whole number in 0..{MAX_WHOLE}, got {format_value(v)}"
                )
        elif abs(v) > MAX_COORDINATE and not math.isinf(v):
            unit = f" {self.unit}" if self.unit else ""
            raise InputError(
                f"{field}: {v:g}{unit} is outside the range +-{MAX_COORDINATE:g}{unit}"
            )
        return v


def broadcast_xy(x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """``x`` and ``y`` as float arrays broadcast to one shape."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if xa.shape == ya.shape:  # what ``broadcast_arrays`` returns then (the arrays themselves)
        return xa, ya
    xb, yb = np.broadcast_arrays(xa, ya)
    return xb, yb


def checked_friction(value: Any, field: str) -> float:
    """``value`` as a friction coefficient in (0, MAX_FRICTION], else an ``InputError``."""
    v = real(value, field, finite=False)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{field} must be finite and > 0, got {value!r}")
    if v > MAX_FRICTION:
        raise InputError(f"{field}: {v:g} is above the largest friction taken, {MAX_FRICTION:g}")
    return v


def checked_length(value: Any, field: str, *, allow_inf: bool = False) -> float:
    """``value`` (m) with |value| <= MAX_COORDINATE (or infinite when allowed)."""
    v = real(value, field, finite=not allow_inf)
    if math.isnan(v) or (abs(v) > MAX_COORDINATE and not math.isinf(v)):
        raise InputError(f"{field}: {v:g} m is outside the coordinate range +-{MAX_COORDINATE:g} m")
    return v


class UnsteppableError(InputError):
    """A contact asked for where no foot may stand: unknown ground or a keep-out area."""


@dataclass(frozen=True)
class Block:
    """A raised box over the closed rectangle [x0, x1] x [y0, y1] (m), its top at world height
    ``top`` (m); its sides are vertical."""

    x0: float
    y0: float
    x1: float
    y1: float
    top: float

    @classmethod
    def checked(cls, values: Any, field: str) -> Block:
        """A block from 5 numbers ``x0, y0, x1, y1, top``; an ``InputError`` naming ``field``
        and the bad value otherwise."""
        x0, y0, x1, y1 = _rectangle(values, field, 5, "x0,y0,x1,y1,top")
        top = checked_length(values[4], f"{field} top")
        return cls(x0, y0, x1, y1, top)

    @property
    def values(self) -> tuple[float, ...]:
        return (self.x0, self.y0, self.x1, self.y1, self.top)


@dataclass(frozen=True)
class Keepout:
    """A closed rectangle [x0, x1] x [y0, y1] (m) where no foot and no part of the robot may
    be."""

    x0: float
    y0: float
    x1: float
    y1: float

    @classmethod
    def checked(cls, values: Any, field: str) -> Keepout:
        """A keep-out area from 4 numbers ``x0, y0, x1, y1``; an ``InputError`` otherwise."""
        return cls(*_rectangle(values, field, 4, "x0,y0,x1,y1"))

    @property
    def values(self) -> tuple[float, ...]:
        return (self.x0, self.y0, self.x1, self.y1)


def _rectangle(values: Any, field: str, count: int, names: str) -> tuple[float, ...]:
    if isinstance(values, Block | Keepout):
        values = values.values
    if not isinstance(values, tuple | list) or len(values) != count:
        raise InputError(f"{field}: expected {names} ({count} numbers), got {values!r}")
    labels = names.split(",")
    x0, y0, x1, y1 = (
        checked_length(v, f"{field} {name}") for v, name in zip(values[:4], labels, strict=False)
    )
    if not x0 < x1:
        raise InputError(f"{field}: need x0 < x1, got x0={x0:g}, x1={x1:g}")
    if not y0 < y1:
        raise InputError(f"{field}: need y0 < y1, got y0={y0:g}, y1={y1:g}")
    return x0, y0, x1, y1


def rectangle_distance(
    x: FloatArray, y: FloatArray, x0: float, y0: float, x1: float, y1: float
) -> tuple[FloatArray, FloatArray]:
    """(distance outside the closed rectangle (0 inside), distance inside it to its border
    (0 outside)), m."""
    dx = np.maximum(np.maximum(x0 - x, x - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - y, y - y1), 0.0)
    outside = np.hypot(dx, dy)
    inside = np.minimum(np.minimum(x - x0, x1 - x), np.minimum(y - y0, y1 - y))
    return outside, np.maximum(inside, 0.0)


# --------------------------------------------------------------------------------------------
# Friction


class FrictionMap:
    """Coulomb coefficient over the plane: a base value and axis-aligned rectangular patches.

    ``patches`` holds ``(x0, y0, x1, y1, mu)`` with x0 < x1, y0 < y1 (metres); the last patch
    containing a point (closed rectangle) decides its friction.
    """

    def __init__(self, mu: float = DEFAULT_MU, patches: tuple[tuple[float, ...], ...] = ()) -> None:
        self.mu = checked_friction(mu, "mu")
        checked = []
        for i, p in enumerate(patches):
            if len(p) != 5:
                raise InputError(
                    f"patch {i + 1}: expected x0,y0,x1,y1,mu (5 numbers), got {len(p)}"
                )
            x0, y0, x1, y1 = (checked_length(v, f"patch {i + 1}") for v in p[:4])
            if not (x0 < x1 and y0 < y1):
                raise InputError(f"patch {i + 1}: need x0 < x1 and y0 < y1, got {p}")
            checked.append((x0, y0, x1, y1, checked_friction(p[4], f"patch {i + 1} mu")))
        self.patches = tuple(checked)

    def __call__(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        xa, ya = broadcast_xy(x, y)
        mu = np.full(xa.shape, self.mu)
        for x0, y0, x1, y1, pmu in self.patches:
            inside = (xa >= x0) & (xa <= x1) & (ya >= y0) & (ya <= y1)
            mu = np.where(inside, pmu, mu)
        return mu


# --------------------------------------------------------------------------------------------
# The interface


class Terrain(ABC):
    """A height field z = h(x, y) with friction and obstacles (see the module docstring).

    A kind declares ``kind`` (its spec name), ``options`` and ``summary``; ``params`` holds the
    option values (every option, defaults filled in). A kind implements ``_height`` and
    ``_gradient`` (and ``_edge_distance`` if it has height jumps, ``_known`` and ``_layer`` if
    it has unknown ground or per-cell layers); the public methods add the blocks on top."""

    kind: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    options: ClassVar[tuple[Option, ...]] = ()

    def __init__(
        self,
        params: dict[str, Any],
        friction: FrictionMap | None = None,
        bounds: Bounds | None = None,
        blocks: Sequence[Block | Sequence[float]] = (),
        keepouts: Sequence[Keepout | Sequence[float]] = (),
    ) -> None:
        known = {o.name: o for o in self.options}
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise InputError(f"{self.kind}: no option {unknown[0]!r}; accepted: {', '.join(known)}")
        self.params: dict[str, Any] = {
            name: o.check(params.get(name, o.default), self.kind) for name, o in known.items()
        }
        self.friction_map = friction if friction is not None else FrictionMap()
        self._bounds = bounds
        self._blocks = tuple(
            b if isinstance(b, Block) else Block.checked(tuple(b), f"block {i + 1}")
            for i, b in enumerate(blocks)
        )
        self._keepouts = tuple(
            k if isinstance(k, Keepout) else Keepout.checked(tuple(k), f"keepout {i + 1}")
            for i, k in enumerate(keepouts)
        )

    @classmethod
    def defaults(cls) -> dict[str, OptionValue]:
        """Option name -> default value."""
        return {o.name: o.default for o in cls.options}

    # Subclasses implement the height and its gradient.
    @abstractmethod
    def _height(self, x: FloatArray, y: FloatArray) -> FloatArray: ...

    @abstractmethod
    def _gradient(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]: ...

    def _default_bounds(self) -> Bounds:
        return DEFAULT_BOUNDS

    def kernel_numbers(self) -> tuple[int, FloatArray] | None:
        """(code, numbers) of this terrain's ``_height`` for ``planner.terrain.height_kernels``,
        or None when the kernels do not copy it (the default; a kind returns None for its
        subclasses, which may change the method)."""
        return None

    def _compiled_height(self, x: FloatArray, y: FloatArray) -> FloatArray | None:
        """``_height(x, y)`` by ``height_kernels.kind_heights`` (the same numbers), or None
        when the kind is not compiled, numba is off (``CRAWLSTANCE_NUMBA=off``) or missing,
        or a coordinate is not finite (the numpy method answers)."""
        found = self._compiled("kind_heights", x, y)
        return None if found is None else found[0]

    def _compiled(
        self, kernel: str, x: FloatArray, y: FloatArray, outputs: int = 1, dtype: type = float
    ) -> tuple[Any, ...] | None:
        """The ``outputs`` arrays (shaped as ``x``) that the point kernel ``kernel`` of
        ``height_kernels`` (called as ``kernel(code, numbers, x, y, *outputs)``) writes for
        this terrain's ``kernel_numbers``, or None when the kind is not compiled, numba is off
        (``CRAWLSTANCE_NUMBA=off``) or missing, or a coordinate is not finite (the numpy
        method answers)."""
        numbers = self.__dict__.get("_kernel_numbers", False)
        if numbers is False:
            numbers = self.__dict__["_kernel_numbers"] = self.kernel_numbers()
        if numbers is None or x.size == 0:
            return None
        from stability._numba.loader import mode

        if mode() == "off":
            return None
        try:
            from planner.terrain import height_kernels
        except ImportError:
            return None
        xf = np.ascontiguousarray(x, dtype=float).reshape(-1)
        yf = np.ascontiguousarray(y, dtype=float).reshape(-1)
        out: list[Any] = [np.empty(xf.shape[0], dtype=dtype) for _ in range(outputs)]
        if not getattr(height_kernels, kernel)(numbers[0], numbers[1], xf, yf, *out):
            return None  # a coordinate is not finite
        shape = x.shape
        return tuple(o.reshape(shape) for o in out)

    def _edge_distance(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """The kind's own height jumps (blocks and keep-outs are added by ``edge_distance``)."""
        return np.full(x.shape, np.inf)

    def _known(self, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        return np.ones(x.shape, dtype=bool)

    def _layer(self, name: str, x: FloatArray, y: FloatArray) -> FloatArray | None:
        return None

    # Obstacles.
    @property
    def blocks(self) -> tuple[Block, ...]:
        """The raised blocks (world frame, m), in spec order."""
        return self._blocks

    @property
    def keepouts(self) -> tuple[Keepout, ...]:
        """The keep-out rectangles (world frame, m), in spec order."""
        return self._keepouts

    def _block_top(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """The highest block top over each point, -inf where there is no block."""
        top = np.full(x.shape, -np.inf)
        for b in self._blocks:
            inside = (x >= b.x0) & (x <= b.x1) & (y >= b.y0) & (y <= b.y1)
            top = np.where(inside, np.maximum(top, b.top), top)
        return top

    # Public, vectorised.
    def height(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Surface height (m) at (x, y), blocks included. On unknown ground (``known`` False)
        a stand-in for display and simulation (the nearest known height of a map)."""
        xa, ya = broadcast_xy(x, y)
        h = self._height(xa, ya)
        if self._blocks:
            h = np.maximum(h, self._block_top(xa, ya))
        return h

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(dh/dx, dh/dy) at (x, y) (zero on the treads of piecewise-flat terrains and on
        block tops)."""
        xa, ya = broadcast_xy(x, y)
        if not self._blocks:
            return self._gradient(xa, ya)
        return self._height_gradient_blocks(xa, ya)[1]

    def normal(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Unit upward surface normal, shape (..., 3)."""
        gx, gy = self.gradient(x, y)
        n = np.stack((-gx, -gy, np.ones_like(gx)), axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def surface(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(height(x, y), normal(x, y))`` in one call (cheaper where they share work)."""
        xa, ya = broadcast_xy(x, y)
        h, (gx, gy) = self._height_gradient_blocks(xa, ya)
        n = np.stack((-gx, -gy, np.ones_like(gx)), axis=-1)
        return h, n / np.linalg.norm(n, axis=-1, keepdims=True)

    def _height_gradient_blocks(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray]]:
        h, (gx, gy) = self._height_gradient(x, y)
        if self._blocks:
            top = self._block_top(x, y)
            on_block = top >= h
            h = np.where(on_block, top, h)
            gx = np.where(on_block, 0.0, gx)
            gy = np.where(on_block, 0.0, gy)
        return h, (gx, gy)

    def _height_gradient(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray]]:
        return self._height(x, y), self._gradient(x, y)

    def friction(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Coulomb friction coefficient at (x, y)."""
        xa, ya = broadcast_xy(x, y)
        return self.friction_map(xa, ya)

    def edge_distance(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Horizontal distance (m) to the nearest height discontinuity (inf when smooth).

        Never more than the true distance (the height is constant within it); it may be less
        where a terrain counts a border as an edge (the ends of a stone field). Block sides are
        edges; keep-out areas and unknown ground count as edges too (0 inside them), so a foot
        kept ``r`` from every edge stays ``r`` clear of them."""
        xa, ya = broadcast_xy(x, y)
        d = self._edge_distance(xa, ya)
        for b in self._blocks:
            outside, inside = rectangle_distance(xa, ya, b.x0, b.y0, b.x1, b.y1)
            d = np.minimum(d, outside + inside)
        for k in self._keepouts:
            d = np.minimum(d, rectangle_distance(xa, ya, k.x0, k.y0, k.x1, k.y1)[0])
        return np.where(self._known(xa, ya), d, 0.0)

    def known(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """Whether the ground at (x, y) is measured (False on a height map's NaN cells)."""
        xa, ya = broadcast_xy(x, y)
        return self._known(xa, ya)

    def in_keepout(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """Whether (x, y) lies in a keep-out area (closed rectangles)."""
        xa, ya = broadcast_xy(x, y)
        out = np.zeros(xa.shape, dtype=bool)
        for k in self._keepouts:
            out |= (xa >= k.x0) & (xa <= k.x1) & (ya >= k.y0) & (ya <= k.y1)
        return out

    def steppable(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """Known ground outside every keep-out area (slope, friction and edges are the
        foothold search's to judge)."""
        return self.known(x, y) & ~self.in_keepout(x, y)

    @property
    def layer_names(self) -> tuple[str, ...]:
        """The per-cell layers this terrain has (``LAYERS``; a map may have none)."""
        xa = np.zeros(1)
        return tuple(n for n in LAYERS if self._layer(n, xa, xa) is not None)

    def layer(self, name: str, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """A per-cell layer at (x, y): ``variance`` (m^2, height variance of the map cell; 0
        when the terrain has none) or ``traversability`` (in [0, 1], 1 fully traversable;
        1 when the terrain has none). NaN on unknown ground."""
        if name not in LAYERS:
            raise InputError(f"layer: unknown layer {name!r}; accepted: {', '.join(LAYERS)}")
        xa, ya = broadcast_xy(x, y)
        v = self._layer(name, xa, ya)
        if v is None:
            v = np.full(xa.shape, LAYERS[name])
        return np.where(self._known(xa, ya), v, np.nan)

    def foothold_penalty(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """A unitless cost >= 0 of a foot at (x, y) from the map's layers:
        ``(1 - traversability) + sqrt(variance) / PENALTY_SIGMA``; inf on unknown ground and
        in keep-out areas. 0 on terrains without layers."""
        xa, ya = broadcast_xy(x, y)
        trav = self.layer("traversability", xa, ya)
        sigma = np.sqrt(np.maximum(self.layer("variance", xa, ya), 0.0))
        p = (1.0 - trav) + sigma / PENALTY_SIGMA
        return np.where(self.steppable(xa, ya) & np.isfinite(p), p, np.inf)

    @property
    def bounds(self) -> Bounds:
        """(xmin, xmax, ymin, ymax) of the area meant for planning and display (m)."""
        return self._bounds if self._bounds is not None else self._default_bounds()

    def contact(self, x: float, y: float, name: str = "") -> Contact:
        """The frictional contact at the surface point above (x, y) (m, |x|, |y| and the height
        within ``MAX_COORDINATE``). An :class:`UnsteppableError` (an ``InputError``) on unknown
        ground or in a keep-out area."""
        xf = checked_length(x, "contact x")
        yf = checked_length(y, "contact y")
        who = f" for {name}" if name else ""
        if not bool(self.known(xf, yf)):
            raise UnsteppableError(
                f"contact{who} at ({xf:g}, {yf:g}): unknown ground (no height measured there)"
            )
        if bool(self.in_keepout(xf, yf)):
            raise UnsteppableError(f"contact{who} at ({xf:g}, {yf:g}): inside a keep-out area")
        z = checked_length(float(self.height(xf, yf)), f"terrain height at ({xf:g}, {yf:g})")
        n = self.normal(xf, yf).reshape(3)
        mu = float(self.friction(xf, yf))
        return Contact((xf, yf, z), n, mu, name)

    def mesh(self, resolution: float = 0.02) -> tuple[FloatArray, NDArray[np.int64]]:
        """Triangle mesh of the surface over ``bounds`` for display: vertices (N, 3), faces
        (M, 3) int, counter-clockwise seen from above. Height jumps appear as steep faces one
        ``resolution`` wide."""
        res = float(resolution)
        if not (res > 0 and math.isfinite(res)):
            raise InputError(f"mesh resolution must be > 0 m, got {resolution!r}")
        xmin, xmax, ymin, ymax = self.bounds
        nx = max(2, math.ceil((xmax - xmin) / res) + 1)
        ny = max(2, math.ceil((ymax - ymin) / res) + 1)
        if nx * ny > 4_000_000:
            raise InputError(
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
        opts = []
        for o in self.options:
            value = self.params.get(o.name, o.default)
            if _same(value, o.default) and not o.printed:
                continue
            opts.append(f"{o.name}={format_value(value)}")
        if not _same(self.friction_map.mu, DEFAULT_MU):
            opts.append(f"mu={format_value(self.friction_map.mu)}")
        for patch in self.friction_map.patches:
            opts.append("patch=" + ",".join(format_value(v) for v in patch))
        for b in self._blocks:
            opts.append("block=" + ",".join(format_value(v) for v in b.values))
        for k in self._keepouts:
            opts.append("keepout=" + ",".join(format_value(v) for v in k.values))
        if self._bounds is not None:
            opts.append("bounds=" + ",".join(format_value(v) for v in self._bounds))
        return self.kind + (":" + ",".join(opts) if opts else "")

    def __repr__(self) -> str:
        return f"terrain_from_spec({self.spec!r})"


def format_value(value: Any) -> str:
    """A spec value as the parser reads it back exactly (shortest round-trip float)."""
    if isinstance(value, str):
        return value
    if isinstance(value, tuple):
        return ",".join(format_value(v) for v in value)
    f = float(value)
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    if f.is_integer() and abs(f) < 1e15:
        return str(int(f))
    return repr(f)


def _has_nan(v: OptionValue) -> bool:
    return not isinstance(v, str) and bool(np.any(np.isnan(np.asarray(v, dtype=float))))


def _has_inf(v: OptionValue) -> bool:
    return not isinstance(v, str) and bool(np.any(np.isinf(np.asarray(v, dtype=float))))


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return bool(a == b)
    aa, bb = np.atleast_1d(np.asarray(a, dtype=float)), np.atleast_1d(np.asarray(b, dtype=float))
    return aa.shape == bb.shape and bool(np.all((aa == bb) | (np.isnan(aa) & np.isnan(bb))))
