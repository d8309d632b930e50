"""The feasible CoM region: the horizontal cross-section of the paper's vertical prism R.

A ``FeasibleRegion`` is a convex polygon in the world's horizontal plane (metres). Its JSON form
is the one in DESIGN.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability import geometry as polygon
from stability.contact import FloatArray

METHODS = ("exact", "polyhedral", "outer")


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
    """

    vertices: FloatArray
    method: str
    tolerance: float = 0.0
    seconds: float = 0.0
    outer_vertices: FloatArray | None = field(default=None, repr=False)
    edges: int | None = None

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
        """Vectorised membership of (N, 2) or (2,) points, or of the polygon grown by ``tol`` metres
        along every edge normal (so slightly more than ``tol`` at sharp corners)."""
        p = np.asarray(points, dtype=float)
        out = polygon.contains(self.vertices, p.reshape(-1, 2), tol)
        return out[0] if p.ndim == 1 else out

    def margin(self, points: ArrayLike) -> FloatArray:
        """Signed distance (metres) to the boundary, positive inside, for (N, 2) or (2,) points."""
        p = np.asarray(points, dtype=float)
        out = polygon.signed_distance(self.vertices, p.reshape(-1, 2))
        return out[0] if p.ndim == 1 else out

    def inscribed_circle(self) -> tuple[FloatArray, float]:
        """Centre (2,) and radius (metres) of the largest inscribed circle: the CoM target
        farthest from every boundary. Raises ``ValueError`` on an empty region."""
        return polygon.largest_inscribed_circle(self.vertices)

    def shrunk(self, margin: float) -> FeasibleRegion:
        """The set of points at least ``margin`` metres inside (possibly empty)."""
        if margin < 0:
            raise ValueError(f"margin must be >= 0, got {margin}")
        shrunk = polygon.shrink_polygon(self.vertices, margin)
        return FeasibleRegion(shrunk, self.method, self.tolerance, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """The region JSON of DESIGN.md (plus ``edges`` for pyramid methods)."""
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
        return d

    def to_json(self, indent: int | None = None) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FeasibleRegion:
        """Validate and load a region dict; errors name the bad field."""
        if not isinstance(d, dict):
            raise ValueError(f"region: expected a JSON object, got {type(d).__name__}")
        for key in ("method", "vertices"):
            if key not in d:
                raise ValueError(f"region: missing field {key!r}")
        try:
            v = np.array(d["vertices"], dtype=float).reshape(-1, 2)
        except (TypeError, ValueError):
            raise ValueError("region: field 'vertices' must be a list of [x, y] pairs") from None
        if not np.all(np.isfinite(v)):
            raise ValueError("region: field 'vertices' must be finite")
        if bool(d.get("empty", False)) != (len(v) == 0):
            raise ValueError("region: field 'empty' disagrees with 'vertices'")
        if len(v) >= 3 and polygon.polygon_area(v) < 0:
            raise ValueError("region: field 'vertices' must be counter-clockwise")
        tol = float(d.get("tolerance", 0.0))
        if not np.isfinite(tol) or tol < 0:
            raise ValueError(f"region: field 'tolerance' must be >= 0, got {d.get('tolerance')}")
        return cls(v, str(d["method"]), tol, float(d.get("seconds", 0.0)), edges=d.get("edges"))

    @classmethod
    def from_json(cls, text: str | Path) -> FeasibleRegion:
        """Load from a JSON string or a file path."""
        if isinstance(text, Path) or (isinstance(text, str) and not text.lstrip().startswith("{")):
            text = Path(text).read_text()
        return cls.from_dict(json.loads(text))


def empty_region(method: str, tolerance: float = 0.0, seconds: float = 0.0) -> FeasibleRegion:
    """The empty region (no CoM position is feasible): a valid answer, not an error."""
    return FeasibleRegion(np.zeros((0, 2)), method, tolerance, seconds)
