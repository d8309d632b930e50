"""Cone margins: the Euclidean distance of a force from its cone's (or inscribed pyramid's)
boundary, >= 0 inside. Weight-scaled forces, world frame."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stability.cones import FloatArray, FrictionCone, unit_face_rows


def exact_cone_margins(contacts: Sequence[FrictionCone], forces: FloatArray) -> FloatArray:
    """Euclidean distance of each force (k, 3) from its Coulomb cone's boundary (>= 0 inside):
    ``(mu f.n - |f_t|) / sqrt(1 + mu^2)``."""
    out = np.empty(len(contacts))
    for i, (c, f) in enumerate(zip(contacts, np.asarray(forces).reshape(-1, 3), strict=True)):
        fn = float(f @ c.normal)
        ft = float(np.linalg.norm(f - fn * c.normal))
        out[i] = (c.mu * fn - ft) / np.sqrt(1.0 + c.mu**2)
    return out


def pyramid_margins(contacts: Sequence[FrictionCone], forces: FloatArray, edges: int) -> FloatArray:
    """Distance of each force (k, 3) from its inscribed ``edges``-pyramid's boundary (>= 0
    inside): the smallest distance to a face."""
    f = np.asarray(forces, dtype=float).reshape(-1, 3)
    n = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3)
    mu = np.array([c.mu for c in contacts], dtype=float)
    rows = unit_face_rows(n, mu, edges)
    return np.asarray(np.min(-np.einsum("kej,kj->ke", rows, f), axis=1))


__all__ = ["exact_cone_margins", "pyramid_margins"]
