"""``feasible_regions``: the feasible CoM regions of many stances in one call, over all cores.

Each stance gets exactly what ``feasible_region(stance, method, edges, tolerance)`` gives it:
the same validation, the same range normalisation (``ranges.py``: translation to the centroid,
division by the stance size; for the pyramid methods ``polyhedral.py``'s own centring) and the
same per-region compiled kernel (``_numba/polyhedral.tracked_polygon`` for the pyramid
methods, ``_numba/critical_pipeline.region`` for the exact three-contact region), only
vectorised over stances in numpy and run over the cores by ``_numba/batch.py`` (numba
``prange``). A stance the compiled path cannot take (outside the paper's method's assumptions
(``critical/assumptions.py``), a kernel that could not certify, a value near a range limit)
is computed by the one-by-one ``feasible_region`` itself, and its status says so.

Statuses (``STATUSES``): ``"ok"`` (compiled path, a nonempty region), ``"empty"`` (compiled
path, no feasible CoM), ``"fallback"`` (computed one by one: ``messages[i]`` says why, and the
region's ``method`` which method answered, for example ``"exact-socp"``), ``"invalid"`` (the
one-by-one call raised ``InputError``, e.g. collinear contacts or an unbounded region:
``messages[i]`` is its message, the region is absent and its area NaN).

Units: metres, world frame z up (as ``feasible_region``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stability.batch_stances import BatchStances, stance_arrays
from stability.cones import FloatArray, check_edges, stance_generators
from stability.critical.assumptions import UPWARD_MARGIN
from stability.critical.constants import METHOD as CRITICAL_METHOD
from stability.critical.region import CERTIFIED, WHY
from stability.errors import InputError
from stability.feasible_region import (
    DEFAULT_TOLERANCE,
    EXACT_ALGORITHMS,
    METHODS,
    MIN_RELATIVE_TOLERANCE,
    PYRAMID_METHODS,
    feasible_region,
)
from stability.io import integer, real
from stability.ranges import MAX_COORDINATE, MAX_MU, MIN_MU, MIN_RELATIVE_SIZE
from stability.region import FeasibleRegion

IntArray = NDArray[np.int64]
#: The per-stance statuses, see the module docstring.
STATUSES = ("ok", "empty", "fallback", "invalid")
#: Vertices per stance the compiled kernels' result slots hold (a region with more, inner or
#: outer) is computed one by one; measured on 300 random uneven stances at 1e-4 m: at most 236).
VERTEX_CAP = 1024
#: Stances per call of a compiled kernel (bounds the memory of the result slots).
CHUNK = 1024
#: Stances per ``prange`` block of the pyramid kernel (one set of work arrays per block).
BLOCK = 16
#: The exact method's refinement limits (``critical.refine.DEFAULT_LIMITS``).
LIMITS = np.array([24, 2000, 25], dtype=np.int64)
#: ``critical_pipeline.region`` status codes, as fallback reasons (and the batch's own, 9).
WHY_EXACT = {**WHY, 9: "more vertices than the batch slots hold"}
WHY_PYRAMID = {
    2: "contour tracking could not certify the polygon",
    3: "contour tracking found a ray to confirm",
    9: "more vertices than the batch slots hold",
}
#: Progress callback: (stances done, stances in all).
Progress = Callable[[int, int], None]


@dataclass(frozen=True, eq=False)
class BatchRegions:
    """The regions of N stances, packed.

    Attributes:
        areas: (N,) m^2 (NaN for invalid stances).
        offsets: (N+1,) stance i's polygon is ``vertices[offsets[i]:offsets[i + 1]]``.
        vertices: (M, 2) every polygon's vertices, metres, world frame, CCW per polygon.
        statuses: (N,) one of ``STATUSES`` per stance.
        messages: (N,) why a stance is not ``"ok"`` ("" when it is).
        methods: (N,) the region's ``method`` (``"exact-critical"``, ``"exact-socp"``,
            ``"polyhedral"``, ``"outer"``; "" for invalid stances).
        tolerances: (N,) the certified tolerance (m) of each region (0 for pyramid methods).
        outer_offsets, outer_vertices: the certified outer polygons of exact regions, packed the
            same way (empty slices when a region has none).
        edges: pyramid edges for the pyramid methods, else None.
        seconds: wall time of the whole call.
    """

    areas: FloatArray
    offsets: IntArray
    vertices: FloatArray
    statuses: tuple[str, ...]
    messages: tuple[str, ...]
    methods: tuple[str, ...]
    tolerances: FloatArray
    outer_offsets: IntArray
    outer_vertices: FloatArray
    edges: int | None = None
    seconds: float = 0.0

    def __len__(self) -> int:
        return len(self.statuses)

    def polygon(self, i: int) -> FloatArray:
        """Stance ``i``'s polygon (V, 2) (empty for empty and invalid stances)."""
        return self.vertices[self.offsets[i] : self.offsets[i + 1]]

    def outer_polygon(self, i: int) -> FloatArray | None:
        """Stance ``i``'s certified outer polygon, or None when its region has none."""
        o = self.outer_vertices[self.outer_offsets[i] : self.outer_offsets[i + 1]]
        return o if len(o) else None

    def region(self, i: int) -> FeasibleRegion:
        """Stance ``i``'s region as ``feasible_region`` returns it; ``InputError`` (its message)
        for an invalid stance."""
        i = integer(i, "i")
        if not -len(self) <= i < len(self):
            raise InputError(f"i: {i} is out of range for {len(self)} stances")
        i %= len(self)
        if self.statuses[i] == "invalid":
            raise InputError(f"stance {i}: {self.messages[i]}")
        return FeasibleRegion(
            self.polygon(i),
            self.methods[i],
            float(self.tolerances[i]),
            outer_vertices=self.outer_polygon(i),
            edges=self.edges,
        )

    def __iter__(self) -> Iterator[FloatArray]:
        """Every stance's polygon (V, 2) in order."""
        return (self.polygon(i) for i in range(len(self)))

    def count(self, status: str) -> int:
        """How many stances have ``status``."""
        return sum(1 for s in self.statuses if s == status)


