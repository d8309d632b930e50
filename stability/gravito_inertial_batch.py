"""Inscribed-pyramid gravito-inertial regions of one stance for many CoM accelerations, in one
compiled call: the planner's per-frame checks (docs/math.md §14).

``pyramid_cuts(positions, normals, mu, accelerations, edges)`` gives, for every acceleration
``a_i``, what ``gravito_inertial_region(contacts, a_i, method="polyhedral", edges=edges)``
gives: the same rotation of the stance about its centroid (``rotation_to_vertical`` of the
apparent down), the same rotated contacts, the same inscribed pyramids (the tangent frames of
``cones.tangent_frame``), the same contour-tracking kernel (``_numba/polyhedral``, through the
batch kernel of ``stability.batch``), mapped back to the region's world-horizontal cut at
``z = 0`` and the shear ``s = d~ / d^z`` (a CoM ``c`` is held iff ``c_xy - c_z s`` lies in that
cut; its margin is the signed distance, ``GravitoInertialRegion.margin``). The only
difference is the Python around it: no ``Contact`` objects, no validation, every rotation and
every pyramid matrix in one numpy pass, all regions in one kernel call.

The input is NOT checked (internal fast path, for callers that validated the stance already:
``Contact`` fields as arrays, unit normals, ``mu`` within ``ranges.MAX_MU``, no force limits);
users call ``gravito_inertial_region``. Accelerations that ``apparent_down`` refuses, stances
the compiled path cannot take and kernels that cannot certify a polygon are handed to
``gravito_inertial_region`` itself, one by one (an ``InputError`` there: no region, margin
``-inf``), so every answer is the public function's. World frame, metres, m/s^2.

``pyramid_margins`` / ``pyramid_checks`` answer the planner's per-frame question (each CoM's
margin in its own acceleration's region, and the ZMP shifts) with all of that fused in one
compiled kernel call (``_numba/gravito_kernels``: the same operations in the same order, no
numpy set-up per frame); ``pyramid_cuts(...).margins`` is their numpy path and reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

from stability.batch import BLOCK, batch_kernels, pyramid_matrices
from stability.cones import FloatArray
from stability.contact import Contact
from stability.equilibrium import GRAVITY
from stability.errors import InputError
from stability.feasible_region import gravito_inertial_region
from stability.geometry import edge_normals, signed_distance
from stability.gravito_inertial import (
    MAX_ACCELERATION,
    MIN_VERTICAL,
    GravitoInertialRegion,
    zmp_shifts,
)
from stability.ranges import MAX_COORDINATE, MAX_MU, MIN_MU, MIN_RELATIVE_SIZE

#: Vertices a compiled slot holds (a region with more is computed one by one).
SLOT_VERTICES = 256
#: How many frames of one stance are computed in one kernel call at most.
CHUNK = 256

_kernels: list[ModuleType] = []
_fused: list[ModuleType] = []
_fused_warming: list[bool] = []
_sides: dict[int, tuple[FloatArray, FloatArray]] = {}


def _batch_kernels() -> ModuleType | None:
    """The batch kernels, looked up once they are ready (``batch_kernels`` checks the cache
    files at every call); None when numba is switched off (``CRAWLSTANCE_NUMBA``)."""
    from stability._numba import loader

    if loader.mode() == "off":
        return None
    if _kernels:
        return _kernels[0]
    k = batch_kernels()
    if k is not None:
        _kernels.append(k)
    return k


def _fused_kernel() -> ModuleType | None:
    """The fused kernel of ``pyramid_checks`` (``_numba/gravito_kernels.py``) once it is ready;
    None when numba is off or missing or (``background`` mode) the kernel is still compiling,
    when a background compilation is started (``_numba/loader.py``)."""
    from stability._numba import cache, loader

    how = loader.mode()
    if how == "off":
        return None
    if _fused:
        return _fused[0]
    try:
        from stability._numba import gravito_kernels as k
    except Exception:  # numba missing or broken: the numpy path stays correct
        return None
    if how == "sync" or cache.is_warm(k):
        _fused.append(k)
        return k
    if not _fused_warming:
        _fused_warming.append(loader.start_warming(k))
    return None


def fused() -> bool:
    """Whether ``pyramid_margins`` and ``pyramid_checks`` run compiled now (one kernel call
    per stance; else the numpy path, ``pyramid_cuts``)."""
    return _fused_kernel() is not None


def compiled() -> bool:
    """Whether ``pyramid_cuts`` runs compiled now (else every region goes the public path:
    numba off, missing, or still compiling in the background)."""
    return _batch_kernels() is not None


@dataclass(frozen=True, eq=False)
class GravitoInertialCuts:
    """Per acceleration ``i``: the gravito-inertial region's world-horizontal cut at ``z = 0``
    (``cut(i)``, CCW vertices, metres), the shear ``shears[i]`` (2,) and whether a region
    was computed (``held[i]``; False: the acceleration or the stance was refused, or the region
    is empty: every margin is ``-inf``). A CoM ``c`` (3,) is in region ``i`` iff its reference
    point ``c_xy - c_z shears[i]`` is in the cut; its margin is that point's signed distance
    to the cut's boundary (``GravitoInertialRegion.margin``)."""

    offsets: NDArray[np.int64]
    vertices: FloatArray
    shears: FloatArray
    held: NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.held)

    def cut(self, i: int) -> FloatArray:
        """Vertices (V, 2) of region ``i``'s cut at ``z = 0`` (empty when not held)."""
        return self.vertices[self.offsets[i] : self.offsets[i + 1]]

    def margins_of(self, i: int, coms: FloatArray) -> FloatArray:
        """Signed world-horizontal distances (m, positive inside) of CoMs (n, 3) to the
        boundary of region ``i`` at their own heights (``GravitoInertialRegion.margin``)."""
        c = np.asarray(coms, dtype=float).reshape(-1, 3)
        v = self.cut(i)
        if not self.held[i] or len(v) == 0:
            return np.full(len(c), -np.inf)
        ref = c[:, :2] - c[:, 2:3] * self.shears[i]
        if len(v) < 3:
            return np.asarray(signed_distance(v, ref))
        n, off = edge_normals(v)
        excess = ref @ n.T - off  # (points, edges)
        out = -excess.max(axis=1)
        far = ~(out >= 0.0) | np.isnan(n).any()
        if far.any():  # outside (or a degenerate edge): the distance to the boundary
            out[far] = signed_distance(v, ref[far])
        return out

    def margins(self, coms: FloatArray) -> FloatArray:
        """The margin (m) of CoM ``coms[i]`` (n, 3) in region ``i``, for every ``i``."""
        c = np.asarray(coms, dtype=float).reshape(-1, 3)
        out = np.full(len(c), -np.inf)
        sizes = np.diff(self.offsets)
        full = self.held & (sizes >= 3)
        if full.any():
            # every polygon's edges at once; the others' vertices are left out first
            keep = np.repeat(full, sizes)
            v = self.vertices[keep]
            k = sizes[full]
            starts = np.zeros(len(k), dtype=np.int64)
            np.cumsum(k[:-1], out=starts[1:])
            nxt = np.arange(1, len(v) + 1)
            nxt[starts + k - 1] = starts
            e = v[nxt] - v
            norm = np.hypot(e[:, 0], e[:, 1])
            nx, ny = e[:, 1] / norm, -e[:, 0] / norm
            off = nx * v[:, 0] + ny * v[:, 1]
            ref = (c[:, :2] - c[:, 2:3] * self.shears)[full]
            r = np.repeat(ref, k, axis=0)
            excess = nx * r[:, 0] + ny * r[:, 1] - off
            out[full] = -np.maximum.reduceat(excess, starts)
        redo = np.flatnonzero(self.held & ~(out >= 0.0))
        for i in redo.tolist():  # outside, a segment or a point, a degenerate edge
            out[i] = self.margins_of(i, c[i])[0]
        return out


