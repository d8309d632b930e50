"""Compiled (numba) closed-form leg IK of several legs at one base pose: the arithmetic of
``LegChain.closed_form_raw`` (robots/ik.py, which stays the reference and the fallback) and of
the world-to-base transform of ``CrawlKinematics._leg_ik``, operation by operation in the same
order, so that both give the same numbers; one call instead of one Python call per leg.

Each leg is described by ``LegChain.closed_form_params()`` (a float row, ``PARAMS`` wide);
``q`` is Pinocchio's configuration (base position, quaternion x y z w, joints), targets are
foot sphere centres in the world frame (m). Compiled on first use and cached on disk by numba
(``cache=True``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

FloatArray = Any

TWO_PI = 2.0 * math.pi
#: Width of a leg's parameter row (``LegChain.closed_form_params``).
PARAMS = 32


@njit(cache=True)
def _wrap_towards(value: float, lo: float, hi: float, ref: float) -> float:
    """``robots.ik._wrap_towards``: ``value + 2 pi k`` in [lo, hi] nearest ``ref`` if any,
    else nearest ``ref``."""
    v = value + TWO_PI * np.rint((ref - value) / TWO_PI)
    if lo <= v <= hi:
        return v
    best = v
    k0 = (lo - v if lo - v > 0.0 else 0.0) + (v - hi if v - hi > 0.0 else 0.0)
    k1 = abs(v - ref)
    for j in range(2):
        cand = v - TWO_PI if j == 0 else v + TWO_PI
        c0 = (lo - cand if lo - cand > 0.0 else 0.0) + (cand - hi if cand - hi > 0.0 else 0.0)
        c1 = abs(cand - ref)
        if c0 < k0 or (c0 == k0 and c1 < k1):
            k0, k1 = c0, c1
            best = cand
    return best


@njit(cache=True)
def closed_form(prm: FloatArray, x: float, y: float, z: float, ref: FloatArray,
                out: FloatArray) -> float:  # fmt: skip
    """``LegChain.closed_form_raw(x, y, z, ref)`` (base frame, m; ``ref`` the leg's angles):
    the angles into ``out``; returns the radians beyond the limits."""
    x -= prm[0]
    y -= prm[1]
    z -= prm[2]
    t_a = prm[3] * x + prm[4] * y + prm[5] * z
    t_b = prm[6] * x + prm[7] * y + prm[8] * z
    t_c = prm[9] * x + prm[10] * y + prm[11] * z
    d = prm[12]
    v0c, v0a = prm[13], prm[14]
    wc, wa = prm[15], prm[16]
    uc, ua = prm[17], prm[18]
    lw, lu, phi_w, phi_u, s3 = prm[19], prm[20], prm[21], prm[22], prm[23]
    haa = prm[24] > 0.5
    n = int(prm[25])
    th3_ref = s3 * ref[n - 1]
    knee_ref = 1.0 if math.sin(th3_ref + phi_u - phi_w) >= 0.0 else -1.0
    pcs = np.empty(2)
    npc = 1
    if haa:
        rho2 = t_b * t_b + t_c * t_c
        disc = rho2 - d * d
        if disc < 0.0:
            disc = 0.0
        pc_abs = math.sqrt(disc)
        ct, st = math.cos(th3_ref), math.sin(th3_ref)
        q2r = ref[1]
        ec = wc + ct * uc - st * ua
        ea = wa + st * uc + ct * ua
        pc_ref = v0c + math.cos(q2r) * ec - math.sin(q2r) * ea
        if pc_ref > 0.0:
            pcs[0], pcs[1] = pc_abs, -pc_abs
        else:
            pcs[0], pcs[1] = -pc_abs, pc_abs
        npc = 2
        if pc_abs == 0.0:
            pcs[0] = 0.0
            npc = 1
        ang = math.atan2(t_c, t_b)
    else:
        pcs[0] = t_c
        ang = 0.0
    cand = np.empty(3)
    best_k0, best_k1 = np.inf, np.inf
    found = False
    da = t_a - v0a
    for ip in range(npc):
        pc = pcs[ip]
        dc = pc - v0c
        r2 = dc * dc + da * da
        kappa = (r2 - lw * lw - lu * lu) / (2.0 * lw * lu)
        if kappa > 1.0:
            kappa = 1.0
        elif kappa < -1.0:
            kappa = -1.0
        base = math.acos(kappa)
        nsg = 2 if 0.0 < base < math.pi else 1
        q2_dir = math.atan2(da, dc)
        for isg in range(nsg):
            if nsg == 1:
                sgn = 1.0
            else:
                sgn = knee_ref if isg == 0 else -knee_ref
            th3 = sgn * base - phi_u + phi_w
            c3, sn3 = math.cos(th3), math.sin(th3)
            ec = wc + c3 * uc - sn3 * ua
            ea = wa + sn3 * uc + c3 * ua
            q2 = q2_dir - math.atan2(ea, ec)
            if haa:
                cand[0] = ang - math.atan2(pc, d)
                cand[1] = q2
                cand[2] = s3 * th3
            else:
                cand[0] = q2
                cand[1] = s3 * th3
            excess = 0.0
            dist = 0.0
            for i in range(n):
                v = cand[i]
                r = ref[i]
                lo, hi = prm[26 + i], prm[29 + i]
                v += TWO_PI * np.rint((r - v) / TWO_PI)
                if v < lo or v > hi:
                    v = _wrap_towards(v, lo, hi, r)
                    if v < lo:
                        excess += lo - v
                    elif v > hi:
                        excess += v - hi
                cand[i] = v
                dist += (v - r) * (v - r)
            if excess == 0.0:
                for i in range(n):
                    out[i] = cand[i]
                return 0.0
            if not found or excess < best_k0 or (excess == best_k0 and dist < best_k1):
                found = True
                best_k0, best_k1 = excess, dist
                for i in range(n):
                    out[i] = cand[i]
    return best_k0


@njit(cache=True)
def legs_ik(q: FloatArray, targets: FloatArray, params: FloatArray,
            qidx: FloatArray) -> FloatArray:  # fmt: skip
    """A copy of ``q`` (nq,) with leg ``k``'s angles (``q[qidx[k, :n_k]]``) put by its closed
    form (``params[k]``) on ``targets[k]`` (world sphere centre, m), from ``q``'s base pose;
    each leg's own angles in ``q`` pick its branch."""
    x, y, z, w = q[3], q[4], q[5], q[6]
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    px, py, pz = q[0], q[1], q[2]
    out = q.copy()
    ref = np.empty(3)
    res = np.empty(3)
    for k in range(targets.shape[0]):
        dx, dy, dz = targets[k, 0] - px, targets[k, 1] - py, targets[k, 2] - pz
        lx = r00 * dx + r10 * dy + r20 * dz
        ly = r01 * dx + r11 * dy + r21 * dz
        lz = r02 * dx + r12 * dy + r22 * dz
        n = int(params[k, 25])
        for i in range(n):
            ref[i] = out[qidx[k, i]]
        closed_form(params[k], lx, ly, lz, ref, res)
        for i in range(n):
            out[qidx[k, i]] = res[i]
    return out


@njit(cache=True)
def closed_form_fk(prm: FloatArray, qa: FloatArray, out: FloatArray) -> None:
    """``LegChain.closed_form_fk``: the sphere centre (base frame, m) of the leg angles ``qa``
    into ``out`` (3,)."""
    s3c = prm[23]
    if prm[24] > 0.5:
        q1, q2, th3 = qa[0], qa[1], s3c * qa[2]
    else:
        q1, q2, th3 = 0.0, qa[0], s3c * qa[1]
    wc, wa = prm[15], prm[16]
    uc, ua = prm[17], prm[18]
    c3, s3 = math.cos(th3), math.sin(th3)
    ec = wc + c3 * uc - s3 * ua
    ea = wa + s3 * uc + c3 * ua
    c2, s2 = math.cos(q2), math.sin(q2)
    pc = prm[13] + c2 * ec - s2 * ea
    pa = prm[14] + s2 * ec + c2 * ea
    d = prm[12]
    c1, s1 = math.cos(q1), math.sin(q1)
    pb, pc = c1 * d - s1 * pc, s1 * d + c1 * pc
    for i in range(3):
        out[i] = prm[i] + prm[3 + i] * pa + prm[6 + i] * pb + prm[9 + i] * pc


@njit(cache=True)
def legs_ik_measured(q: FloatArray, targets: FloatArray, params: FloatArray,
                     qidx: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """``legs_ik`` and where each solved foot lands, by the closed form's own forward
    kinematics at the base pose of ``q``: the configuration, the residuals ``target -
    reached`` (k, 3, world, m) and their lengths (k,)."""
    out = legs_ik(q, targets, params, qidx)
    x, y, z, w = q[3], q[4], q[5], q[6]
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    k_legs = targets.shape[0]
    res = np.empty((k_legs, 3))
    err = np.empty(k_legs)
    qa = np.empty(3)
    loc = np.empty(3)
    for k in range(k_legs):
        n = int(params[k, 25])
        for i in range(n):
            qa[i] = out[qidx[k, i]]
        closed_form_fk(params[k], qa, loc)
        rx = targets[k, 0] - (q[0] + (r00 * loc[0] + r01 * loc[1] + r02 * loc[2]))
        ry = targets[k, 1] - (q[1] + (r10 * loc[0] + r11 * loc[1] + r12 * loc[2]))
        rz = targets[k, 2] - (q[2] + (r20 * loc[0] + r21 * loc[1] + r22 * loc[2]))
        res[k, 0], res[k, 1], res[k, 2] = rx, ry, rz
        err[k] = math.sqrt(rx * rx + ry * ry + rz * rz)
    return out, res, err
