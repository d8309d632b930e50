"""Body-pose QP (OSQP, linearised CoM): checked with the robots module's own CoM and contact
points, and against an independent nonlinear solve (scipy SLSQP on the exact kinematics)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import robots
from planner.crawl.body_pose import ComSample, PoseOptions, halfplanes, solve_body_pose
from planner.crawl.kinematics import CrawlKinematics
from robots.rotations import quat_xyzw_to_matrix as rotation_from_quat
from stability.geometry import convex_hull, signed_distance


@pytest.fixture(scope="module")
def solo():
    r = robots.load("solo12")
    return r, CrawlKinematics(r)


def _triangle(kin, q, legs):
    feet = kin.centres(q)
    tri = convex_hull(np.array([feet[leg][:2] for leg in legs]))
    return feet, tri


def test_com_moves_into_the_shrunk_triangle_and_feet_stay(solo):
    robot, kin = solo
    q0 = robot.q_standing.copy()
    feet, tri = _triangle(kin, q0, ("LF", "RF", "RH"))
    margin = 0.03
    n, c = halfplanes(tri, margin)
    res = solve_body_pose(kin, q0, [ComSample(feet, n, c)], q0[:3], np.eye(3))
    assert res.success, res.message
    com = robot.com(res.q)  # the robots module's CoM, not the planner's
    assert signed_distance(tri, com[None, :2])[0] >= margin - 1e-6
    pts = robot.sphere_centres(res.q)
    for leg in feet:
        assert np.linalg.norm(pts[leg] - feet[leg]) < 1e-5
    assert not robot.joint_limit_violations(res.q)


def test_matches_an_independent_nonlinear_solve(solo):
    robot, kin = solo
    q0 = robot.q_standing.copy()
    feet, tri = _triangle(kin, q0, ("LF", "RF", "LH"))
    margin = 0.025
    n, c = halfplanes(tri, margin)
    opt = PoseOptions(w_com=0.0)
    res = solve_body_pose(kin, q0, [ComSample(feet, n, c)], q0[:3], np.eye(3), opt)
    assert res.success, res.message
    wp = np.array(opt.w_position)
    wr = opt.w_rotation * kin.leg_length / 0.3

    def pose(x):
        p = q0[:3] + x[:3]
        return p, x[3:]

    def config(x):
        p, rpy = pose(x)
        return robot.leg_ik(p, rpy, {leg: feet[leg] - [0, 0, 0.016] for leg in feet}, q_init=q0).q

    def cost(x):
        return float(np.sum((wp * x[:3]) ** 2) + wr**2 * np.sum(x[3:] ** 2))

    def inside(x):
        com = robot.com(config(x))
        return c - n @ com[:2]

    sol = minimize(
        cost,
        np.zeros(6),
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": inside}],
        options={"ftol": 1e-12, "maxiter": 200},
    )
    assert sol.success
    p_qp = res.q[:3] - q0[:3]
    from pinocchio import rpy as pinrpy

    rpy_qp = pinrpy.matrixToRpy(rotation_from_quat(res.q[3:7]))
    x_qp = np.concatenate((p_qp, rpy_qp))
    # Same optimum (the QP's damping term is 1e-3: allow a little).
    assert cost(x_qp) <= sol.fun * 1.02 + 1e-7
    assert np.linalg.norm(x_qp[:3] - sol.x[:3]) < 2e-3


def test_infeasible_region_is_reported(solo):
    robot, kin = solo
    q0 = robot.q_standing.copy()
    feet, tri = _triangle(kin, q0, ("LF", "RF", "RH"))
    # A far-away region: no reachable pose puts the CoM there.
    far = tri + np.array([1.0, 0.0])
    n, c = halfplanes(far, 0.01)
    res = solve_body_pose(kin, q0, [ComSample(feet, n, c, "test stance")], q0[:3], np.eye(3))
    assert not res.success
    assert "CoM outside the shrunk region at test stance" in res.message


def test_dense_qp_matches_a_conic_solver_and_names_infeasible_constraints():
    """``dense_qp`` (quadprog) against clarabel on random strictly convex QPs with half-planes
    and boxes (some bounds infinite), and on a pair of contradicting half-planes."""
    import clarabel
    import scipy.sparse as sp

    from planner.crawl.pose_qp import dense_qp

    rng = np.random.default_rng(3)
    solved = 0
    for _ in range(20):
        n, m = int(rng.integers(3, 9)), int(rng.integers(5, 40))
        b = rng.normal(size=(n, n))
        p = b @ b.T + 1e-3 * np.eye(n)
        g = rng.normal(size=n)
        a = rng.normal(size=(m, n))
        u = rng.uniform(-0.2, 1.0, m)
        u[rng.random(m) < 0.1] = np.inf
        lo, hi = -rng.uniform(0.05, 1.0, n), rng.uniform(0.05, 1.0, n)
        hi[rng.random(n) < 0.2] = np.inf
        x = dense_qp(p, g, a, u, lo, hi)
        # the same QP for clarabel: A x + s = b, s in the nonnegative cone
        rows = [a[np.isfinite(u)], -np.eye(n), np.eye(n)[np.isfinite(hi)]]
        rhs = [u[np.isfinite(u)], -lo, hi[np.isfinite(hi)]]
        s = clarabel.DefaultSettings()
        s.verbose = False
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-10
        solver = clarabel.DefaultSolver(
            sp.csc_matrix(np.triu(p)), g, sp.csc_matrix(np.vstack(rows)), np.concatenate(rhs),
            [clarabel.NonnegativeConeT(sum(len(r) for r in rhs))], s,
        )  # fmt: skip
        sol = solver.solve()
        if str(sol.status) != "Solved":
            assert isinstance(x, str)
            continue
        assert isinstance(x, np.ndarray), x
        assert np.allclose(x, np.array(sol.x), atol=1e-6), (x, np.array(sol.x))
        solved += 1
    assert solved >= 10, f"only {solved} feasible QPs drawn"
    a = np.array([[1.0, 0.0], [-1.0, 0.0]])
    box = np.full(2, 5.0)
    got = dense_qp(np.eye(2), np.zeros(2), a, np.array([-1.0, -1.0]), -box, box)
    assert got == "infeasible"


def test_admm_qp_matches_a_conic_solver_cold_and_warm(monkeypatch):
    """``admm_qp`` (OSQP, as the pose SQP calls it: through OSQP's extension module or its
    Python wrapper) against clarabel on random strictly convex QPs ``lo <= A x <= up``, from
    a cold start and warm-started from a perturbed answer (primal and dual); and the two
    routes give the same answer bit for bit."""
    import clarabel
    import osqp
    import scipy.sparse as sp

    from planner.crawl import pose_qp as body_pose

    rng = np.random.default_rng(5)
    solved = 0
    for _ in range(15):
        n, m = int(rng.integers(3, 8)), int(rng.integers(5, 40))
        b = rng.normal(size=(n, n))
        p = b @ b.T + 1e-2 * np.eye(n)
        g = rng.normal(size=n)
        a = np.vstack((rng.normal(size=(m, n)), np.eye(n)))
        up = np.concatenate((rng.uniform(0.0, 1.0, m), np.full(n, 0.5)))
        lo = np.concatenate((np.full(m, -np.inf), np.full(n, -0.5)))
        s = clarabel.DefaultSettings()
        s.verbose = False
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-10
        fin = np.isfinite(lo)
        solver = clarabel.DefaultSolver(
            sp.csc_matrix(np.triu(p)), g, sp.csc_matrix(np.vstack((a, -a[fin]))),
            np.concatenate((up, -lo[fin])), [clarabel.NonnegativeConeT(m + 2 * n)], s,
        )  # fmt: skip
        ref = solver.solve()
        if str(ref.status) != "Solved":
            continue
        x_ref = np.array(ref.x)
        status, x, y = body_pose.admm_qp(osqp, np.triu(p), g, a, lo, up, None)
        assert status == "solved", status
        assert x is not None and y is not None
        assert np.allclose(x, x_ref, atol=1e-5), (x, x_ref)
        start = (x + 1e-3 * rng.normal(size=n), y + 1e-3 * rng.normal(size=len(y)))
        status, xw, _ = body_pose.admm_qp(osqp, np.triu(p), g, a, lo, up, start)
        assert status == "solved", status
        assert xw is not None and np.allclose(xw, x_ref, atol=1e-5), (xw, x_ref)
        monkeypatch.setattr(body_pose, "_osqp_ext", lambda: None)
        _, x_wrapper, _ = body_pose.admm_qp(osqp, np.triu(p), g, a, lo, up, start)
        monkeypatch.undo()
        assert x_wrapper is not None and np.array_equal(xw, x_wrapper)
        solved += 1
    assert solved >= 10, f"only {solved} QPs solved by clarabel"


def test_feasible_stop_holds_every_constraint_near_the_converged_pose(solo):
    """The early stop (``PoseOptions.feasible_stop``) against the strict criterion (the same
    solver run to a step below ``tolerance``): every constraint holds at the early pose,
    measured with the robots module's own CoM and sphere centres (CoM inside the triangle
    shrunk by the margin, feet on their points, joints within limits), and the pose lies
    within a millimetre / milliradian of the converged one."""
    robot, kin = solo
    q0 = robot.q_standing.copy()
    stopped_early = 0
    for legs in (("LF", "RF", "RH"), ("LF", "RF", "LH"), ("LF", "LH", "RH"), ("RF", "LH", "RH")):
        feet, tri = _triangle(kin, q0, legs)
        for margin in (0.02, 0.035):
            n, c = halfplanes(tri, margin)
            smp = [ComSample(feet, n, c)]
            early = solve_body_pose(kin, q0, smp, q0[:3], np.eye(3))
            strict = solve_body_pose(
                kin, q0, smp, q0[:3], np.eye(3), PoseOptions(feasible_stop=0.0)
            )
            assert early.success and strict.success, (early.message, strict.message)
            com = robot.com(early.q)
            assert signed_distance(tri, com[None, :2])[0] >= margin - 1e-9
            pts = robot.sphere_centres(early.q)
            for leg in feet:
                assert np.linalg.norm(pts[leg] - feet[leg]) < 1e-9
            assert not robot.joint_limit_violations(early.q)
            assert np.linalg.norm(early.q[:3] - strict.q[:3]) < 1e-3
            r_e, r_s = rotation_from_quat(early.q[3:7]), rotation_from_quat(strict.q[3:7])
            assert np.arccos(min(1.0, (np.trace(r_e.T @ r_s) - 1) / 2)) < 1e-3
            stopped_early += early.iterations < strict.iterations
    assert stopped_early >= 1, "the early stop never fired: the test would check nothing"
