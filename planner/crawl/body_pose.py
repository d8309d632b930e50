"""Body pose before lift-off: a sequential QP over the base position and orientation (each QP
by quadprog, ``PoseOptions.dense``, the default; else by OSQP, warm-started from the previous
iteration).

Unknown: the base motion ``dv = (v_lin, w)`` (base frame, Pinocchio's free-flyer tangent). The
feet are held on their world points, so the joint angles follow the base through the leg IK and
the whole-body CoM moves by ``A dv`` with ``A = J_com,base + sum_legs J_com,leg dq_leg/ddv``
(``robot.com_jacobian`` columns and the leg Jacobians). Each iteration linearises at the current
pose and solves

    min  |W_p (p + R v_lin - p_nom)|^2 + |W_r (log(R_nom^T R) + w)|^2 + w_c |CoM_0 - c|^2
         + lambda |dv|^2 + rho * sum(slacks)
    s.t. N_j (com_j + A_j dv)_xy <= c_j + s_j     CoM of every sample j in its region,
                                                   shrunk by the margin (edge half-planes)
         lower <= q_j + M_j dv <= upper + s_lim    joint limits of every held leg
         r_min <= |foot - hip| - n^T dhip <= r_max + s_reach   leg reach (hip to foot)
         |dv| <= trust region,  s >= 0

with one sample per configuration that must hold (lift-off, swing samples, touchdown: the CoM
moves with the swinging leg). The exact L1 penalty on the slacks keeps every QP feasible; a
slack left at convergence names the constraint that cannot be met. Units: metres, radians.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.crawl.compiled import kernel_module
from planner.crawl.kinematics import CrawlKinematics, HeldKernel
from planner.crawl.pose_qp import admm_qp, dense_qp, solve_pose_qp, solve_stacked
from robots.rotations import log_so3, skew

__all__ = [
    "BACK_OFF", "ComSample", "PoseOptions", "PoseResult", "admm_qp", "dense_qp", "halfplanes",
    "pose_kernels", "solve_body_pose",
]  # fmt: skip

#: m (rad for the joint limits) the linearised CoM and joint-limit rows keep back from their
#: bounds: what a converging step's second-order error takes back, so that the pose after it
#: already holds them exactly (``PoseOptions.feasible_stop``) more often than not
BACK_OFF = 1e-6


@dataclass
class ComSample:
    """A configuration the pose must hold: the world sphere centres of the legs on the ground
    (and of the swinging foot, if any), and the CoM half-planes ``N xy <= c`` (already shrunk
    by the margin). ``held`` are the legs whose feet are fixed; ``name`` is for messages."""

    feet: dict[str, np.ndarray]
    normals: np.ndarray
    offsets: np.ndarray
    name: str = "lift-off"


@dataclass
class PoseOptions:
    """Weights and limits of the body-pose QP."""

    w_position: tuple[float, float, float] = (1.0, 1.0, 4.0)  #: per metre
    w_rotation: float = 0.3  #: per radian (times leg length ~ metres)
    w_com: float = 0.5  #: pull of the lift-off CoM towards ``com_target``
    damping: float = 1e-3
    penalty: float = 1e3
    trust_linear: float = 0.08  #: m per iteration
    trust_angular: float = 0.3  #: rad per iteration
    reach_scale: tuple[float, float] = (1.08, 0.93)  #: of (min, max) hip-to-foot distance
    max_iterations: int = 25
    tolerance: float = 5e-5  #: step size (m / rad) at convergence
    #: Stop early after a step below this (m / rad) when every constraint holds exactly at the
    #: new pose (each sample's CoM in its shrunk region, joints within their limits, feet
    #: reached, hips within reach): the objective is then converged to about this step squared
    #: (the SQP converges quadratically), while one more iteration would only confirm it.
    #: 0 turns it off. Spatial legs only (planar robots keep the strict criterion).
    feasible_stop: float = 1e-2
    ik_tolerance: float = 1e-5  #: m
    #: Solve each QP with quadprog (Goldfarb-Idnani, exact) instead of OSQP, which answers
    #: only when quadprog cannot. On by default: on the step-speed benchmark's walks the QP
    #: time falls 3-6x and the pose solve's 10-35 %, with the same footholds; solo12's walk on
    #: the 22 degree cross slope with a slippery half (test_crawl_triangle.py), which once
    #: dead-ended with it, reaches without a backtrack (with OSQP: after 5).
    dense: bool = True


@dataclass
class PoseResult:
    """The pose found (``q``: lift-off configuration) and what holds at it.

    ``margins[j]``: min over the half-planes of ``c_j - N_j com_j`` (m, >= 0 when sample ``j``'s
    CoM is inside its shrunk region); ``samples_q[j]``: that sample's configuration.
    """

    q: np.ndarray
    success: bool
    message: str
    margins: list[float]
    coms: list[np.ndarray]
    samples_q: list[np.ndarray]
    iterations: int
    violations: dict[str, float] = field(default_factory=dict)


def halfplanes(vertices: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Half-planes ``N xy <= c`` of the polygon shrunk by ``margin`` (outward unit normals)."""
    from stability.geometry import edge_normals

    n, c = edge_normals(np.asarray(vertices, dtype=float))
    return n, c - margin


