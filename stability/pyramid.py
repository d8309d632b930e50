"""Inscribed and circumscribed n-sided friction pyramids (MATH.md section 10, equations (16)).

In a contact's frame ``(s, t, n)`` the pyramid with ``edges = n`` sides has the generators

    g_j = (m cos th_j, m sin th_j, 1),   th_j = 2 pi j / n,   j = 0..n-1,

with ``m = mu`` for the inscribed pyramid (inside the Coulomb cone: conservative) and
``m = mu / cos(pi / n)`` for the circumscribed one (contains the cone: an outer bound). The
generators are returned in the world frame (z up); forces are ``f = W lam`` with ``lam >= 0``.
The tangents are those of ``Contact.tangents()`` so every module orients the pyramids alike.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .contact import Contact, FloatArray, contact_arrays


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
    _, normals, mus = contact_arrays(contacts)
    c, s = local_generators(edges)
    m = np.asarray(pyramid_mu(mus, edges, outer), dtype=float)
    R = frames(normals)  # (k, 3, 3)
    # g = m cos th * s_axis + m sin th * t_axis + n
    return (
        (m[:, None, None] * R[:, :, 0:1]) * c[None, None, :]
        + (m[:, None, None] * R[:, :, 1:2]) * s[None, None, :]
        + R[:, :, 2:3]
    )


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
    gx, gy, gz = gens[:, 0, :], gens[:, 1, :], gens[:, 2, :]
    x, y, z = p[:, 0:1], p[:, 1:2], p[:, 2:3]
    A = np.stack((gx, gy, gz, x * gy - y * gx)).reshape(4, -1)
    C = np.stack((x * gz - z * gx, y * gz - z * gy)).reshape(2, -1)
    return A, C