# ------------------------------------------------------------------------ the kernels

_warming: list[bool] = []


def batch_kernels() -> ModuleType | None:
    """The compiled batch kernels (``_numba/batch.py``), or None: numba off or missing, or (in
    the default ``background`` mode) not compiled yet, when a background compilation is
    started and the stances are computed one by one meanwhile (``_numba/loader.py``)."""
    from stability._numba import cache, loader

    how = loader.mode()
    if how == "off":
        return None
    try:
        from stability._numba import batch as kernels
    except Exception:  # numba missing or broken: the one-by-one path stays correct
        return None
    if how == "sync" or cache.is_warm(kernels):
        return kernels
    if not _warming:
        _warming.append(loader.start_warming(kernels))
    return None


def _threads(threads: int | None) -> int:
    import numba

    most = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    if threads is None:
        return most
    t = integer(threads, "threads", minimum=1)
    if t > most:
        raise InputError(f"threads: {t} is more than numba's {most} threads (NUMBA_NUM_THREADS)")
    return t


# ------------------------------------------------------------------------ the result


class _Collector:
    """Per-stance results as they come (compiled blocks, single fallbacks), packed at the end."""

    def __init__(self, n: int, edges: int | None, mass: float | None = None) -> None:
        self.mass = mass
        self.n_in = np.zeros(n, dtype=np.int64)
        self.n_out = np.zeros(n, dtype=np.int64)
        # (stance indices, their vertex counts, their vertices in stance order)
        self.inner: list[tuple[IntArray, IntArray, FloatArray]] = []
        self.outer: list[tuple[IntArray, IntArray, FloatArray]] = []
        self.status = np.full(n, "ok", dtype=object)
        self.message = np.full(n, "", dtype=object)
        self.method = np.full(n, "", dtype=object)
        self.tol = np.zeros(n)
        self.edges = edges

    def compiled(
        self, idx: IntArray, inner: tuple[IntArray, FloatArray], method: str, tol: FloatArray,
        outer: tuple[IntArray, FloatArray] | None = None,
    ) -> None:  # fmt: skip
        """Stances ``idx`` (global indices) from a kernel: counts and packed vertices."""
        self.n_in[idx] = inner[0]
        self.inner.append((idx, inner[0], inner[1]))
        if outer is not None:
            self.n_out[idx] = outer[0]
            self.outer.append((idx, outer[0], outer[1]))
        self.status[idx] = np.where(inner[0] > 0, "ok", "empty")
        self.method[idx] = method
        self.tol[idx] = tol

    def one_by_one(self, i: int, st: BatchStances, why: str, args: tuple[Any, ...]) -> None:
        try:
            method, edges, tolerance, algorithm = args
            r = feasible_region(st.contacts(i), method, edges, tolerance, algorithm, mass=self.mass)
        except InputError as exc:
            self.status[i] = "invalid"
            self.message[i] = str(exc)
            self.tol[i] = np.nan
            return
        one = np.array([i], dtype=np.int64)
        v = np.asarray(r.vertices, dtype=float).reshape(-1, 2)
        self.n_in[i] = len(v)
        self.inner.append((one, self.n_in[i : i + 1].copy(), v))
        if r.outer_vertices is not None:
            o = np.asarray(r.outer_vertices, dtype=float).reshape(-1, 2)
            self.n_out[i] = len(o)
            self.outer.append((one, self.n_out[i : i + 1].copy(), o))
        self.status[i] = "fallback"
        self.message[i] = why + (" (empty region)" if r.is_empty else "")
        self.method[i] = r.method
        self.tol[i] = r.tolerance

    def packed(self, seconds: float) -> BatchRegions:
        offsets, verts = _pack(self.n_in, self.inner)
        ooffsets, outer = _pack(self.n_out, self.outer)
        areas = _areas(verts, offsets)
        areas[self.status == "invalid"] = np.nan
        for a in (verts, outer, areas, offsets, ooffsets, self.tol):
            a.setflags(write=False)
        return BatchRegions(
            areas, offsets, verts, tuple(self.status.tolist()), tuple(self.message.tolist()),
            tuple(self.method.tolist()), self.tol, ooffsets, outer, self.edges, seconds,
        )  # fmt: skip