def solve_body_pose(
    kin: CrawlKinematics,
    q0: np.ndarray,
    samples: Sequence[ComSample],
    p_nom: np.ndarray,
    rot_nom: np.ndarray,
    options: PoseOptions | None = None,
    com_target: np.ndarray | None = None,
    joint_seeds: Mapping[int, np.ndarray] | None = None,
) -> PoseResult:
    """Solve for the base pose (joints follow by IK) that holds every sample.

    Args:
        kin: the planner's kinematics of the robot.
        q0: start configuration (its joint angles pick the IK branches).
        samples: the configurations to hold; sample 0 is the pose returned.
        p_nom, rot_nom: nominal base position (3,) and rotation (3, 3), world frame.
        com_target: optional xy the lift-off CoM is pulled towards (weight ``w_com``).
        joint_seeds: optional per-sample start configurations (joint angles) for the IK.
    """
    opt = options or PoseOptions()
    held = kin.held_kernel()
    rows_kernel = pose_kernels() if held is not None else None
    if held is not None and rows_kernel is not None:
        return _solve_held(kin, held, rows_kernel, q0, samples, p_nom, rot_nom, opt, com_target,
                           joint_seeds)  # fmt: skip
    return _solve_legwise(kin, q0, samples, p_nom, rot_nom, opt, com_target, joint_seeds)


