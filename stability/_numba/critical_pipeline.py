"""The exact method's region (``stability.critical.critical_region``) as one compiled (numba)
kernel, from contact arrays to the certified polygon.

The numpy reference (``stability.critical.region.reference_region`` with ``dual``, ``newton``,
``refine`` and ``certify``) is the specification: ``region`` follows it step by step (the same
candidates, seeds, dual families, Newton and continuation rules, refinement rules and
certificate; per-stance data from ``critical_setup``, per-direction kernels from
``critical_kernels``, the certificate from ``critical_certify``), one direction at a time instead
of batched, so that a region costs no Python or numpy call overhead per refinement round.
Differences that change which verified points are found, never what is certified:

* small linear systems use an inline LU with partial pivoting (``linalg``) instead of LAPACK;
* in refinement rounds, whether a new direction's best point is a closed-form candidate (so that
  its closed-form duals are tried before Newton) is judged from its two neighbours' support
  points rather than from the whole pool;
* support points come from a rotating sweep over the pool's convex hull (the brute-force argmax
  up to exact ties), and the pool is pruned to its hull once per batch of directions;
* empty regions and point or segment regions are certified here (status 5, 6); the reference
  hands them to the conic method;
* the closed-form duals are searched E1 first, then the V point's own contact, and the search stops
  once the bound is within the caller's gap tolerance (``candidate_bound``); before Newton, a
  direction whose best point is a candidate tries that candidate's own duals only (the others
  later, where it is still loose); the seeds' grid is ``SEED_GRID_COMPILED`` (``SEED_GRID``
  when that finds fewer than three);
* the ``a_i = 0`` duals (``critical_kernels.vertex_bound``) stop their bisection at a midpoint
  whose bound is already what the caller needs, and follow the dual line past the bisection's
  interval when its minimum lies beyond it (a dual ray: it certifies the support of a region
  that is one point in every direction, where the bisection's end leaves a gap of the stance's
  size); the seeds' two roots are computed from cosines and sines rather than angles (the same
  seeds to 1e-13);
* continuation steps take at most ``CONTINUATION_ITERS`` Newton iterations; no continuation
  for a direction whose closed-form bound is within ``CONTINUATION_SKIP`` of the refinement
  target, nor from a direction past the end of a critical curve where one from that direction
  already stopped (``_walled``).

Every upper bound is ``umax`` of an explicit dual point plus the same rounding margin as
``critical.dual.dual_bound``; every returned vertex is re-verified here (equilibrium residual and
cone residual <= 1e-9) and ``bound`` is the same proven Hausdorff bound as
``critical.certify.outer_bound`` (docs/math.md §9). Constants come from
``stability.critical.constants`` only (numba compiles them in).

Status codes of ``region``: 0 a certified polygon (three vertices or more); 5 a certified empty
region (no vertices: a Farkas vector of the CoM-free equilibrium equations,
``critical_certify.empty_certificate``); 6 a certified point or segment (one or two vertices,
the same Hausdorff bound); failures: 1 no equilibrium found on the chart or among the
closed-form candidates and no emptiness certificate; 2 the bound was not reached (stall, caps);
3 a vertex failed verification; 4 a degenerate inner polygon (a point or a segment) whose bound
was not reached. ``CERTIFIED`` lists the successes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stability._numba.critical_certify import (
    empty_certificate,
    interval_errors,
    new_directions,
    outer_bound,
    support_points,
)
from stability._numba.critical_kernels import (
    RESIDUAL_TOL,
    argmax_dot,
    argsort1,
    candidate_bound,
    certified_bound,
    cone_residual_max,
    dual_from_primal1,
    dual_span,
    hull,
    near_candidate,
    newton_finish,
    newton_into,
    newton_scratch,
    own_contact,
    qmin,
    residual4,
    take1,
    take2,
    take3,
    umax,
)
from stability._numba.critical_setup import candidates, seeds, setup
from stability.critical.constants import (
    CONE_TOL,
    CONTINUATION_ITERS,
    CONTINUATION_MIN_STEP,
    CONTINUATION_SKIP,
    CONTINUATION_STEPS,
    NEWTON_ITERS,
    SEED_GRID,
    SEED_GRID_COMPILED,
    TARGET_FRACTION,
)

_TWO_PI = 2.0 * math.pi
#: The status codes of a certified answer (polygon, empty, point or segment).
CERTIFIED = (0, 5, 6)


@njit(cache=True, error_model="numpy")
def cold_start(M, c, Jp, xt, z, B, scale, scom, sfrc, G, is_e1, d0, d1, y, b):
    """Start from the best chart seed of the direction (``scom`` its hull); the dual start is
    the lowest-bound smooth one of the seed's complementary-slackness dual and the E1 duals."""
    if scom.shape[0] == 0:
        y[:] = 0.0
        b[:] = 1.0 / 3.0
        return
    j = argmax_dot(scom, scom.shape[0], d0, d1)
    f = sfrc[j]
    dual_from_primal1(B, Jp, z, f, d0, d1, y)
    qlim = (1e-6 * scale) ** 2
    best = umax(M, c, Jp, xt, z, d0, d1, y[0], y[1], y[2])
    if qmin(M, Jp, z, d0, d1, y[0], y[1], y[2]) < qlim:
        best = np.inf
    for k in range(G.shape[0]):
        if not is_e1[k]:
            continue
        y0 = G[k, 0, 0] * d0 + G[k, 0, 1] * d1
        y1 = G[k, 1, 0] * d0 + G[k, 1, 1] * d1
        y2 = G[k, 2, 0] * d0 + G[k, 2, 1] * d1
        u = umax(M, c, Jp, xt, z, d0, d1, y0, y1, y2)
        if qmin(M, Jp, z, d0, d1, y0, y1, y2) < qlim:
            u = np.inf
        if u < best:
            best = u
            y[0], y[1], y[2] = y0, y1, y2
    for i in range(3):
        b[i] = f[i, 2]


