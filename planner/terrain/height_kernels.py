"""Compiled (numba) terrain heights and edge distances at single points: the arithmetic of the
kinds' numpy methods (``analytic.py``, ``maps.Rough``, the height grid of ``maps.Heightmap``
(``grid.HeightGrid``), the blocks and keep-outs of ``base.Terrain``), operation by operation in
the same order, for kernels that query the terrain point by point
(``planner.crawl.collision_kernels``) and for the kinds' own vectorised methods (``kind_heights``,
``kind_edges``, ``map_height_gradients``, ``map_known``). The numpy methods stay the reference
and the fallback; ``planner.terrain.packed`` packs a terrain into the ``(code, prm, blocks,
keepouts)`` these functions take (world frame, z up, metres; a height map's grid travels in
``prm``, laid out as ``kernel_codes.MAP_HEADER`` says).

Bit for bit equal to the numpy methods (rough ground adds its sines in wave order in both, a
height map its 4 x 4 bicubic terms in ``np.einsum``'s order: row by row, each row's columns in
turn, every term ``(wy * h) * wx``). Compiled on first use and cached on disk by numba
(``cache=True``).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

from numba import njit

from planner.terrain.kernel_codes import FLAT, GAPS, HEIGHTMAP, MAP_HEADER, SLOPE, STAIRS, STONES

FloatArray = Any


@njit(cache=True, inline="always")
def _floor(v: float) -> float:
    return float(math.floor(v))


@njit(cache=True, inline="always")
def _round_even(v: float) -> float:
    """``np.round(v)``: the nearest whole number, halves to the even one."""
    r = float(math.floor(v))
    rest = v - r
    if rest > 0.5 or (rest == 0.5 and r % 2.0 != 0.0):
        return r + 1.0
    return r


@njit(cache=True, inline="always")
def _keys(t: float) -> tuple[float, float, float, float]:
    """``grid._keys``'s weights: Keys (a = -1/2) of the nodes -1, 0, 1, 2 at ``t``."""
    t2, t3 = t * t, t * t * t
    return (
        -0.5 * t3 + t2 - 0.5 * t,
        1.5 * t3 - 2.5 * t2 + 1.0,
        -1.5 * t3 + 2.0 * t2 + 0.5 * t,
        0.5 * t3 - 0.5 * t2,
    )


@njit(cache=True, inline="always")
def _dkeys(t: float) -> tuple[float, float, float, float]:
    """``grid._keys``'s derivatives of the weights at ``t``."""
    t2 = t * t
    return (-1.5 * t2 + 2.0 * t - 0.5, 4.5 * t2 - 5.0 * t, -4.5 * t2 + 4.0 * t + 0.5, 1.5 * t2 - t)


#: 2**52: ``(v + _ROUND) - _ROUND`` is ``np.rint(v)`` for 0 <= v < 2**52 (round to nearest,
#: halves to even: the spacing of doubles there is 1), without ``_round_even``'s branches
_ROUND = 4503599627370496.0


@njit(cache=True, inline="always")
def _map_cell(prm: FloatArray, x: float, y: float) -> tuple[float, float, int, int]:
    """``HeightGrid._cells``: (u, v) in cells clamped to the grid, the nearest (row, column)."""
    u = min(max((x - prm[0]) / prm[2], 0.0), prm[4] - 1.0)
    v = min(max((y - prm[1]) / prm[3], 0.0), prm[5] - 1.0)
    return u, v, int((v + _ROUND) - _ROUND), int((u + _ROUND) - _ROUND)


@njit(cache=True, inline="always")
def _tread(prm: FloatArray, cell: int, n: int, home: float, own: float) -> float:
    """The filled height of ``cell`` when it lies on the tread ``home`` (or the point is on
    unknown ground, ``home`` < 0), else the point's own cell's height ``own``."""
    if prm[MAP_HEADER + n + cell] == home or home < 0:
        return prm[MAP_HEADER + cell]
    return own