def _solve_legwise(
    kin: CrawlKinematics,
    q0: np.ndarray,
    samples: Sequence[ComSample],
    p_nom: np.ndarray,
    rot_nom: np.ndarray,
    opt: PoseOptions,
    com_target: np.ndarray | None,
    joint_seeds: Mapping[int, np.ndarray] | None,
) -> PoseResult:
    """``solve_body_pose`` sample by sample through ``CrawlKinematics.solve_feet_linearised``
    and numpy rows (``_constraints``): the planar robots' path, the path without numba and
    the reference of ``_solve_held``."""
    import osqp

    q = np.array(q0, dtype=float)
    seeds = [np.array(q0, dtype=float) for _ in samples]
    if joint_seeds:
        for j, s in joint_seeds.items():
            seeds[j] = np.array(s, dtype=float)
    n_groups = len(samples) + 2  # CoM per sample, joint limits, reach
    legs = _LegData(kin, opt)
    it = 0
    evals: list = []
    # OSQP's warm start: the last hard QP's step (dv, base frame) and duals, and the start
    # they give in this iteration's coordinates (z with dv = dv0 + B z, B may turn)
    warm: dict[str, Any] = {}
    evals = [_evaluate(kin, q, s, seeds[j]) for j, s in enumerate(samples)]
    for it in range(1, opt.max_iterations + 1):
        for j, e in enumerate(evals):
            seeds[j] = e["q"]
        p, rot = kin.base(q)
        pmat, g = _objective(kin, p, rot, p_nom, rot_nom, opt, com_target, evals[0]["A"],
                             evals[0]["com"], n_groups)  # fmt: skip
        # --- constraints: rows . dv <= upper, one slack group per sample, joints, reach
        rows, hi, groups = _constraints(kin, samples, evals, p, rot, legs)
        # Planar legs (no abduction) cannot move their feet across their planes: the base
        # must (P dv = residuals); dv = dv0 + B z spans exactly the motions that do. Every
        # sample's planes, not only the lift-off's: a roll that is free at lift-off (level
        # stance feet) turns the swing leg's plane away from its mid-swing foot.
        dv0, basis = _plane_motions(
            {f"{k}@{j}": v for j, e in enumerate(evals) for k, v in e["planes"].items()}
        )
        if "dv" in warm and not kin.planar:  # planar: cold starts (CrawlKinematics.planar)
            warm["start"] = (basis.T @ (warm["dv"] - dv0), warm["y"])
        x, status = solve_pose_qp(
            osqp, *_reduced(pmat, g, rows, hi, dv0, basis), groups,
            (opt.trust_linear, opt.trust_angular), opt.dense, n_groups, warm,
        )  # fmt: skip
        if x is None:
            return _result(kin, q, samples, evals, it, False, f"QP solver: {status}")
        dv = dv0 + basis @ x[: basis.shape[1]]
        if warm.pop("solved", False):
            warm["dv"] = dv
        q = kin.integrate_base(q, dv)
        evals = [_evaluate(kin, q, s, seeds[j]) for j, s in enumerate(samples)]
        step = float(np.max(np.abs(dv)))
        if step < opt.tolerance:
            break
        if step < opt.feasible_stop and not kin.planar and _holds(kin, samples, evals, legs):
            break
    return _result(kin, q, samples, evals, it, True, "")


def _objective(
    kin: CrawlKinematics,
    p: np.ndarray,
    rot: np.ndarray,
    p_nom: np.ndarray,
    rot_nom: np.ndarray,
    opt: PoseOptions,
    com_target: np.ndarray | None,
    a_lift: np.ndarray,
    com_lift: np.ndarray,
    n_groups: int,
) -> tuple[np.ndarray, np.ndarray]:
    """The QP's Hessian and gradient over ``(dv, slacks)`` at the base pose ``p``, ``rot``
    (``a_lift``, ``com_lift``: the lift-off sample's ``A`` and CoM)."""
    nx = 6 + n_groups
    wp = np.diag(opt.w_position)
    wr = opt.w_rotation * kin.leg_length / 0.3 if kin.leg_length > 0 else opt.w_rotation
    pmat = np.zeros((nx, nx))
    g = np.zeros(nx)
    wpr = wp @ rot
    pmat[:3, :3] += wpr.T @ wpr
    g[:3] += wpr.T @ (wp @ (p - p_nom))
    e0 = log_so3(rot_nom.T @ rot)
    pmat[3:6, 3:6] += wr**2 * np.eye(3)
    g[3:6] += wr**2 * e0
    if com_target is not None:
        a0 = a_lift[:2]
        r0 = com_lift[:2] - np.asarray(com_target, dtype=float)
        pmat[:6, :6] += opt.w_com**2 * a0.T @ a0
        g[:6] += opt.w_com**2 * a0.T @ r0
    pmat[:6, :6] += opt.damping * np.eye(6)
    pmat[6:, 6:] += 1e-6 * np.eye(n_groups)
    g[6:] = opt.penalty
    return pmat, g