def rotations_to_vertical(down: FloatArray) -> FloatArray:
    """``gravito_inertial.rotation_to_vertical`` of each apparent down (n, 3), (n, 3, 3): about
    the unit axis ``k = u x (-e) / s = (-u_y, u_x, 0) / s``, ``s = |u x (-e)|``, ``c = -u_z``,
    ``Rot = I + s [k]x + (1 - c) (k k^T - I)`` (Rodrigues)."""
    u = np.asarray(down, dtype=float).reshape(-1, 3)
    u = u / np.sqrt(np.einsum("ij,ij->i", u, u))[:, None]
    s = np.hypot(u[:, 0], u[:, 1])
    c = -u[:, 2]
    big = s >= 1e-15
    sd = np.where(big, s, 1.0)
    kx, ky = np.where(big, -u[:, 1] / sd, 0.0), np.where(big, u[:, 0] / sd, 0.0)
    w = np.where(big, 1.0 - c, 0.0)
    out = np.empty((len(u), 3, 3))
    out[:, 0, 0] = 1.0 + w * (kx * kx - 1.0)
    out[:, 0, 1] = w * kx * ky
    out[:, 0, 2] = s * ky
    out[:, 1, 0] = out[:, 0, 1]
    out[:, 1, 1] = 1.0 + w * (ky * ky - 1.0)
    out[:, 1, 2] = -s * kx
    out[:, 2, 0] = -s * ky
    out[:, 2, 1] = s * kx
    out[:, 2, 2] = 1.0 - w
    up = ~big & (c <= 0)  # straight up: a half turn about x
    out[up] = np.diag([1.0, -1.0, -1.0])
    return out


