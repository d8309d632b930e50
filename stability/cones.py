"""Friction cones: the one tangent frame, the one ``edges`` check, and the inscribed and
circumscribed n-sided friction pyramids (docs/math.md §3 and §10, equations (16)).

Every module of ``stability`` orients contact frames with :func:`tangent_frame` (``Contact``'s
``tangents()`` and ``frame()`` too), so pyramids and cone rows agree everywhere.

In a contact's frame ``(s, t, n)`` the pyramid with ``edges = n`` sides has the generators

    g_j = (m cos th_j, m sin th_j, 1),   th_j = 2 pi j / n,   j = 0..n-1,

with ``m = mu`` for the inscribed pyramid (inside the Coulomb cone: conservative) and
``m = mu / cos(pi / n)`` for the circumscribed one (contains the cone: an outer bound). The
generators are returned in the world frame (z up); forces are ``f = W lam`` with ``lam >= 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from stability.io import integer

FloatArray = NDArray[np.float64]


class FrictionCone(Protocol):
    """What the pyramid functions read of a contact (``stability.Contact`` has it)."""

    @property
    def position(self) -> FloatArray: ...

    @property
    def normal(self) -> FloatArray: ...

    @property
    def mu(self) -> float: ...


def tangent_frame(normal: Sequence[float] | FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit tangents ``(s, t)`` of a unit ``normal`` (3,) with ``(s, t, n)`` a right-handed
    orthonormal frame: ``s = a x n / |a x n|`` for the world axis ``a`` least aligned with ``n``
    (the first on ties), ``t = n x s``."""
    s, t = _tangents(*(float(v) for v in normal))
    return np.array(s), np.array(t)