def _holds(kin: CrawlKinematics, samples: Sequence[ComSample], evals: list, legs: _LegData) -> bool:
    """Whether every constraint of the pose QP holds exactly (no tolerance) at the evaluated
    pose: each sample's CoM inside its shrunk region, its joints within their limits, its feet
    reached (to rounding: 1e-9 m) and its held feet within the scaled reach of their hips."""
    for s, e in zip(samples, evals, strict=True):
        if e["ik_error"] > 1e-9 or kin.joint_excess(e["q"]) > 1e-9:
            return False
        if len(s.offsets) and float(np.min(s.offsets - s.normals @ e["com"][:2])) < -1e-9:
            return False
        p, rot = kin.base(e["q"])
        for leg in e["maps"]:
            d = s.feet[leg] - (p + rot @ legs.hip[leg])
            dist = math.sqrt(float(d @ d))
            lo, hi = legs.reach[leg]
            if dist < lo or dist > hi:
                return False
    return True


class _LegData:
    """Per leg, what the constraints reuse at every iteration: the joint indices and limits,
    the map ``[I, -[hip]x]`` from ``dv`` to the hip's base-frame motion, the scaled reach;
    and the same stacked (rows in ``legs`` order) for the constraints of a whole sample."""

    def __init__(self, kin: CrawlKinematics, opt: PoseOptions) -> None:
        self.q_index = kin.q_index
        self.upper = {leg: kin.upper[qi - 7] for leg, qi in kin.q_index.items()}
        self.lower = {leg: kin.lower[qi - 7] for leg, qi in kin.q_index.items()}
        self.hip = kin.hip
        self.hip_map = {leg: np.hstack((np.eye(3), -skew(h))) for leg, h in kin.hip.items()}
        self.reach = {
            leg: (lo * opt.reach_scale[0], hi * opt.reach_scale[1])
            for leg, (lo, hi) in kin.reach.items()
        }
        self._stacks: dict[tuple[str, ...], tuple[np.ndarray, ...] | None] = {}

    def stacked(self, legs: tuple[str, ...]) -> tuple[np.ndarray, ...] | None:
        """For ``legs`` with equal joint counts: q indices (k, n), upper and lower limits
        (k, n), hips (k, 3), hip maps (k, 3, 6), reach min and max (k,); else None."""
        if legs not in self._stacks:
            if len({len(self.q_index[x]) for x in legs}) != 1:
                self._stacks[legs] = None
            else:
                self._stacks[legs] = (
                    np.stack([self.q_index[x] for x in legs]),
                    np.stack([self.upper[x] for x in legs]),
                    np.stack([self.lower[x] for x in legs]),
                    np.stack([self.hip[x] for x in legs]),
                    np.stack([self.hip_map[x] for x in legs]),
                    np.array([self.reach[x][0] for x in legs]),
                    np.array([self.reach[x][1] for x in legs]),
                )
        return self._stacks[legs]


