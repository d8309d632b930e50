"""The exact feasible CoM region of k >= 1 contacts with true second-order Coulomb cones
(docs/math.md §9 and §11, method E-SOCP), as a certified inner/outer pair of polygons.

Support function. For a unit direction ``d`` (2,),

    h(d) = max d . L f   s.t.   H f = b,   f_i in C_i,

where ``H f = b`` are the four CoM-free equilibrium equations and ``x~ = L f`` is the CoM map
(equilibrium.py). Its conic dual has only four variables ``lambda`` (R^4):

    h(d) = min lambda_3   s.t.   g_i = H_i^T lambda - L_i^T d  in  C_i^*  (the dual cone),

and weak duality makes ``lambda_3`` of *any* dual-feasible ``lambda`` an upper bound on h(d).

Oracles (all certified, selected by the module constant ``ORACLE``):

* ``"auto"`` (default): with force limits the compiled dual barrier below, else clarabel.
* ``"compiled"``: the whole projection in one numba call (``stability/_numba/socp_kernels.py``,
  docs/math.md §15.1): a log-barrier Newton method per direction on the dual with the limit
  multipliers, the same certification rules as below; clarabel answers whatever it does not
  certify (``region.notes`` says which oracle answered when the stance has limits).

* ``"clarabel"`` (default): one clarabel SOCP per direction, the problem built once per stance
  and only the objective updated. Clarabel's equality multipliers are a dual point; pushing it
  into every dual cone along a strictly feasible dual direction (``e_3`` for upward contacts)
  makes its ``lambda_3`` a certified bound whatever the solver's accuracy.
* ``"barrier"``: a small log-barrier path-following method on that dual, vectorised in numpy
  over all directions of a refinement round at once (no solver call per direction). Its
  iterates are strictly dual feasible, so each bound ``lambda_3`` is certified, and at a centred
  iterate the barrier gradient gives primal forces ``f_i = -M_i^T grad(phi_i) / t`` strictly
  inside the cones with ``H f = b`` up to the centring residual. In the same benchmark run it is
  1.1-1.8x slower than the clarabel oracle (benchmarks/bench_exact.py).

Every primal point has its equation residual removed by a minimum-norm correction and, when
that correction leaves a cone, is mixed with the max-margin equilibrium, so every inner point is
an actual equilibrium (cone membership checked, residual at rounding level). The inner and outer
polygons come from projection.py, and ``region.tolerance = Hausdorff(inner, outer)`` bounds the
distance of any feasible CoM from the returned polygon.

Force limits (``Contact.force_limits``, weight-scaled here: the dispatcher scales them) add the
linear rows ``A f <= b`` to the primal and multipliers ``nu >= 0`` to the dual (docs/math.md
§15): the bound becomes ``lambda_3 + nu . b``, certified the same way (compiled and clarabel
oracles; the numpy barrier knows the cones only).

Emptiness and the strictly interior equilibrium used for mixing come from one clarabel SOCP (the
max-margin force problem of ``feasibility/max_margin.py``). Geometry is normalised (centroid,
size) internally.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stability.contact import Contact, FloatArray, check_not_collinear, contact_arrays
from stability.equilibrium import EQUILIBRIUM_RHS, com_matrix, equilibrium_matrix
from stability.errors import InputError
from stability.feasibility.max_margin import max_margin_equilibrium
from stability.feasibility.solver import settings as clarabel_settings
from stability.feasibility.solver import solved
from stability.force_limits import limit_rows
from stability.io import real
from stability.projection import project
from stability.region import FeasibleRegion, empty_region

METHOD = "exact-socp"
#: Equilibria whose best cone margin (weight-scaled force units) is below this are "empty":
#: such a region has no interior in force space and is physically unusable.
EMPTY_MARGIN = 1e-9

_J = np.array([1.0, -1.0, -1.0])
#: clarabel's default gap and feasibility tolerance (the oracle's bounds are certified anyway).
_ORACLE_TOLERANCE = 1e-8
#: Support oracle: ``"auto"`` (the compiled dual barrier for stances with force limits when
#: the kernels are loaded, else clarabel), ``"compiled"`` (the compiled one for every stance it
#: takes), ``"clarabel"`` (one SOCP per direction) or ``"barrier"`` (batched numpy log-barrier,
#: cones only).
ORACLE = "auto"
#: ``region.notes`` of a region with force limits: which oracle answered.
COMPILED_NOTE = "oracle: compiled dual barrier"
CLARABEL_NOTE = "oracle: clarabel"
FALLBACK_NOTE = "oracle: clarabel (the compiled dual barrier did not certify the tolerance)"
#: The compiled oracle takes stances with at most this many limit rows (dense Newton systems
#: of 4 + rows unknowns); more rows go to clarabel.
COMPILED_MAX_ROWS = 64
#: Compiled barrier: final duality gap ``(2k + r) / t`` as a fraction of the tolerance, the
#: factor between two path values of ``t``, and ``t_final / t`` of the warm-start iterate.
COMPILED_GAP = 0.1
COMPILED_FACTOR = 100.0
COMPILED_WARM = 100.0
#: Directions of the first round.
COMPILED_INITIAL = 16
#: Squared Newton decrements that end a centring: on the path, and at ``t_final``.
COMPILED_CENTRING = (0.5, 1e-10)


@dataclass(frozen=True)
class _Stance:
    """Normalised geometry: positions ``(p - centre) / scale``; forces are unchanged."""

    contacts: tuple[Contact, ...]
    centre: FloatArray  # (3,) metres
    scale: float  # metres
    H: FloatArray  # (4, 3k)
    L: FloatArray  # (2, 3k)
    M: FloatArray  # (k, 3, 3) rows n, mu s, mu t; C_i^* = {g : M_i g in SOC}, C_i = M_i^T SOC
    K: FloatArray  # (k, 3, 4)  M_i H_i^T
    KJK: FloatArray  # (k, 4, 4)  K_i^T J K_i
    R: FloatArray  # (k, 3, 2)  M_i L_i^T
    H_pinv: FloatArray  # (3k, 4)
    mu: FloatArray  # (k,)
    lim_A: FloatArray  # (r, 3k) force limits lim_A f <= lim_b (weight-scaled), r >= 0
    lim_b: FloatArray  # (r,)
    lim_R: FloatArray  # (k, 3, r)  M_i lim_A_i^T: a limit multiplier's share of g_i


def _stance(contacts: Sequence[Contact]) -> _Stance:
    p, _, mu = contact_arrays(contacts)
    k = len(p)
    centre = p.mean(axis=0)
    scale = float(np.max(np.linalg.norm(p - centre, axis=1))) if k > 1 else 1.0
    if not scale > 0:
        scale = 1.0
    pn = (p - centre) / scale
    H = equilibrium_matrix(pn)
    L = com_matrix(pn)
    M = np.zeros((k, 3, 3))
    for i, c in enumerate(contacts):
        s, t = c.tangents()
        M[i] = np.vstack((c.normal, c.mu * s, c.mu * t))
    Hb = H.reshape(4, k, 3).transpose(1, 2, 0)  # (k, 3, 4) = H_i^T
    Lb = L.reshape(2, k, 3).transpose(1, 2, 0)  # (k, 3, 2) = L_i^T
    K = np.einsum("kab,kbj->kaj", M, Hb)
    R = np.einsum("kab,kbj->kaj", M, Lb)
    KJK = np.einsum("kai,a,kaj->kij", K, _J, K)
    H_pinv = np.asarray(np.linalg.pinv(H), dtype=float)
    lim_A, lim_b = limit_rows(contacts)
    lim_R = np.einsum("kab,kbr->kar", M, lim_A.T.reshape(k, 3, len(lim_b)))
    return _Stance(
        tuple(contacts), centre, scale, H, L, M, K, KJK, R, H_pinv, mu, lim_A, lim_b, lim_R
    )


def _soc_entry(a: FloatArray, r: FloatArray) -> FloatArray:
    """Smallest-ish ``alpha`` with ``alpha a - r`` in the closed SOC, for ``a`` strictly inside.

    ``a``, ``r`` (..., 3). Returns an ``alpha`` (...) such that every larger value is feasible.
    """
    a0, av = a[..., 0], a[..., 1:]
    r0, rv = r[..., 0], r[..., 1:]
    A = a0 * a0 - np.einsum("...i,...i->...", av, av)
    B = a0 * r0 - np.einsum("...i,...i->...", av, rv)
    C = r0 * r0 - np.einsum("...i,...i->...", rv, rv)
    disc = B * B - A * C
    root = np.where(disc >= 0, (B + np.sqrt(np.maximum(disc, 0.0))) / A, -np.inf)
    return np.maximum(root, r0 / a0)


class BarrierOracle:
    """Batched certified support oracle of the exact region, in normalised coordinates."""

    def __init__(self, st: _Stance, direction: FloatArray, f_interior: FloatArray | None) -> None:
        self.st = st
        self.direction = direction  # (4,) strictly feasible dual recession direction
        self.f_interior = f_interior  # (3k,) strictly interior equilibrium, or None
        self.t_start = 1.0
        self.t_final = 1.0
        self.t_factor = 100.0
        self.centre_tol = 1.0
        self.solves = 0
        self.newton_steps = 0

    def __call__(self, D: FloatArray) -> tuple[FloatArray, FloatArray]:
        st = self.st
        m = len(D)
        k = len(st.mu)
        r = np.einsum("kab,mb->mka", st.R, D)  # (m, k, 3)
        a = st.K @ self.direction  # (k, 3)
        alpha = np.max(_soc_entry(a[None, :, :], r), axis=1)  # (m,)
        alpha = alpha + 1.0 + 0.1 * np.abs(alpha)
        lam = alpha[:, None] * self.direction[None, :]
        t = self.t_start
        while True:
            last = t >= self.t_final
            lam, w, den = self._centre(lam, r, t, 1e-4 if last else self.centre_tol)
            if last:
                break
            t = min(t * self.t_factor, self.t_final)
        self.solves += m
        # Primal forces from the barrier gradient: strictly inside the cones.
        y = (2.0 / t) * (w * _J) / den[..., None]  # (m, k, 3) in SOC
        f = np.einsum("kab,mka->mkb", st.M, y).reshape(m, 3 * k)
        res = EQUILIBRIUM_RHS[None, :] - f @ st.H.T
        f = f + res @ st.H_pinv.T
        f = self._into_cones(f)
        pts = f @ st.L.T
        bounds = lam[:, 2].copy()
        return pts, bounds

    def _centre(
        self, lam: FloatArray, r: FloatArray, t: float, tol: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Damped Newton on ``t lambda_3 + sum_i -log(w_i^T J w_i)``, all directions at once,
        until every Newton decrement is below ``tol``."""
        st = self.st
        k = len(st.mu)
        m = len(lam)
        Kf = st.K.reshape(3 * k, 4)
        rf = r.reshape(m, 3 * k)
        e3t = np.array([0.0, 0.0, t, 0.0])
        for _ in range(60):
            w = (lam @ Kf.T - rf).reshape(m, k, 3)
            den = w[..., 0] ** 2 - w[..., 1] ** 2 - w[..., 2] ** 2
            Jw = w * _J
            inv = 1.0 / den
            grad = e3t - 2.0 * (Jw * inv[..., None]).reshape(m, 3 * k) @ Kf
            # Hessian of -log(w^T J w): 2/den (-J + 2 Jw Jw^T / den), pulled back through K.
            KJw = np.einsum("mka,kaj->mkj", Jw, st.K) * (2.0 * inv)[..., None]  # (m, k, 4)
            hess = (-2.0 * inv) @ st.KJK.reshape(k, 16)
            hess = hess.reshape(m, 4, 4) + np.matmul(KJw.transpose(0, 2, 1), KJw)
            step = -np.linalg.solve(hess, grad[..., None])[..., 0]
            dec = np.sqrt(np.maximum(-np.einsum("mi,mi->m", grad, step), 0.0))
            self.newton_steps += 1
            if np.all(dec < tol):
                break
            damp = np.where(dec > 0.25, 1.0 / (1.0 + dec), 1.0)
            lam = lam + damp[:, None] * step
        w = (lam @ Kf.T - rf).reshape(m, k, 3)
        den = w[..., 0] ** 2 - w[..., 1] ** 2 - w[..., 2] ** 2
        # Damped Newton on a self-concordant barrier never leaves the domain; check anyway so a
        # bound is never reported from an infeasible dual point.
        bad = ~np.all((den > 0) & (w[..., 0] > 0), axis=1)
        if np.any(bad):
            lam = lam.copy()
            lam[bad, 2] = np.inf
        return lam, w, den

    def _into_cones(self, f: FloatArray) -> FloatArray:
        """Mix each force vector with the interior equilibrium where it leaves a cone; rows that
        cannot be repaired become NaN (the projection skips them)."""
        marg = self._margins(f)  # (m, k + r)
        bad = np.any(marg < 0.0, axis=1)
        if not np.any(bad):
            return f
        f = f.copy()
        if self.f_interior is None:
            f[bad] = np.nan
            return f
        fc = self.f_interior
        mc = self._margins(fc[None, :])[0]
        mb = marg[bad]
        gap = np.maximum(mc[None, :] - mb, 1e-300)  # > 0 where mb < 0 (mc > 0)
        theta = np.max(np.where(mb < 0, -mb / gap, 0.0), axis=1)
        theta = np.minimum(1.0, theta * (1.0 + 1e-6) + 1e-15)
        f[bad] = (1.0 - theta[:, None]) * f[bad] + theta[:, None] * fc[None, :]
        still = np.any(self._margins(f[bad]) < 0.0, axis=1)
        if np.any(still):
            idx = np.flatnonzero(bad)[still]
            f[idx] = np.nan
        return f

    def _margins(self, f: FloatArray) -> FloatArray:
        """Cone margins (m, k) and, with force limits, the slacks ``lim_b - lim_A f`` (m, r),
        side by side: every entry >= 0 iff the forces are admissible (both concave in f)."""
        st = self.st
        marg = cone_margins(st.M, st.mu, f)
        if len(st.lim_b) == 0:
            return marg
        return np.hstack((marg, st.lim_b[None, :] - f @ st.lim_A.T))


