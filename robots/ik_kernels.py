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


# --- the whole body at held feet: IK, CoM and its linearisation ------------------------------
# A kinematic tree of revolute joints on a free flyer, as Pinocchio's model holds it (joint 1
# the free flyer, joints 2.. revolute about an axis of their frame, parents before
# children): ``parent`` (nj,), ``axis_id`` (nj,) 0/1/2 (x/y/z) or 3 (the unit ``jaxis`` (nj,
# 3), which also holds x/y/z as unit vectors), ``jq`` (nj,) q index, ``jrot`` (nj, 3,
# 3) and ``jtrans`` (nj, 3) the joint placements in their parents, ``mass`` (nj,) and ``lever``
# (nj, 3) each body's mass and CoM in its joint frame. ``CrawlKinematics.tree_arrays`` builds
# them from the Pinocchio model; the arithmetic follows Pinocchio's forward kinematics and
# ``centerOfMass`` / ``jacobianCenterOfMass`` (equal to rounding: tests/robots/test_pose_kernel.py).


@njit(cache=True)
def _cross(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _axis(rot: FloatArray, axis: FloatArray, out: FloatArray) -> None:
    """``rot @ axis``: a joint's world axis (a column of ``rot`` exactly for x, y, z)."""
    for row in range(3):
        out[row] = rot[row, 0] * axis[0] + rot[row, 1] * axis[1] + rot[row, 2] * axis[2]


@njit(cache=True)
def tree_fk(q: FloatArray, parent: FloatArray, axis_id: FloatArray, jaxis: FloatArray,
            jq: FloatArray, jrot: FloatArray, jtrans: FloatArray, orot: FloatArray,
            opos: FloatArray) -> None:  # fmt: skip
    """World placements of every joint of ``q`` (Pinocchio's ``oMi``) into ``orot`` (nj, 3, 3)
    and ``opos`` (nj, 3); joint 0 is the world, joint 1 the free flyer (quaternion x y z w
    rotated the way Eigen's ``toRotationMatrix`` does)."""
    x, y, z, w = q[3], q[4], q[5], q[6]
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    r = orot[1]
    r[0, 0], r[0, 1], r[0, 2] = 1.0 - (tyy + tzz), txy - twz, txz + twy
    r[1, 0], r[1, 1], r[1, 2] = txy + twz, 1.0 - (txx + tzz), tyz - twx
    r[2, 0], r[2, 1], r[2, 2] = txz - twy, tyz + twx, 1.0 - (txx + tyy)
    opos[1, 0], opos[1, 1], opos[1, 2] = q[0], q[1], q[2]
    loc = np.empty((3, 3))
    rj = np.empty((3, 3))
    for i in range(2, parent.shape[0]):
        c, s = math.cos(q[jq[i]]), math.sin(q[jq[i]])
        a = axis_id[i]
        pr = jrot[i]
        if a == 3:  # about the unit axis jaxis[i] (Pinocchio's toRotationMatrix)
            ux, uy, uz = jaxis[i, 0], jaxis[i, 1], jaxis[i, 2]
            omc = 1.0 - c
            rj[0, 0], rj[1, 1], rj[2, 2] = c + ux * ux * omc, c + uy * uy * omc, c + uz * uz * omc
            t = omc * ux * uy
            rj[0, 1], rj[1, 0] = t - s * uz, t + s * uz
            t = omc * ux * uz
            rj[0, 2], rj[2, 0] = t + s * uy, t - s * uy
            t = omc * uy * uz
            rj[1, 2], rj[2, 1] = t - s * ux, t + s * ux
        # liMi rotation: the placement's rotation times the joint's
        for row in range(3):
            p0, p1, p2 = pr[row, 0], pr[row, 1], pr[row, 2]
            if a == 0:
                loc[row, 0], loc[row, 1], loc[row, 2] = p0, p1 * c + p2 * s, p2 * c - p1 * s
            elif a == 1:
                loc[row, 0], loc[row, 1], loc[row, 2] = p0 * c - p2 * s, p1, p0 * s + p2 * c
            elif a == 2:
                loc[row, 0], loc[row, 1], loc[row, 2] = p0 * c + p1 * s, p1 * c - p0 * s, p2
            else:
                for col in range(3):
                    loc[row, col] = p0 * rj[0, col] + p1 * rj[1, col] + p2 * rj[2, col]
        j = parent[i]
        rp = orot[j]
        for row in range(3):
            for col in range(3):
                orot[i, row, col] = (
                    rp[row, 0] * loc[0, col] + rp[row, 1] * loc[1, col] + rp[row, 2] * loc[2, col]
                )
            opos[i, row] = opos[j, row] + (
                rp[row, 0] * jtrans[i, 0] + rp[row, 1] * jtrans[i, 1] + rp[row, 2] * jtrans[i, 2]
            )


@njit(cache=True)
def _solve3(mat: FloatArray, rhs: FloatArray, out: FloatArray) -> None:
    """``out = mat^-1 rhs`` for (3, 3) ``mat`` and (3, m) ``rhs``: Gaussian elimination with
    partial pivoting (LAPACK's ``gesv`` steps; ``mat`` and ``rhs`` are overwritten)."""
    m = rhs.shape[1]
    for col in range(3):
        piv = col
        for row in range(col + 1, 3):
            if abs(mat[row, col]) > abs(mat[piv, col]):
                piv = row
        if piv != col:
            for k in range(3):
                mat[col, k], mat[piv, k] = mat[piv, k], mat[col, k]
            for k in range(m):
                rhs[col, k], rhs[piv, k] = rhs[piv, k], rhs[col, k]
        for row in range(col + 1, 3):
            f = mat[row, col] / mat[col, col]
            for k in range(col + 1, 3):
                mat[row, k] -= f * mat[col, k]
            for k in range(m):
                rhs[row, k] -= f * rhs[col, k]
    for k in range(m):
        for row in range(2, -1, -1):
            acc = rhs[row, k]
            for c2 in range(row + 1, 3):
                acc -= mat[row, c2] * out[c2, k]
            out[row, k] = acc / mat[row, row]


@njit(cache=True)
def com_jacobian(q: FloatArray, parent: FloatArray, axis_id: FloatArray, jaxis: FloatArray,
                 jq: FloatArray, jv: FloatArray, jrot: FloatArray, jtrans: FloatArray,
                 mass: FloatArray, lever: FloatArray, orot: FloatArray, opos: FloatArray,
                 com: FloatArray, jcom: FloatArray) -> None:  # fmt: skip
    """The placements of ``q`` (``tree_fk``), the whole-body CoM (3,) into ``com`` and its
    Jacobian (3, nv) into ``jcom`` (free-flyer velocity in the base frame first: Pinocchio's
    ``jacobianCenterOfMass``): per joint, the subtree's mass times the velocity of the world
    origin minus the subtree's first mass moment crossed with the angular velocity, over the
    total mass."""
    tree_fk(q, parent, axis_id, jaxis, jq, jrot, jtrans, orot, opos)
    nj = parent.shape[0]
    moment = np.zeros((nj, 3))
    msub = np.zeros(nj)
    for i in range(1, nj):
        msub[i] = mass[i]
        for row in range(3):
            moment[i, row] = mass[i] * (opos[i, row] + (orot[i, row, 0] * lever[i, 0]
                                        + orot[i, row, 1] * lever[i, 1]
                                        + orot[i, row, 2] * lever[i, 2]))  # fmt: skip
    ax = np.empty(3)
    v = np.empty(3)
    cr = np.empty(3)
    for i in range(nj - 1, 0, -1):
        j = parent[i]
        for row in range(3):
            moment[j, row] += moment[i, row]
        msub[j] += msub[i]
        if i == 1:
            for c in range(3):
                for row in range(3):
                    ax[row] = orot[1, row, c]
                    jcom[row, c] = msub[1] * ax[row]
                _cross(opos[1], ax, v)
                _cross(moment[1], ax, cr)
                for row in range(3):
                    jcom[row, 3 + c] = msub[1] * v[row] - cr[row]
        else:
            _axis(orot[i], jaxis[i], ax)
            _cross(opos[i], ax, v)
            _cross(moment[i], ax, cr)
            for row in range(3):
                jcom[row, jv[i]] = msub[i] * v[row] - cr[row]
    for row in range(3):
        com[row] = moment[0, row] / msub[0]
        for c in range(jcom.shape[1]):
            jcom[row, c] /= msub[0]


@njit(cache=True)
def held_samples(q: FloatArray, seeds: FloatArray, legs: FloatArray, feet: FloatArray,
                 params: FloatArray, qidx: FloatArray, ljoint: FloatArray, fparent: FloatArray,
                 ftrans: FloatArray, parent: FloatArray, axis_id: FloatArray,
                 jaxis: FloatArray, jq: FloatArray, jv: FloatArray, jrot: FloatArray,
                 jtrans: FloatArray, mass: FloatArray, lever: FloatArray,
                 damping: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray,
                                          FloatArray]:  # fmt: skip
    """Every sample ``s`` at the base pose of ``q``: its legs ``legs[s, k]`` (index into the
    leg rows of ``params``, ``qidx`` (4, 3), ``ljoint`` (4, 3): the legs' tree joints, -1
    ends the list) solved by the closed form onto ``feet[s, k]`` (world sphere centres, m)
    from the joint angles of ``seeds[s]`` (``legs_ik``); then the CoM, its derivative
    ``A = dCoM/ddv`` (3, 6) with those feet held (each held leg's damped least squares
    ``dq = M dv``, ``M = -(J'J + damping I)^-1 J' J_base``) and where each solved foot lands
    (the sphere centre frame: parent joint ``fparent``, translation ``ftrans``).

    Returns the configurations (S, nq), CoMs (S, 3), ``A`` (S, 3, 6), maps (S, 4, 3, 6: slot
    ``k`` of the sample's legs) and the feet's distances to their targets (S, 4)."""
    n_s, k_max = legs.shape
    nq = q.shape[0]
    nj = parent.shape[0]
    jcom_width = 6 + (nj - 2)
    qs = np.empty((n_s, nq))
    coms = np.empty((n_s, 3))
    amat = np.zeros((n_s, 3, 6))
    maps = np.zeros((n_s, k_max, 3, 6))
    errs = np.zeros((n_s, k_max))
    x, y, z, w = q[3], q[4], q[5], q[6]
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    px, py, pz = q[0], q[1], q[2]
    ref = np.empty(3)
    res = np.empty(3)
    orot = np.zeros((nj, 3, 3))
    opos = np.zeros((nj, 3))
    jcom = np.zeros((3, jcom_width))
    foot = np.empty(3)
    ax = np.empty(3)
    v = np.empty(3)
    jp = np.empty((3, 6))
    jl = np.empty((3, 3))
    nrm = np.empty((3, 3))
    rhs = np.empty((3, 6))
    sol = np.empty((3, 6))
    for s in range(n_s):
        out = qs[s]
        for i in range(nq):
            out[i] = seeds[s, i]
        for i in range(7):
            out[i] = q[i]
        for k in range(k_max):
            lg = legs[s, k]
            if lg < 0:
                break
            dx, dy, dz = feet[s, k, 0] - px, feet[s, k, 1] - py, feet[s, k, 2] - pz
            lx = r00 * dx + r10 * dy + r20 * dz
            ly = r01 * dx + r11 * dy + r21 * dz
            lz = r02 * dx + r12 * dy + r22 * dz
            n = int(params[lg, 25])
            for i in range(n):
                ref[i] = out[qidx[lg, i]]
            closed_form(params[lg], lx, ly, lz, ref, res)
            for i in range(n):
                out[qidx[lg, i]] = res[i]
        com_jacobian(out, parent, axis_id, jaxis, jq, jv, jrot, jtrans, mass, lever, orot,
                     opos, coms[s], jcom)  # fmt: skip
        for row in range(3):
            for c in range(6):
                amat[s, row, c] = jcom[row, c]
        for k in range(k_max):
            lg = legs[s, k]
            if lg < 0:
                break
            fp = fparent[lg]
            for row in range(3):
                foot[row] = opos[fp, row] + (orot[fp, row, 0] * ftrans[lg, 0]
                                             + orot[fp, row, 1] * ftrans[lg, 1]
                                             + orot[fp, row, 2] * ftrans[lg, 2])  # fmt: skip
            ex = feet[s, k, 0] - foot[0]
            ey = feet[s, k, 1] - foot[1]
            ez = feet[s, k, 2] - foot[2]
            errs[s, k] = math.sqrt(ex * ex + ey * ey + ez * ez)
            # the sphere centre's velocity (world): base columns, then the leg's joints
            for c in range(3):
                for row in range(3):
                    ax[row] = orot[1, row, c]
                    jp[row, c] = ax[row]
                _cross(ax, foot, v)  # (R e_c) x (foot - p), as v_origin + w x foot
                for row in range(3):
                    jp[row, 3 + c] = v[row]
                _cross(ax, opos[1], v)
                for row in range(3):
                    jp[row, 3 + c] -= v[row]
            for i in range(3):
                jt = ljoint[lg, i]
                _axis(orot[jt], jaxis[jt], ax)
                for row in range(3):
                    v[row] = foot[row] - opos[jt, row]
                jl[0, i] = ax[1] * v[2] - ax[2] * v[1]
                jl[1, i] = ax[2] * v[0] - ax[0] * v[2]
                jl[2, i] = ax[0] * v[1] - ax[1] * v[0]
            for a in range(3):
                for b in range(3):
                    nrm[a, b] = jl[0, a] * jl[0, b] + jl[1, a] * jl[1, b] + jl[2, a] * jl[2, b]
                nrm[a, a] += damping
                for c in range(6):
                    rhs[a, c] = jl[0, a] * jp[0, c] + jl[1, a] * jp[1, c] + jl[2, a] * jp[2, c]
            _solve3(nrm, rhs, sol)
            for i in range(3):
                col = jv[ljoint[lg, i]]
                for c in range(6):
                    mv = -sol[i, c]
                    maps[s, k, i, c] = mv
                    for row in range(3):
                        amat[s, row, c] += jcom[row, col] * mv
    return qs, coms, amat, maps, errs
