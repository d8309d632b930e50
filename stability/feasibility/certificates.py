"""Certified per-stance answers for repeated ``is_feasible`` queries (no solver on a hit).

The set of feasible CoMs is convex and the gravity wrench ``w(x) = (0, 0, 1, y, -x, 0)`` is
affine in the CoM, so two kinds of certificate, once found by a solve, answer later queries
exactly:

* **Primal (inner hull).** If equilibria ``f_j`` (residual removed) hold CoMs ``x_j`` with every
  force within the slack ``eps`` of its cone (cone margin ``>= -eps``), then every convex
  combination of the ``x_j`` is held by the same combination of forces, whose margins are still
  ``>= -eps`` (the margin is concave). A witness with margin ``m > 0`` also certifies a disc:
  moving the CoM by ``delta`` needs the force change ``P (0, 0, 0, dy, -dx, 0)`` (``P`` the
  pseudo-inverse of the 6 x 3k wrench matrix), which keeps every force in its cone while its norm
  is ``<= m``. So a point inside the hull of certified CoMs is feasible.
* **Dual (Farkas half-planes).** The dual equality multipliers ``z`` (6,) of the max-margin
  problem give ``v_i = G_i^T z``; when every ``v_i`` lies in the dual cone of contact ``i``
  (checked here, after a push along the vertical-force direction if needed), every equilibrium
  has ``z . w(x) = sum_i v_i . f_i >= -eps * sum_i kappa_i v_i.n_i`` for forces within ``eps``
  of their cones, so ``z . w(x) < -eps * sum_i kappa_i v_i.n_i`` (a half-plane in the CoM
  plane) proves infeasibility.

Both kinds are verified here in floating point with relative rounding guards; the solver's
output is never trusted unchecked. Weight-scaled forces, world frame, metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from stability.cones import FloatArray, FrictionCone, inscribed_generators, unit_face_rows
from stability.geometry import convex_hull

_ROUND = 1e-12  #: relative rounding guard of every certificate check
_MAX_HALF_PLANES = 256
_MAX_HULL_VERTICES = 512
_DISC_POINTS = 8


class StanceCertificates:
    """Inner hull of certified-feasible CoMs and Farkas half-planes for one stance and cone
    model (``kind`` ``"exact"``: Coulomb cones; ``"pyramid"``: inscribed ``edges``-pyramids)."""

    def __init__(
        self,
        contacts: Sequence[FrictionCone],
        kind: str,
        edges: int,
        G: FloatArray,
        eps: float,
        rows: FloatArray | None = None,
    ) -> None:
        self.kind = kind
        self.eps = eps
        self.G = G
        k = len(contacts)
        self.k = k
        self.n = np.array([c.normal for c in contacts], dtype=float).reshape(k, 3)
        self.mu = np.array([c.mu for c in contacts], dtype=float)
        # Pseudo-inverse of G by SVD; G has full row rank for k >= 3 contacts not on one line.
        U, sv, Vt = np.linalg.svd(G, full_matrices=False)
        keep = sv > 1e-9 * sv[0]
        self.P = (Vt[keep].T / sv[keep]) @ U[:, keep].T
        # the disc certificate needs G P = I (to rounding): checked, not assumed
        self.full_rank = bool(
            len(sv) == 6 and np.all(keep) and np.max(np.abs(G @ self.P - np.eye(6))) < 1e-12
        )
        if kind == "exact":
            self.scale = 1.0 / np.sqrt(1.0 + self.mu**2)
            self.kappa = np.sqrt(1.0 + self.mu**2) / self.mu
            self.rows = np.zeros((k, 0, 3))  # unused for true cones
            self.gens = np.zeros((k, 3, 0))
        else:
            self.rows = unit_face_rows(self.n, self.mu, edges) if rows is None else rows
            self.gens = inscribed_generators(self.n, self.mu, edges)  # (k, 3, e)
            # distance of the unit normal from every face: c = n / a has margin 1
            self.kappa = 1.0 / np.min(-np.einsum("kej,kj->ke", self.rows, self.n), axis=1)
        # Disc radius per unit margin: largest force change per metre of CoM motion.
        if self.full_rank:
            # force change of contact i per CoM step (dx, dy): the 3 x 2 block B_i; its spectral
            # norm from the 2 x 2 Gram matrix in closed form
            B = np.stack((-self.P[:, 4], self.P[:, 3]), axis=1).reshape(k, 3, 2)
            a, b, d = (
                np.einsum("kj,kj->k", B[:, :, i], B[:, :, j]) for i, j in ((0, 0), (0, 1), (1, 1))
            )
            sigma = float(np.sqrt(np.max(0.5 * (a + d + np.sqrt((a - d) ** 2 + 4.0 * b * b)))))
            self.radius_per_margin = 0.99 / sigma if sigma > 0 else 0.0
        else:
            self.radius_per_margin = 0.0
        ang = 2.0 * np.pi * np.arange(_DISC_POINTS) / _DISC_POINTS
        self._circle = np.column_stack((np.cos(ang), np.sin(ang)))
        self.c0 = np.array([c.position[:2] for c in contacts], dtype=float).mean(axis=0)
        self.hull_pts: list[tuple[float, float]] = []  # CCW, relative to c0
        self.hull_N: FloatArray | None = None  # (m, 2) inward edge normals
        self.hull_dg: FloatArray | None = None  # (m,): inside iff N @ (x - c0) > dg
        self.H = np.zeros((0, 3))  # rows (h0, hx, hy): infeasible iff h0 + h . (x - c0) < 0
        self.H_xy: FloatArray | None = None
        self.H_0: FloatArray | None = None
        self.H_max0 = 0.0

    # ---------------------------------------------------------------- queries

    def answer(self, xy: FloatArray) -> bool | None:
        """True/False when a cached certificate decides ``xy``, else None."""
        # Coordinates relative to the stance centre c0 keep the rounding guards scalar.
        dxy = xy - self.c0
        if self.hull_N is not None and (self.hull_N @ dxy - self.hull_dg).min() > 0.0:
            return True
        if self.H_xy is not None:
            g = _ROUND * (self.H_max0 + abs(dxy[0]) + abs(dxy[1]))
            if (self.H_xy @ dxy + self.H_0).min() < -g:
                return False
        return None

    # ---------------------------------------------------------------- learning

    def margins(self, f: FloatArray) -> FloatArray:
        """Cone margins (k,) of forces (k, 3): distance from the cone boundary, >= 0 inside."""
        if self.kind == "exact":
            fn = np.einsum("ij,ij->i", f, self.n)
            ft = np.linalg.norm(f - fn[:, None] * self.n, axis=1)
            return (self.mu * fn - ft) * self.scale
        return np.min(-np.einsum("kej,kj->ke", self.rows, f), axis=1)

    def learn_feasible(self, xy: FloatArray, forces: FloatArray) -> None:
        """Verify the solver's forces (3k,) at ``xy`` and add the CoMs they certify."""
        w = np.array([0.0, 0.0, 1.0, xy[1], -xy[0], 0.0])
        f = forces + self.P @ (w - self.G @ forces)
        res = float(np.max(np.abs(self.G @ f - w)))
        if not res <= 1e-10 * (1.0 + abs(xy[0]) + abs(xy[1])):
            return
        m = float(np.min(self.margins(f.reshape(self.k, 3))))
        if not m >= -self.eps:
            return
        if len(self.hull_pts) > _MAX_HULL_VERTICES:
            return  # enough: keep the hit test cheap
        d = xy - self.c0
        pts = [(float(d[0]), float(d[1]))]
        r = m * self.radius_per_margin
        if r > 0.0:
            pts += [(float(a), float(b)) for a, b in d + r * self._circle]
        self._extend_hull(pts)

    def learn_infeasible(self, xy: FloatArray, z_eq: FloatArray) -> None:
        """Verify the dual multipliers ``z_eq`` (6,) and add the half-plane they certify."""
        z = np.asarray(z_eq, dtype=float).reshape(6)
        if not np.all(np.isfinite(z)):
            return
        v = (self.G.T @ z).reshape(self.k, 3)
        push = self._push(v)
        if push is None:
            return
        z = z.copy()
        z[2] += push  # + push * (0, 0, 1, 0, 0, 0): v_i += push * e_z
        v = (self.G.T @ z).reshape(self.k, 3)
        if not self._in_dual_cones(v):
            return
        vn = np.einsum("ij,ij->i", v, self.n)
        T = self.eps * float(np.sum(self.kappa * np.maximum(vn, 0.0)))
        # z . w(x) = z2 + z3 y - z4 x; infeasible iff z . w(x) + T < 0
        h = np.array([z[2] + T, -z[4], z[3]])
        val = h[0] + h[1] * xy[0] + h[2] * xy[1]
        if not val < 0.0:
            return  # does not separate this CoM: useless (and a sign of a poor dual)
        norm = math.hypot(h[1], h[2])
        h = h / norm if norm > 0 else h / abs(h[0])
        h[0] += h[1] * self.c0[0] + h[2] * self.c0[1]  # relative to c0
        self.H = np.vstack((self.H, h))[-_MAX_HALF_PLANES:]
        self.H_xy = np.ascontiguousarray(self.H[:, 1:])
        self.H_0 = np.ascontiguousarray(self.H[:, 0])
        self.H_max0 = 4.0 * float(np.max(np.abs(self.H_0)))

    # ---------------------------------------------------------------- helpers

    def _dual_slack(self, v: FloatArray) -> FloatArray:
        """Per contact, how far ``v_i`` is inside the dual cone (>= 0 inside), and the guard."""
        if self.kind == "exact":
            vn = np.einsum("ij,ij->i", v, self.n)
            vt = np.linalg.norm(v - vn[:, None] * self.n, axis=1)
            return vn - self.mu * vt
        return np.min(np.einsum("kj,kje->ke", v, self.gens), axis=1)

    def _in_dual_cones(self, v: FloatArray) -> bool:
        guard = 4.0 * _ROUND * np.linalg.norm(v, axis=1) * (1.0 + self.mu)
        return bool(np.all(self._dual_slack(v) >= guard))

    def _push(self, v: FloatArray) -> float | None:
        """Smallest ``t >= 0`` (with a small safety factor) with every ``v_i + t e_z`` in its
        dual cone, or None when ``e_z`` does not help (a contact's cone reaches the horizontal)."""
        slack = self._dual_slack(v)
        guard = 8.0 * _ROUND * (np.linalg.norm(v, axis=1) + 1.0) * (1.0 + self.mu)
        need = guard - slack
        if np.all(need <= 0.0):
            return 0.0
        gain = self._dual_slack(np.tile([0.0, 0.0, 1.0], (self.k, 1)))  # slack of e_z itself
        bad = need > 0.0
        if np.any(gain[bad] <= 0.0):
            return None
        return float(np.max(need[bad] / gain[bad])) * 1.01 + 1e-15

    def _extend_hull(self, pts: list[tuple[float, float]]) -> None:
        hull = [
            (float(a), float(b)) for a, b in convex_hull(np.array(self.hull_pts + pts), rel_tol=0.0)
        ]
        self.hull_pts = hull
        if len(hull) < 3:
            self.hull_N = self.hull_dg = None
            return
        V = np.array(hull)
        E = np.roll(V, -1, axis=0) - V
        N = np.column_stack((-E[:, 1], E[:, 0]))  # inward for a CCW polygon
        d = np.einsum("ij,ij->i", N, V)
        # A hit lies inside the hull, so |x - c0| <= the hull's extent: a scalar guard covers
        # the rounding of N @ (x - c0) and of d.
        ext = float(np.max(np.abs(V)))
        guard = 4.0 * _ROUND * (np.abs(N).sum(axis=1) * ext + np.abs(d))
        self.hull_N = N
        self.hull_dg = d + guard
