"""The compiled body-pose path (``body_pose._solve_held``: ``robots.ik_kernels.held_samples``
and ``planner.crawl.body_pose_kernels``) against the numpy path it replaces
(``_solve_legwise``: ``_evaluate``, ``_constraints``, ``_objective``, ``dense_qp``,
``CrawlKinematics.integrate_base``), piece by piece on the same inputs and as a whole solve,
on random stances of spatial robots."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import robots
from planner.crawl import body_pose
from planner.crawl.body_pose import BACK_OFF, ComSample, PoseOptions, halfplanes, pose_kernels
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.pose_qp import dense_qp
from robots import LEGS
from robots.rotations import exp_so3
from stability.geometry import convex_hull

_KIN: dict[str, CrawlKinematics] = {}


def _kin(name: str) -> CrawlKinematics:
    if name not in _KIN:
        _KIN[name] = CrawlKinematics(robots.load(name))
    return _KIN[name]


def _kernels(kin: CrawlKinematics):
    held, kern = kin.held_kernel(), pose_kernels()
    if held is None or kern is None:
        pytest.skip("numba is off or missing: the legwise path answers")
    return held, kern


def _scene(kin: CrawlKinematics, rng: np.random.Generator, margin: float):
    """A stance like a crawl step's: the body moved off its standing pose, three feet around
    a support triangle shrunk by ``margin``, samples lift-off (4 feet), mid-swing and
    touchdown (the swing foot up and ahead)."""
    q0 = kin.q_standing.copy()
    q0[:3] += rng.normal(0.0, 0.01, 3)
    feet = kin.centres(q0)
    swing = LEGS[int(rng.integers(4))]
    rest = [x for x in LEGS if x != swing]
    tri = convex_hull(np.array([feet[x][:2] for x in rest]))
    n, c = halfplanes(tri, margin)
    samples = [ComSample(dict(feet), n, c, "lift-off")]
    for name, lift in (("mid-swing", 0.4 * kin.leg_length), ("touchdown", 0.0)):
        f = {x: feet[x] for x in rest}
        f[swing] = feet[swing] + np.array([0.3 * kin.leg_length, 0.0, lift])
        samples.append(ComSample(f, n, c, name))
    p_nom = q0[:3] + np.r_[rng.normal(0.0, 0.02, 2), 0.0]
    return q0, samples, p_nom, np.eye(3), tri.mean(axis=0)


@pytest.mark.parametrize("name", ["solo12", "anymal", "anymal_c", "a1", "go2"])
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), margin=st.sampled_from([0.0, 0.02, 0.5]))
@example(seed=9147, margin=0.5)
@example(seed=16341, margin=0.5)
def test_compiled_pieces_and_solve_match_the_legwise_path(name, seed, margin) -> None:
    kin = _kin(name)
    held, kern = _kernels(kin)
    rng = np.random.default_rng(seed)
    q0, samples, p_nom, rot_nom, target = _scene(kin, rng, margin * kin.leg_length)
    opt = PoseOptions()
    # --- one evaluation at a moved base: the rows from the reference's own evaluations
    q = kin.integrate_base(q0, rng.normal(0.0, 0.02, 6))
    evals = [body_pose._evaluate(kin, q, s, q0) for s in samples]
    prob = body_pose._HeldProblem(kin, held, samples, opt)
    p, rot = kin.base(q)
    legs = body_pose._LegData(kin, opt)
    rows, hi, groups = body_pose._constraints(kin, samples, evals, p, rot, legs)
    maps = np.zeros((len(samples), 4, 3, 6))
    for j, e in enumerate(evals):
        for k, m in enumerate(e["maps"].values()):
            maps[j, k] = m
    got = kern.pose_rows(
        np.array([e["com"] for e in evals]), np.array([e["A"] for e in evals]),
        np.array([e["q"] for e in evals]), maps, prob.legs, prob.feet, prob.normals,
        prob.offsets, prob.hstart, p, rot, *prob.leg_rows, BACK_OFF,
    )  # fmt: skip
    np.testing.assert_allclose(got[0], np.vstack(rows), rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(got[1], np.concatenate(hi), rtol=0.0, atol=1e-12)
    assert np.array_equal(got[2], np.concatenate(groups))
    for j, (s, e) in enumerate(zip(samples, evals, strict=True)):
        want = float(np.min(s.offsets - s.normals @ e["com"][:2]))
        assert got[3][j] == pytest.approx(want, abs=1e-12)
    # --- the objective and the hard QP
    pmat, g = body_pose._objective(kin, p, rot, p_nom, rot_nom, opt, target, evals[0]["A"],
                                   evals[0]["com"], len(samples) + 2)  # fmt: skip
    wr = opt.w_rotation * kin.leg_length / 0.3
    pk, gk, hess = kern.objective(p, rot, p_nom, rot_nom, np.array(opt.w_position), wr,
                                  opt.w_com, target, evals[0]["A"], evals[0]["com"],
                                  opt.damping, opt.penalty, len(samples) + 2)  # fmt: skip
    np.testing.assert_allclose(pk, pmat, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(gk, g, rtol=1e-13, atol=1e-13)
    trust = np.array([opt.trust_linear] * 3 + [opt.trust_angular] * 3)
    want_x = dense_qp(pmat[:6, :6], g[:6], np.vstack(rows), np.concatenate(hi), -trust, trust)
    got_x = body_pose._hard_qp(kern, hess, gk, got[0], got[1], trust)
    if isinstance(want_x, np.ndarray):
        assert got_x is not None
        np.testing.assert_allclose(got_x, want_x, rtol=0.0, atol=1e-10)
    else:
        assert got_x is None
    # --- the base integration
    dv = rng.normal(0.0, 0.05, 6)
    q1, p1, r1 = kern.integrate_base(q, dv)
    want_q = kin.integrate_base(q, dv)
    np.testing.assert_allclose(q1, want_q, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(r1, rot @ exp_so3(dv[3:]), rtol=0.0, atol=1e-15)
    assert np.array_equal(p1, q1[:3])
    # --- the whole solve
    fast = body_pose.solve_body_pose(kin, q0, samples, p_nom, rot_nom, opt, com_target=target)
    ref = body_pose._solve_legwise(kin, q0, samples, p_nom, rot_nom, opt, target, None)
    assert (fast.success, fast.iterations) == (ref.success, ref.iterations)
    if not ref.success:
        # A pose that cannot be met (the region shrunk to nothing): both paths take the same
        # L1-penalised steps and fail alike, but the rounding grows on the way (their last
        # poses: 6.5e-6 rad apart for solo12 and 0.13 for anymal after all 25 iterations;
        # 7.7e-8 for anymal seed 9147, margin 0.5, after 22, the CoM 140 mm outside). Both
        # name the CoM outside the region at the same samples; a joint limit a few centi-rad
        # past at the last, diverged pose may be named by one path only (anymal seed 16341,
        # margin 0.5: 0.024 rad at touchdown in the legwise path alone), so each path's joint
        # names are checked against its own last samples and the URDF's limits.
        com = {k for k in fast.violations if k.startswith("CoM")}
        assert com and com == {k for k in ref.violations if k.startswith("CoM")}
        lower = kin.robot.model.lowerPositionLimit[7:]
        upper = kin.robot.model.upperPositionLimit[7:]
        for res in (fast, ref):
            for j, s in enumerate(samples):
                qj = np.asarray(res.samples_q[j])[7:]
                exc = float(max(0.0, np.max(np.maximum(lower - qj, qj - upper))))
                named = res.violations.get(f"joint limits at {s.name}", 0.0)
                assert named == pytest.approx(exc if exc > 1e-6 else 0.0, abs=1e-12), s.name
        return
    assert set(fast.violations) == set(ref.violations), (fast.violations, ref.violations)
    np.testing.assert_allclose(fast.q, ref.q, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(fast.margins, ref.margins, rtol=0.0, atol=1e-9)
    for a, b in zip(fast.samples_q, ref.samples_q, strict=True):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)


def test_without_numba_the_legwise_path_answers_the_same(monkeypatch) -> None:
    """``CRAWLSTANCE_NUMBA=off``: no compiled kernel is looked up (``held_kernel`` and
    ``pose_kernels`` are None) and the legwise path gives the compiled path's pose."""
    kin = _kin("a1")
    _kernels(kin)
    q0, samples, p_nom, rot_nom, target = _scene(kin, np.random.default_rng(4), 0.02)
    fast = body_pose.solve_body_pose(kin, q0, samples, p_nom, rot_nom, com_target=target)
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "off")
    plain = CrawlKinematics(kin.robot)
    assert plain.held_kernel() is None and pose_kernels() is None
    ref = body_pose.solve_body_pose(plain, q0, samples, p_nom, rot_nom, com_target=target)
    assert fast.success and ref.success, (fast.message, ref.message)
    assert fast.iterations == ref.iterations
    np.testing.assert_allclose(fast.q, ref.q, rtol=0.0, atol=1e-9)