def _gather(slots: FloatArray, counts: IntArray, sel: IntArray) -> tuple[IntArray, FloatArray]:
    """The vertices of slots ``sel`` (``counts[sel]`` each), concatenated in order, and the
    slot row of each vertex: ``(rows, vertices)``."""
    cnt = counts[sel]
    rows = np.repeat(sel, cnt)
    starts = np.cumsum(cnt) - cnt
    cols = np.arange(int(cnt.sum())) - np.repeat(starts, cnt)
    return rows, slots[rows, cols]


def _pack(
    counts: IntArray, blocks: list[tuple[IntArray, IntArray, FloatArray]]
) -> tuple[IntArray, FloatArray]:
    """Offsets (N+1,) and the vertices (M, 2) of every stance in order."""
    offsets = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    verts = np.empty((int(offsets[-1]), 2))
    for idx, cnt, v in blocks:
        starts = np.cumsum(cnt) - cnt
        within = np.arange(len(v)) - np.repeat(starts, cnt)
        verts[np.repeat(offsets[idx], cnt) + within] = v
    return offsets, verts


def _areas(verts: FloatArray, offsets: IntArray) -> FloatArray:
    """Shoelace areas of the packed CCW polygons (0 for points and segments)."""
    n = len(offsets) - 1
    if len(verts) == 0:
        return np.zeros(n)
    idx = np.arange(len(verts))
    owner = np.repeat(np.arange(n), np.diff(offsets))
    nxt = idx + 1
    last = offsets[1:] - 1
    has = np.diff(offsets) > 0
    nxt[last[has]] = offsets[:-1][has]
    cross = verts[:, 0] * verts[nxt, 1] - verts[nxt, 0] * verts[:, 1]
    areas = np.asarray(0.5 * np.bincount(owner, weights=cross, minlength=n), dtype=np.float64)
    areas[np.diff(offsets) < 3] = 0.0
    return areas


# --------------------------------------------------------------------------- the API


