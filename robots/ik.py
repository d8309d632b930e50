"""Leg inverse kinematics on a product-of-exponentials model of each leg.

Each leg is a serial chain of revolute joints from the base to the foot sphere centre. At zero
joint angles (base at the origin, identity orientation) joint ``i`` has its origin ``o_i`` and
unit axis ``a_i`` in the base frame and the sphere centre is at ``p0``; then

    p(q) = o_1 + R_1(q_1) [ (o_2 - o_1) + R_2(q_2) [ (o_3 - o_2) + R_3(q_3) (p0 - o_3) ] ]

with ``R_i(t)`` the rotation by ``t`` about ``a_i``. Every quadruped of the catalog has legs
HAA then HFE and KFE on parallel axes (perpendicular to HAA) in this description, also ANYmal C
and HyQ whose joint frames are rotated, so the closed form applies to all of them; the
damped least squares solver (``dls``) is the general fallback and the polish for targets that
cannot be reached within the limits. Frames: base frame, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["PARALLEL_TOL", "TWO_PI", "IKResult", "LegChain"]

FloatArray = NDArray[np.float64]

TWO_PI = 2.0 * math.pi
PARALLEL_TOL = 1e-9  #: |sin| below which two axes count as parallel (perpendicular for cos)


@dataclass
class LegChain:
    """One leg: joint origins and axes at zero joint angles, in the base frame.

    Attributes:
        leg: canonical leg name.
        joint_names: URDF joint names, base to foot.
        q_index: indices of the joints in q; v_index: in v.
        origins: (n, 3); axes: (n, 3) unit; tip: (3,) foot sphere centre at zero angles.
        lower, upper: joint limits (rad), (n,).
        closed_form: True when the HAA + parallel HFE/KFE closed form applies.
    """

    leg: str
    joint_names: list[str]
    q_index: list[int]
    v_index: list[int]
    origins: FloatArray
    axes: FloatArray
    tip: FloatArray
    lower: FloatArray
    upper: FloatArray
    closed_form: bool = False
    _cf: dict[str, Any] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._origins_t = [tuple(float(v) for v in o) for o in self.origins]
        self._axes_t = [tuple(float(v) for v in a) for a in self.axes]
        self._tip_t = tuple(float(v) for v in self.tip)
        self._lo_list = [float(v) for v in self.lower]
        self._hi_list = [float(v) for v in self.upper]
        self.closed_form = self._prepare_closed_form()

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    # ----------------------------------------------------------------------------------------
    # Forward kinematics and Jacobian (base frame)
    def fk(self, q: FloatArray) -> FloatArray:
        """Sphere centre (3,) in the base frame for joint angles q (n,)."""
        p, _ = self._fk_jac(q, jacobian=False)
        return p

    def fk_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Sphere centre (3,) and its Jacobian (3, n) with respect to q, base frame."""
        p, jac = self._fk_jac(q, jacobian=True)
        assert jac is not None
        return p, jac

    def _fk_jac(self, q: FloatArray, jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        # Accumulate the rigid motions from the base: T = exp(xi_1 q_1) ... exp(xi_k q_k),
        # in plain floats (these chains have 2 or 3 joints: numpy's per-call cost dominates).
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        t0 = t1 = t2 = 0.0
        lines = []
        for i in range(self.n):
            ox, oy, oz = self._origins_t[i]
            ax, ay, az = self._axes_t[i]
            # Current joint axis line: o = R o_i + t, a = R a_i.
            o0 = r00 * ox + r01 * oy + r02 * oz + t0
            o1 = r10 * ox + r11 * oy + r12 * oz + t1
            o2 = r20 * ox + r21 * oy + r22 * oz + t2
            a0 = r00 * ax + r01 * ay + r02 * az
            a1 = r10 * ax + r11 * ay + r12 * az
            a2 = r20 * ax + r21 * ay + r22 * az
            lines.append((o0, o1, o2, a0, a1, a2))
            c = math.cos(float(q[i]))
            s = math.sin(float(q[i]))
            v = 1.0 - c
            m00, m01, m02 = c + a0 * a0 * v, a0 * a1 * v - a2 * s, a0 * a2 * v + a1 * s
            m10, m11, m12 = a1 * a0 * v + a2 * s, c + a1 * a1 * v, a1 * a2 * v - a0 * s
            m20, m21, m22 = a2 * a0 * v - a1 * s, a2 * a1 * v + a0 * s, c + a2 * a2 * v
            # Rotation about the line through o: x -> M (x - o) + o, composed after T.
            d0, d1, d2 = t0 - o0, t1 - o1, t2 - o2
            t0 = m00 * d0 + m01 * d1 + m02 * d2 + o0
            t1 = m10 * d0 + m11 * d1 + m12 * d2 + o1
            t2 = m20 * d0 + m21 * d1 + m22 * d2 + o2
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
                m00 * r00 + m01 * r10 + m02 * r20,
                m00 * r01 + m01 * r11 + m02 * r21,
                m00 * r02 + m01 * r12 + m02 * r22,
                m10 * r00 + m11 * r10 + m12 * r20,
                m10 * r01 + m11 * r11 + m12 * r21,
                m10 * r02 + m11 * r12 + m12 * r22,
                m20 * r00 + m21 * r10 + m22 * r20,
                m20 * r01 + m21 * r11 + m22 * r21,
                m20 * r02 + m21 * r12 + m22 * r22,
            )
        px, py, pz = self._tip_t
        p0 = r00 * px + r01 * py + r02 * pz + t0
        p1 = r10 * px + r11 * py + r12 * pz + t1
        p2 = r20 * px + r21 * py + r22 * pz + t2
        p = np.array((p0, p1, p2))
        if not jacobian:
            return p, None
        cols = []
        for o0, o1, o2, a0, a1, a2 in lines:
            e0, e1, e2 = p0 - o0, p1 - o1, p2 - o2
            cols.append((a1 * e2 - a2 * e1, a2 * e0 - a0 * e2, a0 * e1 - a1 * e0))
        return p, np.array(cols).T

    # ----------------------------------------------------------------------------------------
    # Closed form
    def _prepare_closed_form(self) -> bool:
        n = self.n
        if n not in (2, 3):
            return False
        if n == 3:
            a = self.axes[0]
            b = self.axes[1]
            if abs(float(a @ b)) > PARALLEL_TOL:
                return False
            i2, i3 = 1, 2
        else:
            b = self.axes[0]
            a = np.zeros(3)
            i2, i3 = 0, 1
        b3 = self.axes[i3]
        if np.linalg.norm(np.cross(b, b3)) > PARALLEL_TOL:
            return False
        s3 = 1.0 if float(b @ b3) > 0 else -1.0
        if n == 3:
            c = np.cross(a, b)
            o1 = self.origins[0]
            v0 = self.origins[1] - o1
        else:
            # Solo 8: no HAA. Any c perpendicular to b; the 'a' axis completes the frame.
            c = np.cross(np.array([1.0, 0.0, 0.0]), b)
            if np.linalg.norm(c) < 0.5:
                c = np.cross(np.array([0.0, 0.0, 1.0]), b)
            c /= np.linalg.norm(c)
            a = np.cross(b, c)
            o1 = self.origins[0]
            v0 = np.zeros(3)
        w = self.origins[i3] - self.origins[i2]
        u = self.tip - self.origins[i3]
        frame = np.vstack((a, b, c))  # rows: components along a, b, c
        v0f, wf, uf = frame @ v0, frame @ w, frame @ u
        self._cf = {
            "frame": frame,
            "o1": o1,
            "frame_t": tuple(tuple(float(v) for v in row) for row in frame),
            "o1_t": tuple(float(v) for v in o1),
            "d": float(v0f[1] + wf[1] + uf[1]),
            "v0": (float(v0f[2]), float(v0f[0])),  # planar (c, a)
            "W": (float(wf[2]), float(wf[0])),
            "U": (float(uf[2]), float(uf[0])),
            "s3": s3,
            "haa": n == 3,
            "lw": float(math.hypot(wf[2], wf[0])),
            "lu": float(math.hypot(uf[2], uf[0])),
            "phi_w": float(math.atan2(wf[0], wf[2])),
            "phi_u": float(math.atan2(uf[0], uf[2])),
        }
        return True

    def solve_closed_form(self, target: FloatArray, q_ref: FloatArray) -> FloatArray:
        """Joint angles putting the sphere centre nearest ``target`` (base frame).

        Of the (up to four) branches (hip side of P_c, knee direction) the first within the
        joint limits in the order: the branches of ``q_ref`` first; else the one least beyond
        the limits. Each angle is shifted by multiples of 2*pi into the limits, nearest
        ``q_ref``. Unreachable targets give the nearest branch configuration (the distance is
        left to the caller to measure); nothing here clips to limits.
        """
        q, _, _ = self.closed_form_raw(
            float(target[0]), float(target[1]), float(target[2]), [float(v) for v in q_ref]
        )
        return np.array(q)

    def closed_form_raw(
        self, x: float, y: float, z: float, ref: list[float]
    ) -> tuple[list[float], float, bool]:
        """``solve_closed_form`` on plain floats: (angles, radians beyond the limits, exact).

        ``exact`` is True when no square root or arccosine argument had to be clamped, i.e.
        the returned angles reach the target exactly (up to rounding).
        """
        cf = self._cf
        o1 = cf["o1_t"]
        x -= o1[0]
        y -= o1[1]
        z -= o1[2]
        fa, fb, fc = cf["frame_t"]
        t_a = fa[0] * x + fa[1] * y + fa[2] * z
        t_b = fb[0] * x + fb[1] * y + fb[2] * z
        t_c = fc[0] * x + fc[1] * y + fc[2] * z
        d = cf["d"]
        exact = True
        v0c, v0a = cf["v0"]
        wc, wa = cf["W"]
        uc, ua = cf["U"]
        lw, lu, phi_w, phi_u, s3 = cf["lw"], cf["lu"], cf["phi_w"], cf["phi_u"], cf["s3"]
        # The reference's branches: sign of P_c and of the knee angle (relative to W).
        th3_ref = s3 * ref[-1]
        knee_ref = 1.0 if math.sin(th3_ref + phi_u - phi_w) >= 0.0 else -1.0
        haa = cf["haa"]
        if haa:
            rho2 = t_b * t_b + t_c * t_c
            disc = rho2 - d * d
            if disc < 0.0:
                exact = False
                disc = 0.0
            pc_abs = math.sqrt(disc)
            ct, st = math.cos(th3_ref), math.sin(th3_ref)
            q2r = ref[1]
            ec = wc + ct * uc - st * ua
            ea = wa + st * uc + ct * ua
            pc_ref = v0c + math.cos(q2r) * ec - math.sin(q2r) * ea
            pcs: tuple[float, ...] = (pc_abs, -pc_abs) if pc_ref > 0.0 else (-pc_abs, pc_abs)
            if pc_abs == 0.0:
                pcs = (0.0,)
            ang = math.atan2(t_c, t_b)
        else:
            if abs(t_b - d) > 1e-12:
                exact = False
            pcs = (t_c,)
            ang = 0.0
        lo, hi = self._lo_list, self._hi_list
        n = self.n
        best: list[float] = []
        best_key = (math.inf, math.inf)
        best_exact = exact
        da = t_a - v0a
        for pc in pcs:
            dc = pc - v0c
            r2 = dc * dc + da * da
            kappa = (r2 - lw * lw - lu * lu) / (2.0 * lw * lu)
            ok = exact
            if kappa > 1.0:
                kappa, ok = 1.0, False
            elif kappa < -1.0:
                kappa, ok = -1.0, False
            base = math.acos(kappa)
            signs = (knee_ref, -knee_ref) if 0.0 < base < math.pi else (1.0,)
            q2_dir = math.atan2(da, dc)
            for sgn in signs:
                th3 = sgn * base - phi_u + phi_w  # rotation of U relative to W
                c3, sn3 = math.cos(th3), math.sin(th3)
                ec = wc + c3 * uc - sn3 * ua
                ea = wa + sn3 * uc + c3 * ua
                q2 = q2_dir - math.atan2(ea, ec)
                if haa:
                    cand = [ang - math.atan2(pc, d), q2, s3 * th3]
                else:
                    cand = [q2, s3 * th3]
                excess = 0.0
                dist = 0.0
                for i in range(n):
                    v = cand[i]
                    r = ref[i]
                    v += TWO_PI * round((r - v) / TWO_PI)
                    if v < lo[i] or v > hi[i]:
                        v = _wrap_towards(v, lo[i], hi[i], r)
                        if v < lo[i]:
                            excess += lo[i] - v
                        elif v > hi[i]:
                            excess += v - hi[i]
                    cand[i] = v
                    dist += (v - r) * (v - r)
                if excess == 0.0:
                    # Branches come in order of preference (the reference's first).
                    return cand, 0.0, ok
                key = (excess, dist)
                if key < best_key:
                    best_key, best, best_exact = key, cand, ok
        return best, best_key[0], best_exact

    def closed_form_params(self) -> FloatArray:
        """The closed form's constants as one float row (``robots.ik_kernels.PARAMS`` wide),
        the layout ``robots.ik_kernels.closed_form`` reads: origin of the first joint (3),
        frame rows a, b, c (9), d, v0 (c, a), W (c, a), U (c, a), lw, lu, phi_w, phi_u, s3,
        haa (1 or 0), joint count, lower limits (3), upper limits (3). Only when
        ``closed_form`` is True."""
        cf = self._cf
        row = np.zeros(32)
        row[0:3] = cf["o1_t"]
        row[3:12] = np.ravel(cf["frame_t"])
        row[12] = cf["d"]
        row[13:15], row[15:17], row[17:19] = cf["v0"], cf["W"], cf["U"]
        row[19:24] = (cf["lw"], cf["lu"], cf["phi_w"], cf["phi_u"], cf["s3"])
        row[24], row[25] = float(cf["haa"]), float(self.n)
        row[26 : 26 + self.n] = self._lo_list
        row[29 : 29 + self.n] = self._hi_list
        return row

    def closed_form_fk(self, q: FloatArray) -> FloatArray:
        """Sphere centre (3,), base frame: the closed form's own forward kinematics (equal to
        ``fk`` when ``closed_form`` is True; cheaper)."""
        cf = self._cf
        if cf["haa"]:
            q1, q2, th3 = float(q[0]), float(q[1]), cf["s3"] * float(q[2])
        else:
            q1, q2, th3 = 0.0, float(q[0]), cf["s3"] * float(q[1])
        wc, wa = cf["W"]
        uc, ua = cf["U"]
        c3, s3 = math.cos(th3), math.sin(th3)
        ec = wc + c3 * uc - s3 * ua
        ea = wa + s3 * uc + c3 * ua
        c2, s2 = math.cos(q2), math.sin(q2)
        pc = cf["v0"][0] + c2 * ec - s2 * ea
        pa = cf["v0"][1] + s2 * ec + c2 * ea
        d = cf["d"]
        c1, s1 = math.cos(q1), math.sin(q1)
        pb, pc = c1 * d - s1 * pc, s1 * d + c1 * pc
        fa, fb, fc = cf["frame_t"]
        o1 = cf["o1_t"]
        return np.array(
            (
                o1[0] + fa[0] * pa + fb[0] * pb + fc[0] * pc,
                o1[1] + fa[1] * pa + fb[1] * pb + fc[1] * pc,
                o1[2] + fa[2] * pa + fb[2] * pb + fc[2] * pc,
            )
        )

    # ----------------------------------------------------------------------------------------
    # Damped least squares
    def solve_dls(
        self,
        target: FloatArray,
        q_start: FloatArray,
        max_iter: int = 100,
        tol: float = 1e-10,
        damping: float = 1e-6,
    ) -> FloatArray:
        """Projected damped least squares from ``q_start``, staying within the joint limits.

        The damping is ``damping + |e|^2`` (m^2): strong far from the target, vanishing at
        convergence (quadratic). Joints at a limit that a step would push out are frozen for
        that step, and a backtracking line search keeps every step a descent, so it stops
        sensibly (no progress) on unreachable targets.
        """
        lo, hi = self.lower, self.upper
        q = np.clip(np.asarray(q_start, dtype=float).copy(), lo, hi)
        target = np.asarray(target, dtype=float)
        p, jac = self.fk_jacobian(q)
        e = target - p
        err = float(np.linalg.norm(e))
        eye = np.eye(3)
        for _ in range(max_iter):
            if err < tol:
                break
            lam2 = damping + err * err
            # Joints at a limit that the step pushes outwards are frozen (active set).
            free = np.ones(self.n)
            for _ in range(self.n):
                jf = jac * free
                step = jf.T @ np.linalg.solve(jf @ jf.T + lam2 * eye, e)
                out = ((q <= lo + 1e-12) & (step < 0)) | ((q >= hi - 1e-12) & (step > 0))
                out &= free > 0
                if not out.any():
                    break
                free[out] = 0.0
            # Backtracking: accept the first fraction of the step that lowers the error.
            alpha = 1.0
            for _ in range(12):
                q_new = np.clip(q + alpha * step, lo, hi)
                p_new, jac_new = self.fk_jacobian(q_new)
                e_new = target - p_new
                err_new = float(np.linalg.norm(e_new))
                if err_new < err:
                    break
                alpha *= 0.5
            else:
                break  # no descent: a local minimum of the distance (unreachable target)
            if err - err_new < 1e-15:
                q, e, err, jac = q_new, e_new, err_new, jac_new
                break
            q, e, err, jac = q_new, e_new, err_new, jac_new
        return q


