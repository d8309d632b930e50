"""A height grid as a sensor gives it: unknown cells, one-cell jumps read as edges, treads.

World frame, z up, metres. Cell (i, j) holds the height at ``(x0 + j dx, y0 + i dy)`` (row i
is y, column j is x). NaN cells are unknown ground. Between two neighbouring cells there is an
EDGE (a rim) when the height jumps by at least ``edge_height`` and by at least twice each of
the differences on either side of it along the same axis that go the same way (up or down) as
the jump (the jump stands out of the ground around it: flat or gently sloped treads on both
sides; a difference the other way is the ground coming back, as across a one-cell gap or
ridge, whose two rims are both edges), or when one of the two cells is unknown. The rim lies
on the cell border, midway between the two centres.

A TREAD is a connected set of known cells (4-neighbours not separated by an edge). The height
at a point is a Catmull-Rom (Keys, a = -1/2) bicubic interpolation over the 4 x 4 cells
around it, in which every cell of another tread than the point's own (its nearest cell's) and
every unknown cell takes the value of that nearest cell: on a tread the surface and its normal
come from that tread only, flat up to the rim, instead of a steep face smeared over a cell.
Where no edge is near, this is the plain C1 interpolant, exact at the cell centres and for
quadratic ground. Outside the grid the border heights continue, flat.

``edge_distance`` is exact (the distance to the nearest rim segment) within 2.75 cells of a
rim and a lower bound beyond (a distance transform of the rims); unknown cells are at
distance 0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from planner.terrain.kernel_codes import MAP_HEADER
from stability.errors import InputError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
#: cells around a point in which rims are searched: the distance is exact up to WINDOW - 0.25
#: cells (the window less the half diagonal of a cell), a lower bound beyond
WINDOW = 3


def _keys(t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Keys cubic convolution weights (a = -1/2) of the 4 nodes -1, 0, 1, 2 at t in [0, 1]
    and their derivatives: shapes (N, 4)."""
    t2, t3 = t * t, t * t * t
    w = np.stack(
        (
            -0.5 * t3 + t2 - 0.5 * t,
            1.5 * t3 - 2.5 * t2 + 1.0,
            -1.5 * t3 + 2.0 * t2 + 0.5 * t,
            0.5 * t3 - 0.5 * t2,
        ),
        axis=-1,
    )
    dw = np.stack(
        (
            -1.5 * t2 + 2.0 * t - 0.5,
            4.5 * t2 - 5.0 * t,
            -4.5 * t2 + 4.0 * t + 0.5,
            1.5 * t2 - t,
        ),
        axis=-1,
    )
    return w, dw


def _jumps(h: FloatArray, edge_height: float) -> NDArray[np.bool_]:
    """Edges between the cells j and j + 1 of each row (shape (ny, nx - 1)) by the rule of the
    module docstring (unknown neighbours count as no difference)."""
    d = np.diff(h, axis=1)
    known = np.isfinite(d)
    d0 = np.where(known, d, 0.0)
    # A side difference continues the jump (a slope) only in the jump's own sense; one of the
    # other sense is the ground coming back: a one-cell gap (stone, -0.3, stone) has two rims
    # of 0.3 whose outer sides are flat, not a 0.6 m wide V.
    ahead = np.zeros(d.shape)
    ahead[:, :-1] = d0[:, 1:]
    behind = np.zeros(d.shape)
    behind[:, 1:] = d0[:, :-1]
    side = np.maximum(np.maximum(ahead * np.sign(d0), 0.0), np.maximum(behind * np.sign(d0), 0.0))
    a = np.abs(d0)
    unknown_rim = np.isfinite(h[:, :-1]) ^ np.isfinite(h[:, 1:])
    return np.asarray(known & (a >= edge_height) & (a >= 2.0 * side) | unknown_rim)