@njit(cache=True, error_model="numpy")
def _continuation(M, c, Jp, xt, z, scale, th0, y0, b0, th1, work, pp, pf, npool):
    """Newton warm-started along directions from the converged ``th0`` to ``th1`` (step doubled
    on success, halved on failure; ``CONTINUATION_ITERS`` iterations a step: a step that needs
    more is halved); every converged intermediate point joins the pool. Returns (converged at
    th1, pool size, the angle reached from ``th0`` (rad)); ``work``'s ``yw``, ``bw``, ``fw``,
    ``pw`` hold the final iterate."""
    yw, bw, yc, bc, fw, pw, K, rhs, V = work
    delta = (th1 - th0 + math.pi) % _TWO_PI - math.pi
    yc[:] = y0  # (the cold start's arrays: free once the directions' starts are done)
    bc[:] = b0
    done = 0.0
    h = 0.25
    for _ in range(CONTINUATION_STEPS):
        frac = min(1.0, done + h)
        t = th0 + frac * delta
        d0, d1 = math.cos(t), math.sin(t)
        yw[:] = yc
        bw[:] = bc
        newton_into(M, c, Jp, xt, z, scale, d0, d1, yw, bw, CONTINUATION_ITERS, K, rhs, V)
        if newton_finish(M, c, Jp, xt, z, scale, d0, d1, yw, bw, fw, pw):
            if npool < pp.shape[0]:
                pp[npool] = pw
                pf[npool] = fw
                npool += 1
            if frac >= 1.0:
                return True, npool, abs(delta)
            done = frac
            yc[:] = yw
            bc[:] = bw
            h *= 2.0
        else:
            h *= 0.5
            if h * abs(delta) < CONTINUATION_MIN_STEP:
                break
    return False, npool, done * abs(delta)


