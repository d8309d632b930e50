"""An independent exact feasible CoM region for the physics tests: the support function of the
region by a conic program of this file's own (clarabel), not the stability module's code.

For a unit horizontal direction d, h(d) = max d . c over CoM positions c (world x, y, metres) for
which forces f_i in the Coulomb cones {||f_t|| <= mu f_n} balance the weight (scaled to 1):
    sum_i f_i = e_z,    sum_i p_i x f_i = c x e_z = (c_y, -c_x, 0)   (c_z drops out: a prism).
The convex hull of the maximisers lies inside the true region; the support lines bound it from
outside, which certifies how far the hull can be from the region.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stability import Contact


def support_points(contacts: Sequence[Contact], directions: np.ndarray) -> np.ndarray | None:
    """Maximisers (N, 2) of d . c for each row d of ``directions`` (N, 2); None when infeasible."""
    import clarabel
    import scipy.sparse as sp

    k = len(contacts)
    nx = 2 + 3 * k  # c (2), then each contact's force in its own frame (s, t, n)
    a_eq = np.zeros((6, nx))
    b_eq = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    a_eq[3, 1] = -1.0  # torque rows minus (c_y, -c_x, 0)
    a_eq[4, 0] = 1.0
    rows, rhs = [a_eq], [b_eq]
    cones = [clarabel.ZeroConeT(6)]
    for i, c in enumerate(contacts):
        frame = c.frame()
        x, y, z = c.position
        cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        a_eq[0:3, 2 + 3 * i : 5 + 3 * i] = frame
        a_eq[3:6, 2 + 3 * i : 5 + 3 * i] = cross @ frame
        soc = np.zeros((3, nx))  # s = -A x = (mu f_n, f_s, f_t) in the second-order cone
        soc[0, 4 + 3 * i] = -c.mu
        soc[1, 2 + 3 * i] = -1.0
        soc[2, 3 + 3 * i] = -1.0
        rows.append(soc)
        rhs.append(np.zeros(3))
        cones.append(clarabel.SecondOrderConeT(3))
    a = sp.csc_matrix(np.vstack(rows))
    b = np.concatenate(rhs)
    p = sp.csc_matrix((nx, nx))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    out = []
    for d in np.asarray(directions, dtype=float).reshape(-1, 2):
        q = np.zeros(nx)
        q[:2] = -d
        sol = clarabel.DefaultSolver(p, q, a, b, cones, settings).solve()
        if sol.status != clarabel.SolverStatus.Solved:
            return None
        out.append(np.array(sol.x[:2]))
    return np.array(out)


def exact_region_vertices(
    contacts: Sequence[Contact], tolerance: float = 1e-5, initial: int = 16
) -> np.ndarray:
    """Vertices (M, 2), counter-clockwise, of an inner polygon of the exact region, within
    ``tolerance`` metres of it (empty (0, 2) when no CoM position is feasible).

    Adaptive: between two neighbouring support directions the true boundary lies in the triangle
    of the two support points and the intersection of their support lines; the bisecting
    direction is added until every such triangle is thinner than ``tolerance``.
    """
    from stability.geometry import convex_hull

    angles = list(np.linspace(0.0, 2.0 * np.pi, initial, endpoint=False))
    pts = support_points(contacts, _dirs(angles))
    if pts is None:
        return np.zeros((0, 2))
    support = dict(zip(angles, pts, strict=True))
    for _ in range(20):
        order = sorted(support)
        new = []
        for a0, a1 in zip(order, [*order[1:], order[0] + 2.0 * np.pi], strict=True):
            if _gap(a0, support[a0], a1, support[a1 % (2.0 * np.pi)]) > tolerance:
                new.append(0.5 * (a0 + a1) % (2.0 * np.pi))
        if not new:
            break
        more = support_points(contacts, _dirs(new))
        if more is None:
            return np.zeros((0, 2))
        support.update(zip(new, more, strict=True))
    return convex_hull(np.array(list(support.values())))


def _dirs(angles: Sequence[float]) -> np.ndarray:
    a = np.asarray(angles, dtype=float)
    return np.column_stack((np.cos(a), np.sin(a)))


def _gap(a0: float, p0: np.ndarray, a1: float, p1: np.ndarray) -> float:
    """Height of the triangle (p0, p1, q), q the intersection of the support lines at a0, a1."""
    d0, d1 = _dirs([a0, a1])
    m = np.array([d0, d1])
    if abs(np.linalg.det(m)) < 1e-12:
        return float(np.linalg.norm(p1 - p0))
    q = np.linalg.solve(m, [d0 @ p0, d1 @ p1])
    e = p1 - p0
    ln = float(np.linalg.norm(e))
    if ln < 1e-12:
        return float(np.linalg.norm(q - p0))
    return abs(float(e[0] * (q - p0)[1] - e[1] * (q - p0)[0])) / ln


def random_stance(rng: np.random.Generator, max_tilt_deg: float = 25.0) -> list[Contact]:
    """Three contacts near an equilateral triangle (circumradius 0.25 m) with heights in
    [-0.08, 0.08] m, normals tilted up to ``max_tilt_deg`` in random directions, mu in [0.3, 1]."""
    contacts = []
    for k in range(3):
        ang = np.pi / 2 + 2 * np.pi * k / 3
        xy = 0.25 * np.array([np.cos(ang), np.sin(ang)]) + rng.uniform(-0.05, 0.05, 2)
        tilt = np.radians(rng.uniform(0.0, max_tilt_deg))
        az = rng.uniform(0.0, 2 * np.pi)
        n = [np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)]
        contacts.append(Contact([*xy, rng.uniform(-0.08, 0.08)], n, rng.uniform(0.3, 1.0)))
    return contacts
