"""Compiled (numba) glue of the whole-body controller's step: the same arithmetic as the numpy
path of :mod:`planner.sim.wbc` (which stays the reference and the fallback), in one call
instead of about forty small numpy operations.

Shapes: ``nv`` generalized velocities, 4 feet in ``robots.LEGS`` order. Frames: world-aligned.
Compiled on first use and cached on disk by numba (``cache=True``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

FloatArray = Any


#: The gains vector: base kp, kd, attitude kp, kd, sqrt w_base, sqrt w_attitude, swing kp, kd,
#: stance kd, sqrt w_stance, sqrt w_swing, w_posture, posture kp, kd, friction velocity (rad/s),
#: full normal-force bound (robot weights).
N_GAINS = 16


@njit(cache=True)
def log3(R: FloatArray) -> FloatArray:
    """Rotation vector of the rotation matrix ``R`` (rad)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    cos = min(1.0, max(-1.0, 0.5 * (tr - 1.0)))
    th = np.arccos(cos)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-6:
        return 0.5 * v
    if th > np.pi - 1e-4:  # near a half turn: the axis from the diagonal
        k = np.argmax(np.array([R[0, 0], R[1, 1], R[2, 2]]))
        axis = np.empty(3)
        axis[k] = np.sqrt(max(1e-12, 0.5 * (R[k, k] + 1.0)))  # R = 2 a a^T - I at a half turn
        for i in range(3):
            if i != k:
                axis[i] = (R[i, k] + R[k, i]) / (4.0 * axis[k])
        axis /= np.sqrt(axis @ axis)
        if axis @ v < 0.0:
            axis = -axis
        return th * axis
    return th / (2.0 * np.sin(th)) * v


@njit(cache=True)
def assemble(
    q: FloatArray,  # (nq,) Pinocchio's configuration (quaternion x y z w)
    v: FloatArray,  # (nv,)
    base: FloatArray,  # (6, 3) planned base p, v, a, angular velocity, angular acceleration, 0
    base_R: FloatArray,  # (3, 3) planned base rotation
    joints: FloatArray,  # (3, nv - 6) planned joint angles, velocities and accelerations
    Jf: FloatArray,  # (4, 6, nv) sphere-centre Jacobians (linear, angular)
    af: FloatArray,  # (4, 6) their drift accelerations
    pf: FloatArray,  # (4, 3) sphere centres
    offsets: FloatArray,  # (4, 3) centre -> contact point
    on: FloatArray,  # (4,) 1.0 for a stance foot
    pva: FloatArray,  # (3, 4, 3) planned centre position, velocity, acceleration
    gains: FloatArray,  # (N_GAINS,)
    Jt: FloatArray,  # (18, nv) work: weighted task rows
    bt: FloatArray,  # (18,) work: their targets
    Jpt: FloatArray,  # (4, 3, nv) out: contact-point Jacobians
    P: FloatArray,  # (nv, nv) out: cost Hessian on dv (without the regularisation)
    c: FloatArray,  # (n,) out: cost gradient (the force part is zeroed)
    idx: Any,  # stance feet (indices into the 4 feet)
    weight: float,  # robot weight (N): forces are solved for in weights
    JT: FloatArray,  # (nv, 3 ns) out: weight * stance contact-point Jacobians' transpose
    h: FloatArray,  # (nv,) nonlinear effects
    joint_terms: FloatArray,  # (3, nv - 6): damping, dry friction, effort limit
    load: FloatArray,  # (4,) normal-force bound fractions
    out: FloatArray,  # (4, nv - 6) out: comp (incl. h), tau_lo, tau_hi, fn_max (first ns)
) -> None:
    nv = Jf.shape[2]
    nj = nv - 6
    base_tasks(q, v, base, base_R, gains, Jt, bt)
    vf = np.zeros((4, 6))
    for i in range(4):
        for r in range(6):
            s = 0.0
            for k in range(nv):
                s += Jf[i, r, k] * v[k]
            vf[i, r] = s
    feet_tasks(Jf, af, vf, pf, offsets, on, pva, gains, Jt, bt, Jpt)
    m = Jt.shape[0]
    for a in range(nv):
        for b in range(a, nv):
            s = 0.0
            for r in range(m):
                s += Jt[r, a] * Jt[r, b]
            P[a, b] = s
            P[b, a] = s
        s = 0.0
        for r in range(m):
            s += Jt[r, a] * bt[r]
        c[a] = -s
    wpost, kp, kd = gains[11], gains[12], gains[13]
    fric_v, fmax_w = gains[14], gains[15]
    for j in range(nj):
        P[6 + j, 6 + j] += wpost
        posture = joints[2, j] + kp * (joints[0, j] - q[7 + j]) + kd * (joints[1, j] - v[6 + j])
        c[6 + j] -= wpost * posture
        comp = (
            h[6 + j]
            + joint_terms[0, j] * v[6 + j]
            + joint_terms[1, j] * np.tanh(joints[1, j] / fric_v)
        )
        out[0, j] = comp
        out[1, j] = -joint_terms[2, j] - comp
        out[2, j] = joint_terms[2, j] - comp
    for k in range(nv, c.shape[0]):
        c[k] = 0.0
    for s_ in range(idx.shape[0]):
        out[3, s_] = load[idx[s_]] * fmax_w
        for r in range(3):
            for k in range(nv):
                JT[k, 3 * s_ + r] = weight * Jpt[idx[s_], r, k]