class HeightGrid:
    """Heights (ny, nx) (m, NaN unknown) on cells (dx, dy) (m) from ``origin`` (the centre of
    cell (0, 0)), edges at one-cell jumps of at least ``edge_height`` (m); see the module
    docstring."""

    def __init__(
        self,
        heights: FloatArray,
        resolution: tuple[float, float],
        origin: tuple[float, float],
        edge_height: float,
    ) -> None:
        h = np.asarray(heights, dtype=float)
        self.known = np.isfinite(h)
        if not self.known.any():
            raise InputError("heightmap: every cell is unknown (NaN)")
        self.heights = h
        self.dx, self.dy = float(resolution[0]), float(resolution[1])
        self.x0, self.y0 = float(origin[0]), float(origin[1])
        self.ny, self.nx = h.shape
        # The nearest known height stands in on unknown cells (display, simulation).
        idx = ndimage.distance_transform_edt(
            ~self.known, sampling=(self.dy, self.dx), return_distances=False, return_indices=True
        )
        self.filled = h[idx[0], idx[1]]
        self.edge_x = _jumps(h, edge_height)  # (ny, nx - 1): between columns j and j + 1
        self.edge_y = _jumps(h.T, edge_height).T  # (ny - 1, nx): between rows i and i + 1
        self.labels = self._treads()
        self._far = self._rim_lower_bound()

    # Treads and rims.
    def _treads(self) -> IntArray:
        """Tread label per cell (-1 on unknown cells)."""
        ny, nx = self.ny, self.nx
        idx = np.arange(ny * nx).reshape(ny, nx)
        kn = self.known
        jx = ~self.edge_x & kn[:, :-1] & kn[:, 1:]
        jy = ~self.edge_y & kn[:-1, :] & kn[1:, :]
        rows = np.concatenate((idx[:, :-1][jx], idx[:-1, :][jy]))
        cols = np.concatenate((idx[:, 1:][jx], idx[1:, :][jy]))
        graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(ny * nx, ny * nx))
        _, lab = connected_components(graph, directed=False)
        return np.where(kn, lab.reshape(ny, nx), -1).astype(np.int64)

    def _rim_lower_bound(self) -> FloatArray:
        """Per cell centre, a lower bound of the distance (m) to the nearest rim segment: a
        distance transform on the half-cell lattice where rims are sampled at their ends and
        middles (any rim point is within a quarter cell of a sample)."""
        ny, nx = self.ny, self.nx
        fine = np.ones((2 * ny + 1, 2 * nx + 1), dtype=bool)
        ii, jj = np.nonzero(self.edge_x)
        for di in (0, 1, 2):
            fine[2 * ii + di, 2 * jj + 2] = False
        ii, jj = np.nonzero(self.edge_y)
        for dj in (0, 1, 2):
            fine[2 * ii + 2, 2 * jj + dj] = False
        ii, jj = np.nonzero(~self.known)
        fine[2 * ii + 1, 2 * jj + 1] = False
        if fine.all():
            return np.full((ny, nx), np.inf)
        d = ndimage.distance_transform_edt(fine, sampling=(self.dy / 2, self.dx / 2))
        return np.maximum(d[1::2, 1::2] - max(self.dx, self.dy) / 4.0, 0.0)

    # Queries.
    def _cells(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, FloatArray, IntArray, IntArray]:
        """(u, v) in cells, clamped to the grid, and the nearest cell (row, column)."""
        u = np.clip((x - self.x0) / self.dx, 0.0, self.nx - 1.0)
        v = np.clip((y - self.y0) / self.dy, 0.0, self.ny - 1.0)
        return u, v, np.rint(v).astype(np.int64), np.rint(u).astype(np.int64)

    def is_known(self, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        """Whether the nearest cell of each point is known."""
        _, _, ri, rj = self._cells(x.ravel(), y.ravel())
        return np.asarray(self.known[ri, rj].reshape(x.shape))

    def height_gradient(
        self, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray]]:
        """(height (m), (dh/dx, dh/dy)) at the points, from the point's own tread."""
        shape = x.shape
        xf, yf = x.ravel(), y.ravel()
        u, v, ri, rj = self._cells(xf, yf)
        j0 = np.clip(np.floor(u).astype(np.int64), 0, max(self.nx - 2, 0))
        i0 = np.clip(np.floor(v).astype(np.int64), 0, max(self.ny - 2, 0))
        off = np.arange(-1, 3)
        cols = np.clip(j0[:, None] + off, 0, self.nx - 1)  # (N, 4)
        rows = np.clip(i0[:, None] + off, 0, self.ny - 1)
        vals = self.filled[rows[:, :, None], cols[:, None, :]]  # (N, 4 rows, 4 cols)
        home = self.labels[ri, rj]
        same = self.labels[rows[:, :, None], cols[:, None, :]] == home[:, None, None]
        same |= (home < 0)[:, None, None]  # an unknown point: the filled heights as they are
        vals = np.where(same, vals, self.filled[ri, rj][:, None, None])
        wx, dwx = _keys(u - j0)
        wy, dwy = _keys(v - i0)
        h = np.einsum("ni,nij,nj->n", wy, vals, wx)
        gx = np.einsum("ni,nij,nj->n", wy, vals, dwx) / self.dx
        gy = np.einsum("ni,nij,nj->n", dwy, vals, wx) / self.dy
        xs_max = self.x0 + self.dx * (self.nx - 1)
        ys_max = self.y0 + self.dy * (self.ny - 1)
        gx = np.where((xf < self.x0) | (xf > xs_max), 0.0, gx)
        gy = np.where((yf < self.y0) | (yf > ys_max), 0.0, gy)
        return h.reshape(shape), (gx.reshape(shape), gy.reshape(shape))

    def edge_distance(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Horizontal distance (m) to the nearest rim (exact within ``WINDOW - 0.25`` cells, a
        lower bound beyond); 0 on unknown cells."""
        shape = x.shape
        xf, yf = x.ravel(), y.ravel()
        _, _, ri, rj = self._cells(xf, yf)
        cx, cy = self.x0 + self.dx * rj, self.y0 + self.dy * ri
        offset = np.hypot(xf - cx, yf - cy)
        reach = (WINDOW + 0.5) * min(self.dx, self.dy)
        d = np.maximum(self._far[ri, rj] - offset, reach - offset)
        near = self._far[ri, rj] < (WINDOW + 1.5) * max(self.dx, self.dy)
        if near.any():
            d[near] = np.minimum(d[near], self._window(xf[near], yf[near], ri[near], rj[near]))
        d = np.where(self.known[ri, rj], np.maximum(d, 0.0), 0.0)
        return d.reshape(shape)

    def _window(self, x: FloatArray, y: FloatArray, ri: IntArray, rj: IntArray) -> FloatArray:
        """Exact distance to the rims bordering the cells within ``WINDOW`` of (ri, rj) (only
        the rims present are measured)."""
        w = WINDOW
        best = np.full(x.shape, np.inf)
        a = np.arange(-w, w + 1)
        b = np.arange(-w - 1, w + 1)
        for vertical in (True, False):
            flags = self.edge_x if vertical else self.edge_y
            if flags.size == 0:
                continue
            da, db = (a, b) if vertical else (b, a)
            i = ri[:, None, None] + da[None, :, None]
            j = rj[:, None, None] + db[None, None, :]
            ok = (i >= 0) & (i < flags.shape[0]) & (j >= 0) & (j < flags.shape[1])
            ic = np.clip(i, 0, flags.shape[0] - 1)
            jc = np.clip(j, 0, flags.shape[1] - 1)
            q, ka, kb = np.nonzero(ok & flags[ic, jc])
            if not len(q):
                continue
            ii, jj = i[q, ka, 0], j[q, 0, kb]
            if vertical:  # x = the border between columns jj and jj + 1, y over row ii
                along = np.abs(y[q] - (self.y0 + self.dy * ii)) - self.dy / 2
                dist = np.hypot(x[q] - (self.x0 + self.dx * (jj + 0.5)), np.maximum(along, 0.0))
            else:  # y = the border between rows ii and ii + 1, x over column jj
                along = np.abs(x[q] - (self.x0 + self.dx * jj)) - self.dx / 2
                dist = np.hypot(np.maximum(along, 0.0), y[q] - (self.y0 + self.dy * (ii + 0.5)))
            np.minimum.at(best, q, dist)
        return best

    def kernel_numbers(self) -> FloatArray:
        """This grid as the numbers of the compiled queries (``planner.terrain.height_kernels``,
        laid out as ``kernel_codes.MAP_HEADER`` says): one flat float vector (5 per cell), built
        once (the queries and ``planner.terrain.packed`` share it; not to be written to)."""
        built = self.__dict__.get("_numbers")
        if built is not None:
            return np.asarray(built)
        ny, nx = self.ny, self.nx
        head = np.zeros(MAP_HEADER)
        head[:7] = (self.x0, self.y0, self.dx, self.dy, nx, ny, WINDOW)
        edge_x = np.zeros((ny, nx))
        edge_x[:, : nx - 1] = self.edge_x
        edge_y = np.zeros((ny, nx))
        edge_y[: ny - 1, :] = self.edge_y
        layers = (self.filled, self.labels.astype(float), self._far, edge_x, edge_y)
        numbers = np.concatenate([head] + [np.asarray(a, dtype=float).ravel() for a in layers])
        self._numbers = numbers
        return numbers

    def cell_values(self, layer: FloatArray, x: FloatArray, y: FloatArray) -> FloatArray:
        """A per-cell layer (ny, nx) at the points (the nearest cell's value)."""
        _, _, ri, rj = self._cells(x.ravel(), y.ravel())
        return np.asarray(layer[ri, rj].reshape(x.shape), dtype=float)