def _constraints(
    kin: CrawlKinematics,
    samples: Sequence[ComSample],
    evals: list,
    p: np.ndarray,
    rot: np.ndarray,
    legs: _LegData,
) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """The linearised constraints ``rows . dv <= hi`` at the base pose ``p``, ``rot``, with
    their slack groups: per sample its CoM half-planes (group j), and per held leg its joint
    limits (group ``len(samples)``) and its reach (group ``len(samples) + 1``)."""
    rows: list[np.ndarray] = []
    hi: list[np.ndarray] = []
    groups: list[np.ndarray] = []
    n = len(samples)
    for j, (smp, e) in enumerate(zip(samples, evals, strict=True)):
        nrm, off = smp.normals, smp.offsets
        rows.append(nrm @ e["A"][:2])
        hi.append(off - nrm @ e["com"][:2] - BACK_OFF)
        groups.append(np.full(len(off), j))
        held = tuple(e["maps"])
        # planar robots row by row (see CrawlKinematics.planar)
        st = legs.stacked(held) if held and not kin.planar else None
        if st is None:
            for leg in held:
                r, h, g = _leg_rows(smp, e, leg, p, rot, legs, n)
                rows.append(r)
                hi.append(h)
                groups.append(g)
            continue
        # every held leg at once, rows in the order of _leg_rows: limits (2 n_leg), reach (2)
        qi, upper, lower, hips, hip_maps, rmin, rmax = st
        k, nl = qi.shape
        ql = e["q"][qi]  # (k, nl)
        m = np.stack(list(e["maps"].values()))  # (k, nl, 6)
        d = np.stack([smp.feet[leg] for leg in held]) - (p + hips @ rot.T)
        dist = np.sqrt(np.einsum("ki,ki->k", d, d))
        n_w = d / np.maximum(dist, 1e-9)[:, None]
        # reach: hip-to-foot distance; foot fixed, so d|d| = -n . dhip,
        # dhip = R (v_lin + w x hip_local)
        row = -np.einsum("kj,kjl->kl", n_w @ rot, hip_maps)
        block = np.concatenate((m, -m, row[:, None, :], -row[:, None, :]), axis=1)
        bhi = np.concatenate(
            (upper - ql - BACK_OFF, ql - lower - BACK_OFF, (rmax - dist)[:, None],
             (dist - rmin)[:, None]), axis=1,
        )  # fmt: skip
        rows.append(block.reshape(-1, 6))
        hi.append(bhi.reshape(-1))
        groups.append(
            np.repeat(np.array([n, n + 1]), [2 * nl, 2])[None, :].repeat(k, 0).reshape(-1)
        )
    return rows, hi, groups


def _leg_rows(
    smp: ComSample, e: dict, leg: str, p: np.ndarray, rot: np.ndarray, legs: _LegData, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One held leg's joint-limit and reach rows (legs of unequal joint counts)."""
    m = e["maps"][leg]
    ql = e["q"][legs.q_index[leg]]
    hip = p + rot @ legs.hip[leg]
    d = smp.feet[leg] - hip
    dist = math.sqrt(float(d @ d))
    n_w = d / max(dist, 1e-9)
    row = -(n_w @ (rot @ legs.hip_map[leg]))
    rmin, rmax = legs.reach[leg]
    r = np.concatenate((m, -m, row[None, :], -row[None, :]))
    h = np.concatenate((legs.upper[leg] - ql, ql - legs.lower[leg], [rmax - dist, dist - rmin]))
    g = np.concatenate((np.full(2 * len(ql), n), np.full(2, n + 1)))
    return r, h, g


def _plane_motions(planes: Mapping[str, tuple[np.ndarray, float]]) -> tuple[np.ndarray, np.ndarray]:
    """The base motions ``dv = dv0 + B z`` (base frame) that put every planar foot back on
    its plane (``row dv = rhs`` for each; ``dv0`` the least-norm one) and keep it there
    (``B``: orthonormal basis of the rows' null space). No planar leg: ``dv0 = 0``, ``B = I``."""
    if not planes:
        return np.zeros(6), np.eye(6)
    prows = np.vstack([r for r, _ in planes.values()])
    rhs = np.array([v for _, v in planes.values()])
    _, sv, vt = np.linalg.svd(prows)
    rank = int(np.sum(sv > 1e-9 * max(float(sv[0]), 1e-12)))
    dv0 = np.linalg.pinv(prows, rcond=1e-9) @ rhs
    return dv0, vt[rank:].T


def _reduced(
    pmat: np.ndarray,
    g: np.ndarray,
    rows: list[np.ndarray],
    hi: list[np.ndarray],
    dv0: np.ndarray,
    basis: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], list[np.ndarray], int]:
    """The QP in ``(z, slacks)`` with ``dv = dv0 + basis z`` substituted."""
    m = basis.shape[1]
    ns = pmat.shape[0] - 6
    t = np.zeros((m + ns, pmat.shape[0]))
    t[:m, :6] = basis.T
    t[m:, 6:] = np.eye(ns)
    x0 = np.concatenate((dv0, np.zeros(ns)))
    p_red = t @ pmat @ t.T
    g_red = t @ (pmat @ x0 + g)
    rows_red = [r @ basis for r in rows]
    hi_red = [h - r @ dv0 for r, h in zip(rows, hi, strict=True)]
    return p_red, g_red, rows_red, hi_red, m