@njit(cache=True)
def map_height_gradient(
    prm: FloatArray, x: float, y: float, slopes: bool
) -> tuple[float, float, float]:
    """``HeightGrid.height_gradient`` at one point: (height (m), dh/dx, dh/dy); the gradient
    is left 0 unless ``slopes``. The 16 terms added as ``np.einsum`` adds them (row by row,
    each row's columns in turn, every term ``(wy * h) * wx``)."""
    nx, ny = int(prm[4]), int(prm[5])
    n = nx * ny
    u, v, ri, rj = _map_cell(prm, x, y)
    j0 = min(max(int(_floor(u)), 0), max(nx - 2, 0))
    i0 = min(max(int(_floor(v)), 0), max(ny - 2, 0))
    home = prm[MAP_HEADER + n + ri * nx + rj]
    own = prm[MAP_HEADER + ri * nx + rj]
    tu, tv = u - j0, v - i0
    wx0, wx1, wx2, wx3 = _keys(tu)
    dx0, dx1, dx2, dx3 = _dkeys(tu)
    wy, dwy = _keys(tv), _dkeys(tv)
    c0, c1, c2, c3 = max(j0 - 1, 0), j0, min(j0 + 1, nx - 1), min(j0 + 2, nx - 1)
    h = gx = gy = 0.0
    for a in range(4):
        row = min(max(i0 + a - 1, 0), ny - 1) * nx
        v0 = _tread(prm, row + c0, n, home, own)
        v1 = _tread(prm, row + c1, n, home, own)
        v2 = _tread(prm, row + c2, n, home, own)
        v3 = _tread(prm, row + c3, n, home, own)
        w = wy[a]
        h = h + w * v0 * wx0
        h = h + w * v1 * wx1
        h = h + w * v2 * wx2
        h = h + w * v3 * wx3
        if slopes:
            gx = gx + w * v0 * dx0
            gx = gx + w * v1 * dx1
            gx = gx + w * v2 * dx2
            gx = gx + w * v3 * dx3
            dw = dwy[a]
            gy = gy + dw * v0 * wx0
            gy = gy + dw * v1 * wx1
            gy = gy + dw * v2 * wx2
            gy = gy + dw * v3 * wx3
    if not slopes:
        return h, 0.0, 0.0
    gx = gx / prm[2]
    gy = gy / prm[3]
    if x < prm[0] or x > prm[0] + prm[2] * (nx - 1):
        gx = 0.0
    if y < prm[1] or y > prm[1] + prm[3] * (ny - 1):
        gy = 0.0
    return h, gx, gy


@njit(cache=True, inline="always")
def _map_known(prm: FloatArray, x: float, y: float) -> bool:
    """``HeightGrid.is_known`` at one point: whether its nearest cell is known."""
    _, _, ri, rj = _map_cell(prm, x, y)
    nx, ny = int(prm[4]), int(prm[5])
    return prm[MAP_HEADER + nx * ny + ri * nx + rj] >= 0.0


@njit(cache=True)
def _map_window(prm: FloatArray, x: float, y: float, ri: int, rj: int) -> float:
    """``HeightGrid._window`` at one point: the exact distance (m) to the rims bordering the
    cells within the window of (ri, rj) (inf when there are none)."""
    x0, y0, dx, dy = prm[0], prm[1], prm[2], prm[3]
    nx, ny, w = int(prm[4]), int(prm[5]), int(prm[6])
    n = nx * ny
    best = math.inf
    # Between columns j and j + 1 (flags (ny, nx - 1)): rows ri +- w, columns rj - w - 1 .. rj + w.
    base = MAP_HEADER + 3 * n
    for i in range(max(ri - w, 0), min(ri + w + 1, ny)):
        for j in range(max(rj - w - 1, 0), min(rj + w + 1, nx - 1)):
            if prm[base + i * nx + j] != 0.0:
                along = abs(y - (y0 + dy * i)) - dy / 2
                best = min(best, math.hypot(x - (x0 + dx * (j + 0.5)), max(along, 0.0)))
    # Between rows i and i + 1 (flags (ny - 1, nx)): rows ri - w - 1 .. ri + w, columns rj +- w.
    base = MAP_HEADER + 4 * n
    for i in range(max(ri - w - 1, 0), min(ri + w + 1, ny - 1)):
        for j in range(max(rj - w, 0), min(rj + w + 1, nx)):
            if prm[base + i * nx + j] != 0.0:
                along = abs(x - (x0 + dx * j)) - dx / 2
                best = min(best, math.hypot(max(along, 0.0), y - (y0 + dy * (i + 0.5))))
    return best


