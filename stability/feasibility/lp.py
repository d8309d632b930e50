"""Inscribed ``edges``-sided friction pyramids (MATH.md section 10) for the polyhedral
feasibility test and witness: face rows and margins. Weight-scaled forces, world frame."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stability.contact import Contact, FloatArray


def pyramid_rows(contact: Contact, edges: int) -> FloatArray:
    """Unit outward face normals (edges, 3) of the inscribed pyramid, world frame: the pyramid is
    ``{f : rows @ f <= 0}``; ``-rows[j] @ f`` is the distance of ``f`` from face ``j``."""
    th = 2.0 * np.pi * np.arange(edges + 1) / edges
    a = np.column_stack(
        (
            np.sin(th[1:]) - np.sin(th[:-1]),
            np.cos(th[:-1]) - np.cos(th[1:]),
            np.full(edges, -contact.mu * np.sin(2.0 * np.pi / edges)),
        )
    )
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    s, t = contact.tangents()
    return a @ np.vstack((s, t, contact.normal))


def pyramid_rows_all(contacts: Sequence[Contact], edges: int) -> FloatArray:
    """``pyramid_rows`` of every contact at once, (k, edges, 3) (vectorised, same frames)."""
    from stability.feasibility.query import _cone_rows

    th = 2.0 * np.pi * np.arange(edges + 1) / edges
    mu = np.array([c.mu for c in contacts], dtype=float)
    k = len(mu)
    a = np.empty((k, edges, 3))
    a[:, :, 0] = np.sin(th[1:]) - np.sin(th[:-1])
    a[:, :, 1] = np.cos(th[:-1]) - np.cos(th[1:])
    a[:, :, 2] = -mu[:, None] * np.sin(2.0 * np.pi / edges)
    a /= np.sqrt(np.einsum("kej,kej->ke", a, a))[:, :, None]
    nst = _cone_rows(contacts)  # (k, 3, 3): rows n, s, t
    return np.einsum("kej,kjm->kem", a, nst[:, [1, 2, 0], :])


def pyramid_generators_all(contacts: Sequence[Contact], edges: int) -> FloatArray:
    """Inscribed pyramids' generators ``n + mu (cos th_j s + sin th_j t)``, (k, 3, edges),
    world frame, the frames of ``pyramid_rows``."""
    from stability.feasibility.query import _cone_rows

    th = 2.0 * np.pi * np.arange(edges) / edges
    mu = np.array([c.mu for c in contacts], dtype=float)
    nst = _cone_rows(contacts)
    n, s, t = nst[:, 0], nst[:, 1], nst[:, 2]
    g = (
        n[:, :, None]
        + mu[:, None, None] * np.cos(th)[None, None, :] * s[:, :, None]
        + mu[:, None, None] * np.sin(th)[None, None, :] * t[:, :, None]
    )
    return g


def pyramid_margins(contacts: Sequence[Contact], forces: FloatArray, edges: int) -> FloatArray:
    """Distance of each force (k, 3) from its inscribed pyramid's boundary (>= 0 inside)."""
    f = np.asarray(forces, dtype=float).reshape(-1, 3)
    return np.array(
        [float(np.min(-pyramid_rows(c, edges) @ fi)) for c, fi in zip(contacts, f, strict=True)]
    )