def _result(
    kin: CrawlKinematics,
    q: np.ndarray,
    samples: Sequence[ComSample],
    evals: list,
    iterations: int,
    solved: bool,
    message: str,
) -> PoseResult:
    margins = []
    violations: dict[str, float] = {}
    for s, e in zip(samples, evals, strict=True):
        m = float(np.min(s.offsets - s.normals @ e["com"][:2])) if len(s.offsets) else -np.inf
        margins.append(m)
        if m < -1e-6:
            violations[f"CoM outside the shrunk region at {s.name}"] = -m
        if e["ik_error"] > 1e-5:
            violations[f"foot {e['ik_leg']} unreachable at {s.name}"] = e["ik_error"]
        exc = kin.joint_excess(e["q"])
        if exc > 1e-6:
            violations[f"joint limits at {s.name}"] = exc
    ok = solved and not violations
    if not message:
        message = (
            "ok"
            if ok
            else "; ".join(f"{k} (by {v * 1000:.1f} mm/mrad)" for k, v in violations.items())
        )
    return PoseResult(
        evals[0]["q"] if evals else q,
        ok,
        message,
        margins,
        [e["com"] for e in evals],
        [e["q"] for e in evals],
        iterations,
        violations,
    )


def _evaluate(kin: CrawlKinematics, q: np.ndarray, s: ComSample, seed: np.ndarray) -> dict:
    qs = np.array(seed, dtype=float)
    qs[:7] = q[:7]
    sol, com, a, maps, rows = kin.solve_feet_linearised(qs, s.feet)
    planes = {}
    rot = kin.base(sol.q)[1] if rows else np.eye(3)
    for leg, row in rows.items():
        axis = kin.plane_axis[leg]
        assert axis is not None
        planes[leg] = (row, float((rot @ axis) @ sol.residuals[leg]))
    worst_leg = max(sol.errors, key=lambda k: sol.errors[k]) if sol.errors else ""
    return {
        "q": sol.q,
        "com": com,
        "A": a,
        "maps": maps,
        "planes": planes,
        "ik_error": sol.worst,
        "ik_leg": worst_leg,
    }


def pose_kernels() -> Any:
    """:mod:`planner.crawl.body_pose_kernels` (numba, compiled on first use), or None when
    numba is off (``CRAWLSTANCE_NUMBA=off``) or missing: ``_solve_legwise`` then answers."""
    return kernel_module("planner.crawl.body_pose_kernels")


