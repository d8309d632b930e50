"""Compiled (numba) terrain heights and edge distances at single points: the arithmetic of the
kinds' numpy methods (``analytic.py``, ``maps.Rough``, the blocks and keep-outs of
``base.Terrain``), operation by operation in the same order, for kernels that query the terrain
point by point (``planner.crawl.collision_kernels``). The numpy methods stay the reference and
the fallback; ``planner.terrain.packed`` packs a terrain into the ``(code, prm, blocks,
keepouts)`` these functions take (world frame, z up, metres).

Bit for bit equal to the numpy methods except rough ground, whose sum of sines numpy forms as a
matrix product (BLAS: its own summation order), here added in wave order: the heights differ by
rounding (a few 1e-17 m). Compiled on first use and cached on disk by numba (``cache=True``).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

from numba import njit

from planner.terrain.kernel_codes import FLAT, GAPS, SLOPE, STAIRS, STONES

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
    borders (these kinds know all their ground)."""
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


@njit(cache=True)
def kind_heights(code: int, prm: FloatArray, x: FloatArray, y: FloatArray, out: FloatArray) -> None:
    """``kind_height`` (the kind's own ``_height``, no blocks) at every point of the flat
    arrays ``x``, ``y`` into ``out``."""
    for i in range(x.shape[0]):
        out[i] = kind_height(code, prm, x[i], y[i])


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