def feasible_regions(
    stances: Any,
    method: str = "exact",
    edges: int = 8,
    tolerance: float = DEFAULT_TOLERANCE,
    exact_algorithm: str = "auto",
    *,
    threads: int | None = None,
    progress: Progress | None = None,
    mass: float | None = None,
) -> BatchRegions:
    """``feasible_region`` for N stances of the same contact count, compiled over the cores.

    Args:
        stances: a list of N contact lists (``Contact``, dicts or ``(p, n, mu)`` tuples, as
            ``feasible_region`` takes), or arrays ``(positions, normals, mu)`` (a tuple, or a
            dict with those keys): positions and normals (N, k, 3) (metres, world frame; normals
            need not be unit), mu (N, k) or anything that broadcasts to it; a 1-D mu of length N
            (N != k) is one coefficient per stance.
        method, edges, tolerance, exact_algorithm: as for ``feasible_region`` (``tolerance`` in
            metres, for every stance).
        threads: numba threads to run on (default: all of numba's, ``NUMBA_NUM_THREADS``).
        progress: called as ``progress(done, total)`` after each chunk of stances.
        mass: kg, as ``feasible_region`` takes it (required for stances with force limits, which
            are computed one by one).

    Returns:
        ``BatchRegions``: stance i's region equals ``feasible_region(stances[i], ...)`` (to the
        certified tolerance; the same pyramid polygon), with a status per stance
        (``STATUSES``).

    Raises:
        InputError: a bad argument, or a stance that cannot be read (NaN, a wrong shape, a zero
            normal, mu <= 0, contact counts that differ), naming the field and the stance index.
            A stance that the one-by-one call refuses (collinear contacts, an unbounded region,
            a value out of the numerical range) is not an error: its status is ``"invalid"``.
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    pyramid = method in PYRAMID_METHODS
    n_edges = check_edges(edges) if pyramid else 8
    tol = DEFAULT_TOLERANCE
    if not pyramid:
        tol = real(tolerance, "tolerance", positive=True)
        if exact_algorithm not in EXACT_ALGORITHMS:
            raise InputError(
                f"exact_algorithm: expected one of {', '.join(EXACT_ALGORITHMS)}, "
                f"got {exact_algorithm!r}"
            )
    st = stance_arrays(stances)
    n = st.positions.shape[0]
    if threads is not None:
        integer(threads, "threads", minimum=1)
    out = _Collector(n, n_edges if pyramid else None, mass)
    args = (method, n_edges, tol, exact_algorithm)
    kernels = batch_kernels() if n else None
    if kernels is None:
        for i in range(n):
            out.one_by_one(i, st, "compiled kernels not available", args)
        if progress is not None:
            progress(n, n)
        return out.packed(time.perf_counter() - t0)
    import numba

    n_threads = _threads(threads)
    before = numba.get_num_threads()
    numba.set_num_threads(n_threads)
    try:
        for lo in range(0, n, CHUNK):
            hi = min(n, lo + CHUNK)
            if pyramid:
                _pyramid_chunk(kernels, st, lo, hi, method == "outer", n_edges, out, args)
            else:
                _exact_chunk(kernels, st, lo, hi, tol, exact_algorithm, out, args)
            if progress is not None:
                progress(hi, n)
    finally:
        numba.set_num_threads(before)
    return out.packed(time.perf_counter() - t0)


def _range_ok(p: FloatArray, mu: FloatArray) -> NDArray[np.bool_]:
    """Stances plainly inside the numerical range (``ranges.check_range`` passes, changes
    nothing)."""
    ok = np.all((mu >= MIN_MU) & (mu <= MAX_MU), axis=1)
    ok &= np.all(np.abs(p) <= MAX_COORDINATE, axis=(1, 2))
    return np.asarray(ok)


def _normalised(p: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
    """``ranges.in_range``'s map, vectorised: centroids (N, 3), scales (N,), the normalised
    positions, and which stances pass the relative-size check."""
    k = p.shape[1]
    centre = p.sum(axis=1) / k
    d = p - centre[:, None, :]
    size = np.sqrt(np.max(d[:, :, 0] ** 2 + d[:, :, 1] ** 2 + d[:, :, 2] ** 2, axis=1))
    far = np.sqrt(np.sum(centre**2, axis=1))
    ok = ~((k > 1) & (size > 0.0) & (size < MIN_RELATIVE_SIZE * far))
    scale = np.where((k > 1) & (size > 0.0), size, 1.0)
    inv = 1.0 / scale
    return centre, scale, d * inv[:, None, None], ok


def _supported(p: FloatArray, n: FloatArray, mu: FloatArray) -> NDArray[np.bool_]:
    """``critical.assumptions.supports_validated`` for normalised three-contact stances."""
    ok = np.all(n[:, :, 2] > mu / np.sqrt(1.0 + mu**2), axis=1)
    xy = p[:, :, :2]
    span = np.max(np.ptp(xy, axis=1), axis=1)
    ok &= ~(span <= 1e-12 * np.maximum(1.0, np.max(np.abs(xy), axis=(1, 2))))
    sv = np.linalg.svd(xy - xy.mean(axis=1, keepdims=True), compute_uv=False)
    ok &= ~(sv[:, 1] <= 1e-9 * sv[:, 0])
    m = 1.0 + mu**2
    ok &= np.all(m * n[:, :, 2] ** 2 - (m - 1.0) > UPWARD_MARGIN, axis=1)
    return np.asarray(ok)


def _exact_chunk(
    kernels: ModuleType,
    st: BatchStances,
    lo: int,
    hi: int,
    tol: float,
    algorithm: str,
    out: _Collector,
    args: tuple[Any, ...],
) -> None:
    """Stances ``lo:hi`` for ``method="exact"``: the compiled exact region where the paper's
    method applies and ``algorithm`` allows it, one by one otherwise."""
    p, n, mu = st.positions[lo:hi], st.unit[lo:hi], st.mu[lo:hi]
    m = hi - lo
    why = np.full(m, "", dtype=object)
    centre, scale, pn, size_ok = _normalised(p)
    ok = _range_ok(p, mu) & size_ok & (tol >= MIN_RELATIVE_TOLERANCE * scale)
    why[~ok] = "near a limit of the numerical range"
    if st.limited is not None and st.limited[lo:hi].any():
        why[st.limited[lo:hi]], ok = "force limits: one by one", ok & ~st.limited[lo:hi]
    if algorithm == "socp":
        why[ok] = "exact_algorithm 'socp'"
        ok[:] = False
    elif p.shape[1] != 3:
        why[ok] = f"{p.shape[1]} contacts: the conic method"
        ok[:] = False
    else:
        sup = _supported(pn, n, mu)
        why[ok & ~sup] = "outside the paper's method's assumptions: the conic method"
        ok &= sup
    idx = np.flatnonzero(ok)
    socp = np.zeros(m, dtype=bool)
    if len(idx):
        c = len(idx)
        inner = np.empty((c, VERTEX_CAP, 2))
        outer = np.empty((c, VERTEX_CAP, 2))
        ninner = np.empty(c, dtype=np.int64)
        nouter = np.empty(c, dtype=np.int64)
        bound = np.empty(c)
        status = np.empty(c, dtype=np.int64)
        tols = tol / scale[idx]
        kernels.critical_regions(
            np.ascontiguousarray(pn[idx]), np.ascontiguousarray(n[idx]),
            np.ascontiguousarray(mu[idx]), tols, LIMITS, VERTEX_CAP, inner, ninner, outer, nouter,
            bound, status,
        )  # fmt: skip
        certified = np.isin(status, CERTIFIED)
        good = np.flatnonzero(certified)
        for t in np.flatnonzero(~certified).tolist():
            code = int(status[t])
            why[idx[t]] = "exact: " + WHY_EXACT.get(code, "unknown") + ", one by one"
            # the paper's method then hands the stance to socp_region(contacts, max(tol, 1e-6)):
            # exactly what exact_algorithm="socp" runs when tol >= 1e-6 (no second attempt). A
            # region certified with more vertices than the slots hold is certified one by one
            # too: it reruns with the same algorithm
            socp[idx[t]] = code != kernels.OVERFLOW and tols[t] >= 1e-6
        sel = idx[good]
        rows, vin = _gather(inner, ninner, good)
        vin = centre[idx[rows], :2] + scale[idx[rows], None] * vin
        rows, vout = _gather(outer, nouter, good)
        vout = centre[idx[rows], :2] + scale[idx[rows], None] * vout
        out.compiled(
            lo + sel, (ninner[good], vin), CRITICAL_METHOD, bound[good] * scale[sel],
            (nouter[good], vout),
        )  # fmt: skip
    for j in np.flatnonzero(why != "").tolist():
        out.one_by_one(lo + j, st, str(why[j]), (*args[:3], "socp") if socp[j] else args)


def _clearly_not_collinear(p: FloatArray) -> NDArray[np.bool_]:
    """``polyhedral._clearly_not_collinear`` vectorised (3+ contacts far from collinear)."""
    xy = p[:, :, :2]
    d = xy - xy.mean(axis=1, keepdims=True)
    sxx = np.sum(d[:, :, 0] ** 2, axis=1)
    syy = np.sum(d[:, :, 1] ** 2, axis=1)
    sxy = np.sum(d[:, :, 0] * d[:, :, 1], axis=1)
    tr = sxx + syy
    det = sxx * syy - sxy * sxy
    big = 0.5 * (tr + np.sqrt(np.maximum(tr * tr - 4.0 * det, 0.0)))
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (tr > 0.0) & (det > 0.0) & (det / big > 1e-10 * big)
    return np.asarray(ok) & (p.shape[1] >= 3)


def pyramid_matrices(
    p: FloatArray, n: FloatArray, mu: FloatArray, edges: int, outer: bool
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``cones.generators`` and ``cones.stacked_from_generators`` on ``polyhedral_region``'s
    centred and scaled positions, vectorised: (A (N, 4, k e), C (N, 2, k e), centres, scales)."""
    m = mu * (1.0 / math.cos(math.pi / edges) if outer else 1.0)
    g = stance_generators(n, m, edges)  # generator j of contact i (N, k, 3, edges)
    centre = p.mean(axis=1)
    scale = np.max(np.ptp(p, axis=1), axis=1)
    q = (p - centre[:, None, :]) / scale[:, None, None]
    big_n, k = p.shape[0], p.shape[1]
    gw = g.transpose(0, 2, 1, 3).reshape(big_n, 3, k * edges)
    x, y, z = (np.repeat(q[:, :, i], edges, axis=1) for i in range(3))
    A = np.empty((big_n, 4, k * edges))
    A[:, :3] = gw
    A[:, 3] = x * gw[:, 1] - y * gw[:, 0]
    C = np.empty((big_n, 2, k * edges))
    C[:, 0] = x * gw[:, 2] - z * gw[:, 0]
    C[:, 1] = y * gw[:, 2] - z * gw[:, 1]
    return A, C, centre, scale