@njit(cache=True, error_model="numpy")
def _prune(pp, pf, npool):
    """Keep the pool's hull vertices (CCW) at its front; returns (size, is_convex)."""
    if npool < 3:
        return npool, False
    idx = hull(pp[:npool])
    h = idx.shape[0]
    if h < 3:
        return npool, False
    tp = np.empty((h, 2))
    tf = np.empty((h, 3, 3))
    for k in range(h):  # explicit loops: fancy indexing costs seconds of compilation
        j = idx[k]
        tp[k, 0], tp[k, 1] = pp[j, 0], pp[j, 1]
        for a in range(3):
            for b in range(3):
                tf[k, a, b] = pf[j, a, b]
    for k in range(h):
        pp[k, 0], pp[k, 1] = tp[k, 0], tp[k, 1]
        for a in range(3):
            for b in range(3):
                pf[k, a, b] = tf[k, a, b]
    return h, True


# --------------------------------------------------------------------------------------------
# The region
# --------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _verified(xt, n, mu, frc):
    for k in range(frc.shape[0]):
        if residual4(xt, frc[k]) > RESIDUAL_TOL or cone_residual_max(n, mu, frc[k]) > CONE_TOL:
            return False
    return True


@njit(cache=True, error_model="numpy")
def _quick(M, c, Jp, xt, z, n, mu, scale, span, cp, cf, is_e1, G, tol):
    """``critical.region.candidate_hull_region``: the hull of E1 u V when its edge normals are
    certified by the closed-form duals alone. Returns (ok, verts, forces, outer, bound)."""
    empty2 = np.zeros((0, 2))
    empty3 = np.zeros((0, 3, 3))
    idx = hull(cp)
    nv = idx.shape[0]
    if nv < 3:
        return False, empty2, empty3, empty2, np.inf
    verts = take2(cp, idx)
    th = np.empty(nv)
    for k in range(nv):
        k2 = (k + 1) % nv
        ex, ey = verts[k2, 0] - verts[k, 0], verts[k2, 1] - verts[k, 1]
        th[k] = math.atan2(-ex, ey) % _TWO_PI
    order = argsort1(th)
    ths = take1(th, order)
    up = np.empty(nv)
    pt = np.empty((nv, 2))
    for t in range(nv):
        d0, d1 = math.cos(ths[t]), math.sin(ths[t])
        up[t] = candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1, -1, -np.inf)
        pt[t, 0], pt[t, 1] = verts[order[t], 0], verts[order[t], 1]
        if up[t] - (d0 * pt[t, 0] + d1 * pt[t, 1]) > 0.5 * tol:
            return False, empty2, empty3, empty2, np.inf
    cx, cy = np.mean(verts[:, 0]), np.mean(verts[:, 1])
    outer, bound = outer_bound(ths, up, pt, nv, cx, cy)
    if not (bound <= tol):
        return False, empty2, empty3, empty2, np.inf
    frc = take3(cf, idx)
    if not _verified(xt, n, mu, frc):
        return False, empty2, empty3, empty2, np.inf
    return True, verts, frc, outer, bound


@njit(cache=True, error_model="numpy")
def _allocate(cap):
    """Per-direction state, sorted by angle (``critical.certify.SupportState``): angles,
    upper bounds, dual iterates, multipliers, Newton converged, support points, closed-form duals
    tried, solved."""
    return (
        np.empty(cap),
        np.empty(cap),
        np.empty((cap, 3)),
        np.empty((cap, 3)),
        np.zeros(cap, dtype=np.bool_),
        np.empty((cap, 2)),
        np.zeros(cap, dtype=np.bool_),
        np.zeros(cap, dtype=np.bool_),
    )