class ClarabelOracle(BarrierOracle):
    """The same certified oracle with one clarabel SOCP per direction (problem built once per
    stance, only the objective updated). Clarabel's equality multipliers are a dual point; it
    is pushed into the dual cones along the recession direction, which makes its third entry a
    certified upper bound. Primal forces are corrected and mixed as in the barrier oracle."""

    def __init__(self, st: _Stance, direction: FloatArray, f_interior: FloatArray | None) -> None:
        super().__init__(st, direction, f_interior)
        import clarabel
        import scipy.sparse as sp

        k = len(st.mu)
        nl = len(st.lim_b)
        rows = [st.H, st.lim_A]
        for i, c in enumerate(st.contacts):
            s_, t_ = c.tangents()
            blk = np.zeros((3, 3 * k))
            blk[:, 3 * i : 3 * i + 3] = -np.vstack((c.mu * c.normal, s_, t_))
            rows.append(blk)
        A = sp.csc_matrix(np.vstack(rows))
        b = np.concatenate((EQUILIBRIUM_RHS, st.lim_b, np.zeros(3 * k)))
        cones = [clarabel.ZeroConeT(4)]
        if nl:
            cones.append(clarabel.NonnegativeConeT(nl))
        cones += [clarabel.SecondOrderConeT(3)] * k
        P = sp.csc_matrix((3 * k, 3 * k))
        self._solver = clarabel.DefaultSolver(
            P, np.zeros(3 * k), A, b, cones, clarabel_settings(_ORACLE_TOLERANCE)
        )

    def __call__(self, D: FloatArray) -> tuple[FloatArray, FloatArray]:
        st = self.st
        m = len(D)
        k = len(st.mu)
        nl = len(st.lim_b)
        f = np.full((m, 3 * k), np.nan)
        lam = np.zeros((m, 4))
        nu = np.zeros((m, nl))
        good = np.zeros(m, dtype=bool)
        for j, d in enumerate(D):
            self._solver.update(q=-(st.L.T @ d))
            sol = self._solver.solve()
            if str(sol.status) in ("Solved", "AlmostSolved"):
                f[j] = sol.x
                z = np.asarray(sol.z)
                lam[j] = z[:4]
                nu[j] = z[4 : 4 + nl]
                good[j] = True
        self.solves += m
        # Certified bounds: push each dual point into every dual cone along `direction`. With
        # force limits the dual point is (lambda, nu >= 0), g_i = H_i^T lambda + A_i^T nu -
        # L_i^T d, and the bound lambda_3 + nu . b (docs/math.md §15).
        r = np.einsum("kab,mb->mka", st.R, D)
        if nl:
            nu = np.maximum(nu, 0.0)
            r = r - np.einsum("kar,mr->mka", st.lim_R, nu)
        a = st.K @ self.direction
        rr = r - np.einsum("kaj,mj->mka", st.K, lam)
        alpha = np.maximum(np.max(_soc_entry(a[None, :, :], rr), axis=1), 0.0)
        lam = lam + (alpha * (1.0 + 1e-12) + 1e-13)[:, None] * self.direction[None, :]
        w = np.einsum("kaj,mj->mka", st.K, lam) - r
        feasible = np.all((w[..., 0] ** 2 >= w[..., 1] ** 2 + w[..., 2] ** 2) & (w[..., 0] >= 0), 1)
        value = lam[:, 2] + (nu @ st.lim_b if nl else 0.0)
        bounds = np.where(good & feasible, value, np.inf)
        res = EQUILIBRIUM_RHS[None, :] - np.nan_to_num(f) @ st.H.T
        f = f + res @ st.H_pinv.T
        f[~good] = np.nan
        f = self._into_cones(np.nan_to_num(f))
        f[~good] = np.nan
        pts = f @ st.L.T
        return pts, bounds


