"""Compiled (numba) kernel of ``stability.gravito_inertial_batch.pyramid_checks``: the
inscribed-pyramid gravito-inertial regions of one stance for many CoM accelerations, and the
margin of each frame's CoM in its own region, in one call without numpy set-up per frame.

``pyramid_margins`` runs, per acceleration, what ``gravito_inertial_batch.pyramid_cuts`` and
``GravitoInertialCuts.margins`` do in numpy (the apparent down and its checks, the rotation to
the vertical, the rotated contacts, ``_compilable``, ``batch.pyramid_matrices``, the contour
tracking of ``polyhedral.tracked_polygon``, the map back to the world-horizontal cut at
``z = 0``, the CoM's signed distance inside the cut), operation by operation in the same order,
so that its numbers are the numpy path's (numpy's ``einsum`` adds its three or four products
in two lanes, ``(t0 + t2) + (t1 + t3)``: copied here; ``_dot3``). What the numpy path hands to
the public one-by-one path (refused accelerations, stances out of range, failed certificates,
a CoM outside its region) is flagged for the caller to do the same.

Nothing of the contour tracking is copied: ``tracked_polygon`` is called as the batch kernels
call it.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numba import njit

from stability._numba.polyhedral import tracked_polygon

#: Status of an acceleration or a stance the compiled path does not take (the caller uses the
#: public path); the others are ``tracked_polygon``'s (0 OK, 1 EMPTY, 2 FAIL, 3 RAY) and
#: ``OVERFLOW``.
REFUSED = -1
#: A region with more vertices than the slots hold (as ``_numba/batch.OVERFLOW``).
OVERFLOW = 9


@njit(cache=True, inline="always")
def _dot3(a0, a1, a2, b0, b1, b2):
    """``einsum`` of three products, in numpy's order: ``(t0 + t2) + t1``."""
    return (a0 * b0 + a2 * b2) + a1 * b1


@njit(cache=True)
def _rotation(u0, u1, u2, rot):
    """``gravito_inertial_batch.rotations_to_vertical`` of one apparent down into ``rot``."""
    r = math.sqrt(_dot3(u0, u1, u2, u0, u1, u2))
    u0 = u0 / r
    u1 = u1 / r
    u2 = u2 / r
    s = math.hypot(u0, u1)
    c = -u2
    big = s >= 1e-15
    sd = s if big else 1.0
    kx = -u1 / sd if big else 0.0
    ky = u0 / sd if big else 0.0
    w = 1.0 - c if big else 0.0
    rot[0, 0] = 1.0 + w * (kx * kx - 1.0)
    rot[0, 1] = w * kx * ky
    rot[0, 2] = s * ky
    rot[1, 0] = rot[0, 1]
    rot[1, 1] = 1.0 + w * (ky * ky - 1.0)
    rot[1, 2] = -s * kx
    rot[2, 0] = -s * ky
    rot[2, 1] = s * kx
    rot[2, 2] = 1.0 - w
    if not big and c <= 0:  # straight up: a half turn about x
        for i in range(3):
            for j in range(3):
                rot[i, j] = 0.0
        rot[0, 0] = 1.0
        rot[1, 1] = -1.0
        rot[2, 2] = -1.0


@njit(cache=True)
def _down(a, gravity, max_acc, min_vertical, d):
    """``gravito_inertial_batch._downs`` of one acceleration: the unit apparent down into
    ``d`` and whether ``apparent_down`` accepts it."""
    l0 = -a[0]
    l1 = -a[1]
    l2 = -gravity - a[2]
    size = math.sqrt((l0 * l0 + l1 * l1) + l2 * l2)
    if not size > 0.0:
        return False
    d[0] = l0 / size
    d[1] = l1 / size
    d[2] = l2 / size
    finite = math.isfinite(a[0]) and math.isfinite(a[1]) and math.isfinite(a[2])
    ok = finite and math.sqrt((a[0] * a[0] + a[1] * a[1]) + a[2] * a[2]) <= max_acc
    return ok and -d[2] >= min_vertical