@njit(cache=True)
def map_edge(prm: FloatArray, x: float, y: float) -> float:
    """``HeightGrid.edge_distance`` at one point (m; 0 on unknown cells)."""
    _, _, ri, rj = _map_cell(prm, x, y)
    x0, y0, dx, dy = prm[0], prm[1], prm[2], prm[3]
    nx, ny, w = int(prm[4]), int(prm[5]), prm[6]
    n = nx * ny
    if not prm[MAP_HEADER + n + ri * nx + rj] >= 0.0:
        return 0.0
    offset = math.hypot(x - (x0 + dx * rj), y - (y0 + dy * ri))
    far = prm[MAP_HEADER + 2 * n + ri * nx + rj]
    reach = (w + 0.5) * min(dx, dy)
    d = max(far - offset, reach - offset)
    if far < (w + 1.5) * max(dx, dy):
        d = min(d, _map_window(prm, x, y, ri, rj))
    return max(d, 0.0)


@njit(cache=True, inline="always")
def kind_height(code: int, prm: FloatArray, x: float, y: float) -> float:
    """The kind's own ``_height(x, y)`` (m), blocks not included; ``prm`` as packed."""
    if code == FLAT:
        return prm[0]
    if code == SLOPE:  # z, gx, gy, x0, y0
        return prm[0] + prm[1] * (x - prm[3]) + prm[2] * (y - prm[4])
    if code == STAIRS:  # cos, sin, start, run, steps, rise
        s = x * prm[0] + y * prm[1]
        k = _floor((s - prm[2]) / prm[3]) + 1.0
        k = max(k, 0.0)
        if prm[4] > 0:
            k = min(k, prm[4])
        return k * prm[5]
    if code == GAPS:  # cos, sin, start, spacing, width, count, depth
        s = (x * prm[0] + y * prm[1]) - prm[2]
        k = _floor(s / prm[3])
        r = s - k * prm[3]
        if r > 0 and r < prm[4] and k >= 0 and k < prm[5]:
            return -prm[6]
        return 0.0
    if code == STONES:  # start, gap, pitch, size, z, depth, end, jitter, seed
        z = prm[4]
        if x < prm[0] or x > prm[6]:
            return z
        u = x - prm[0] - prm[1]
        i = _floor(u / prm[2])
        ru = u - i * prm[2]
        v = y + prm[3] / 2.0
        j = _floor(v / prm[2])
        rv = v - j * prm[2]
        if not (ru <= prm[3] and rv <= prm[3]):
            return z - prm[5]
        if prm[7] == 0:
            return z
        h = math.sin(i * 12.9898 + j * 78.233 + prm[8] * 37.719) * 43758.5453
        frac = h - math.floor(h)
        return z + prm[7] * (2.0 * frac - 1.0)
    if code == HEIGHTMAP:
        return map_height_gradient(prm, x, y, False)[0]
    # ROUGH: flat radius, wavelength, x0, y0, waves n, then kx (n), ky (n), phase (n), amp (n)
    n = int(prm[4])
    h = math.sin(x * prm[5] + y * prm[5 + n] + prm[5 + 2 * n]) * prm[5 + 3 * n]
    for w in range(1, n):
        arg = x * prm[5 + w] + y * prm[5 + n + w] + prm[5 + 2 * n + w]
        h = h + math.sin(arg) * prm[5 + 3 * n + w]
    r0 = prm[0]
    if r0 <= 0:
        return 1.0 * h
    width = prm[1]
    r = math.hypot(x - prm[2], y - prm[3])
    t = min(max((r - r0) / width, 0.0), 1.0)
    b = t * t * (3.0 - 2.0 * t)
    return b * h


