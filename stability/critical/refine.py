"""Adaptive, certified refinement of the support function over directions (docs/math.md §9, §11).

The numpy reference of the exact method's main loop: a first batch of uniform directions from
cold starts (angle-chart seeds), then rounds that add directions inside the intervals whose
certified bound is above the target (chord normals, as in the incremental projection of
docs/math.md §11, plus uniform splits), each solved by Newton from warm starts (its converged
neighbours), with continuation along the critical curve where no start converges. Every
converged point joins the pool of verified equilibria; every direction keeps the smallest of its
dual bounds.

Units: metres, weight-scaled forces. numpy only (compiled: ``stability/_numba/critical_pipeline``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from stability.contact import FloatArray
from stability.critical.certify import SupportState, directions, hull, interval_errors_robust
from stability.critical.constants import (
    CHORD_MARGIN,
    CONTINUATION_MIN_STEP,
    CONTINUATION_STEPS,
    SEED_GRID,
)
from stability.critical.dual import (
    Candidates,
    DualData,
    a_of_y,
    candidate_bounds,
    dual_bound,
    dual_from_primal,
    dual_values,
    edge_duals_all,
)
from stability.critical.newton import newton
from stability.critical.parametrization import Mask, Stance3, angle_chart

#: A warm start: dual points (N, 3) and multipliers (N, 3).
Start = tuple[FloatArray, FloatArray]


@dataclass
class Pool:
    """Every verified feasible equilibrium found so far: CoMs (K, 2) and forces (K, 3, 3)."""

    points: FloatArray
    forces: FloatArray

    def add(self, p: FloatArray, f: FloatArray) -> None:
        """Add points and keep only the hull vertices (interior points never support)."""
        pts = np.concatenate((self.points, p))
        frc = np.concatenate((self.forces, f))
        if len(pts) >= 3:
            _, idx = hull(pts)
            pts, frc = pts[idx], frc[idx]
        self.points, self.forces = pts, frc

    def support(self, d: FloatArray) -> FloatArray:
        """The pool point farthest along each direction of d (N, 2): (N, 2)."""
        return np.asarray(self.points[np.argmax(d @ self.points.T, axis=1)])


@dataclass(frozen=True)
class Seeds:
    """All-on-boundary equilibria of the angle chart: CoMs (N, 2), forces (N, 3, 3), angles."""

    com: FloatArray
    forces: FloatArray
    phi: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))


def seed_points(st: Stance3, n: int = SEED_GRID) -> Seeds:
    """All-on-boundary equilibria on an ``n x n`` angle-chart grid, for the three choices of the
    solved contact and both sheets (docs/math.md §9, E-CRIT step 2)."""
    g = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False) + 0.1
    A, B = np.meshgrid(g, g, indexing="ij")
    coms, fs, phis = [], [], []
    for k in range(3):
        cp = angle_chart(st, A, B, solved=k)
        coms.append(cp.com)
        fs.append(cp.forces)
        phis.append(cp.phi)
    return Seeds(np.concatenate(coms), np.concatenate(fs), np.concatenate(phis))


def cold_start(D: DualData, seeds: Seeds, cand: Candidates, theta: FloatArray) -> Start:
    """Start from the best angle-chart seed of each direction; the dual start is the best (lowest
    bound) of the seed's complementary-slackness dual and the candidates' duals."""
    d = directions(theta)
    if len(seeds.com) == 0:
        return np.zeros((len(d), 3)), np.full((len(d), 3), 1.0 / 3.0)
    f = seeds.forces[np.argmax(d @ seeds.com.T, axis=1)]
    # (The a_i = 0 duals are not smooth starting points, so only these two families.)
    Y = np.concatenate((dual_from_primal(D, d, f)[:, None, :], edge_duals_all(D, cand, d)), axis=1)
    u = np.max(dual_values(D, d[:, None, :], Y), axis=-1)
    a = a_of_y(D, d[:, None, :], Y)
    qmin = np.min(np.einsum("nmik,ikl,nmil->nmi", a, D.M, a), axis=-1)
    # Newton needs a smooth start: skip dual points with some a_i = 0 (the V/type-2 family).
    u[qmin < (1e-6 * D.scale) ** 2] = np.inf
    y = Y[np.arange(len(d)), np.argmin(u, axis=1)]
    return y, f[:, :, 2].copy()


@dataclass
class _Batch:
    """Working arrays of one batch of new directions (see ``solve_directions``)."""

    d: FloatArray
    upper: FloatArray
    y: FloatArray
    beta: FloatArray
    ok_any: Mask
    tight: Mask
    done_extra: Mask
    gap_tol: float


def solve_directions(
    D: DualData,
    cand: Candidates,
    pool: Pool,
    theta: FloatArray,
    starts: list[Start],
    prev: SupportState | None = None,
) -> SupportState:
    """Newton from each warm start, keep the best converged one per direction, add its point to
    the pool, and certify every direction with the smallest of its dual bounds."""
    d = directions(theta)
    N = len(d)
    b = _Batch(
        d,
        np.full(N, np.inf),
        np.zeros((N, 3)),
        np.full((N, 3), 1.0 / 3.0),
        np.zeros(N, dtype=bool),
        np.zeros(N, dtype=bool),
        np.zeros(N, dtype=bool),
        1e-11 * (1.0 + D.scale),
    )
    _certify_candidate_corners(D, cand, pool, b)
    _newton_from_starts(D, pool, b, starts)
    newton_ok = b.ok_any & ~b.tight
    fail = _still_failing(D, cand, pool, b)
    _continue_failing(D, pool, b, theta, fail, newton_ok, prev)
    point = pool.support(d)
    # Where the Newton dual is not tight, try the other dual families: a_i = 0 for each contact
    # (V corners, type-2 flat edges) and the E1 complementary-slackness duals.
    loose = (b.upper - np.einsum("nk,nk->n", d, point) > b.gap_tol) & ~b.done_extra
    if np.any(loose):
        b.upper[loose] = np.minimum(b.upper[loose], candidate_bounds(D, cand, d[loose]))
    return SupportState(theta, b.upper, b.y, b.beta, newton_ok, point)


def _certify_candidate_corners(D: DualData, cand: Candidates, pool: Pool, b: _Batch) -> None:
    """Directions whose best known point is an E1/V candidate: try its closed-form duals first;
    when they certify the candidate, no Newton is needed (V corners, type-1 edges)."""
    if len(cand.points) == 0:
        return
    point = pool.support(b.d)
    dist = np.min(np.linalg.norm(point[:, None, :] - cand.points[None], axis=-1), axis=1)
    at = np.nonzero(dist <= 1e-12 * (1.0 + D.scale))[0]
    if len(at):
        b.upper[at] = candidate_bounds(D, cand, b.d[at])
        b.tight[at] = b.upper[at] - np.einsum("nk,nk->n", b.d[at], point[at]) <= b.gap_tol
        b.done_extra[at] = True
    b.ok_any |= b.tight  # certified: no Newton needed


def _newton_from_starts(D: DualData, pool: Pool, b: _Batch, starts: list[Start]) -> None:
    """Newton from each start in turn, for the directions the earlier ones did not solve."""
    best_val = np.full(len(b.d), -np.inf)
    for si, (y0, b0) in enumerate(starts):
        run = np.nonzero(~b.ok_any)[0]
        if len(run) == 0:
            break
        nr = newton(D, b.d[run], y0[run], b0[run])
        b.upper[run] = np.minimum(b.upper[run], dual_bound(D, b.d[run], nr.y))
        val = np.where(nr.ok, np.einsum("nk,nk->n", b.d[run], nr.points), -np.inf)
        better = val > best_val[run]
        sel = run[better]
        best_val[sel] = val[better]
        b.y[sel], b.beta[sel] = nr.y[better], nr.beta[better]
        if si == 0:
            b.y[run[~better]] = nr.y[~better]
            b.beta[run[~better]] = nr.beta[~better]
        b.ok_any[run] |= nr.ok
        if np.any(nr.ok):
            pool.add(nr.points[nr.ok], nr.forces[nr.ok])


def _still_failing(D: DualData, cand: Candidates, pool: Pool, b: _Batch) -> NDArray[np.intp]:
    """The directions no start solved and no closed-form dual certifies."""
    fail = np.nonzero(~b.ok_any)[0]
    if len(fail) == 0:
        return fail
    fresh = fail[~b.done_extra[fail]]
    b.upper[fresh] = np.minimum(b.upper[fresh], candidate_bounds(D, cand, b.d[fresh]))
    b.done_extra[fail] = True
    best = pool.support(b.d[fail])
    return fail[b.upper[fail] - np.einsum("nk,nk->n", b.d[fail], best) > b.gap_tol]


def _continue_failing(
    D: DualData,
    pool: Pool,
    b: _Batch,
    theta: FloatArray,
    fail: NDArray[np.intp],
    newton_ok: Mask,
    prev: SupportState | None,
) -> None:
    """Continuation along the critical curve for the failing directions, from the nearest
    converged direction of either set (updates ``newton_ok`` in place)."""
    src_th = np.concatenate((prev.theta, theta)) if prev is not None else theta
    src_ok = np.concatenate((prev.newton_ok, newton_ok)) if prev is not None else newton_ok
    if len(fail) == 0 or not np.any(src_ok):
        return
    src_y = np.concatenate((prev.y, b.y)) if prev is not None else b.y
    src_b = np.concatenate((prev.beta, b.beta)) if prev is not None else b.beta
    conv = np.nonzero(src_ok)[0]
    dist = np.abs(np.mod(theta[fail, None] - src_th[None, conv] + np.pi, 2 * np.pi) - np.pi)
    j = conv[np.argmin(dist, axis=1)]  # first minimum, as the compiled loop
    okc, yc, bc = continuation(D, pool, src_th[j], src_y[j], src_b[j], theta[fail])
    sel = fail[okc]
    b.y[sel], b.beta[sel] = yc[okc], bc[okc]
    b.upper[sel] = np.minimum(b.upper[sel], dual_bound(D, b.d[sel], yc[okc]))
    newton_ok[sel] = True


def continuation(
    D: DualData, pool: Pool, th0: FloatArray, y0: FloatArray, b0: FloatArray, th1: FloatArray
) -> tuple[Mask, FloatArray, FloatArray]:
    """Newton warm-started along directions from converged ones ``th0`` (with their iterates
    ``y0``, ``b0``) to ``th1``: the step (a fraction of the way) doubles on success and halves on
    failure. Every converged intermediate point joins the pool (it is a verified equilibrium).
    Returns (converged at th1, y, beta), all (N,) / (N, 3)."""
    N = len(th1)
    delta = np.mod(th1 - th0 + np.pi, 2 * np.pi) - np.pi
    yc, bc = y0.copy(), b0.copy()
    y_out, b_out = np.zeros((N, 3)), np.zeros((N, 3))
    done, h = np.zeros(N), np.full(N, 0.25)
    ok = np.zeros(N, dtype=bool)
    active = np.ones(N, dtype=bool)
    for _ in range(CONTINUATION_STEPS):
        idx = np.nonzero(active)[0]
        if len(idx) == 0:
            break
        frac = np.minimum(1.0, done[idx] + h[idx])
        nr = newton(D, directions(th0[idx] + frac * delta[idx]), yc[idx], bc[idx])
        if np.any(nr.ok):
            pool.add(nr.points[nr.ok], nr.forces[nr.ok])
        fin = nr.ok & (frac >= 1.0)
        ok[idx[fin]] = True
        y_out[idx[fin]], b_out[idx[fin]] = nr.y[fin], nr.beta[fin]
        active[idx[fin]] = False
        adv = nr.ok & (frac < 1.0)
        ia = idx[adv]
        done[ia], yc[ia], bc[ia] = frac[adv], nr.y[adv], nr.beta[adv]
        h[ia] *= 2.0
        ib = idx[~nr.ok]
        h[ib] *= 0.5
        active[ib[h[ib] * np.abs(delta[ib]) < CONTINUATION_MIN_STEP]] = False
    return ok, y_out, b_out


def merge(a: SupportState, b: SupportState, pool: Pool) -> SupportState:
    """Both direction sets in angular order, support points from the current pool."""
    theta = np.concatenate((a.theta, b.theta))
    order = np.argsort(theta, kind="stable")
    return SupportState(
        theta[order],
        np.concatenate((a.upper, b.upper))[order],
        np.concatenate((a.y, b.y))[order],
        np.concatenate((a.beta, b.beta))[order],
        np.concatenate((a.newton_ok, b.newton_ok))[order],
        pool.support(directions(theta[order])),
    )


def new_directions(
    S: SupportState, bad: NDArray[np.intp], ratio: FloatArray
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """New directions inside the intervals ``bad``: the outer normal of the chord between the two
    support points (docs/math.md §11: exact on flat edges, a bisection on arcs), plus uniform
    splits where the error is large (on smooth arcs it scales with the square of the gap).
    Returns (theta, first neighbour, second neighbour, fraction of the way between them)."""
    n = len(S.theta)
    th0 = S.theta[bad]
    th1 = np.where(bad + 1 < n, S.theta[(bad + 1) % n], S.theta[0] + 2 * np.pi)
    gap = th1 - th0
    ch = S.point[(bad + 1) % n] - S.point[bad]
    tc = np.mod(np.arctan2(-ch[:, 0], ch[:, 1]) - th0, 2 * np.pi)
    has = (
        (np.hypot(ch[:, 0], ch[:, 1]) > 0)
        & (tc > CHORD_MARGIN * gap)
        & (tc < (1.0 - CHORD_MARGIN) * gap)
    )
    fc = np.where(has, tc / np.where(gap > 0, gap, 1.0), 0.5)
    ratio = np.where(np.isfinite(ratio), ratio, 64.0)
    # (Near corners with a slowly tightening bound the error is only linear in the gap: small
    # ratios get a linear split so that the last rounds do not halve one interval at a time.)
    m = np.clip(np.ceil(np.where(ratio <= 4.0, ratio, 1.3 * np.sqrt(ratio))), 1, 12).astype(int)
    # Per interval k: the chord fraction fc_k, then the uniform splits j / m_k (j = 1..m_k-1)
    # that are not within 0.5 / m_k of it (flattened, intervals in order).
    k_of = np.repeat(np.arange(len(m)), m - 1)
    start = np.cumsum(m - 1) - (m - 1)
    j = np.arange(len(k_of)) - start[k_of] + 1
    frac = j / m[k_of]
    keep = np.abs(frac - fc[k_of]) > 0.5 / m[k_of]
    ks = np.concatenate((np.arange(len(m)), k_of[keep]))
    ws = np.concatenate((fc, frac[keep]))
    pos = np.concatenate((np.full(len(m), -1.0), frac[keep]))
    order = np.lexsort((pos, ks))  # each interval: chord fraction first, then the splits
    w = ws[order]
    ia = bad[ks[order]].astype(int)
    nt = np.mod(S.theta[ia] + w * gap[np.searchsorted(bad, ia)], 2 * np.pi)
    return nt, ia, (ia + 1) % n, w


def warm_starts(
    S: SupportState, ia: NDArray[np.intp], ib: NDArray[np.intp], w: FloatArray, cold: Start
) -> list[Start]:
    """The starts of new directions between ``ia`` and ``ib`` (fraction ``w``): first the
    interpolation of both neighbours (when both converged) or the converged one; then the nearer
    converged neighbour; then the other one; the cold start where no neighbour converged."""
    cold_y, cold_b = cold
    near_a = w <= 0.5
    j1 = np.where(near_a, ia, ib)
    j2 = np.where(near_a, ib, ia)
    ok1, ok2 = S.newton_ok[j1], S.newton_ok[j2]
    first = np.where(ok1, j1, j2)
    ok_first = (ok1 | ok2)[:, None]
    both = (ok1 & ok2)[:, None]
    wa = w[:, None]
    # Both converged: interpolate in angle (second-order accurate on smooth arcs).
    y_i = (1 - wa) * S.y[ia] + wa * S.y[ib]
    b_i = (1 - wa) * S.beta[ia] + wa * S.beta[ib]
    y_f = np.where(ok_first, S.y[first], cold_y)
    b_f = np.where(ok_first, S.beta[first], cold_b)
    return [
        (np.where(both, y_i, y_f), np.where(both, b_i, b_f)),
        (y_f, b_f),
        (np.where(both, S.y[j2], cold_y), np.where(both, S.beta[j2], cold_b)),
    ]


@dataclass(frozen=True)
class Limits:
    """Refinement caps: the first batch, at most this many directions and rounds."""

    initial_directions: int
    max_directions: int
    max_rounds: int


#: The caps of ``critical_region``'s defaults.
DEFAULT_LIMITS = Limits(24, 2000, 25)


def refine(
    D: DualData, cand: Candidates, seeds: Seeds, pool: Pool, target: float, limits: Limits
) -> tuple[SupportState, bool]:
    """The support state after refinement and whether every interval's bound reached
    ``target`` (m). Stops early on stagnation (3 rounds without a 30 % gain) or at the caps."""
    theta = np.linspace(0.0, 2.0 * np.pi, limits.initial_directions, endpoint=False)
    S = solve_directions(D, cand, pool, theta, [cold_start(D, seeds, cand, theta)])
    stall, best_worst = 0, np.inf
    for _ in range(limits.max_rounds):
        if len(S.theta) >= limits.max_directions:
            break
        err = interval_errors_robust(S, pool.points.mean(axis=0))
        bad = np.nonzero(err > target)[0]
        if len(bad) == 0:
            return S, True
        # Stagnation (loose certificates that refinement does not tighten): give up early and
        # let the conic method answer, rather than refining forever.
        worst = float(np.max(err))
        stall = stall + 1 if worst > 0.7 * best_worst else 0
        best_worst = min(best_worst, worst)
        if stall >= 3:
            break
        nt, ia, ib, w = new_directions(S, bad, err[bad] / target)
        if len(S.theta) + len(nt) > limits.max_directions:
            break  # refinement is not converging: the conic method answers instead
        starts = warm_starts(S, ia, ib, w, cold_start(D, seeds, cand, nt))
        S = merge(S, solve_directions(D, cand, pool, nt, starts, S), pool)
    return S, False


__all__ = [
    "DEFAULT_LIMITS",
    "Limits",
    "Pool",
    "Seeds",
    "Start",
    "cold_start",
    "continuation",
    "merge",
    "new_directions",
    "refine",
    "seed_points",
    "solve_directions",
    "warm_starts",
]