@njit(cache=True)
def _lanes(x, y, k):
    """``einsum("k,k->", x, y)`` over ``k`` terms in numpy's two lanes (even and odd terms;
    for fewer than 8 terms, the planner's stances)."""
    if k == 1:
        return x[0] * y[0]
    e = x[0] * y[0]
    o = x[1] * y[1]
    for j in range(2, k):
        if j % 2 == 0:
            e = e + x[j] * y[j]
        else:
            o = o + x[j] * y[j]
    return e + o


@njit(cache=True)
def _compilable_one(rp, k, dx, dy):
    """The shape test of ``gravito_inertial_batch._compilable`` for one rotated stance (k, 3):
    3+ contacts clearly not collinear."""
    mx = 0.0
    my = 0.0
    for j in range(k):
        mx = mx + rp[j, 0]
        my = my + rp[j, 1]
    mx = mx / k
    my = my / k
    for j in range(k):
        dx[j] = rp[j, 0] - mx
        dy[j] = rp[j, 1] - my
    sxx = _lanes(dx, dx, k)
    syy = _lanes(dy, dy, k)
    sxy = _lanes(dx, dy, k)
    tr = sxx + syy
    det = sxx * syy - sxy * sxy
    big = 0.5 * (tr + math.sqrt(max(tr * tr - 4.0 * det, 0.0)))
    return tr > 0.0 and det > 0.0 and det / big > 1e-10 * big


@njit(cache=True)
def _matrices(rp, rn, mu, cth, sth, A, C):
    """``batch.pyramid_matrices`` (inscribed, ``cones.stance_generators``) of one rotated
    stance into ``A`` (4, k e) and ``C`` (2, k e); returns the centre (x, y) and the scale."""
    k = rp.shape[0]
    e = cth.shape[0]
    cx = 0.0
    cy = 0.0
    cz = 0.0
    for j in range(k):
        cx = cx + rp[j, 0]
        cy = cy + rp[j, 1]
        cz = cz + rp[j, 2]
    cx = cx / k
    cy = cy / k
    cz = cz / k
    scale = 0.0
    for a in range(3):
        lo = rp[0, a]
        hi = rp[0, a]
        for j in range(1, k):
            lo = min(lo, rp[j, a])
            hi = max(hi, rp[j, a])
        scale = max(scale, hi - lo) if a > 0 else hi - lo
    for i in range(k):
        nx, ny, nz = rn[i, 0], rn[i, 1], rn[i, 2]
        ax, ay, az = abs(nx), abs(ny), abs(nz)
        use_x = ax <= ay and ax <= az
        use_y = not use_x and ay <= az
        if use_x:
            sx, sy, sz = 0.0, -nz, ny
        elif use_y:
            sx, sy, sz = nz, 0.0, -nx
        else:
            sx, sy, sz = -ny, nx, 0.0
        r = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
        sx, sy, sz = sx * r, sy * r, sz * r
        tx, ty, tz = ny * sz - nz * sy, nz * sx - nx * sz, nx * sy - ny * sx
        m = mu[i] * 1.0
        x = (rp[i, 0] - cx) / scale
        y = (rp[i, 1] - cy) / scale
        z = (rp[i, 2] - cz) / scale
        for j in range(e):
            g0 = (m * sx) * cth[j] + (m * tx) * sth[j] + nx
            g1 = (m * sy) * cth[j] + (m * ty) * sth[j] + ny
            g2 = (m * sz) * cth[j] + (m * tz) * sth[j] + nz
            col = i * e + j
            A[0, col] = g0
            A[1, col] = g1
            A[2, col] = g2
            A[3, col] = x * g1 - y * g0
            C[0, col] = x * g2 - z * g0
            C[1, col] = y * g2 - z * g1
    return cx, cy, scale


@njit(cache=True)
def _margin(v, nv, rx, ry):
    """``GravitoInertialCuts.margins`` of one reference point in a polygon (nv >= 3): minus
    the largest excess over the edges' lines (NaN propagates)."""
    worst = -math.inf
    for i in range(nv):
        j = i + 1 if i + 1 < nv else 0
        ex = v[j, 0] - v[i, 0]
        ey = v[j, 1] - v[i, 1]
        norm = math.hypot(ex, ey)
        nx = ey / norm
        ny = -ex / norm
        off = nx * v[i, 0] + ny * v[i, 1]
        excess = nx * rx + ny * ry - off
        if excess > worst or math.isnan(excess):
            worst = excess
            if math.isnan(excess):
                break
    return -worst