def _tangents(
    nx: float, ny: float, nz: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """:func:`tangent_frame` on plain floats (k is small and numpy calls cost microseconds)."""
    ax, ay, az = abs(nx), abs(ny), abs(nz)
    if ax <= ay and ax <= az:  # axis x: x cross n
        sx, sy, sz = 0.0, -nz, ny
    elif ay <= az:  # axis y
        sx, sy, sz = nz, 0.0, -nx
    else:  # axis z
        sx, sy, sz = -ny, nx, 0.0
    r = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
    sx, sy, sz = sx * r, sy * r, sz * r
    return (sx, sy, sz), (ny * sz - nz * sy, nz * sx - nx * sz, nx * sy - ny * sx)


def normal_frames(normals: FloatArray) -> FloatArray:
    """Per unit normal the rows ``[n; s; t]`` (world -> contact frame, normal first), (k, 3, 3),
    with the tangents of :func:`tangent_frame`."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    out = []
    for nx, ny, nz in n.tolist():
        s, t = _tangents(nx, ny, nz)
        out.append(((nx, ny, nz), s, t))
    return np.array(out, dtype=float).reshape(-1, 3, 3)


def frames(normals: FloatArray) -> FloatArray:
    """Rotations ``R = [s t n]`` (k, 3, 3) (columns), identical to ``Contact.frame()``."""
    nst = normal_frames(normals)
    return np.ascontiguousarray(nst[:, [1, 2, 0], :].transpose(0, 2, 1))


def check_edges(edges: object, field: str = "edges") -> int:
    """``edges`` as an int >= 3 (Python's or numpy's integers), else ``InputError`` naming it."""
    if type(edges) is int and edges >= 3:  # the common case, without the general checks
        return edges
    return integer(edges, field, minimum=3)


def pyramid_mu(mu: float | FloatArray, edges: int, outer: bool = False) -> float | FloatArray:
    """Radius of the pyramid's generators at unit normal force: ``mu`` (inscribed) or
    ``mu / cos(pi / edges)`` (circumscribed)."""
    n = check_edges(edges)
    return mu / np.cos(np.pi / n) if outer else mu


def local_generators(edges: int) -> tuple[FloatArray, FloatArray]:
    """``(cos th_j, sin th_j)`` for ``th_j = 2 pi j / edges``: two arrays of shape (edges,)."""
    n = check_edges(edges)
    th = 2.0 * np.pi * np.arange(n) / n
    return np.cos(th), np.sin(th)


_CIRCLES: dict[int, tuple[FloatArray, FloatArray]] = {}


def _unit_circle(n: int) -> tuple[FloatArray, FloatArray]:
    if n not in _CIRCLES:
        _CIRCLES[n] = local_generators(n)
    return _CIRCLES[n]


def generators(contacts: Sequence[FrictionCone], edges: int, outer: bool = False) -> FloatArray:
    """World-frame generators (k, 3, edges): ``[:, :, j]`` is ``g_j`` of each contact.

    Each generator has unit component along its contact normal (weight-scaled units).
    """
    n = check_edges(edges)
    c, s = _unit_circle(n)
    scale = 1.0 / math.cos(math.pi / n) if outer else 1.0
    rows = []
    for ct in contacts:
        nx, ny, nz = ct.normal.tolist()
        (sx, sy, sz), (tx, ty, tz) = _tangents(nx, ny, nz)
        m = ct.mu * scale
        rows.append(((m * sx, m * tx, nx), (m * sy, m * ty, ny), (m * sz, m * tz, nz)))
    R = np.array(rows)  # (k, 3, 3): columns m s, m t, n
    return R @ np.vstack((c, s, np.ones(n)))


def generator_matrix(contact: FrictionCone, edges: int, outer: bool = False) -> FloatArray:
    """World-frame generator matrix (3, edges) of one contact's pyramid."""
    return generators([contact], edges, outer)[0]


def halfspace_rows(contact: FrictionCone, edges: int, outer: bool = False) -> FloatArray:
    """H-representation ``A f <= 0`` (edges, 3), world frame, of one contact's pyramid.

    Row j is ``(sin th_{j+1} - sin th_j, cos th_j - cos th_{j+1}, -beta)`` in ``(s, t, n)``
    (docs/math.md §10, (16)) with ``beta = mu sin(2 pi / n)`` (inscribed) or ``2 mu sin(pi / n)``
    (circumscribed); the rows imply ``f . n >= 0``.
    """
    n = check_edges(edges)
    c, s = local_generators(n)
    c1, s1 = np.roll(c, -1), np.roll(s, -1)
    beta = 2.0 * contact.mu * np.sin(np.pi / n) if outer else contact.mu * np.sin(2 * np.pi / n)
    local = np.column_stack((s1 - s, c - c1, np.full(n, -beta)))
    return local @ frames(contact.normal)[0].T


def unit_face_rows(normals: FloatArray, mus: FloatArray, edges: int) -> FloatArray:
    """Unit outward face normals (k, edges, 3) of the inscribed pyramids, world frame: pyramid
    ``i`` is ``{f : rows[i] @ f <= 0}`` and ``-rows[i, j] @ f`` is the Euclidean distance of
    ``f`` from face ``j`` (the rows of :func:`halfspace_rows`, normalised)."""
    e = check_edges(edges)
    th = 2.0 * np.pi * np.arange(e + 1) / e
    mu = np.asarray(mus, dtype=float).reshape(-1)
    k = len(mu)
    a = np.empty((k, e, 3))
    a[:, :, 0] = np.sin(th[1:]) - np.sin(th[:-1])
    a[:, :, 1] = np.cos(th[:-1]) - np.cos(th[1:])
    a[:, :, 2] = -mu[:, None] * np.sin(2.0 * np.pi / e)
    a /= np.sqrt(np.einsum("kej,kej->ke", a, a))[:, :, None]
    nst = normal_frames(normals)  # (k, 3, 3): rows n, s, t
    return np.einsum("kej,kjm->kem", a, nst[:, [1, 2, 0], :])


def inscribed_generators(normals: FloatArray, mus: FloatArray, edges: int) -> FloatArray:
    """Inscribed pyramids' generators ``n + mu (cos th_j s + sin th_j t)``, (k, 3, edges),
    world frame (the frames of :func:`tangent_frame`)."""
    e = check_edges(edges)
    th = 2.0 * np.pi * np.arange(e) / e
    mu = np.asarray(mus, dtype=float).reshape(-1)
    nst = normal_frames(normals)
    n, s, t = nst[:, 0], nst[:, 1], nst[:, 2]
    return np.asarray(
        n[:, :, None]
        + mu[:, None, None] * np.cos(th)[None, None, :] * s[:, :, None]
        + mu[:, None, None] * np.sin(th)[None, None, :] * t[:, :, None]
    )


def stance_generators(normals: FloatArray, mu: FloatArray, edges: int) -> FloatArray:
    """Pyramid generators ``mu (cos th_j s + sin th_j t) + n`` of many stances' unit normals
    (m, k, 3), world frame, with the tangents of :func:`tangent_frame`: (m, k, 3, edges).
    ``mu`` broadcasts against (m, k). Unchecked input (the batch paths' arrays are validated)."""
    nx, ny, nz = normals[..., 0], normals[..., 1], normals[..., 2]
    ax, ay, az = np.abs(nx), np.abs(ny), np.abs(nz)
    use_x = (ax <= ay) & (ax <= az)
    use_y = ~use_x & (ay <= az)
    zero = np.zeros_like(nx)
    sx = np.where(use_x, 0.0, np.where(use_y, nz, -ny))
    sy = np.where(use_x, -nz, np.where(use_y, zero, nx))
    sz = np.where(use_x, ny, np.where(use_y, -nx, zero))
    r = 1.0 / np.sqrt(sx * sx + sy * sy + sz * sz)
    sx, sy, sz = sx * r, sy * r, sz * r
    tx, ty, tz = ny * sz - nz * sy, nz * sx - nx * sz, nx * sy - ny * sx
    th = 2.0 * np.pi * np.arange(edges) / edges
    cth, sth = np.cos(th), np.sin(th)
    g = np.empty((*normals.shape[:2], 3, edges))
    for a, (s_, t_, n_) in enumerate(((sx, tx, nx), (sy, ty, ny), (sz, tz, nz))):
        g[:, :, a, :] = (mu * s_)[..., None] * cth + (mu * t_)[..., None] * sth + n_[..., None]
    return g


def in_pyramid(contact: FrictionCone, force: FloatArray, edges: int, outer: bool = False) -> bool:
    """True when ``force`` (3,) lies in the pyramid, with a tolerance relative to ``|force|``."""
    f = np.asarray(force, dtype=float).reshape(3)
    rows = halfspace_rows(contact, edges, outer)
    scale = np.linalg.norm(rows, axis=1) * max(float(np.linalg.norm(f)), 1e-300)
    return bool(np.all(rows @ f <= 1e-12 * scale))


def stacked(
    contacts: Sequence[FrictionCone], edges: int, outer: bool = False
) -> tuple[FloatArray, FloatArray]:
    """``A = H W`` (4, k*edges) and ``C = L W`` (2, k*edges) for the pyramid variables ``lam``.

    ``A lam = (0, 0, 1, 0)`` is equilibrium (docs/math.md §2, (4a), (4b)) and ``C lam`` the CoM
    (4c'). Column ``i * edges + j`` is generator ``j`` of contact ``i``.
    """
    p = np.array([c.position for c in contacts], dtype=float).reshape(-1, 3)
    return stacked_from_generators(p, generators(contacts, edges, outer))


def stacked_from_generators(
    positions: FloatArray, gens: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``A`` and ``C`` of :func:`stacked` from positions (k, 3) and generators (k, 3, n)."""
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    k, _, n = gens.shape
    g = gens.transpose(1, 0, 2).reshape(3, k * n)  # rows gx, gy, gz; column i * n + j
    x, y, z = (np.repeat(p[:, i], n) for i in range(3))
    A = np.empty((4, k * n))
    A[:3] = g
    A[3] = x * g[1] - y * g[0]
    C = np.empty((2, k * n))
    C[0] = x * g[2] - z * g[0]
    C[1] = y * g[2] - z * g[1]
    return A, C


__all__ = [
    "FloatArray",
    "FrictionCone",
    "check_edges",
    "frames",
    "generator_matrix",
    "generators",
    "halfspace_rows",
    "in_pyramid",
    "inscribed_generators",
    "local_generators",
    "normal_frames",
    "pyramid_mu",
    "stacked",
    "stacked_from_generators",
    "tangent_frame",
    "unit_face_rows",
]
