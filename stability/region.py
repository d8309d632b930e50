"""The feasible CoM region: the horizontal cross-section of the paper's vertical prism R.

A ``FeasibleRegion`` is a convex polygon in the world's horizontal plane (metres). Its JSON form
is the one in docs/stability.md ("Region JSON").
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability import geometry as polygon
from stability.cones import FloatArray
from stability.errors import InputError
from stability.io import integer, loads_json, read_json, real, real_array


@dataclass(frozen=True)
class FeasibleRegion:
    """Convex set of horizontal CoM positions ``(x, y)`` (metres, world frame).

    Attributes:
        vertices: (N, 2) counter-clockwise, first vertex not repeated. N = 0: empty; N = 1: a
            point; N = 2: a segment.
        method: how it was computed, for example ``"exact"``, ``"exact-socp"``, ``"polyhedral"``.
        tolerance: for exact methods, a certified bound on the distance from any point of the
            true region to this polygon (which lies inside the true region); 0 for polyhedral
            and outer regions, which are the exact projections of their polytopes.
        seconds: wall time spent computing it.
        outer_vertices: optional certified outer polygon (exact methods): the true region lies
            inside it.
        edges: pyramid edge count for polyhedral and outer regions, else None.
        notes: optional remarks of the dispatcher (for example why a method ran: force limits
            route the exact region to the conic method), "" when none.
    """

    vertices: FloatArray
    method: str
    tolerance: float = 0.0
    seconds: float = 0.0
    outer_vertices: FloatArray | None = field(default=None, repr=False)
    edges: int | None = None
    notes: str = ""

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float).reshape(-1, 2)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        if self.outer_vertices is not None:
            o = np.asarray(self.outer_vertices, dtype=float).reshape(-1, 2)
            o.setflags(write=False)
            object.__setattr__(self, "outer_vertices", o)

    @property
    def is_empty(self) -> bool:
        """True when no CoM position is feasible."""
        return len(self.vertices) == 0

    @property
    def area(self) -> float:
        """Area in square metres (0 for empty, point and segment regions)."""
        return polygon.polygon_area(self.vertices)

    def contains(self, points: ArrayLike, tol: float = 0.0) -> polygon.BoolArray:
        """Vectorised membership of (N, 2) or (2,) points (metres), or of the polygon grown by
        ``tol`` (finite, >= 0 metres) along every edge normal (so slightly more than ``tol`` at
        sharp corners). Returns (N,) booleans, or one for a (2,) point."""
        p, single = _points(points)
        t = real(tol, "tol", nonnegative=True)
        out = polygon.contains(self.vertices, p, t)
        return out[0] if single else out

    def margin(self, points: ArrayLike) -> FloatArray:
        """Signed distance (metres) to the boundary, positive inside, for (N, 2) or (2,) points:
        (N,) values, or one for a (2,) point."""
        p, single = _points(points)
        out = polygon.signed_distance(self.vertices, p)
        return out[0] if single else out

    def inscribed_circle(self) -> tuple[FloatArray, float]:
        """Centre (2,) and radius (metres) of the largest inscribed circle: the CoM target
        farthest from every boundary. Raises ``InputError`` on an empty region."""
        return polygon.largest_inscribed_circle(self.vertices)

    def shrunk(self, margin: float) -> FeasibleRegion:
        """The set of points at least ``margin`` (finite, >= 0) metres inside (possibly empty)."""
        m = real(margin, "margin", nonnegative=True)
        shrunk = polygon.shrink_polygon(self.vertices, m)
        return FeasibleRegion(shrunk, self.method, self.tolerance, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """The region JSON of docs/stability.md (plus ``edges`` for pyramid methods)."""
        d: dict[str, Any] = {
            "method": self.method,
            "empty": self.is_empty,
            "vertices": [[float(x), float(y)] for x, y in self.vertices],
            "area": self.area,
            "tolerance": self.tolerance,
            "seconds": self.seconds,
        }
        if self.edges is not None:
            d["edges"] = self.edges
        if self.notes:
            d["notes"] = self.notes
        return d

    def to_json(self, indent: int | None = None) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FeasibleRegion:
        """Validate and load a region dict; errors (``InputError``) name the bad field."""
        if not isinstance(d, dict):
            raise InputError(f"region: expected a JSON object, got {type(d).__name__}")
        for key in ("method", "vertices"):
            if key not in d:
                raise InputError(f"region: missing field {key!r}")
        if not isinstance(d["method"], str):
            raise InputError(f"region.method: expected a string, got {d['method']!r}")
        raw = d["vertices"]
        v = real_array(raw, "region.vertices")
        if v.size == 0:
            v = v.reshape(0, 2)
        if v.ndim != 2 or v.shape[1] != 2:
            raise InputError(f"region.vertices: expected a list of [x, y] pairs, got {v.shape}")
        empty = d.get("empty", False)
        if not isinstance(empty, bool):
            raise InputError(f"region.empty: expected true or false, got {empty!r}")
        if empty != (len(v) == 0):
            raise InputError("region.empty: disagrees with 'vertices'")
        if len(v) >= 3 and polygon.polygon_area(v) < 0:
            raise InputError("region.vertices: must be counter-clockwise")
        tol = real(d.get("tolerance", 0.0), "region.tolerance", nonnegative=True)
        seconds = real(d.get("seconds", 0.0), "region.seconds", nonnegative=True)
        edges = d.get("edges")
        if edges is not None:
            edges = integer(edges, "region.edges", minimum=3)
        notes = d.get("notes", "")
        if not isinstance(notes, str):
            raise InputError(f"region.notes: expected a string, got {notes!r}")
        return cls(v, d["method"], tol, seconds, edges=edges, notes=notes)

    @classmethod
    def from_json(cls, text: str | Path) -> FeasibleRegion:
        """Load from a JSON string or a file path (read strictly, ``stability.io``)."""
        if isinstance(text, Path) or (isinstance(text, str) and not text.lstrip().startswith("{")):
            return cls.from_dict(read_json(text, "region file"))
        return cls.from_dict(loads_json(text, "region"))


def _points(points: ArrayLike) -> tuple[FloatArray, bool]:
    """(N, 2) float points of an (N, 2) or (2,) array of real numbers, and whether it was one
    point; an ``InputError`` naming ``points`` otherwise."""
    try:
        p = np.asarray(points)
    except (TypeError, ValueError):
        raise InputError("points: expected an (N, 2) or (2,) array of numbers") from None
    if p.dtype.kind not in "iuf":
        raise InputError(f"points: expected real numbers, got an array of dtype {p.dtype}")
    if p.shape == (2,):
        return p.astype(float, copy=False).reshape(1, 2), True
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(f"points: expected shape (N, 2) or (2,), got {p.shape}")
    return p.astype(float, copy=False), False


def empty_region(method: str, tolerance: float = 0.0, seconds: float = 0.0) -> FeasibleRegion:
    """The empty region (no CoM position is feasible): a valid answer, not an error."""
    return FeasibleRegion(np.zeros((0, 2)), method, tolerance, seconds)