@njit(cache=True)
def _regions(p, nrm, mu, acc, sel, cth, sth, limits, status, counts, verts, shears):
    """``gravito_inertial_batch.pyramid_cuts`` of the accelerations ``acc[sel]`` (as one
    batch), written into the rows ``sel`` of ``status``, ``counts``, ``verts`` (N, cap, 2) and
    ``shears`` (N, 2); rows the compiled path does not take are left ``REFUSED``."""
    gravity, max_acc, min_vertical = limits[0], limits[1], limits[2]
    max_coord, min_rel, min_mu, max_mu = limits[3], limits[4], limits[5], limits[6]
    cap = verts.shape[1]
    k = p.shape[0]
    n = len(sel)
    e = cth.shape[0]
    rps = np.empty((n, k, 3))
    rns = np.empty((n, k, 3))
    maps = np.empty((n, 2, 3))
    oks = np.zeros(n, dtype=np.bool_)
    # the stance's centroid, as ``p.mean(axis=0)``
    px, py, pz = 0.0, 0.0, 0.0
    for j in range(k):
        px = px + p[j, 0]
        py = py + p[j, 1]
        pz = pz + p[j, 2]
    px, py, pz = px / k, py / k, pz / k
    rel = np.empty((k, 3))
    span2 = -math.inf
    for j in range(k):
        rel[j, 0] = p[j, 0] - px
        rel[j, 1] = p[j, 1] - py
        rel[j, 2] = p[j, 2] - pz
        span2 = max(span2, _dot3(rel[j, 0], rel[j, 1], rel[j, 2], rel[j, 0], rel[j, 1], rel[j, 2]))
    span = math.sqrt(span2)
    d = np.empty(3)
    rot = np.empty((3, 3))
    far2 = 0.0
    for t in range(n):
        i = sel[t]
        status[i] = REFUSED
        counts[i] = 0
        ok = _down(acc[i], gravity, max_acc, min_vertical, d)
        oks[t] = ok
        if ok:
            _rotation(d[0], d[1], d[2], rot)
        else:
            _rotation(0.0, 0.0, -1.0, rot)
        # the cut map (``_cut_maps``): m = rot^T
        mz = rot[2, 2]
        for a in range(2):
            for b in range(2):
                maps[t, a, b] = rot[b, a] - rot[2, a] * rot[b, 2] / mz
            shears[i, a] = rot[2, a] / mz
        maps[t, 0, 2] = px - shears[i, 0] * pz
        maps[t, 1, 2] = py - shears[i, 1] * pz
        cx, cy, cz = 0.0, 0.0, 0.0
        for j in range(k):
            for a in range(3):
                r0, r1, r2 = rot[a, 0], rot[a, 1], rot[a, 2]
                rps[t, j, a] = _dot3(r0, r1, r2, rel[j, 0], rel[j, 1], rel[j, 2])
                rns[t, j, a] = _dot3(r0, r1, r2, nrm[j, 0], nrm[j, 1], nrm[j, 2])
            for _ in range(2):  # normalised twice, as the numpy path (``Contact`` does again)
                r = math.sqrt(_dot3(rns[t, j, 0], rns[t, j, 1], rns[t, j, 2],
                                    rns[t, j, 0], rns[t, j, 1], rns[t, j, 2]))  # fmt: skip
                for a in range(3):
                    rns[t, j, a] = rns[t, j, a] / r
            cx = cx + rps[t, j, 0]
            cy = cy + rps[t, j, 1]
            cz = cz + rps[t, j, 2]
        cx, cy, cz = cx / k, cy / k, cz / k
        far2 = max(far2, _dot3(cx, cy, cz, cx, cy, cz))
    far = math.sqrt(far2)
    inside = span <= max_coord and not (0.0 < span < min_rel * far)
    mu_ok = True
    for j in range(k):
        mu_ok = mu_ok and mu[j] >= min_mu and mu[j] <= max_mu
    if k < 3 or not inside or not mu_ok:
        return
    m = k * e
    kcap = 60 + 20 * m
    A = np.empty((4, m))
    C = np.empty((2, m))
    bases = np.empty((kcap, 4), dtype=np.int64)
    starts = np.empty(kcap + 1)
    ends = np.empty(kcap)
    info = np.empty(5, dtype=np.int64)
    poly = np.empty((kcap, 2))
    dx = np.empty(k)
    dy = np.empty(k)
    for t in range(n):
        i = sel[t]
        if not oks[t] or not _compilable_one(rps[t], k, dx, dy):
            continue
        cx, cy, scale = _matrices(rps[t], rns[t], mu, cth, sth, A, C)
        st, nv = tracked_polygon(A, C, bases, starts, ends, info, poly)
        if st == 0 and nv > cap:
            st = OVERFLOW
        status[i] = st
        if st != 0:
            continue
        counts[i] = nv
        a00, a01, b0 = maps[t, 0, 0], maps[t, 0, 1], maps[t, 0, 2]
        a10, a11, b1 = maps[t, 1, 0], maps[t, 1, 1], maps[t, 1, 2]
        flip = a00 * a11 - a01 * a10 < 0 and nv >= 3
        for j in range(nv):
            x = poly[j, 0] * scale + cx
            y = poly[j, 1] * scale + cy
            w = nv - 1 - j if flip else j
            verts[i, w, 0] = x * a00 + y * a01 + b0
            verts[i, w, 1] = x * a10 + y * a11 + b1