class _HeldProblem:
    """The samples of one solve as the compiled kernels read them: per sample its legs (rows
    of ``HeldKernel.leg_row`` in the order of ``ComSample.feet``, -1 padded) and feet (S, 4,
    3), every half-plane stacked (``hstart``: each sample's first), and per leg row (``LEGS``
    order) its q indices, joint limits, hip, hip map and scaled reach."""

    def __init__(self, kin: CrawlKinematics, held: HeldKernel, samples: Sequence[ComSample],
                 opt: PoseOptions) -> None:  # fmt: skip
        n_s = len(samples)
        self.legs = np.full((n_s, 4), -1, dtype=np.int64)
        self.feet = np.zeros((n_s, 4, 3))
        for j, smp in enumerate(samples):
            for k, (leg, c) in enumerate(smp.feet.items()):
                self.legs[j, k] = held.leg_row[leg]
                self.feet[j, k] = c
        self.normals = np.concatenate(
            [np.asarray(s.normals, dtype=float).reshape(-1, 2) for s in samples]
        )
        self.offsets = np.concatenate([np.asarray(s.offsets, dtype=float) for s in samples])
        self.hstart = np.zeros(n_s + 1, dtype=np.int64)
        np.cumsum([len(s.offsets) for s in samples], out=self.hstart[1:])
        cache = kin.__dict__.setdefault("_pose_leg_rows", {})
        key = tuple(opt.reach_scale)
        if key not in cache:
            legs = _LegData(kin, opt)
            order = list(held.leg_row)
            cache[key] = (
                np.stack([legs.q_index[x] for x in order]).astype(np.int64),
                np.stack([legs.upper[x] for x in order]),
                np.stack([legs.lower[x] for x in order]),
                np.stack([legs.hip[x] for x in order]),
                np.stack([legs.hip_map[x] for x in order]),
                np.array([legs.reach[x][0] for x in order]),
                np.array([legs.reach[x][1] for x in order]),
            )
        self.leg_rows = cache[key]

    def evaluate(self, held: HeldKernel, kern: Any, q: np.ndarray, p: np.ndarray,
                 rot: np.ndarray, seeds: np.ndarray) -> tuple[np.ndarray, ...]:  # fmt: skip
        """``held_samples`` at ``q`` (configurations, CoMs, ``A``, maps, foot errors), then
        ``pose_rows`` at its base pose ``p``, ``rot`` (rows, bounds, groups, CoM margins,
        reach held)."""
        qs, com, amat, maps, errs = held.samples(q, seeds, self.legs, self.feet)
        out = kern.pose_rows(com, amat, qs, maps, self.legs, self.feet, self.normals,
                             self.offsets, self.hstart, p, rot, *self.leg_rows,
                             BACK_OFF)  # fmt: skip
        return (qs, com, amat, errs, *out)


def _solve_held(
    kin: CrawlKinematics,
    held: HeldKernel,
    kern: Any,
    q0: np.ndarray,
    samples: Sequence[ComSample],
    p_nom: np.ndarray,
    rot_nom: np.ndarray,
    opt: PoseOptions,
    com_target: np.ndarray | None,
    joint_seeds: Mapping[int, np.ndarray] | None,
) -> PoseResult:
    """``_solve_legwise`` with every sample evaluated, every row and the objective built by
    compiled calls per iterate (``HeldKernel``, ``body_pose_kernels``): the same steps (a
    spatial robot's plane motions are ``dv0 = 0``, ``B = I``, which ``_reduced`` leaves
    unchanged), the same numbers to rounding. The hard QP goes to quadprog directly
    (``dense_qp``'s checks); anything else through ``solve_stacked`` as before."""
    import osqp

    q = np.array(q0, dtype=float)
    seeds = np.tile(q, (len(samples), 1))
    if joint_seeds:
        for j, s in joint_seeds.items():
            seeds[j] = np.asarray(s, dtype=float)
    n_groups = len(samples) + 2
    prob = _HeldProblem(kin, held, samples, opt)
    trust = np.array([opt.trust_linear] * 3 + [opt.trust_angular] * 3)
    wp = np.array(opt.w_position, dtype=float)
    wr = opt.w_rotation * kin.leg_length / 0.3 if kin.leg_length > 0 else opt.w_rotation
    target = np.full(2, np.nan) if com_target is None else np.asarray(com_target, dtype=float)
    p_nom = np.asarray(p_nom, dtype=float)
    rot_nom = np.asarray(rot_nom, dtype=float)
    warm: dict[str, Any] = {}
    p, rot = kin.base(q)
    ev = prob.evaluate(held, kern, q, p, rot, seeds)
    it = 0
    for it in range(1, opt.max_iterations + 1):
        seeds = ev[0]
        pmat, g, hess = kern.objective(p, rot, p_nom, rot_nom, wp, wr, opt.w_com, target,
                                       ev[2][0], ev[1][0], opt.damping, opt.penalty,
                                       n_groups)  # fmt: skip
        x = _hard_qp(kern, hess, g, ev[4], ev[5], trust) if opt.dense else None
        if x is None:
            if "dv" in warm:
                warm["start"] = (warm["dv"], warm["y"])
            x, status = solve_stacked(osqp, pmat, g, ev[4], ev[5], ev[6], trust, opt.dense, 6,
                                      n_groups, warm)  # fmt: skip
            if x is None:
                return _held_result(kin, q, samples, ev, it, False, f"QP solver: {status}")
        dv = x[:6].copy()
        if warm.pop("solved", False):
            warm["dv"] = dv
        q, p, rot = kern.integrate_base(q, dv)
        ev = prob.evaluate(held, kern, q, p, rot, seeds)
        step = float(np.max(np.abs(dv)))
        if step < opt.tolerance:
            break
        if step < opt.feasible_stop and _held_holds(kin, ev):
            break
    return _held_result(kin, q, samples, ev, it, True, "")