def _downs(acc: FloatArray, gravity: float) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Unit apparent downs (n, 3) and which accelerations ``apparent_down`` accepts."""
    load = np.column_stack((-acc[:, 0], -acc[:, 1], -gravity - acc[:, 2]))
    size = np.linalg.norm(load, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = load / size[:, None]
    ok = np.isfinite(acc).all(axis=1) & (np.linalg.norm(acc, axis=1) <= MAX_ACCELERATION)
    ok &= size > 0.0
    ok[ok] &= -d[ok, 2] >= MIN_VERTICAL
    return d, ok


def _compilable(p: FloatArray, mu: FloatArray, span: float, far: float) -> NDArray[np.bool_]:
    """Rotated stances (n, k, 3) the compiled path takes as ``polyhedral_region`` would: inside
    the numerical range (no friction replaced, no refusal: ``span`` the largest distance of a
    contact from the centroid the stance is rotated about, ``far`` the centroid's distance
    from the rotated origin, both kept by the rotation) and 3+ contacts clearly not collinear
    (``stability.batch``'s own tests, for ``feasible_regions``)."""
    n, k = p.shape[0], p.shape[1]
    inside = span <= MAX_COORDINATE and not (0.0 < span < MIN_RELATIVE_SIZE * far)
    if k < 3 or not inside or not (np.all(mu >= MIN_MU) and np.all(mu <= MAX_MU)):
        return np.zeros(n, dtype=bool)
    d = p[:, :, :2] - p[:, :, :2].mean(axis=1, keepdims=True)
    sxx, syy = (
        np.einsum("nk,nk->n", d[:, :, 0], d[:, :, 0]),
        np.einsum("nk,nk->n", d[:, :, 1], d[:, :, 1]),
    )
    sxy = np.einsum("nk,nk->n", d[:, :, 0], d[:, :, 1])
    tr, det = sxx + syy, sxx * syy - sxy * sxy
    big = 0.5 * (tr + np.sqrt(np.maximum(tr * tr - 4.0 * det, 0.0)))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray((tr > 0.0) & (det > 0.0) & (det / big > 1e-10 * big))


def _cut_maps(rot: FloatArray, pivot: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``GravitoInertialRegion._cut_map`` of each rotation (n, 3, 3): ``(A, b0, s)``."""
    m = rot.transpose(0, 2, 1)
    mz = m[:, 2, 2]
    a = m[:, :2, :2] - m[:, :2, 2, None] * m[:, None, 2, :2] / mz[:, None, None]
    s = m[:, :2, 2] / mz[:, None]
    b0 = pivot[None, :2] - s * pivot[2]
    return a, b0, s


def _tracked(
    kernels: ModuleType, p: FloatArray, n: FloatArray, mu: FloatArray, edges: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray]:
    """The inscribed-pyramid regions of stances (m, k, 3) (``polyhedral_region``'s centring,
    scaling and matrices, vectorised; friction (k,)): statuses, vertex counts and vertices (m,
    SLOT_VERTICES, 2) in the stances' own coordinates (zeros beyond the counts)."""
    A, C, centre, scale = pyramid_matrices(p, n, mu, edges, False)
    big_n = p.shape[0]
    verts = np.zeros((big_n, SLOT_VERTICES, 2))
    counts = np.empty(big_n, dtype=np.int64)
    status = np.empty(big_n, dtype=np.int64)
    import numba  # only with the kernels (numba is optional)

    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # a few small regions: waking the other threads costs more
    try:
        kernels.polyhedral_regions(A, C, SLOT_VERTICES, BLOCK, verts, counts, status)
    finally:
        numba.set_num_threads(threads)
    counts[status != 0] = 0
    verts = verts * scale[:, None, None] + centre[:, None, :2]
    return status, counts, verts


def pyramid_cuts(
    positions: FloatArray,
    normals: FloatArray,
    mu: FloatArray,
    accelerations: FloatArray,
    edges: int,
    gravity: float = GRAVITY,
) -> GravitoInertialCuts:
    """The inscribed-pyramid gravito-inertial regions of one stance for every acceleration.

    Args (NOT checked, see the module docstring):
        positions: (k, 3) contact points, metres, world frame.
        normals: (k, 3) unit normals into the robot.
        mu: (k,) friction coefficients in ``(0, ranges.MAX_MU]``.
        accelerations: (n, 3) CoM accelerations, m/s^2, world frame.
        edges: pyramid sides (an int >= 3).
        gravity: m/s^2.

    Returns:
        ``GravitoInertialCuts``: region ``i`` is ``gravito_inertial_region(contacts,
        accelerations[i], method="polyhedral", edges=edges)`` (its cut at ``z = 0`` and shear);
        not held where that raises ``InputError`` or is empty.
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=float).reshape(-1, 3)
    mus = np.asarray(mu, dtype=float).reshape(-1)
    acc = np.asarray(accelerations, dtype=float).reshape(-1, 3)
    count = len(acc)
    down, ok = _downs(acc, gravity)
    rot = rotations_to_vertical(np.where(ok[:, None], down, [0.0, 0.0, -1.0]))
    pivot = p.mean(axis=0)
    a_map, b0, shears = _cut_maps(rot, pivot)
    rel = p - pivot
    rp = np.einsum("nij,kj->nki", rot, rel)
    rn = np.einsum("nij,kj->nki", rot, nrm)
    rn /= np.sqrt(np.einsum("nki,nki->nk", rn, rn))[:, :, None]
    rn /= np.sqrt(np.einsum("nki,nki->nk", rn, rn))[:, :, None]  # ``Contact`` normalises again
    span = float(np.sqrt(np.max(np.einsum("ki,ki->k", rel, rel))))
    centre = rp.mean(axis=1)
    far = float(np.sqrt(np.max(np.einsum("ni,ni->n", centre, centre), initial=0.0)))
    fast = ok & _compilable(rp, mus, span, far)
    kernels = _batch_kernels() if fast.any() else None
    if kernels is None:
        fast[:] = False
    counts = np.zeros(count, dtype=np.int64)
    vertices = np.zeros((0, 2))
    idx = np.flatnonzero(fast)
    if len(idx) and kernels is not None:
        status = np.full(count, -1, dtype=np.int64)
        slots = np.zeros((count, SLOT_VERTICES, 2))
        for lo in range(0, len(idx), CHUNK):
            part = idx[lo : lo + CHUNK]
            status[part], counts[part], slots[part] = _tracked(
                kernels, rp[part], rn[part], mus, edges
            )
        fast &= (status == 0) | (status == 1)  # else not certified, a ray, too many vertices
        counts[~fast] = 0
        width = int(counts.max())
        slots = np.einsum("nvj,nij->nvi", slots[:, :width], a_map) + b0[:, None, :]
        det = a_map[:, 0, 0] * a_map[:, 1, 1] - a_map[:, 0, 1] * a_map[:, 1, 0]
        for i in np.flatnonzero((det < 0) & (counts >= 3)).tolist():
            slots[i, : counts[i]] = slots[i, : counts[i]][::-1]
        vertices = slots[np.arange(width)[None, :] < counts[:, None]]
    redo = np.flatnonzero(~fast).tolist()
    if redo:  # the public path, one by one
        cuts = [
            vertices[o : o + c] for o, c in zip(np.cumsum(counts) - counts, counts, strict=True)
        ]
        for i in redo:
            cuts[i], shear = _one_by_one(p, nrm, mus, acc[i], edges, gravity)
            if shear is not None:
                shears[i] = shear
        counts = np.array([len(c) for c in cuts], dtype=np.int64)
        vertices = np.vstack(cuts)
    offsets = np.zeros(count + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return GravitoInertialCuts(offsets, vertices.reshape(-1, 2), shears, counts > 0)


def pyramid_margins(
    positions: FloatArray,
    normals: FloatArray,
    mu: FloatArray,
    accelerations: FloatArray,
    coms: FloatArray,
    edges: int,
    gravity: float = GRAVITY,
) -> FloatArray:
    """``pyramid_cuts(positions, normals, mu, accelerations, edges, gravity).margins(coms)``:
    the margin (m) of CoM ``coms[i]`` (n, 3) in the region of ``accelerations[i]`` (n, 3),
    ``-inf`` where there is none; the input is NOT checked (as ``pyramid_cuts``). Compiled,
    one kernel call without numpy set-up per frame (``_numba/gravito_kernels``)."""
    return _checks(positions, normals, mu, accelerations, coms, edges, None, None, gravity)[0]


def pyramid_checks(
    positions: FloatArray,
    normals: FloatArray,
    mu: FloatArray,
    accelerations: FloatArray,
    coms: FloatArray,
    edges: int,
    com_height: float,
    at_least: float | None = None,
    gravity: float = GRAVITY,
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """The per-frame checks of a planner's shift or swing in one compiled pass: margins,
    ZMP shifts and which margins are exact.

    ``pyramid_margins`` (m) and ``gravito_inertial.zmp_shifts(com_height, accelerations)``
    (m; its ``InputError`` for an acceleration that ``apparent_down`` refuses). With
    ``at_least`` (m), a frame may get instead of its margin a proven lower bound of it that is
    at least ``at_least`` (``exact`` False there), so ``margin >= at_least`` reads the same
    either way, for a few regions per call instead of one per frame. The proof: only the load
    direction ``g_vec - a`` matters, a frame is its tilt ``t = -a_xy / (g + a_z)``; for a
    fixed CoM the loads the contacts hold form a convex cone, so a CoM held with a margin for
    the loads of the corners of a box around the frames' tilts is held with it for every tilt
    in the box (a horizontal disc of CoMs around it held for each corner); and every pyramid of
    ``edges`` sides inscribed in a friction cone (whatever its rotation) contains the circular
    cone of friction ``mu cos(pi / edges)``, on which the corners' regions are computed.
    Compiled only: the numpy path returns every frame's own margin."""
    return _checks(
        positions, normals, mu, accelerations, coms, edges, com_height, at_least, gravity
    )


def _pyramid_sides(edges: int) -> tuple[FloatArray, FloatArray]:
    """Cosines and sines of the pyramid sides' angles, as ``cones.stance_generators``."""
    got = _sides.get(edges)
    if got is None:
        th = 2.0 * np.pi * np.arange(edges) / edges
        got = _sides[edges] = (np.cos(th), np.sin(th))
    return got


def _checks(
    positions: FloatArray,
    normals: FloatArray,
    mu: FloatArray,
    accelerations: FloatArray,
    coms: FloatArray,
    edges: int,
    com_height: float | None,
    at_least: float | None,
    gravity: float,
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=float).reshape(-1, 3)
    mus = np.asarray(mu, dtype=float).reshape(-1)
    acc = np.asarray(accelerations, dtype=float).reshape(-1, 3)
    c = np.asarray(coms, dtype=float).reshape(-1, 3)
    kernel = _fused_kernel() if len(acc) else None
    if kernel is None:  # the numpy path (the reference of the kernel)
        z = np.zeros(len(acc)) if com_height is None else zmp_shifts(com_height, acc, gravity)
        m = pyramid_cuts(p, nrm, mus, acc, edges, gravity).margins(c)
        return m, z, np.ones(len(acc), dtype=bool)
    cth, sth = _pyramid_sides(edges)
    limits = np.array(
        [gravity, MAX_ACCELERATION, MIN_VERTICAL, MAX_COORDINATE, MIN_RELATIVE_SIZE, MIN_MU, MAX_MU]
    )
    status, counts, verts, shears, m, z, proved = kernel.pyramid_margins(
        np.ascontiguousarray(p),
        np.ascontiguousarray(nrm),
        np.ascontiguousarray(mus),
        np.ascontiguousarray(acc),
        np.ascontiguousarray(c),
        cth,
        sth,
        limits,
        0.0 if com_height is None else float(com_height),
        SLOT_VERTICES,
        mus * math.cos(math.pi / edges),
        math.inf if at_least is None else float(at_least),
    )
    if com_height is not None and np.isnan(z).any():
        zmp_shifts(com_height, acc, gravity)  # raises its InputError
    redo = (status != 0) & (status != 1)
    fix = np.flatnonzero(redo | np.isnan(m))
    if len(fix):  # the public path, or a CoM outside: as ``pyramid_cuts`` and ``margins``
        cuts = []
        for i in fix.tolist():
            if redo[i]:
                cut, shear = _one_by_one(p, nrm, mus, acc[i], edges, gravity)
                if shear is not None:
                    shears[i] = shear
            else:
                cut = verts[i, : counts[i]]
            cuts.append(cut)
        sizes = np.array([len(x) for x in cuts], dtype=np.int64)
        offsets = np.zeros(len(cuts) + 1, dtype=np.int64)
        np.cumsum(sizes, out=offsets[1:])
        sub = GravitoInertialCuts(offsets, np.vstack(cuts).reshape(-1, 2), shears[fix], sizes > 0)
        m[fix] = sub.margins(c[fix])
    return m, z, ~proved


def _one_by_one(
    p: FloatArray, n: FloatArray, mu: FloatArray, acc: FloatArray, edges: int, gravity: float
) -> tuple[FloatArray, FloatArray | None]:
    """The public path for one acceleration: the cut at ``z = 0`` and the shear (an empty cut
    and no shear where it raises ``InputError``)."""
    contacts = [Contact(p[j], n[j], float(mu[j])) for j in range(len(p))]
    try:
        reg: GravitoInertialRegion = gravito_inertial_region(
            contacts, acc, method="polyhedral", edges=edges, gravity=gravity
        )
    except InputError:
        return np.zeros((0, 2)), None
    if reg.is_empty:
        return np.zeros((0, 2)), None
    _, _, s = _cut_maps(reg.rotation[None], reg.pivot)
    return np.asarray(reg.at_height(0.0).vertices, dtype=float), s[0]


__all__ = [
    "CHUNK",
    "SLOT_VERTICES",
    "GravitoInertialCuts",
    "compiled",
    "fused",
    "pyramid_checks",
    "pyramid_cuts",
    "pyramid_margins",
    "rotations_to_vertical",
]