def _pyramid_chunk(
    kernels: ModuleType,
    st: BatchStances,
    lo: int,
    hi: int,
    outer: bool,
    edges: int,
    out: _Collector,
    args: tuple[Any, ...],
) -> None:
    """Stances ``lo:hi`` for the pyramid methods: contour tracking compiled over the cores
    where ``polyhedral_region`` would track the contour, one by one otherwise."""
    p, n, mu = st.positions[lo:hi], st.unit[lo:hi], st.mu[lo:hi]
    m = hi - lo
    why = np.full(m, "", dtype=object)
    ok = _range_ok(p, mu) & _normalised(p)[3]
    why[~ok] = "near a limit of the numerical range"
    if st.limited is not None and st.limited[lo:hi].any():
        why[st.limited[lo:hi]], ok = "force limits: one by one", ok & ~st.limited[lo:hi]
    shape = _clearly_not_collinear(p)
    why[ok & ~shape] = "fewer than 3 contacts or nearly collinear ones"
    ok &= shape
    idx = np.flatnonzero(ok)
    method = "outer" if outer else "polyhedral"
    if len(idx):
        A, C, centre, scale = pyramid_matrices(p[idx], n[idx], mu[idx], edges, outer)
        c = len(idx)
        verts = np.empty((c, VERTEX_CAP, 2))
        counts = np.empty(c, dtype=np.int64)
        status = np.empty(c, dtype=np.int64)
        kernels.polyhedral_regions(A, C, VERTEX_CAP, BLOCK, verts, counts, status)
        good = np.flatnonzero((status == 0) | (status == 1))  # OK, EMPTY
        counts[status == 1] = 0
        for t in np.flatnonzero((status != 0) & (status != 1)).tolist():
            reason = WHY_PYRAMID.get(int(status[t]), "unknown")
            why[idx[t]] = f"{method}: {reason}, one by one"
        rows, v = _gather(verts, counts, good)
        v = v * scale[rows, None] + centre[rows, :2]
        out.compiled(lo + idx[good], (counts[good], v), method, np.zeros(len(good)))
    for j in np.flatnonzero(why != "").tolist():
        out.one_by_one(lo + j, st, str(why[j]), args)


__all__ = [
    "BLOCK",
    "CHUNK",
    "STATUSES",
    "VERTEX_CAP",
    "BatchRegions",
    "batch_kernels",
    "feasible_regions",
    "stance_arrays",
]