def cone_margins(M: FloatArray, mu: FloatArray, f: FloatArray) -> FloatArray:
    """Euclidean distance of each force to its cone boundary, ``(mu n.f - |f_t|) / sqrt(1+mu^2)``,
    shape (m, k); >= 0 iff the force lies in its cone. ``f`` (m, 3k), ``M`` as in ``_Stance``."""
    k = len(M)
    y = np.einsum("kab,mkb->mka", M, f.reshape(len(f), k, 3))
    ft = np.sqrt(y[..., 1] ** 2 + y[..., 2] ** 2) / mu
    return (mu * y[..., 0] - ft) / np.sqrt(1.0 + mu**2)


def socp_region(contacts: Sequence[Contact], tolerance: float = 1e-4) -> FeasibleRegion:
    """Certified exact region (true Coulomb cones) of ``k >= 1`` contacts.

    Args:
        contacts: validated contacts; for ``k >= 3`` their horizontal projections must not be
            collinear (``InputError`` otherwise).
        tolerance: metres, > 0: the returned polygon lies inside the true region and no point of
            the true region is farther than ``region.tolerance <= tolerance`` from it.

    Returns:
        ``FeasibleRegion`` with ``method="exact-socp"``, ``outer_vertices`` the certified outer
        polygon. ``k = 1``: a point or empty; ``k = 2``: a segment, a point or empty.

    Raises:
        InputError: collinear contacts (k >= 3), or a region that is unbounded (possible only when
            a contact's cone reaches below the horizontal; the message names those contacts).
    """
    import clarabel  # noqa: F401  (loaded before the clock starts: `seconds` is compute time)
    import scipy.sparse
    import scipy.spatial  # noqa: F401

    t0 = time.perf_counter()
    cs = list(contacts)
    if not cs:
        raise InputError("contacts: need at least one contact, got none")
    tol = real(tolerance, "tolerance", positive=True)
    k = len(cs)
    if k == 1:
        c = cs[0]
        fl = c.force_limits
        if c.holds_vertical and (fl is None or fl.holds([0.0, 0.0, 1.0])):
            v = c.position[:2].reshape(1, 2)
            return FeasibleRegion(v, METHOD, 0.0, time.perf_counter() - t0, outer_vertices=v)
        return empty_region(METHOD, 0.0, time.perf_counter() - t0)
    if k >= 3:
        check_not_collinear(cs, "exact method")
    live = _live_contacts(cs)
    if live is None:
        return empty_region(METHOD, 0.0, time.perf_counter() - t0)
    cs, f_int = live
    if len(cs) == 1:
        v = cs[0].position[:2].reshape(1, 2)
        return FeasibleRegion(v, METHOD, 0.0, time.perf_counter() - t0, outer_vertices=v)
    st = _stance(cs)
    direction = _dual_direction(st)
    tol_n = tol / st.scale
    xy_c, ell = st.centre[:2], st.scale
    line = _line_direction(cs)
    notes = ""
    if line is None and f_int is not None and _wants_compiled(st, f_int):
        got = compiled_region(st, direction, f_int, tol_n)
        if got is not None:
            return _unscaled(*got, xy_c, ell, t0, COMPILED_NOTE)
        notes = FALLBACK_NOTE
    elif len(st.lim_b):
        notes = CLARABEL_NOTE
    # the barrier oracle knows the cones only: force limits always use clarabel
    barrier = ORACLE == "barrier" and len(st.lim_b) == 0
    oracle = (BarrierOracle if barrier else ClarabelOracle)(st, direction, f_int)
    # Barrier gap 2k/t well below the tolerance, so the polygons meet it with few directions.
    oracle.t_final = 16.0 * 2.0 * len(cs) / tol_n
    if line is not None:
        inner, outer, gap = _segment(oracle, line)
    else:
        proj = project(oracle, tol_n, initial=16)
        inner, outer, gap = proj.inner, proj.outer, proj.gap
    return _unscaled(inner, outer, gap, xy_c, ell, t0, notes)