def _hard_qp(kern: Any, hess: np.ndarray, g: np.ndarray, rows: np.ndarray, hi: np.ndarray,
             trust: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """``dense_qp`` of the hard QP (``rows dv <= hi``, ``|dv| <= trust``) with quadprog's
    arrays packed by ``body_pose_kernels.hard_constraints``: its answer, or None when it has
    none (infeasible, failed, quadprog missing: ``solve_stacked`` then decides)."""
    try:
        import quadprog
    except ImportError:
        return None
    cmat, b = kern.hard_constraints(rows, hi, trust)
    try:
        x = quadprog.solve_qp(hess, -g[:6], cmat, b, 0)[0]
    except ValueError:
        return None
    if not math.isfinite(float(x.sum())):
        return None
    # b holds the 12 trust bounds: never empty (``dense_qp``'s ``initial=0`` as max(0, .))
    viol = max(0.0, float((b - cmat.T @ x).max()))
    return x if viol <= 1e-9 * (1.0 + max(0.0, float(np.abs(b).max()))) else None


def _held_holds(kin: CrawlKinematics, ev: tuple[np.ndarray, ...]) -> bool:
    """``_holds`` of an evaluation of ``_HeldProblem.evaluate``."""
    qs, errs, margin, reach_ok = ev[0], ev[3], ev[7], ev[8]
    if float(errs.max(initial=0.0)) > 1e-9 or not bool(reach_ok.all()):
        return False
    if float(margin.min(initial=np.inf)) < -1e-9:
        return False
    return all(kin.joint_excess(qj) <= 1e-9 for qj in qs)


def _held_result(
    kin: CrawlKinematics,
    q: np.ndarray,
    samples: Sequence[ComSample],
    ev: tuple[np.ndarray, ...],
    iterations: int,
    solved: bool,
    message: str,
) -> PoseResult:
    """``_result`` of an evaluation of ``_HeldProblem.evaluate``."""
    qs, com, errs, margin = ev[0], ev[1], ev[3], ev[7]
    margins = []
    violations: dict[str, float] = {}
    for j, s in enumerate(samples):
        m = float(margin[j]) if len(s.offsets) else -np.inf
        margins.append(m)
        if m < -1e-6:
            violations[f"CoM outside the shrunk region at {s.name}"] = -m
        if s.feet:
            k = int(np.argmax(errs[j, : len(s.feet)]))
            if errs[j, k] > 1e-5:
                violations[f"foot {list(s.feet)[k]} unreachable at {s.name}"] = float(errs[j, k])
        exc = kin.joint_excess(qs[j])
        if exc > 1e-6:
            violations[f"joint limits at {s.name}"] = exc
    ok = solved and not violations
    if not message:
        message = (
            "ok"
            if ok
            else "; ".join(f"{k} (by {v * 1000:.1f} mm/mrad)" for k, v in violations.items())
        )
    return PoseResult(qs[0].copy(), ok, message, margins, [c.copy() for c in com],
                      [x.copy() for x in qs], iterations, violations)  # fmt: skip
