"""Inscribed ``edges``-sided friction pyramids (MATH.md section 10) for the polyhedral
feasibility test and witness: face rows and margins. Weight-scaled forces, world frame."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .contact import Contact, FloatArray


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


def pyramid_margins(contacts: Sequence[Contact], forces: FloatArray, edges: int) -> FloatArray:
    """Distance of each force (k, 3) from its inscribed pyramid's boundary (>= 0 inside)."""
    f = np.asarray(forces, dtype=float).reshape(-1, 3)
    return np.array(
        [float(np.min(-pyramid_rows(c, edges) @ fi)) for c, fi in zip(contacts, f, strict=True)]
    )