@njit(cache=True, error_model="numpy")
def _scratch():
    """Work arrays of one Newton solve: y, beta, cold y, cold beta, forces, CoM, and
    ``newton_scratch``'s."""
    K, rhs, V = newton_scratch()
    return (
        np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty((3, 3)), np.empty(2), K,
        rhs, V,
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _start_kind(si, both, ok_first):
    """Start ``si`` of a refined direction: 0 interpolated, 1 a converged neighbour, 2 the other
    one, 3 cold (``critical.refine.warm_starts``)."""
    if si == 0:
        return 0 if both else (1 if ok_first else 3)
    if si == 1:
        return 1 if ok_first else 3
    return 2 if both else 3


@njit(cache=True, error_model="numpy")
def _candidate_first(st, cands, pool, npool, dirs, q, ia, ib, tols):
    """Direction q: when its best point is a closed-form candidate, its closed-form duals first
    (``critical.refine``: candidate corners). Returns whether they certify it (no Newton)."""
    M, c, Jp, xt, z, _B, scale, span = st
    cp, _cf, is_e1, G = cands
    pp, _pf = pool
    th, up, _Y, _Bt, _nok, pt, done_extra, _solved = dirs
    gap_tol, cand_tol = tols
    if cp.shape[0] == 0:
        return False
    d0, d1 = math.cos(th[q]), math.sin(th[q])
    if ia < 0:
        j = argmax_dot(pp, npool, d0, d1)
        px, py = pp[j, 0], pp[j, 1]
    else:
        va = d0 * pt[ia, 0] + d1 * pt[ia, 1]
        vb = d0 * pt[ib, 0] + d1 * pt[ib, 1]
        px, py = (pt[ia, 0], pt[ia, 1]) if va >= vb else (pt[ib, 0], pt[ib, 1])
    k = near_candidate(cp, px, py, cand_tol)
    if k < 0:
        return False
    val = d0 * px + d1 * py
    own = own_contact(xt, cp, k)
    # the candidate's own duals only: when they do not certify it, Newton runs and the other
    # duals are tried later only where the direction is still loose (continuation, merge)
    stop = val + gap_tol
    up[q] = candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1, own, stop, False)
    tight = up[q] - val <= gap_tol
    done_extra[q] = tight
    return tight


@njit(cache=True, error_model="numpy")
def _solve_direction(st, cands, seeds_, pool, npool, dirs, q, ia, ib, w, tols, work):
    """Direction q (``th[q]`` set): Newton from its starts in turn until one converges, keeping
    the best iterate, every bound and every verified point. Returns the pool size."""
    M, c, Jp, xt, z, B, scale, _span = st
    _cp, _cf, is_e1, G = cands
    scom, sfrc = seeds_
    pp, pf = pool
    th, up, Y, Bt, nok, _pt, done_extra, solved = dirs
    yw, bw, yc, bc, fw, pw, K, rhs, V = work
    d0, d1 = math.cos(th[q]), math.sin(th[q])
    up[q] = np.inf
    Y[q, :] = 0.0
    Bt[q, :] = 1.0 / 3.0
    done_extra[q] = False
    tight = _candidate_first(st, cands, pool, npool, dirs, q, ia, ib, tols)
    ok_any = tight
    both = ok_first = False
    first = j2 = 0
    nstart = 1
    if ia >= 0:
        j1 = ia if w <= 0.5 else ib
        j2 = ib if w <= 0.5 else ia
        first = j1 if nok[j1] else j2
        ok_first = nok[j1] or nok[j2]
        both = nok[j1] and nok[j2]
        nstart = 3
    best_val = -np.inf
    have_cold = False
    prev_kind = -1
    for si in range(nstart):
        if ok_any:
            break
        kind = _start_kind(si, both, ok_first)
        if kind == prev_kind:
            continue  # the same start again: the same answer
        prev_kind = kind
        if kind == 0:
            for a in range(3):
                yw[a] = (1.0 - w) * Y[ia, a] + w * Y[ib, a]
                bw[a] = (1.0 - w) * Bt[ia, a] + w * Bt[ib, a]
        elif kind == 1:
            yw[:] = Y[first]
            bw[:] = Bt[first]
        elif kind == 2:
            yw[:] = Y[j2]
            bw[:] = Bt[j2]
        else:
            if not have_cold:
                cold_start(M, c, Jp, xt, z, B, scale, scom, sfrc, G, is_e1, d0, d1, yc, bc)
                have_cold = True
            yw[:] = yc
            bw[:] = bc
        newton_into(M, c, Jp, xt, z, scale, d0, d1, yw, bw, NEWTON_ITERS, K, rhs, V)
        up[q] = min(up[q], certified_bound(M, c, Jp, xt, z, scale, d0, d1, yw[0], yw[1], yw[2]))
        okn = newton_finish(M, c, Jp, xt, z, scale, d0, d1, yw, bw, fw, pw)
        val = d0 * pw[0] + d1 * pw[1] if okn else -np.inf
        if val > best_val or si == 0:
            if val > best_val:
                best_val = val
            Y[q, :] = yw
            Bt[q, :] = bw
        if okn:
            ok_any = True
            if npool < pp.shape[0]:  # (a dropped point only loosens the bound)
                pp[npool] = pw
                pf[npool] = fw
                npool += 1
    nok[q] = ok_any and not tight
    solved[q] = ok_any
    return npool