def _unscaled(
    inner: FloatArray,
    outer: FloatArray,
    gap: float,
    xy_c: FloatArray,
    ell: float,
    t0: float,
    notes: str,
) -> FeasibleRegion:
    """The region in world units from the normalised polygons (centre ``xy_c``, size ``ell``,
    m) and gap; ``t0`` the ``perf_counter`` start."""
    return FeasibleRegion(
        xy_c + ell * inner,
        METHOD,
        float(gap * ell),
        time.perf_counter() - t0,
        outer_vertices=xy_c + ell * outer,
        notes=notes,
    )


def _wants_compiled(st: _Stance, f_int: FloatArray | None) -> bool:
    if f_int is None or ORACLE not in ("auto", "compiled"):
        return False
    if ORACLE == "auto" and len(st.lim_b) == 0:
        return False
    return len(st.lim_b) <= COMPILED_MAX_ROWS


def compiled_region(
    st: _Stance, direction: FloatArray, f_int: FloatArray, tol_n: float
) -> tuple[FloatArray, FloatArray, float] | None:
    """Inner polygon, outer polygon and certified gap (normalised coordinates) from the compiled
    dual-barrier kernel (``stability/_numba/socp_kernels.py``), or None when the kernels are not
    loaded or did not certify ``tol_n`` (the caller then runs the clarabel oracle)."""
    from stability._numba import loader

    kern = loader.socp_kernels()
    if kern is None:
        return None
    k = len(st.mu)
    nl = len(st.lim_b)
    KF = np.concatenate((st.K, st.lim_R), axis=2)  # (k, 3, 4 + r)
    owner = np.argmax(np.abs(st.lim_A).reshape(nl, k, 3).sum(axis=2), axis=1) if nl else []
    per = [4 + np.flatnonzero(np.asarray(owner) == i) for i in range(k)]
    ncol = np.array([4 + len(p) for p in per], dtype=np.int64)
    cols = np.zeros((k, int(ncol.max())), dtype=np.int64)
    for i, p in enumerate(per):
        cols[i, : ncol[i]] = np.concatenate((np.arange(4), p))
    c = np.concatenate((EQUILIBRIUM_RHS, st.lim_b))
    # the interior equilibrium made exact to rounding, and its margins (cones, then rows)
    f0 = f_int + st.H_pinv @ (EQUILIBRIUM_RHS - st.H @ f_int)
    m0 = cone_margins(st.M, st.mu, f0[None, :])[0]
    if nl:
        m0 = np.concatenate((m0, st.lim_b - st.lim_A @ f0))
    if not np.all(m0 > 0):
        return None
    dual = (KF, st.R, cols, ncol, c, np.asarray(direction, dtype=float), st.K @ direction)
    data = (*dual, st.M, st.mu, st.H, st.H_pinv, st.L, st.lim_A, st.lim_b, EQUILIBRIUM_RHS, f0, m0)
    t_final = (2.0 * k + nl) / (COMPILED_GAP * tol_n)
    status, inner, outer, gap, *_ = kern.region(
        data,
        tol_n,
        COMPILED_INITIAL,
        2000,
        60,
        t_final,
        COMPILED_FACTOR,
        COMPILED_WARM,
        *COMPILED_CENTRING,
    )
    if status != kern.OK or not gap <= tol_n:
        return None
    return inner, outer, float(gap)