@njit(cache=True)
def _inside_margin(verts, counts, shears, i, c):
    """The margin (m) of CoM ``c`` (3,) in region ``i``, NaN where the caller must use
    ``margins_of`` (the CoM outside, a segment or a point)."""
    nv = counts[i]
    if nv < 3:
        return math.nan
    rx = c[0] - c[2] * shears[i, 0]
    ry = c[1] - c[2] * shears[i, 1]
    mg = _margin(verts[i], nv, rx, ry)
    return mg if mg >= 0.0 else math.nan


@njit(cache=True)
def _zmp(acc, limits, height, zmp):
    """``gravito_inertial.zmp_shifts(height, acc)`` into ``zmp`` (NaN where refused)."""
    d = np.empty(3)
    absh = abs(height)
    for i in range(acc.shape[0]):
        if _down(acc[i], limits[0], limits[1], limits[2], d):
            zmp[i] = absh * math.hypot(d[0], d[1]) / -d[2]
        else:
            zmp[i] = math.nan


@njit(cache=True)
def _corner_bound(p, nrm, shrunk, acc, coms, cth, sth, limits, cap, bound):
    """``planner.crawl.dynamic_bounds._corner_bound``: the smallest margin of each CoM over the
    regions, on the pyramids of friction ``shrunk``, of the corners of a box around the frames'
    tilts ``t = -a_xy / (g + a_z)`` (``-inf`` where no bound is found)."""
    n = acc.shape[0]
    gravity = limits[0]
    for i in range(n):
        bound[i] = -math.inf
    if n <= 2:
        return
    tilt = np.empty((n, 2))
    far = 0
    big = -1.0
    for i in range(n):
        lift = gravity + acc[i, 2]
        if not lift > 0.0:
            return
        tilt[i, 0] = -acc[i, 0] / lift
        tilt[i, 1] = -acc[i, 1] / lift
        t2 = tilt[i, 0] * tilt[i, 0] + tilt[i, 1] * tilt[i, 1]
        if t2 > big:
            big = t2
            far = i
    size = math.sqrt(big)
    u0, u1 = 1.0, 0.0
    if size > 1e-12:
        u0, u1 = tilt[far, 0] / size, tilt[far, 1] / size
    v0, v1 = -u1, u0
    s_lo, s_hi, l_lo, l_hi = math.inf, -math.inf, math.inf, -math.inf
    for i in range(n):
        s = tilt[i, 0] * u0 + tilt[i, 1] * u1
        lat = tilt[i, 0] * v0 + tilt[i, 1] * v1
        s_lo, s_hi = min(s_lo, s), max(s_hi, s)
        l_lo, l_hi = min(l_lo, lat), max(l_hi, lat)
    corners = np.zeros((4, 3))
    nc = 0
    for along in (s_lo, s_hi):
        for across in (l_lo, l_hi):
            t0 = along * u0 + across * v0
            t1 = along * u1 + across * v1
            new = True
            for j in range(nc):
                if corners[j, 0] == -gravity * t0 and corners[j, 1] == -gravity * t1:
                    new = False
            if new:
                corners[nc, 0] = -gravity * t0
                corners[nc, 1] = -gravity * t1
                nc += 1
    cacc = corners[:nc]
    sel = np.arange(nc)
    status = np.empty(nc, dtype=np.int64)
    counts = np.zeros(nc, dtype=np.int64)
    verts = np.zeros((nc, cap, 2))
    shears = np.empty((nc, 2))
    _regions(p, nrm, shrunk, cacc, sel, cth, sth, limits, status, counts, verts, shears)
    for j in range(nc):
        if status[j] != 0 or counts[j] < 3:
            return
    for i in range(n):
        best = math.inf
        for j in range(nc):
            mg = _inside_margin(verts, counts, shears, j, coms[i])
            if not mg >= 0.0:
                best = -math.inf
                break
            best = min(best, mg)
        bound[i] = best