@njit(cache=True, error_model="numpy")
def _solve_batch(st, cands, seeds_, pool, npool, dirs, nd, new, tols, work):
    """The new directions ``new = (theta, ia, ib, w)``, appended after the nd sorted ones."""
    new_th, new_ia, new_ib, new_w = new
    th = dirs[0]
    for t in range(new_th.shape[0]):
        th[nd + t] = new_th[t]
        npool = _solve_direction(
            st, cands, seeds_, pool, npool, dirs, nd + t, new_ia[t], new_ib[t], new_w[t], tols, work
        )
    return npool


@njit(cache=True, error_model="numpy")
def _walled(walls, nwall, th0, delta):
    """Whether a continuation from ``th0`` over ``delta`` (rad) goes past the end of a critical
    curve an earlier one from the same direction ran into (``walls``: start, sign, angle
    reached)."""
    for w in range(nwall):
        if walls[w, 0] == th0 and walls[w, 1] * delta > 0.0 and abs(delta) > walls[w, 2]:
            return True
    return False


@njit(cache=True, error_model="numpy")
def _continue_batch(st, cands, pool, npool, dirs, nd, nb, skip_tol, work, walls, nwall):
    """Continuation along the critical curve for the new directions no start solved (and no
    closed-form dual certifies to within ``skip_tol``), from the nearest converged direction
    (chosen for all of them before any continues); none past the end of a curve where one from
    the same direction stopped (``walls``, kept over the rounds). Returns (pool size, walls)."""
    M, c, Jp, xt, z, _B, scale, span = st
    cp, _cf, is_e1, G = cands
    pp, pf = pool
    th, up, Y, Bt, nok, _pt, done_extra, solved = dirs
    yw, bw = work[0], work[1]
    ntot = nd + nb
    src = np.full(nb, -1, dtype=np.int64)
    cand_tol = 1e-12 * (1.0 + scale)
    for t in range(nb):
        q = nd + t
        if solved[q]:
            continue
        d0, d1 = math.cos(th[q]), math.sin(th[q])
        j = argmax_dot(pp, npool, d0, d1)
        val = d0 * pp[j, 0] + d1 * pp[j, 1]
        if not done_extra[q]:
            own = own_contact(xt, cp, near_candidate(cp, pp[j, 0], pp[j, 1], cand_tol))
            stop = val + skip_tol
            cb = candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1, own, stop)
            up[q] = min(up[q], cb)
            done_extra[q] = True
        if up[q] - val <= skip_tol:
            continue  # a corner certified by the closed-form duals needs no continuation
        best_gap = np.inf
        for j in range(ntot):
            if nok[j]:
                g_ = abs((th[q] - th[j] + math.pi) % _TWO_PI - math.pi)
                if g_ < best_gap:
                    src[t], best_gap = j, g_
    cont_ok = np.zeros(nb, dtype=np.bool_)
    for t in range(nb):
        j = src[t]
        if j < 0:
            continue
        q = nd + t
        delta = (th[q] - th[j] + math.pi) % _TWO_PI - math.pi
        if _walled(walls, nwall, th[j], delta):
            continue
        okc, npool, reach = _continuation(
            M, c, Jp, xt, z, scale, th[j], Y[j], Bt[j], th[q], work, pp, pf, npool
        )
        if okc:
            d0, d1 = math.cos(th[q]), math.sin(th[q])
            Y[q, :] = yw
            Bt[q, :] = bw
            up[q] = min(up[q], certified_bound(M, c, Jp, xt, z, scale, d0, d1, yw[0], yw[1], yw[2]))
            cont_ok[t] = True
        elif nwall < walls.shape[0]:
            walls[nwall, 0], walls[nwall, 1] = th[j], math.copysign(1.0, delta)
            walls[nwall, 2] = reach
            nwall += 1
    for t in range(nb):
        if cont_ok[t]:
            nok[nd + t] = True
    return npool, nwall