def _live_contacts(cs: list[Contact]) -> tuple[list[Contact], FloatArray | None] | None:
    """None when no equilibrium exists (empty region). Otherwise the contacts that can carry a
    force strictly inside their cone, and an equilibrium of theirs strictly inside every cone
    (None if even they admit none). Contacts whose force is zero in every equilibrium do not
    change the region and are dropped (their margin can never be positive)."""
    got = max_margin_equilibrium(cs)
    if got is None or got[1] < -EMPTY_MARGIN:
        return None
    if got[1] > EMPTY_MARGIN:
        return cs, got[0].reshape(-1)
    live = []
    for i in range(len(cs)):
        own = max_margin_equilibrium(cs, only=[i])
        if own is not None and own[1] > EMPTY_MARGIN:
            live.append(cs[i])
    if not live:
        return None
    got = max_margin_equilibrium(live)
    f_int = got[0].reshape(-1) if got is not None and got[1] > EMPTY_MARGIN else None
    return live, f_int


def _line_direction(contacts: Sequence[Contact]) -> FloatArray | None:
    """Unit direction of the line through the contacts' horizontal projections when they are
    collinear (then every feasible CoM lies on it: the contact forces have no moment about the
    line, so the weight must have none either), else None. Coincident projections give None:
    then the region need not lie on a line and the general projection runs."""
    xy = np.array([c.position[:2] for c in contacts])
    centred = xy - xy.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred)
    scale = max(1.0, float(np.max(np.abs(xy))))
    if sv[0] <= 1e-12 * scale:
        return None
    if len(sv) > 1 and sv[1] > 1e-9 * sv[0]:
        return None
    return np.asarray(vt[0], dtype=float)