@njit(cache=True)
def pyramid_margins(p, nrm, mu, acc, coms, cth, sth, limits, height, cap, shrunk, need):
    """Regions and margins of one stance for N accelerations.

    ``p``, ``nrm`` (k, 3): contact points and unit normals (world frame); ``mu`` (k,);
    ``acc``, ``coms`` (N, 3); ``cth``, ``sth`` (edges,): the pyramid sides' cosines and sines;
    ``limits``: (gravity, MAX_ACCELERATION, MIN_VERTICAL, MAX_COORDINATE, MIN_RELATIVE_SIZE,
    MIN_MU, MAX_MU); ``height``: the CoM height of the ZMP shifts (m); ``cap``: vertex slots;
    ``shrunk`` (k,) and ``need`` (m): a frame whose corner bound (``_corner_bound`` on the
    pyramids of friction ``shrunk``) is at least ``need`` gets that bound instead of its own
    region (``need = inf``: every frame its own region).
    Returns (status (N,), counts (N,), vertices (N, cap, 2) of the cuts at ``z = 0``, shears
    (N, 2), margins (N,), ZMP shifts (N,), proved (N,)). A margin is NaN where the caller must
    use ``margins_of`` (a CoM outside, a segment or a point); a ZMP shift is NaN where the
    acceleration is refused; status ``REFUSED`` where the caller must use the public path."""
    n = acc.shape[0]
    status = np.full(n, REFUSED, dtype=np.int64)
    counts = np.zeros(n, dtype=np.int64)
    verts = np.zeros((n, cap, 2))
    shears = np.zeros((n, 2))
    margins = np.full(n, -math.inf)
    zmp = np.empty(n)
    _zmp(acc, limits, height, zmp)
    bound = np.full(n, -math.inf)
    if need < math.inf:
        _corner_bound(p, nrm, shrunk, acc, coms, cth, sth, limits, cap, bound)
    proved = bound >= need
    sel = np.flatnonzero(~proved)
    _regions(p, nrm, mu, acc, sel, cth, sth, limits, status, counts, verts, shears)
    for i in range(n):
        if proved[i]:
            margins[i] = bound[i]
            status[i] = 0
        elif status[i] == 0:
            margins[i] = _inside_margin(verts, counts, shears, i, coms[i])
    return status, counts, verts, shears, margins, zmp, proved


# Drop cached kernels built from other sources (numba checks a cached function against its
# own file only; see cache.sync_cache).
from stability._numba.cache import sync_cache  # noqa: E402

sync_cache(sys.modules[__name__])