@njit(cache=True)
def base_tasks(
    q: FloatArray,
    v: FloatArray,
    base: FloatArray,
    base_R: FloatArray,
    gains: FloatArray,
    Jt: FloatArray,
    bt: FloatArray,
) -> None:
    """Rows 0-5: base position and attitude, PD in the world. The base frame is the free
    joint's: its world-aligned Jacobian is diag(R, R) on the first six dofs and its drift
    (classical) acceleration R (w_b x v_b), zero angular."""
    x, y, z, w = q[3], q[4], q[5], q[6]
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    vb, wb = v[0:3], v[3:6]
    lin = R @ vb
    ang = R @ wb
    cr = np.array(
        [
            wb[1] * vb[2] - wb[2] * vb[1],
            wb[2] * vb[0] - wb[0] * vb[2],
            wb[0] * vb[1] - wb[1] * vb[0],
        ]
    )
    drift = R @ cr
    e_rot = R @ log3(R.T @ base_R)
    kp, kd, akp, akd, swb, swa = gains[0], gains[1], gains[2], gains[3], gains[4], gains[5]
    nv = Jt.shape[1]
    for r in range(6):
        for k in range(nv):
            Jt[r, k] = 0.0
    for r in range(3):
        for k in range(3):
            Jt[r, k] = swb * R[r, k]
            Jt[3 + r, 3 + k] = swa * R[r, k]
        a_lin = base[2, r] + kp * (base[0, r] - q[r]) + kd * (base[1, r] - lin[r])
        a_ang = base[4, r] + akp * e_rot[r] + akd * (base[3, r] - ang[r])
        bt[r] = swb * (a_lin - drift[r])
        bt[3 + r] = swa * a_ang


@njit(cache=True)
def feet_tasks(
    Jf: FloatArray,
    af: FloatArray,
    vf: FloatArray,
    pf: FloatArray,
    offsets: FloatArray,
    on: FloatArray,
    pva: FloatArray,
    gains: FloatArray,
    Jt: FloatArray,
    bt: FloatArray,
    Jpt: FloatArray,
) -> None:
    """Rows 6-17: a stance foot holds the material point of its sphere at the contact (zero
    acceleration, damping on its velocity); a swing foot's centre tracks the plan (PD)."""
    nv = Jf.shape[2]
    kp, kd, kds, sws, sww = gains[6], gains[7], gains[8], gains[9], gains[10]
    for i in range(4):
        d0, d1, d2 = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        w0, w1, w2 = vf[i, 3], vf[i, 4], vf[i, 5]
        # material point at the contact: J = J_lin - [d]x J_ang
        for k in range(nv):
            a0, a1, a2 = Jf[i, 3, k], Jf[i, 4, k], Jf[i, 5, k]
            Jpt[i, 0, k] = Jf[i, 0, k] + a1 * d2 - a2 * d1
            Jpt[i, 1, k] = Jf[i, 1, k] + a2 * d0 - a0 * d2
            Jpt[i, 2, k] = Jf[i, 2, k] + a0 * d1 - a1 * d0
        if on[i] > 0.5:
            sw = sws
            u0, u1, u2 = w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0  # w x d
            e0, e1, e2 = af[i, 3], af[i, 4], af[i, 5]
            acc0 = af[i, 0] + (e1 * d2 - e2 * d1) + (w1 * u2 - w2 * u1)
            acc1 = af[i, 1] + (e2 * d0 - e0 * d2) + (w2 * u0 - w0 * u2)
            acc2 = af[i, 2] + (e0 * d1 - e1 * d0) + (w0 * u1 - w1 * u0)
            bt[6 + 3 * i] = sw * (-kds * (vf[i, 0] + u0) - acc0)
            bt[7 + 3 * i] = sw * (-kds * (vf[i, 1] + u1) - acc1)
            bt[8 + 3 * i] = sw * (-kds * (vf[i, 2] + u2) - acc2)
            for r in range(3):
                for k in range(nv):
                    Jt[6 + 3 * i + r, k] = sw * Jpt[i, r, k]
        else:
            sw = sww
            for r in range(3):
                target = (
                    pva[2, i, r]
                    + kp * (pva[0, i, r] - pf[i, r])
                    + kd * (pva[1, i, r] - vf[i, r])
                    - af[i, r]
                )
                bt[6 + 3 * i + r] = sw * target
                for k in range(nv):
                    Jt[6 + 3 * i + r, k] = sw * Jf[i, r, k]