def _segment(oracle: BarrierOracle, h: FloatArray) -> tuple[FloatArray, FloatArray, float]:
    """Collinear contacts (k = 2): the region lies on their line (docs/math.md §4); query
    both line directions. The inner segment joins the support points, the outer one the bounds."""
    D = np.vstack((h, -h))
    pts, bounds = oracle(D)
    ok = np.all(np.isfinite(pts), axis=1)
    if not np.all(ok):
        return np.zeros((0, 2)), np.zeros((0, 2)), np.inf
    s_hi, s_lo = float(h @ pts[0]), float(h @ pts[1])
    base = pts[0] - s_hi * h  # a point of the line
    inner = np.vstack((base + s_lo * h, base + s_hi * h))
    outer = np.vstack((base - bounds[1] * h, base + bounds[0] * h))
    gap = max(bounds[0] - s_hi, bounds[1] + s_lo, 0.0)
    if s_hi - s_lo <= 1e-12:
        inner = inner[:1]
    return inner, outer, float(gap)


def _dual_direction(st: _Stance) -> FloatArray:
    """A ``lambda`` with ``K_i lambda`` strictly inside the SOC for every contact.

    For upward contacts ``e_3`` (a vertical force direction) works. Otherwise a small SOCP looks
    for one; none exists exactly when the region is unbounded (then ``InputError`` naming the
    contacts whose cones reach below the horizontal)."""
    e3 = np.array([0.0, 0.0, 1.0, 0.0])
    if all(c.is_upward for c in st.contacts):
        return e3
    lam = strict_dual_direction(st.K)
    if lam is None:
        names = [
            f"{i} ({c.name})" if c.name else str(i)
            for i, c in enumerate(st.contacts)
            if not c.is_upward
        ]
        raise InputError(
            "exact method: the feasible region is unbounded: the friction cone of contact(s) "
            f"{', '.join(names)} reaches below the horizontal (normal tilt >= 90 deg - atan(mu))"
        )
    return lam