@njit(cache=True, error_model="numpy")
def _merge_batch(st, cands, pool, npool, dirs, nd, nb, gap_tol):
    """Prune the pool, sort all directions, find their support points and tighten the loose
    certificates of the new ones with the closed-form duals (``critical.refine.merge``).
    Returns the pool size."""
    M, c, Jp, xt, z, _B, scale, span = st
    _cp, _cf, is_e1, G = cands
    pp, pf = pool
    th, up, Y, Bt, nok, pt, done_extra, _solved = dirs
    npool, convex = _prune(pp, pf, npool)
    ntot = nd + nb
    order = argsort1(th[:ntot])
    th[:ntot] = take1(th, order)
    up[:ntot] = take1(up, order)
    Y[:ntot] = take2(Y, order)
    Bt[:ntot] = take2(Bt, order)
    nok[:ntot] = take1(nok, order)
    done_extra[:ntot] = take1(done_extra, order)
    support_points(pp, npool, convex, th, ntot, pt)
    for k in range(ntot):
        if order[k] >= nd and not done_extra[k]:
            d0, d1 = math.cos(th[k]), math.sin(th[k])
            if up[k] - (d0 * pt[k, 0] + d1 * pt[k, 1]) > gap_tol:
                stop = d0 * pt[k, 0] + d1 * pt[k, 1] + gap_tol
                cb = candidate_bound(M, c, Jp, xt, z, scale, span, G, is_e1, d0, d1, -1, stop)
                up[k] = min(up[k], cb)
    return npool


@njit(cache=True, error_model="numpy")
def _bad_intervals(err, nd, target):
    """The intervals whose bound exceeds ``target``, their ratio to it, and the worst bound."""
    nbad = 0
    worst = 0.0
    for k in range(nd):
        if err[k] > target:
            nbad += 1
        worst = max(worst, err[k])
    bad = np.empty(nbad, dtype=np.int64)
    ratio = np.empty(nbad)
    t = 0
    for k in range(nd):
        if err[k] > target:
            bad[t] = k
            ratio[t] = err[k] / target
            t += 1
    return bad, ratio, worst