@njit(cache=True)
def torques(
    M: FloatArray,
    JT: FloatArray,
    x: FloatArray,
    out: FloatArray,
    effort: FloatArray,
    tau: FloatArray,
) -> None:
    """tau = M_a dv - J_a^T f + comp, clipped to the effort limits (``out`` from assemble)."""
    nv = M.shape[0]
    nf = JT.shape[1]
    for j in range(nv - 6):
        s = out[0, j]
        for k in range(nv):
            s += M[6 + j, k] * x[k]
        for k in range(nf):
            s -= JT[6 + j, k] * x[nv + k]
        tau[j] = min(effort[j], max(-effort[j], s))


@njit(cache=True)
def pack_quadprog(
    G: FloatArray,  # (n, n) out: Hessian; its force block is left as it is
    Ct: FloatArray,  # (m, n) out: rows of C^T: 6 equalities, 2 (nv - 6) torque rows, friction
    b: FloatArray,  # (m,) out
    P: FloatArray,  # (nv, nv) cost Hessian on dv
    w_dv: float,
    M: FloatArray,  # (nv, nv)
    h: FloatArray,  # (nv,)
    JT: FloatArray,  # (nv, 3 ns)
    tau_lo: FloatArray,
    tau_hi: FloatArray,
    fn_rows: Any,
    fn_max: FloatArray,
) -> None:
    nv = M.shape[0]
    nj = nv - 6
    nf = JT.shape[1]
    for i in range(nv):
        for k in range(nv):
            G[i, k] = P[i, k]
            Ct[i, k] = M[i, k]
        G[i, i] += w_dv
        for k in range(nf):
            Ct[i, nv + k] = -JT[i, k]
    for i in range(nj):
        for k in range(nv + nf):
            Ct[nv + i, k] = -Ct[6 + i, k]
    for i in range(6):
        b[i] = -h[i]
    for i in range(nj):
        b[6 + i] = tau_lo[i]
        b[nv + i] = -tau_hi[i]
    for s in range(fn_rows.shape[0]):
        b[fn_rows[s]] = -fn_max[s]


@njit(cache=True)
def slide(
    geom: Any,  # (ncon, 2) the contacts' geoms
    pos: FloatArray,  # (ncon, 3) their positions (world)
    leg_of: Any,  # (ngeom,) foot index of a foot geom, else -1
    on: Any,  # (4,) bool: the foot's slip is being integrated (it is in stance)
    cvel: FloatArray,  # (nbody, 6) MuJoCo's body velocities: angular, linear at the subtree CoM
    subtree_com: FloatArray,  # (nbody, 3)
    foot_body: Any,  # (4,)
    foot_root: Any,  # (4,) the root body of each foot's tree
    dt: float,
    acc: FloatArray,  # (4, 2) in/out: the integrals (m)
    slip: FloatArray,  # (4,) in/out: their largest norm so far (m)
    grew: Any,  # (4,) out, bool: the largest norm grew this step
) -> bool:
    """The simulation loop's slip integral (:meth:`planner.sim.execute.Runner._slide`): each
    stance foot's contact point (the last contact of the foot) integrates the velocity of the
    sphere's material point there, ``v_lin + w x (p - c)``."""
    last = np.full(4, -1)
    for i in range(geom.shape[0]):
        k = leg_of[geom[i, 0]]
        if k < 0:
            k = leg_of[geom[i, 1]]
        if k >= 0:
            last[k] = i
    out = False
    for k in range(4):
        grew[k] = False
        i = last[k]
        if i < 0 or not on[k]:
            continue
        b, rt = foot_body[k], foot_root[k]
        r0 = pos[i, 0] - subtree_com[rt, 0]
        r1 = pos[i, 1] - subtree_com[rt, 1]
        r2 = pos[i, 2] - subtree_com[rt, 2]
        w0, w1, w2 = cvel[b, 0], cvel[b, 1], cvel[b, 2]
        acc[k, 0] += dt * (cvel[b, 3] + w1 * r2 - w2 * r1)
        acc[k, 1] += dt * (cvel[b, 4] + w2 * r0 - w0 * r2)
        s = np.sqrt(acc[k, 0] ** 2 + acc[k, 1] ** 2)
        if s > slip[k]:
            slip[k] = s
            grew[k] = True
            out = True
    return out
