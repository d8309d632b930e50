"""The paper's critical curves of a three-contact stance (Or & Rimon Prop. IV.1, docs/math.md §6).

A study tool (``critical_curves``), not the region computation (``critical.critical_region`` is
the fast certified method). Curves are sampled on a bounded window of the ``r`` plane around the
support triangle (``r`` at infinity, i.e. parallel horizontal forces, is not drawn), so they are
approximations for plotting and inspection; every returned image point is computed exactly from
its ``(r, zeta)`` and is a feasible all-on-boundary equilibrium.

Types (each ``CurvePiece.kind``):
    ``"3A"``: all three forces on their cone boundaries with ``r`` on the boundary of ``P`` (the
        wedge-edge lines through ``x~_k`` where the vertical is outside cone ``k``).
    ``"3B"``: folds ``det D Psi_b(r) = 0`` inside ``P`` (all three on the boundary).
    ``"2"``: type-2 points ``r*`` (two forces on their boundaries, the third free): the image is a
        straight segment through ``x~_i``.
    ``"1"``: two-contact segments ``S_ij`` (``f_k = 0``; ``r`` on the line ``lambda_k = 0``).
    ``"V"``: single contacts whose cone holds the vertical (``x~_i``).

Units: metres; world frame z up.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from stability.contact import Contact, FloatArray, as_contacts
from stability.critical.assumptions import supports_validated
from stability.critical.parametrization import (
    J2,
    Mask,
    Stance3,
    check_chart,
    forces,
    in_P,
    lambdas,
    offsets,
    phi_map,
    zeta_star,
)
from stability.errors import InputError
from stability.two_contact import two_contact_segment


@dataclass(frozen=True)
class CurvePiece:
    """One sampled critical curve: ``r`` points (n, 2), their images ``x`` (n, 2), the type
    (``"3A"``, ``"3B"``, ``"2"``, ``"1"``, ``"V"``) and a label (branch signs or contacts)."""

    kind: str
    r: FloatArray
    x: FloatArray
    label: str = ""


@dataclass(frozen=True)
class CriticalCurves:
    """All critical curves of a stance. ``pieces`` holds every piece; ``window`` is the sampled
    ``r``-plane box ``(xmin, xmax, ymin, ymax)``; ``P_grid`` = (X, Y, mask of P+ | P-) for plots."""

    pieces: list[CurvePiece]
    window: tuple[float, float, float, float]
    P_grid: tuple[FloatArray, FloatArray, Mask] = field(repr=False)

    def of_kind(self, kind: str) -> list[CurvePiece]:
        """Pieces of one type."""
        return [p for p in self.pieces if p.kind == kind]

    def image_points(self) -> FloatArray:
        """All image points (m, 2) of every piece (their convex hull approximates the region)."""
        pts = [p.x for p in self.pieces if len(p.x)]
        return np.concatenate(pts) if pts else np.zeros((0, 2))


_BRANCHES = list(itertools.product((0, 1), repeat=3))


def _valid(st: Stance3, r: FloatArray, zeta: FloatArray) -> Mask:
    """Mask of (r, zeta) whose forces are all in their cones with ``f . n >= 0``."""
    with np.errstate(all="ignore"):
        f = forces(st, r, zeta)
        fn = np.einsum("...ij,ij->...i", f, st.n)
        ok = np.all(np.isfinite(f), axis=(-1, -2)) & np.all(fn >= -1e-12, axis=-1)
        ft = np.linalg.norm(f - fn[..., None] * st.n, axis=-1)
        ok &= np.all(ft <= st.mu * fn + 1e-9 * (1 + np.linalg.norm(f, axis=-1)), axis=-1)
    # r = x~_k is the chart's blow-up point (docs/math.md §5, singularity b): 0/0 there.
    scale = 1.0 + float(np.max(np.abs(st.xt)))
    near = np.min(np.linalg.norm(r[..., None, :] - st.xt, axis=-1), axis=-1) <= 1e-9 * scale
    return ok & ~near


def _zeta_branch(zs: FloatArray, b: tuple[int, ...]) -> FloatArray:
    return np.stack([zs[..., i, b[i]] for i in range(3)], axis=-1)


def _wedge_edges(st: Stance3, k: int) -> list[FloatArray]:
    """Unit horizontal directions ``w`` with ``w^T B~_k w = 0`` (wedge edges of cone k), or []
    when the vertical is inside the cone (no wedge)."""
    if st.eBe[k] < 0:
        return []
    Bt = st.Bt[k]
    # w = (cos t, sin t): Bt00 c^2 + 2 Bt01 c s + Bt11 s^2 = 0 -> quadratic in tan t (or c = 0).
    a, b, c = Bt[1, 1], 2 * Bt[0, 1], Bt[0, 0]
    out = []
    if abs(a) < 1e-15:
        out.append(np.array([0.0, 1.0]))
        roots = [-c / b] if abs(b) > 1e-15 else []
    else:
        disc = b * b - 4 * a * c
        roots = [] if disc < 0 else [(-b + sg * np.sqrt(disc)) / (2 * a) for sg in (1, -1)]
    for t in roots:
        w = np.array([1.0, t]) / np.hypot(1.0, t)
        out.append(w)
    return out


def critical_curves(contacts: Sequence[Contact], resolution: int = 121) -> CriticalCurves:
    """Sample the critical curves of three upward, non-collinear contacts.

    Args:
        contacts: three contacts (``critical.supports`` must hold; validated here, once).
        resolution: grid points per axis of the ``r``-plane window for the fold (3B) and type-2
            searches.

    Returns:
        ``CriticalCurves`` with pieces of types 3A, 3B, 2, 1 and V.
    """
    cs = as_contacts(contacts)
    if not supports_validated(cs):
        raise InputError("critical_curves needs three upward, non-collinear contacts")
    st = Stance3.from_validated(cs)
    check_chart(st, cs)
    xt = st.xt
    lo, hi = xt.min(0), xt.max(0)
    span = float(np.max(hi - lo))
    win = (lo[0] - span, hi[0] + span, lo[1] - span, hi[1] + span)
    pieces: list[CurvePiece] = []

    # --- type V and type 1 (closed form)
    for i, c in enumerate(cs):
        if c.holds_vertical:
            pieces.append(CurvePiece("V", xt[i : i + 1].copy(), xt[i : i + 1].copy(), f"V{i}"))
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        seg = two_contact_segment(cs[i], cs[j])
        if seg is None:
            continue
        h = (xt[j] - xt[i]) / np.linalg.norm(xt[j] - xt[i])
        rline = xt[i] + np.outer(np.linspace(-span, np.linalg.norm(xt[j] - xt[i]) + span, 2), h)
        pieces.append(CurvePiece("1", rline, seg.endpoints.copy(), f"S{i}{j} (f{k}=0)"))

    # --- type 3A: r on wedge-edge lines through x~_k (D_k = 0, double root)
    alpha = np.linspace(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, 800)
    s = span * np.tan(alpha)
    s = s[np.abs(s) > 1e-6 * span]  # r = x~_k is the chart's blow-up point (docs/math.md §5b)
    for k in range(3):
        for w in _wedge_edges(st, k):
            r = xt[k] + s[:, None] * w
            zs = zeta_star(st, r)
            zs[:, k, :] = np.einsum("nk,k->n", offsets(st, r)[:, k], st.bt[k])[:, None]
            for b in _BRANCHES:
                if b[k] == 1:
                    continue  # double root: both branches coincide
                zeta = _zeta_branch(zs, b)
                ok = _valid(st, r, zeta)
                if np.sum(ok) < 2:
                    continue
                x = phi_map(st, r[ok], zeta[ok])
                pieces.append(CurvePiece("3A", r[ok], x, f"k={k} b={b}"))

    # --- grid for 3B folds and type-2 points
    gx = np.linspace(win[0], win[1], resolution)
    gy = np.linspace(win[2], win[3], resolution)
    X, Y = np.meshgrid(gx, gy)
    R = np.stack((X, Y), axis=-1)
    plus, minus = in_P(st, R)
    Pmask = plus | minus
    h = 1e-6 * span
    zs0 = zeta_star(st, R)
    for b in _BRANCHES:
        zeta = _zeta_branch(zs0, b)
        ok = _valid(st, R, zeta) & Pmask
        if np.sum(ok) < 4:
            continue
        det = np.full(X.shape, np.nan)
        with np.errstate(all="ignore"):
            cols = []
            for e in (np.array([h, 0.0]), np.array([0.0, h])):
                zp = _zeta_branch(zeta_star(st, R + e), b)
                zm = _zeta_branch(zeta_star(st, R - e), b)
                cols.append((phi_map(st, R + e, zp) - phi_map(st, R - e, zm)) / (2 * h))
            dval = cols[0][..., 0] * cols[1][..., 1] - cols[0][..., 1] * cols[1][..., 0]
        det[ok] = dval[ok]
        lines = _zero_contours(gx, gy, det)
        for line in lines:
            zl = _zeta_branch(zeta_star(st, line), b)
            okl = _valid(st, line, zl)
            if np.sum(okl) < 2:
                continue
            pieces.append(CurvePiece("3B", line[okl], phi_map(st, line[okl], zl[okl]), f"b={b}"))

    # --- type 2: f_i free, f_j, f_k on their boundaries; Dp^T J (p - x~_i) = 0
    for i in range(3):
        pieces += _type2(st, i, R, Pmask, h)
    return CriticalCurves(pieces, win, (X, Y, Pmask))


def _zero_contours(gx: FloatArray, gy: FloatArray, Z: FloatArray) -> list[FloatArray]:
    import contourpy

    if not np.any(np.isfinite(Z)):
        return []
    Zm = np.ma.masked_invalid(Z)
    gen = contourpy.contour_generator(gx, gy, Zm)
    return [np.asarray(ln, dtype=float) for ln in gen.lines(0.0) if len(ln) >= 2]


def _p_of(st: Stance3, r: FloatArray, i: int, bj: int, bk: int) -> tuple[FloatArray, FloatArray]:
    """``p(r) = Phi(r, zeta_i = 0, zeta*_j, zeta*_k)`` and the zeta used."""
    zs = zeta_star(st, r)
    j, k = (i + 1) % 3, (i + 2) % 3
    zeta = np.zeros((*r.shape[:-1], 3))
    zeta[..., j] = zs[..., j, bj]
    zeta[..., k] = zs[..., k, bk]
    return phi_map(st, r, zeta), zeta


def _type2(st: Stance3, i: int, R: FloatArray, Pmask: Mask, h: float) -> list[CurvePiece]:
    out: list[CurvePiece] = []
    xi = st.xt[i]
    J = J2

    def F(r: FloatArray, bj: int, bk: int) -> FloatArray:
        with np.errstate(all="ignore"):
            p, _ = _p_of(st, r, i, bj, bk)
            dpx = (
                _p_of(st, r + np.array([h, 0.0]), i, bj, bk)[0]
                - _p_of(st, r - [h, 0], i, bj, bk)[0]
            ) / (2 * h)
            dpy = (
                _p_of(st, r + np.array([0.0, h]), i, bj, bk)[0]
                - _p_of(st, r - [0, h], i, bj, bk)[0]
            ) / (2 * h)
            t = (p - xi) @ J.T
            return np.stack((np.sum(dpx * t, -1), np.sum(dpy * t, -1)), axis=-1)

    found: list[FloatArray] = []
    for bj, bk in itertools.product((0, 1), repeat=2):
        Fg = F(R, bj, bk)
        Fg[~Pmask] = np.nan
        # cells where both components change sign
        s0, s1 = np.sign(Fg[..., 0]), np.sign(Fg[..., 1])
        a, b = slice(None, -1), slice(1, None)
        ch0 = (s0[a, a] != s0[b, b]) | (s0[a, a] != s0[a, b]) | (s0[a, a] != s0[b, a])
        ch1 = (s1[a, a] != s1[b, b]) | (s1[a, a] != s1[a, b]) | (s1[a, a] != s1[b, a])
        fin = np.isfinite(Fg[a, a, 0]) & np.isfinite(Fg[b, b, 0])
        cand = np.argwhere(ch0 & ch1 & fin)
        if len(cand) == 0:
            continue
        # Newton on F(r) = 0 from every candidate cell at once (finite-difference Jacobian).
        r = R[cand[:, 0], cand[:, 1]].copy()
        ex, ey = np.array([h, 0.0]), np.array([0.0, h])
        for _ in range(15):
            f0 = F(r, bj, bk)
            Jm = np.stack(((F(r + ex, bj, bk) - f0) / h, (F(r + ey, bj, bk) - f0) / h), axis=-1)
            det = Jm[:, 0, 0] * Jm[:, 1, 1] - Jm[:, 0, 1] * Jm[:, 1, 0]
            with np.errstate(all="ignore"):
                dr = (
                    -np.stack(
                        (
                            Jm[:, 1, 1] * f0[:, 0] - Jm[:, 0, 1] * f0[:, 1],
                            -Jm[:, 1, 0] * f0[:, 0] + Jm[:, 0, 0] * f0[:, 1],
                        ),
                        axis=-1,
                    )
                    / det[:, None]
                )
            dr[~np.all(np.isfinite(dr), axis=1)] = 0.0
            r = r + dr
        res = np.linalg.norm(F(r, bj, bk), axis=1)
        for rk, rs in zip(r, res, strict=True):
            if not (np.all(np.isfinite(rk)) and rs <= 1e-6):
                continue
            if any(np.linalg.norm(rk - q) < 1e-6 for q in found):
                continue
            seg = _type2_segment(st, i, rk, bj, bk)
            if seg is None:
                continue
            found.append(rk)
            out.append(CurvePiece("2", rk[None], seg, f"i={i} b=({bj},{bk})"))
    return out


def _type2_segment(st: Stance3, i: int, r: FloatArray, bj: int, bk: int) -> FloatArray | None:
    """Image segment ``{x~_i + w (p(r*) - x~_i)}`` over the feasible ``w`` (sampled)."""
    p, zeta = _p_of(st, r[None], i, bj, bk)
    lam = lambdas(st, r[None])[0]
    u = offsets(st, r[None])[0]
    j, k = (i + 1) % 3, (i + 2) % 3
    c = lam[j] * zeta[0, j] + lam[k] * zeta[0, k]
    if not np.isfinite(c) or abs(c) < 1e-15:
        return None
    w = np.linspace(0.0, 1.0, 2001)
    f = np.zeros((len(w), 3, 3))
    f[:, i, :2] = (w / c)[:, None] * lam[i] * u[i]
    f[:, i, 2] = 1.0 - w
    for m in (j, k):
        f[:, m, :2] = (w / c)[:, None] * lam[m] * u[m]
        f[:, m, 2] = (w / c) * lam[m] * zeta[0, m]
    fn = np.einsum("nij,ij->ni", f, st.n)
    ft = np.linalg.norm(f - fn[..., None] * st.n, axis=-1)
    ok = np.all(fn >= -1e-12, axis=1) & np.all(ft <= st.mu * fn + 1e-9, axis=1)
    if not np.any(ok):
        return None
    ws = w[ok]
    ends = np.array([ws.min(), ws.max()])
    return st.xt[i] + ends[:, None] * (p[0] - st.xt[i])


__all__ = ["CriticalCurves", "CurvePiece", "critical_curves"]