def strict_dual_direction(K: FloatArray) -> FloatArray | None:
    """A ``lambda`` (4,) with every ``K_i lambda`` strictly inside the second-order cone, or
    None when none exists (then the exact region is unbounded). ``K`` (k, 3, 4) as in
    ``_Stance``: maximise ``t`` with ``K_i lambda - t e_1`` in the SOC, ``|lambda|_inf <= 1``."""
    import clarabel
    import scipy.sparse as sp

    k = len(K)
    nv = 5
    A = np.zeros((8 + 3 * k, nv))
    b = np.zeros(8 + 3 * k)
    A[:4, :4] = np.eye(4)  # lambda <= 1
    b[:4] = 1.0
    A[4:8, :4] = -np.eye(4)  # -lambda <= 1
    b[4:8] = 1.0
    for i in range(k):
        r0 = 8 + 3 * i
        A[r0 : r0 + 3, :4] = -K[i]
        A[r0, 4] = 1.0
    q = np.zeros(nv)
    q[4] = -1.0
    cones = [clarabel.NonnegativeConeT(8)] + [clarabel.SecondOrderConeT(3)] * k
    solver = clarabel.DefaultSolver(
        sp.csc_matrix((nv, nv)), q, sp.csc_matrix(A), b, cones, clarabel_settings(1e-10)
    )
    sol = solver.solve()
    if not solved(sol):
        return None
    x = np.asarray(sol.x)
    if x[4] <= 1e-9:
        return None
    return np.asarray(x[:4])