@njit(cache=True, inline="always")
def kind_edge(code: int, prm: FloatArray, x: float, y: float) -> float:
    """The kind's own ``_edge_distance(x, y)`` (m; inf on smooth kinds)."""
    if code == STAIRS:
        s = (x * prm[0] + y * prm[1]) - prm[2]
        n_edges = prm[4] if prm[4] > 0 else math.inf
        k = min(max(_round_even(s / prm[3]), 0.0), max(n_edges - 1, 0.0))
        return abs(s - k * prm[3])
    if code == GAPS:
        s = (x * prm[0] + y * prm[1]) - prm[2]
        k = _floor(s / prm[3])
        d = math.inf
        for dk in (-1.0, 0.0, 1.0):
            kk = min(max(k + dk, 0.0), prm[5] - 1)
            left = kk * prm[3]
            d = min(d, min(abs(s - left), abs(s - left - prm[4])))
        return d
    if code == STONES:
        u = x - prm[0] - prm[1]
        pitch, size = prm[2], prm[3]
        ru = u - _floor(u / pitch) * pitch
        v = y + size / 2.0
        rv = v - _floor(v / pitch) * pitch
        du = min(min(abs(ru), abs(ru - size)), abs(ru - pitch))
        dv = min(min(abs(rv), abs(rv - size)), abs(rv - pitch))
        if ru <= size and rv <= size:
            d = min(du, dv)
        else:
            d = math.hypot(0.0 if ru <= size else du, 0.0 if rv <= size else dv)
        if x < prm[0]:
            d = abs(x - prm[0])
        d = min(d, abs(x - prm[0]))
        return min(d, abs(x - prm[6]))
    if code == HEIGHTMAP:
        return map_edge(prm, x, y)
    return math.inf


@njit(cache=True, inline="always")
def height(code: int, prm: FloatArray, blocks: FloatArray, x: float, y: float) -> float:
    """``Terrain.height(x, y)`` (m): the kind's height, raised to the blocks' tops over them
    (``blocks`` (nb, 5): x0, y0, x1, y1, top)."""
    h = kind_height(code, prm, x, y)
    if blocks.shape[0] == 0:
        return h
    top = -math.inf
    for b in range(blocks.shape[0]):
        if x >= blocks[b, 0] and x <= blocks[b, 2] and y >= blocks[b, 1] and y <= blocks[b, 3]:
            top = max(top, blocks[b, 4])
    return max(h, top)


@njit(cache=True, inline="always")
def _rect(x: float, y: float, x0: float, y0: float, x1: float, y1: float) -> tuple[float, float]:
    """``base.rectangle_distance``: (outside, inside) distances (m)."""
    dx = max(max(x0 - x, x - x1), 0.0)
    dy = max(max(y0 - y, y - y1), 0.0)
    inside = min(min(x - x0, x1 - x), min(y - y0, y1 - y))
    return math.hypot(dx, dy), max(inside, 0.0)


@njit(cache=True, inline="always")
def edge_distance(
    code: int, prm: FloatArray, blocks: FloatArray, keepouts: FloatArray, x: float, y: float
) -> float:
    """``Terrain.edge_distance(x, y)`` (m): the kind's jumps, the block sides, the keep-out
    borders (0 on a height map's unknown cells: its own distance is 0 there, and the others
    are >= 0)."""
    d = kind_edge(code, prm, x, y)
    for b in range(blocks.shape[0]):
        outside, inside = _rect(x, y, blocks[b, 0], blocks[b, 1], blocks[b, 2], blocks[b, 3])
        d = min(d, outside + inside)
    for k in range(keepouts.shape[0]):
        outside, _ = _rect(x, y, keepouts[k, 0], keepouts[k, 1], keepouts[k, 2], keepouts[k, 3])
        d = min(d, outside)
    return d


@njit(cache=True)
def heights(
    code: int, prm: FloatArray, blocks: FloatArray, x: FloatArray, y: FloatArray, out: FloatArray
) -> None:
    """``height`` at every point of the flat arrays ``x``, ``y`` into ``out``."""
    for i in range(x.shape[0]):
        out[i] = height(code, prm, blocks, x[i], y[i])