def _wrap_towards(value: float, lo: float, hi: float, ref: float) -> float:
    """``value + 2*pi*k`` inside [lo, hi] nearest ``ref`` if one exists, else nearest ``ref``."""
    v = value + TWO_PI * round((ref - value) / TWO_PI)
    if lo <= v <= hi:
        return v
    best = v
    best_key = (max(0.0, lo - v) + max(0.0, v - hi), abs(v - ref))
    for cand in (v - TWO_PI, v + TWO_PI):
        key = (max(0.0, lo - cand) + max(0.0, cand - hi), abs(cand - ref))
        if key < best_key:
            best_key = key
            best = cand
    return best


@dataclass
class IKResult:
    """Result of ``Robot.leg_ik``.

    Attributes:
        q: (nq,) configuration with the requested base pose. When ``success`` is False it is
            the closest configuration found within the joint limits: it does NOT reach the
            targets, do not use it as a solution.
        success: every requested foot reaches its target (to ``tolerance`` m) within limits.
        errors: leg -> distance (m) between the reached and the requested contact point
            (0 up to rounding when reached).
        limit_violations: leg -> {joint name: radians beyond the limit} needed by the exact
            solution; empty when none.
        message: a sentence naming every leg that fails and why.
        method: "closed-form", "dls" or "closed-form+dls".
    """

    q: FloatArray
    success: bool
    errors: dict[str, float]
    limit_violations: dict[str, dict[str, float]]
    message: str
    method: str = "closed-form"
    tolerance: float = 1e-6

    def __bool__(self) -> bool:
        return self.success
