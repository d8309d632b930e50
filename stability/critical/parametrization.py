"""The paper's force parametrizations for three contacts (Or & Rimon Section III, docs/math.md §5).

Everything is vectorised over leading axes of ``r`` (points of the horizontal plane, metres) and
uses weight-scaled forces (``|f_g| = 1``), world frame, z up. Contact ``i`` has horizontal position
``x~_i = xt[i]`` and height ``x_i^z = z[i]``; indices are taken mod 3.

* ``lambdas(st, r)``: ``lambda_i(r) = (r - x~_{i+1}) . J (x~_{i+2} - x~_{i+1})`` (5).
* ``in_P(st, r)``: membership of ``P+``, ``P-`` (6): horizontal forces ``sigma lambda_i (r - x~_i)``
  inside the horizontal projections of the cones.
* ``zeta_star(st, r)``: cone-boundary values ``zeta*_i+-`` with the corrected ``B~_i`` of (9).
* ``sigma(st, r, zeta)``, ``forces(st, r, zeta)`` (7) and ``phi_map(st, r, zeta)`` (10).
* ``angle_chart(st, phi_a, phi_b, solved)``: all-on-boundary equilibria ``f_i = t_i g_i(phi_i)``
  (docs/math.md §9, E-CRIT step 2) with the closed-form roots for the solved contact's angle.

``Stance3.from_contacts`` validates three contacts and precomputes per-contact matrices;
``Stance3.from_validated`` precomputes them for contacts validated at a public entry.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stability.contact import Contact, FloatArray, check_not_collinear, contact_arrays

#: Boolean masks.
Mask = NDArray[np.bool_]
#: Rotation by +90 degrees in the horizontal plane (docs/math.md §1).
J2: FloatArray = np.array([[0.0, -1.0], [1.0, 0.0]])
#: Right-hand side of the four CoM-free equilibrium equations: sum f~ = 0, sum f^z = 1, yaw 0.
B4: FloatArray = np.array([0.0, 0.0, 1.0, 0.0])


@dataclass(frozen=True)
class Stance3:
    """Per-contact data of a three-contact stance (world frame, metres, weight-scaled forces).

    Attributes:
        p: (3, 3) contact positions; ``xt = p[:, :2]``, ``z = p[:, 2]``.
        n, s, t: (3, 3) unit normals and tangents (``(s, t, n)`` right-handed).
        mu: (3,) friction coefficients.
        B: (3, 3, 3) cone matrices ``B_i = I - (1 + mu^2) n n^T`` (2)/(3).
        eBe: (3,) ``e^T B_i e``; negative iff the vertical lies inside cone i.
        bt: (3, 2) ``b~_i = -E^T B_i e / (e^T B_i e)`` (9).
        Bt: (3, 2, 2) corrected ``B~_i = b~ b~^T - E^T B E / (e^T B e)`` (9).
        area2: twice the signed area of the support triangle.
    """

    p: FloatArray
    n: FloatArray
    s: FloatArray
    t: FloatArray
    mu: FloatArray
    B: FloatArray
    eBe: FloatArray
    bt: FloatArray
    Bt: FloatArray
    area2: float

    @property
    def xt(self) -> FloatArray:
        return self.p[:, :2]

    @property
    def z(self) -> FloatArray:
        return self.p[:, 2]

    @classmethod
    def from_contacts(cls, contacts: Sequence[Contact]) -> Stance3:
        """Validate three non-collinear contacts and precompute their matrices.

        Raises ``ValueError`` for a count other than 3, collinear projections, or a contact with
        ``e^T B_i e = 0`` (a cone edge exactly horizontal or vertical: the chart is singular).
        """
        cs = list(contacts)
        if len(cs) != 3:
            raise ValueError(
                f"contacts: the (r, zeta) parametrization needs exactly 3, got {len(cs)}"
            )
        check_not_collinear(cs, "the (r, zeta) parametrization")
        st = cls.from_validated(cs)
        check_chart(st, cs)
        return st

    @classmethod
    def from_validated(cls, cs: Sequence[Contact]) -> Stance3:
        """The matrices of three contacts already validated at a public entry (no checks; the
        chart data ``bt``, ``Bt`` are not finite where ``e^T B_i e = 0``, see ``check_chart``)."""
        p, n, mu = contact_arrays(cs)
        st = np.array([np.column_stack(c.tangents()).T for c in cs])  # (3, 2, 3)
        m = 1.0 + mu**2
        B = np.eye(3)[None] - m[:, None, None] * n[:, :, None] * n[:, None, :]
        eBe = B[:, 2, 2]
        EBe = B[:, :2, 2]
        EBE = B[:, :2, :2]
        with np.errstate(divide="ignore", invalid="ignore"):
            bt = -EBe / eBe[:, None]
            Bt = bt[:, :, None] * bt[:, None, :] - EBE / eBe[:, None, None]
        xt = p[:, :2]
        e1, e2 = xt[1] - xt[0], xt[2] - xt[0]
        area2 = float(e1[0] * e2[1] - e1[1] * e2[0])
        return cls(p, n, st[:, 0], st[:, 1], mu, B, eBe, bt, Bt, area2)


def check_chart(st: Stance3, cs: Sequence[Contact]) -> None:
    """``ValueError`` naming the contact whose ``e^T B_i e`` is 0 (a cone edge is vertical: the
    zeta chart of docs/math.md §5 is singular there)."""
    for i, c in enumerate(cs):
        if abs(st.eBe[i]) < 1e-12:
            raise ValueError(
                f"{c.label}: e^T B e = 0 (a cone edge is vertical); the zeta chart is singular"
            )


def _as_r(r: ArrayLike) -> FloatArray:
    a = np.asarray(r, dtype=float)
    if a.shape[-1:] != (2,):
        raise ValueError(f"r must have a last axis of length 2, got shape {a.shape}")
    return a


def lambdas(st: Stance3, r: ArrayLike) -> FloatArray:
    """``lambda_i(r)`` (5), shape ``r.shape[:-1] + (3,)``: twice the signed area of
    ``(x~_{i+1}, x~_{i+2}, r)``. ``lambda / (2A)`` are the barycentric coordinates of ``r``."""
    r = _as_r(r)
    xt = st.xt
    out = []
    for i in range(3):
        a, b = xt[(i + 1) % 3], xt[(i + 2) % 3]
        grad = J2 @ (b - a)
        out.append((r - a) @ grad)
    return np.stack(out, axis=-1)


def lambda_gradients(st: Stance3) -> FloatArray:
    """``grad lambda_i = J (x~_{i+2} - x~_{i+1})``, shape (3, 2)."""
    xt = st.xt
    return np.array([J2 @ (xt[(i + 2) % 3] - xt[(i + 1) % 3]) for i in range(3)])


def offsets(st: Stance3, r: ArrayLike) -> FloatArray:
    """``u_i = r - x~_i``, shape ``r.shape[:-1] + (3, 2)``."""
    r = _as_r(r)
    return r[..., None, :] - st.xt


def horizontal_cone_test(st: Stance3, w: ArrayLike) -> Mask:
    """Boolean ``w_i in C~_i`` (the horizontal projection of cone i) for ``w`` of shape (..., 3, 2).

    ``C~_i`` is the plane when the vertical is inside the cone; otherwise the wedge of horizontal
    parts of cone vectors: ``w^T B~_i w >= 0`` and ``b~_i . w >= 0`` (the apex side).
    """
    w = np.asarray(w, dtype=float)
    D = np.einsum("...ij,ijk,...ik->...i", w, st.Bt, w)
    inside_plane = st.eBe < 0
    side = np.einsum("...ij,ij->...i", w, st.bt)
    scale = np.einsum("...ij,...ij->...i", w, w)
    wedge = (D >= -1e-12 * scale) & (side >= 0)
    return np.where(inside_plane, True, wedge)


def in_P(st: Stance3, r: ArrayLike) -> tuple[Mask, Mask]:
    """Membership masks ``(in P+, in P-)`` of (6) for points ``r`` (..., 2)."""
    lam = lambdas(st, r)
    u = offsets(st, r)
    w = lam[..., None] * u
    plus = np.all(horizontal_cone_test(st, w), axis=-1)
    minus = np.all(horizontal_cone_test(st, -w), axis=-1)
    return plus, minus


def discriminants(st: Stance3, r: ArrayLike) -> FloatArray:
    """``D_i(u_i) = u_i^T B~_i u_i`` (9), shape (..., 3): ``>= 0`` iff the vertical line through
    ``r`` meets the double cone at contact i."""
    u = offsets(st, r)
    return np.einsum("...ij,ijk,...ik->...i", u, st.Bt, u)


def zeta_star(st: Stance3, r: ArrayLike) -> FloatArray:
    """Cone-boundary values ``zeta*_i+-(r) = b~_i . u_i +- sqrt(u_i^T B~_i u_i)`` (9, corrected),
    shape (..., 3, 2) with the ``+`` root first; NaN where the discriminant is negative."""
    return zeta_star_u(st, offsets(st, r))


def zeta_star_u(st: Stance3, u: ArrayLike) -> FloatArray:
    """``zeta*_i+-`` of (9) for arbitrary offsets ``u`` of shape (..., 3, 2) (homogeneous of
    degree 1 in ``u``: the rescaling rule of docs/math.md §5)."""
    u = np.asarray(u, dtype=float)
    D = np.einsum("...ij,ijk,...ik->...i", u, st.Bt, u)
    base = np.einsum("...ij,ij->...i", u, st.bt)
    with np.errstate(invalid="ignore"):
        root = np.sqrt(np.where(D >= 0, D, np.nan))
    return np.stack((base + root, base - root), axis=-1)


def zeta_star_gradients(st: Stance3, r: ArrayLike) -> FloatArray:
    """``grad zeta*_i+- = b~_i +- B~_i u_i / sqrt(u_i^T B~_i u_i)`` (11), shape (..., 3, 2, 2)
    (contact, root, component)."""
    u = offsets(st, r)
    Bu = np.einsum("ijk,...ik->...ij", st.Bt, u)
    D = np.einsum("...ij,...ij->...i", u, Bu)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = Bu / np.sqrt(np.where(D > 0, D, np.nan))[..., None]
    return np.stack((st.bt + q, st.bt - q), axis=-2)


def sigma(st: Stance3, r: ArrayLike, zeta: ArrayLike) -> FloatArray:
    """``sigma(r, zeta) = 1 / sum_j lambda_j(r) zeta_j`` (7); ``zeta`` has shape (..., 3)."""
    lam = lambdas(st, r)
    return 1.0 / np.sum(lam * np.asarray(zeta, dtype=float), axis=-1)


def forces(st: Stance3, r: ArrayLike, zeta: ArrayLike) -> FloatArray:
    """Contact forces ``f_i = sigma lambda_i (E u_i + zeta_i e)`` (7), shape (..., 3, 3).

    They satisfy the four CoM-free equilibrium equations (4a), (4b) for every ``(r, zeta)``
    with ``sum lambda_j zeta_j != 0``; cone membership is a separate condition (8).
    """
    zeta = np.asarray(zeta, dtype=float)
    lam = lambdas(st, r)
    u = offsets(st, r)
    sg = 1.0 / np.sum(lam * zeta, axis=-1)
    vec = np.concatenate((u, zeta[..., None]), axis=-1)
    return (sg[..., None] * lam)[..., None] * vec


def phi_map(st: Stance3, r: ArrayLike, zeta: ArrayLike) -> FloatArray:
    """The CoM map ``x~ = Phi(r, zeta) = sigma sum_i lambda_i [zeta_i x~_i - x_i^z (r - x~_i)]``
    (10), shape (..., 2), metres."""
    zeta = np.asarray(zeta, dtype=float)
    lam = lambdas(st, r)
    u = offsets(st, r)
    sg = 1.0 / np.sum(lam * zeta, axis=-1)
    terms = zeta[..., None] * st.xt - st.z[:, None] * u
    return sg[..., None] * np.sum(lam[..., None] * terms, axis=-2)


def com_of_forces(st: Stance3, f: ArrayLike) -> FloatArray:
    """CoM ``x~ = sum_i (f_i^z x~_i - x_i^z f~_i)`` (4c') for forces (..., 3, 3), shape (..., 2)."""
    f = np.asarray(f, dtype=float)
    return np.sum(f[..., 2:3] * st.xt - st.z[:, None] * f[..., :2], axis=-2)


def equilibrium_residual4(st: Stance3, f: ArrayLike) -> FloatArray:
    """Residual of the four CoM-free equations ``H f - (0, 0, 1, 0)``, shape (..., 4)."""
    f = np.asarray(f, dtype=float)
    tot = np.sum(f, axis=-2)
    yaw = np.sum(st.p[:, 0] * f[..., 1] - st.p[:, 1] * f[..., 0], axis=-1)
    return np.concatenate((tot, yaw[..., None]), axis=-1) - B4


def cone_residual(st: Stance3, f: ArrayLike) -> FloatArray:
    """Normalised cone violation ``(|f_t| - mu f_n) / |f|`` per force, shape (..., 3); <= 0 inside,
    0 on the boundary (0 for a zero force)."""
    f = np.asarray(f, dtype=float)
    fn = np.einsum("...ij,ij->...i", f, st.n)
    ft = np.linalg.norm(f - fn[..., None] * st.n, axis=-1)
    nrm = np.linalg.norm(f, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(nrm > 0, (ft - st.mu * fn) / np.where(nrm > 0, nrm, 1.0), 0.0)


def cone_rays(st: Stance3, phi: ArrayLike) -> FloatArray:
    """Boundary rays ``g_i(phi_i) = n_i + mu_i (cos phi_i s_i + sin phi_i t_i)``, phi (..., 3) ->
    (..., 3, 3)."""
    phi = np.asarray(phi, dtype=float)
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    return st.n + st.mu[:, None] * (c * st.s + s * st.t)


def _wrench4(p: FloatArray, g: FloatArray) -> FloatArray:
    """``(g, (x x g)^z)`` in R^4 for positions p (3,) or (..., 3) and vectors g (..., 3)."""
    yaw = p[..., 0] * g[..., 1] - p[..., 1] * g[..., 0]
    return np.concatenate((g, yaw[..., None]), axis=-1)


@dataclass(frozen=True)
class ChartPoints:
    """All-on-boundary equilibria from the angle chart (flattened over grid and sheets).

    Attributes:
        phi: (N, 3) angles of the three boundary rays (contact order, radians).
        t: (N, 3) ray magnitudes (``f_i = t_i g_i(phi_i)``), all ``>= 0`` in this set.
        forces: (N, 3, 3) weight-scaled forces.
        com: (N, 2) CoM positions ``Phi`` (metres).
        residual: (N,) max-abs residual of the four CoM-free equilibrium equations.
    """

    phi: FloatArray
    t: FloatArray
    forces: FloatArray
    com: FloatArray
    residual: FloatArray


def angle_chart(
    st: Stance3,
    phi_a: ArrayLike,
    phi_b: ArrayLike,
    solved: int = 2,
    residual_tol: float = 1e-9,
) -> ChartPoints:
    """All-on-boundary equilibria ``f_i = t_i g_i(phi_i)`` (docs/math.md §9, angle chart).

    For each pair ``(phi_a, phi_b)`` (broadcast together) of the two free contacts, the angle of
    contact ``solved`` is one of the two closed-form roots of ``det[c_a c_b c_c b] = 0``; then the
    magnitudes ``t`` solve ``sum t_i c_i = (0, 0, 1, 0)``. Only solutions with ``t >= 0`` and an
    equilibrium residual below ``residual_tol`` are returned.
    """
    if solved not in (0, 1, 2):
        raise ValueError(f"solved must be 0, 1 or 2, got {solved!r}")
    ia, ib = [i for i in range(3) if i != solved]
    pa, pb = np.broadcast_arrays(np.asarray(phi_a, dtype=float), np.asarray(phi_b, dtype=float))
    pa, pb = pa.reshape(-1), pb.reshape(-1)
    ga = st.n[ia] + st.mu[ia] * (np.cos(pa)[:, None] * st.s[ia] + np.sin(pa)[:, None] * st.t[ia])
    gb = st.n[ib] + st.mu[ib] * (np.cos(pb)[:, None] * st.s[ib] + np.sin(pb)[:, None] * st.t[ib])
    ca, cb = _wrench4(st.p[ia], ga), _wrench4(st.p[ib], gb)
    M = np.stack((ca, cb, np.broadcast_to(B4, ca.shape)), axis=-1)  # (N, 4, 3)
    omega = np.stack(
        [(-1.0) ** m * np.linalg.det(np.delete(M, m, axis=1)) for m in range(4)], axis=-1
    )
    k = solved
    c0 = _wrench4(st.p[k], st.n[k])
    cc = st.mu[k] * _wrench4(st.p[k], st.s[k])
    cs = st.mu[k] * _wrench4(st.p[k], st.t[k])
    a0, ac, asn = omega @ c0, omega @ cc, omega @ cs
    rho = np.hypot(ac, asn)
    with np.errstate(invalid="ignore", divide="ignore"):
        arg = -a0 / rho
    ok = np.abs(arg) <= 1.0
    base = np.arctan2(asn, ac)
    delta = np.arccos(np.clip(arg, -1.0, 1.0))
    out_phi, out_t, out_f, out_res = [], [], [], []
    for sign in (1.0, -1.0):
        pc = base + sign * delta
        gc = st.n[k] + st.mu[k] * (np.cos(pc)[:, None] * st.s[k] + np.sin(pc)[:, None] * st.t[k])
        C = np.stack((ca, cb, _wrench4(st.p[k], gc)), axis=-1)  # (N, 4, 3)
        CtC = np.einsum("nij,nik->njk", C, C)
        Ctb = np.einsum("nij,i->nj", C, B4)
        with np.errstate(invalid="ignore", divide="ignore"):
            # Tiny ridge: never singular; the residual test below rejects poor solutions.
            tt = np.linalg.solve(CtC + 1e-14 * np.eye(3), Ctb[..., None])[..., 0]
        res = np.max(np.abs(np.einsum("nij,nj->ni", C, tt) - B4), axis=-1)
        keep = ok & np.all(tt >= 0.0, axis=-1) & (res <= residual_tol)
        phi = np.empty((len(pa), 3))
        phi[:, ia], phi[:, ib], phi[:, k] = pa, pb, pc
        f = np.empty((len(pa), 3, 3))
        f[:, ia], f[:, ib], f[:, k] = tt[:, :1] * ga, tt[:, 1:2] * gb, tt[:, 2:] * gc
        t3 = np.empty((len(pa), 3))
        t3[:, ia], t3[:, ib], t3[:, k] = tt[:, 0], tt[:, 1], tt[:, 2]
        out_phi.append(phi[keep])
        out_t.append(t3[keep])
        out_f.append(f[keep])
        out_res.append(res[keep])
    phi = np.concatenate(out_phi)
    f = np.concatenate(out_f)
    return ChartPoints(
        phi=phi,
        t=np.concatenate(out_t),
        forces=f,
        com=com_of_forces(st, f),
        residual=np.concatenate(out_res),
    )