@njit(cache=True, error_model="numpy")
def _refine(st, cands, seeds_, pool, npool, dirs, target, limits, tols):
    """``critical.refine.refine``: the first batch of uniform directions from cold starts, then
    rounds of new directions in the intervals above ``target`` (m) until none is left (reached),
    refinement stalls (3 rounds without a 30 % gain) or a cap is hit. Returns (directions, pool
    size, reached)."""
    initial_directions, max_directions, max_rounds = limits
    pp = pool[0]
    th, up, _Y, _Bt, _nok, pt, _done_extra, _solved = dirs
    err = np.empty(th.shape[0])
    work = _scratch()
    n0 = initial_directions
    new_th = np.empty(n0)
    for k in range(n0):
        new_th[k] = _TWO_PI * k / n0
    new = (new_th, np.full(n0, -1, dtype=np.int64), np.full(n0, -1, dtype=np.int64), np.zeros(n0))
    nd = 0
    stall = 0
    best_worst = np.inf
    walls = np.empty((64, 3))  # continuation: start, sign, angle reached where a curve ended
    nwall = 0
    skip_tol = max(tols[0], CONTINUATION_SKIP * target)
    for rnd in range(max_rounds + 1):
        nb = new[0].shape[0]
        npool = _solve_batch(st, cands, seeds_, pool, npool, dirs, nd, new, tols, work)
        npool, nwall = _continue_batch(
            st, cands, pool, npool, dirs, nd, nb, skip_tol, work, walls, nwall
        )
        npool = _merge_batch(st, cands, pool, npool, dirs, nd, nb, tols[0])
        nd += nb
        if rnd == max_rounds or nd >= max_directions:
            break
        interval_errors(th, up, pt, nd, np.mean(pp[:npool, 0]), np.mean(pp[:npool, 1]), err)
        bad, ratio, worst = _bad_intervals(err, nd, target)
        if bad.shape[0] == 0:
            return nd, npool, True
        stall = stall + 1 if worst > 0.7 * best_worst else 0
        best_worst = min(best_worst, worst)
        if stall >= 3:
            break
        new = new_directions(th, pt, nd, bad, bad.shape[0], ratio)
        if nd + new[0].shape[0] > max_directions:
            break
    return nd, npool, False


@njit(cache=True, error_model="numpy")
def _initial_pool(scom, sfrc, cp, cf, max_directions):
    """The pool of verified equilibria (seeds and candidates), room for every later point, its
    hull kept at the front. Returns (points, forces, size)."""
    ns, nc = scom.shape[0], cp.shape[0]
    pcap = ns + nc + 3 * max_directions + 64
    pp = np.empty((pcap, 2))
    pf = np.empty((pcap, 3, 3))
    pp[:ns] = scom
    pf[:ns] = sfrc
    pp[ns : ns + nc] = cp
    pf[ns : ns + nc] = cf
    npool, _convex = _prune(pp, pf, ns + nc)
    return pp, pf, npool


@njit(cache=True, error_model="numpy")
def _seed_hull(p, n, mu, S, T):
    """The angle-chart seeds (``critical.refine.seed_points``), reduced to their hull: on the
    ``SEED_GRID_COMPILED`` grid, on the reference's ``SEED_GRID`` when that finds fewer than
    three (a small region)."""
    scom, sfrc = seeds(p, n, mu, S, T, SEED_GRID_COMPILED)
    if scom.shape[0] < 3 and SEED_GRID != SEED_GRID_COMPILED:  # (not the same grid twice)
        scom, sfrc = seeds(p, n, mu, S, T, SEED_GRID)
    if scom.shape[0] >= 3:
        sh = hull(scom)
        if sh.shape[0] >= 3:
            return take2(scom, sh), take3(sfrc, sh)
    return scom, sfrc


@njit(cache=True, error_model="numpy")
def _degenerate(xt, n, mu, pp, pf, idx, th, up, nd, tol):
    """A region that is a point or a segment (the hull of the verified points has one or two
    vertices): certified like a polygon, by the Hausdorff bound of the outer polygon to the
    segment (or point) of the kept vertices, recomputed for them (status 6), else status 4."""
    empty2 = np.zeros((0, 2))
    empty3 = np.zeros((0, 3, 3))
    nv = idx.shape[0]
    if nv == 2:  # the same point twice (the hull keeps both of two equal points)
        a, b = idx[0], idx[1]
        size = 1.0 + abs(pp[a, 0]) + abs(pp[a, 1])
        if math.hypot(pp[a, 0] - pp[b, 0], pp[a, 1] - pp[b, 1]) <= 1e-12 * size:
            nv = 1
    verts = take2(pp, idx[:nv])
    vf = take3(pf, idx[:nv])
    pt = np.empty((nd, 2))
    support_points(verts, nv, False, th, nd, pt)
    outer, bound = outer_bound(th, up, pt, nd, np.mean(verts[:, 0]), np.mean(verts[:, 1]))
    if not (bound <= tol):
        return 4, empty2, empty3, empty2, bound, nd
    if not _verified(xt, n, mu, vf):
        return 3, empty2, empty3, empty2, bound, nd
    return 6, verts, vf, outer, bound, nd


