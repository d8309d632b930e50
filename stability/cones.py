"""Inscribed and circumscribed n-sided friction pyramids (MATH.md section 10, equations (16)).

In a contact's frame ``(s, t, n)`` the pyramid with ``edges = n`` sides has the generators

    g_j = (m cos th_j, m sin th_j, 1),   th_j = 2 pi j / n,   j = 0..n-1,

with ``m = mu`` for the inscribed pyramid (inside the Coulomb cone: conservative) and
``m = mu / cos(pi / n)`` for the circumscribed one (contains the cone: an outer bound). The
generators are returned in the world frame (z up); forces are ``f = W lam`` with ``lam >= 0``.
The tangents are those of ``Contact.tangents()`` so every module orients the pyramids alike.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from stability.contact import Contact, FloatArray, contact_arrays


def check_edges(edges: object) -> int:
    """``edges`` as an int >= 3, else ``ValueError`` naming the bad value."""
    if isinstance(edges, bool) or not isinstance(edges, (int, np.integer)) or int(edges) < 3:
        raise ValueError(f"edges must be an integer >= 3, got {edges!r}")
    return int(edges)


def pyramid_mu(mu: float | FloatArray, edges: int, outer: bool = False) -> float | FloatArray:
    """Radius of the pyramid's generators at unit normal force: ``mu`` (inscribed) or
    ``mu / cos(pi / edges)`` (circumscribed)."""
    n = check_edges(edges)
    return mu / np.cos(np.pi / n) if outer else mu


def frames(normals: FloatArray) -> FloatArray:
    """Rotations ``R = [s t n]`` (k, 3, 3), vectorised, identical to ``Contact.frame()``."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    axis = np.zeros_like(n)
    axis[np.arange(len(n)), np.argmin(np.abs(n), axis=1)] = 1.0
    s = np.cross(axis, n)
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    t = np.cross(n, s)
    return np.stack((s, t, n), axis=2)


def local_generators(edges: int) -> tuple[FloatArray, FloatArray]:
    """``(cos th_j, sin th_j)`` for ``th_j = 2 pi j / edges``: two arrays of shape (edges,)."""
    n = check_edges(edges)
    th = 2.0 * np.pi * np.arange(n) / n
    return np.cos(th), np.sin(th)


def generators(contacts: Sequence[Contact], edges: int, outer: bool = False) -> FloatArray:
    """World-frame generators (k, 3, edges): ``[:, :, j]`` is ``g_j`` of each contact.

    Each generator has unit component along its contact normal (weight-scaled units).
    """
    n = check_edges(edges)
    c, s = _unit_circle(n)
    scale = 1.0 / math.cos(math.pi / n) if outer else 1.0
    rows = []
    for ct in contacts:  # frames in plain Python: k is small and numpy calls cost microseconds
        nx, ny, nz = (float(v) for v in ct.normal)
        ax, ay, az = abs(nx), abs(ny), abs(nz)
        if ax <= ay and ax <= az:  # same axis rule as Contact.tangents(): argmin |n_i|
            sx, sy, sz = 0.0, -nz, ny
        elif ay <= az:
            sx, sy, sz = nz, 0.0, -nx
        else:
            sx, sy, sz = -ny, nx, 0.0
        norm = math.sqrt(sx * sx + sy * sy + sz * sz)
        sx, sy, sz = sx / norm, sy / norm, sz / norm
        tx, ty, tz = ny * sz - nz * sy, nz * sx - nx * sz, nx * sy - ny * sx
        m = ct.mu * scale
        rows.append(((m * sx, m * tx, nx), (m * sy, m * ty, ny), (m * sz, m * tz, nz)))
    R = np.array(rows)  # (k, 3, 3): columns m s, m t, n
    return R @ np.vstack((c, s, np.ones(n)))


_CIRCLES: dict[int, tuple[FloatArray, FloatArray]] = {}


def _unit_circle(n: int) -> tuple[FloatArray, FloatArray]:
    if n not in _CIRCLES:
        _CIRCLES[n] = local_generators(n)
    return _CIRCLES[n]


def generator_matrix(contact: Contact, edges: int, outer: bool = False) -> FloatArray:
    """World-frame generator matrix (3, edges) of one contact's pyramid."""
    return generators([contact], edges, outer)[0]


def halfspace_rows(contact: Contact, edges: int, outer: bool = False) -> FloatArray:
    """H-representation ``A f <= 0`` (edges, 3), world frame, of one contact's pyramid.

    Row j is ``(sin th_{j+1} - sin th_j, cos th_j - cos th_{j+1}, -beta)`` in ``(s, t, n)``
    (MATH.md (16)) with ``beta = mu sin(2 pi / n)`` (inscribed) or ``2 mu sin(pi / n)``
    (circumscribed); the rows imply ``f . n >= 0``.
    """
    n = check_edges(edges)
    c, s = local_generators(n)
    c1, s1 = np.roll(c, -1), np.roll(s, -1)
    beta = 2.0 * contact.mu * np.sin(np.pi / n) if outer else contact.mu * np.sin(2 * np.pi / n)
    local = np.column_stack((s1 - s, c - c1, np.full(n, -beta)))
    return local @ frames(contact.normal)[0].T


def in_pyramid(contact: Contact, force: FloatArray, edges: int, outer: bool = False) -> bool:
    """True when ``force`` (3,) lies in the pyramid, with a tolerance relative to ``|force|``."""
    f = np.asarray(force, dtype=float).reshape(3)
    rows = halfspace_rows(contact, edges, outer)
    scale = np.linalg.norm(rows, axis=1) * max(float(np.linalg.norm(f)), 1e-300)
    return bool(np.all(rows @ f <= 1e-12 * scale))


def stacked(
    contacts: Sequence[Contact], edges: int, outer: bool = False
) -> tuple[FloatArray, FloatArray]:
    """``A = H W`` (4, k*edges) and ``C = L W`` (2, k*edges) for the pyramid variables ``lam``.

    ``A lam = (0, 0, 1, 0)`` is equilibrium (MATH.md (4a), (4b)) and ``C lam`` the CoM (4c').
    Column ``i * edges + j`` is generator ``j`` of contact ``i``.
    """
    p, _, _ = contact_arrays(contacts)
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
