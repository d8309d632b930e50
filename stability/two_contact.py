"""Two frictional contacts in closed form (docs/math.md §7; the paper's type-1 segments).

With two contacts, the two forces and gravity lie in the vertical plane through the contacts, so
the feasible CoM set is a segment of the line through their horizontal projections. In the plane
spanned by ``(Eh, e)`` (``h`` the unit horizontal direction from contact i to contact j), each cone
cuts an interval of slopes ``a`` (force direction ``a Eh + e``); with ``beta = f_i^z`` and ``g`` the
component of ``f~_i`` along ``h`` the constraints are linear, and the CoM abscissa
``s = (1 - beta) L + (z_j - z_i) g`` is extreme at a vertex of that small polygon.

Units: metres, weight-scaled forces, world frame z up.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stability.contact import Contact, FloatArray, as_contacts
from stability.errors import InputError
from stability.region import FeasibleRegion, empty_region


@dataclass(frozen=True)
class TwoContactSegment:
    """Feasible CoM segment of a contact pair.

    Attributes:
        endpoints: (2, 2) horizontal CoM positions (metres) of the two ends (equal for a point).
        forces: (2, 2, 3) weight-scaled forces ``[end, (f_i, f_j)]`` realising each end.
        s: (2,) abscissae of the ends along ``h`` from ``x~_i`` (metres).
    """

    endpoints: FloatArray
    forces: FloatArray
    s: FloatArray


def planar_slopes(contact: Contact, h: FloatArray) -> tuple[float, float] | None:
    """Slope interval ``[a-, a+]`` of the cone's section by the vertical plane ``(Eh, e)``:
    in-plane cone vectors are ``b (a Eh + e)``, ``b >= 0``. ``None`` when the plane meets the cone
    only at its apex. Requires an upward cone (``Contact.is_upward``)."""
    m = 1.0 + contact.mu**2
    n = contact.normal
    B = np.eye(3) - m * np.outer(n, n)
    Eh = np.array([h[0], h[1], 0.0])
    e = np.array([0.0, 0.0, 1.0])
    q11, q12, q22 = Eh @ B @ Eh, Eh @ B @ e, e @ B @ e
    disc = q12 * q12 - q11 * q22
    if disc < 0.0 or q11 <= 0.0:
        return None
    r = np.sqrt(disc)
    return float((-q12 - r) / q11), float((-q12 + r) / q11)


def two_contact_segment(ci: Contact, cj: Contact) -> TwoContactSegment | None:
    """Closed-form feasible CoM segment of the pair ``(ci, cj)`` (docs/math.md §7), or ``None``
    when no equilibrium exists.

    Raises ``InputError`` if a cone is not upward (``n_z <= mu / sqrt(1 + mu^2)``) or the two
    contacts have the same horizontal position.
    """
    for c in (ci, cj):
        if not c.is_upward:
            raise InputError(
                f"{c.label}: friction cone reaches below the horizontal "
                f"(normal z {c.normal[2]:.4g} <= mu/sqrt(1+mu^2)); the planar closed form needs "
                "upward cones"
            )
    d = cj.position[:2] - ci.position[:2]
    L = float(np.hypot(d[0], d[1]))
    scale = max(1.0, float(np.max(np.abs(np.concatenate((ci.position, cj.position))))))
    if L <= 1e-12 * scale:
        raise InputError("two contacts with the same horizontal position: the pair is degenerate")
    h = d / L
    si, sj = planar_slopes(ci, h), planar_slopes(cj, h)
    # Lines a*beta + b*g <= c in the unknowns (beta, g).
    rows: list[tuple[float, float, float]] = [(-1.0, 0.0, 0.0), (1.0, 0.0, 1.0)]
    if si is None:
        rows += [(0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0)]  # f_i = 0: beta = g = 0
    else:
        rows += [(si[0], -1.0, 0.0), (-si[1], 1.0, 0.0)]  # a- beta <= g <= a+ beta
    if sj is None:
        rows += [(0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (-1.0, 0.0, -1.0)]  # f_j = 0: beta = 1, g = 0
    else:
        # -a+ (1 - beta) <= g <= -a- (1 - beta)
        rows += [(sj[1], -1.0, sj[1]), (-sj[0], 1.0, -sj[0])]
    A = np.array([r[:2] for r in rows])
    rhs = np.array([r[2] for r in rows])
    # Every pairwise intersection of the lines (Cramer's rule), kept when feasible; pairs in
    # lexicographic order.
    ia, ib = np.triu_indices(len(rows), 1)
    det = A[ia, 0] * A[ib, 1] - A[ia, 1] * A[ib, 0]
    nz = np.abs(det) >= 1e-14
    ia, ib, det = ia[nz], ib[nz], det[nz]
    ra, rb = rhs[ia], rhs[ib]
    cand = np.column_stack(
        ((ra * A[ib, 1] - A[ia, 1] * rb) / det, (A[ia, 0] * rb - A[ib, 0] * ra) / det)
    )
    feas = np.all(cand @ A.T <= rhs + 1e-12 * (1.0 + np.abs(rhs)), axis=1)
    if not np.any(feas):
        return None
    V = cand[feas]
    dz = cj.position[2] - ci.position[2]
    s = (1.0 - V[:, 0]) * L + dz * V[:, 1]
    ends = [int(np.argmin(s)), int(np.argmax(s))]
    out_f = np.zeros((2, 2, 3))
    for k, idx in enumerate(ends):
        beta, g = V[idx]
        out_f[k, 0] = [g * h[0], g * h[1], beta]
        out_f[k, 1] = [-g * h[0], -g * h[1], 1.0 - beta]
    s_end = s[ends]
    endpoints = ci.position[:2] + s_end[:, None] * h
    return TwoContactSegment(endpoints=endpoints, forces=out_f, s=s_end)


def two_contact_region(contacts: Sequence[Contact]) -> FeasibleRegion:
    """Exact feasible region of exactly two upward contacts: a segment, a point or empty.

    ``method`` is ``"exact-planar"`` and ``tolerance`` 0 (closed form, exact up to rounding).
    """
    t0 = time.perf_counter()
    cs = as_contacts(contacts)
    if len(cs) != 2:
        raise InputError(f"contacts: two_contact_region needs exactly 2, got {len(cs)}")
    seg = two_contact_segment(cs[0], cs[1])
    if seg is None:
        return empty_region("exact-planar", 0.0, time.perf_counter() - t0)
    v = seg.endpoints
    if np.linalg.norm(v[1] - v[0]) <= 1e-12 * max(1.0, float(np.max(np.abs(v)))):
        v = v[:1]
    return FeasibleRegion(v, "exact-planar", 0.0, time.perf_counter() - t0)
