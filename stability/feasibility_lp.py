"""Pyramid (polyhedral) feasibility of a CoM: inscribed ``edges``-sided friction pyramids
(MATH.md section 10), as small linear programs. Weight-scaled forces, world frame."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .contact import Contact, FloatArray, contact_arrays
from .equilibrium import wrench_matrix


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


def pyramid_witness(
    contacts: Sequence[Contact], com_xy: FloatArray, edges: int
) -> tuple[FloatArray, float] | None:
    """Forces (k, 3) maximising the smallest distance from the pyramid faces (capped at 1) and
    that distance (negative: infeasible), by one clarabel LP. None if the solver fails."""
    import clarabel

    from .feasibility import _csc, _settings, _zero_csc

    p, _, _ = contact_arrays(contacts)
    k = len(p)
    nv = 3 * k + 1
    Gm = wrench_matrix(p)
    w = np.array([0.0, 0.0, 1.0, com_xy[1], -com_xy[0], 0.0])
    rows = [pyramid_rows(c, edges) for c in contacts]
    m = edges * k
    A = np.zeros((6 + 1 + m, nv))
    b = np.zeros(6 + 1 + m)
    A[:6, : 3 * k] = Gm
    b[:6] = w
    A[6, -1] = 1.0
    b[6] = 1.0
    for i, r in enumerate(rows):
        sl = slice(7 + edges * i, 7 + edges * (i + 1))
        A[sl, 3 * i : 3 * i + 3] = r
        A[sl, -1] = 1.0
    q = np.zeros(nv)
    q[-1] = -1.0
    cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(1 + m)]
    sol = clarabel.DefaultSolver(_zero_csc(nv), q, _csc(A), b, cones, _settings()).solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    x = np.asarray(sol.x)
    return x[: 3 * k].reshape(k, 3), float(x[-1])