@njit(cache=True)
def edge_distances(
    code: int,
    prm: FloatArray,
    blocks: FloatArray,
    keepouts: FloatArray,
    x: FloatArray,
    y: FloatArray,
    out: FloatArray,
) -> None:
    """``edge_distance`` at every point of the flat arrays ``x``, ``y`` into ``out``."""
    for i in range(x.shape[0]):
        out[i] = edge_distance(code, prm, blocks, keepouts, x[i], y[i])


@njit(cache=True, inline="always")
def _finite(x: float, y: float) -> bool:
    return math.isfinite(x) and math.isfinite(y)


@njit(cache=True)
def kind_heights(code: int, prm: FloatArray, x: FloatArray, y: FloatArray, out: FloatArray) -> bool:
    """``kind_height`` (the kind's own ``_height``, no blocks) at every point of the flat
    arrays ``x``, ``y`` into ``out``. False (``out`` incomplete) at the first point that is
    not finite, for the numpy method to answer; True otherwise (so are the kernels below)."""
    for i in range(x.shape[0]):
        if not _finite(x[i], y[i]):
            return False
        out[i] = kind_height(code, prm, x[i], y[i])
    return True


@njit(cache=True)
def kind_edges(code: int, prm: FloatArray, x: FloatArray, y: FloatArray, out: FloatArray) -> bool:
    """``kind_edge`` (the kind's own ``_edge_distance``, no blocks or keep-outs) at every point
    of the flat arrays ``x``, ``y`` into ``out``."""
    for i in range(x.shape[0]):
        if not _finite(x[i], y[i]):
            return False
        out[i] = kind_edge(code, prm, x[i], y[i])
    return True


@njit(cache=True)
def map_height_gradients(
    code: int, prm: FloatArray, x: FloatArray, y: FloatArray, h: FloatArray, gx: FloatArray,
    gy: FloatArray,
) -> bool:  # fmt: skip
    """A height map's ``HeightGrid.height_gradient`` at every point of the flat arrays ``x``,
    ``y``: heights (m) into ``h``, dh/dx and dh/dy into ``gx``, ``gy`` (``code`` is
    ``HEIGHTMAP``; taken for the callers' common signature)."""
    for i in range(x.shape[0]):
        if not _finite(x[i], y[i]):
            return False
        h[i], gx[i], gy[i] = map_height_gradient(prm, x[i], y[i], True)
    return True


@njit(cache=True)
def map_known(code: int, prm: FloatArray, x: FloatArray, y: FloatArray, out: FloatArray) -> bool:
    """A height map's ``HeightGrid.is_known`` at every point of the flat arrays ``x``, ``y``
    into ``out`` (bool; ``code`` is ``HEIGHTMAP``)."""
    for i in range(x.shape[0]):
        if not _finite(x[i], y[i]):
            return False
        out[i] = _map_known(prm, x[i], y[i])
    return True


def sync_cache(kernel: Any, sources: tuple[Path, ...]) -> None:
    """numba's on-disk cache of a kernel checks the kernel's own file, not the files of the
    kernels and constants it compiles in: drop the cache files of ``kernel``'s module when one
    of ``sources`` changed since they were written (a marker next to them holds the digest).
    Called when a kernel module is imported, before any of its kernels runs; does nothing when
    the cache folder cannot be told or written."""
    try:
        folder = Path(kernel._cache._cache_path)
        stem = Path(kernel.py_func.__code__.co_filename).stem
    except Exception:
        return
    h = hashlib.sha1()
    for path in sources:
        try:
            h.update(path.read_bytes())
        except OSError:
            pass
        h.update(b"\0")
    digest = h.hexdigest()
    marker = folder / f"{stem}.sources.sha1"
    try:
        if marker.read_text().strip() == digest:
            return
    except OSError:
        pass
    try:
        for pattern in (f"{stem}.*.nbi", f"{stem}.*.nbc"):
            for f in folder.glob(pattern):
                f.unlink(missing_ok=True)
        folder.mkdir(parents=True, exist_ok=True)
        marker.write_text(digest + "\n")
    except OSError:
        return


sync_cache(height, (Path(__file__).with_name("kernel_codes.py"),))