@njit(cache=True, error_model="numpy")
def _finish(xt, n, mu, pool, npool, dirs, nd, reached, tol):
    """The inner polygon, its certificate and the verification of every vertex: the return
    value of ``region``."""
    empty2 = np.zeros((0, 2))
    empty3 = np.zeros((0, 3, 3))
    pp, pf = pool
    th, up, _Y, _Bt, _nok, pt, _done_extra, _solved = dirs
    idx = hull(pp[:npool])
    if idx.shape[0] < 3:
        if not reached:
            return 4, empty2, empty3, empty2, np.inf, nd
        return _degenerate(xt, n, mu, pp, pf, idx, th, up, nd, tol)
    verts = take2(pp, idx)
    vf = take3(pf, idx)
    if not reached:
        return 2, empty2, empty3, empty2, np.inf, nd
    outer, bound = outer_bound(th, up, pt, nd, np.mean(verts[:, 0]), np.mean(verts[:, 1]))
    if not (bound <= tol):
        return 2, empty2, empty3, empty2, bound, nd
    if not _verified(xt, n, mu, vf):
        return 3, empty2, empty3, empty2, bound, nd
    return 0, verts, vf, outer, bound, nd


@njit(cache=True, error_model="numpy")
def region(p, n, mu, tol, initial_directions, max_directions, max_rounds):
    """``critical.region.reference_region`` (with the candidates): returns
    (status, vertices (V, 2), their forces (V, 3, 3), outer polygon (K, 2), bound, directions)."""
    M, c, Jp, B, S, T, scale = setup(p, n, mu)
    xt = p[:, :2].copy()
    z = p[:, 2].copy()
    span = dual_span(Jp, scale)
    cp, cf, is_e1, G = candidates(p, n, mu, B, Jp)
    if cp.shape[0] >= 3:
        ok, verts, vf, outer, bound = _quick(
            M, c, Jp, xt, z, n, mu, scale, span, cp, cf, is_e1, G, tol
        )
        if ok:
            return 0, verts, vf, outer, bound, verts.shape[0]
    scom, sfrc = _seed_hull(p, n, mu, S, T)
    if scom.shape[0] + cp.shape[0] == 0:
        if empty_certificate(p, n, mu, M, c, Jp, np.empty(4)):
            return 5, np.zeros((0, 2)), np.zeros((0, 3, 3)), np.zeros((0, 2)), 0.0, 0
        return 1, np.zeros((0, 2)), np.zeros((0, 3, 3)), np.zeros((0, 2)), np.inf, 0
    pp, pf, npool = _initial_pool(scom, sfrc, cp, cf, max_directions)
    st = (M, c, Jp, xt, z, B, scale, span)
    dirs = _allocate(max_directions + 16)
    tols = (1e-11 * (1.0 + scale), 1e-12 * (1.0 + scale))  # support gap, candidate distance
    limits = (initial_directions, max_directions, max_rounds)
    nd, npool, reached = _refine(
        st, (cp, cf, is_e1, G), (scom, sfrc), (pp, pf), npool, dirs, TARGET_FRACTION * tol, limits,
        tols,
    )  # fmt: skip
    return _finish(xt, n, mu, (pp, pf), npool, dirs, nd, reached, tol)
