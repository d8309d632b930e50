"""The whole-body controller's QP against independent references.

Each check recomputes from q with Pinocchio on the robot's own model (not the controller's copy
with its added frames): the full rigid-body dynamics with RNEA, ``rnea(q, v, dv) = S^T tau +
sum J_c^T f`` (J_c the Jacobian of each stance foot's contact point, rebuilt from the foot
frame and ``robot.sphere_centres``); forces inside the friction cone of
``Gains.friction_fraction`` mu (the circle that contains the controller's inscribed pyramid)
and under the hand-over bound; torques within
their limits. The compiled step and the numpy step must give the same numbers (their base tasks
are computed differently: from q and v, and from Pinocchio's frames).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.sim.reference import Reference, Sample
from planner.sim.wbc import FRICTION_VELOCITY, WholeBodyController
from planner.terrain import terrain_from_spec
from stability import GRAVITY

pin = pytest.importorskip("pinocchio")
pytest.importorskip("osqp")

SOLVERS = ["osqp"]
try:
    import quadprog  # noqa: F401

    SOLVERS.append("quadprog")
except ImportError:  # pragma: no cover - quadprog is optional
    pass

#: Equality residual allowed, in robot weights: OSQP stops at eps 1e-5 (absolute and relative,
#: rows scaled to robot weights); quadprog's active-set solution is exact to rounding.
DYNAMICS_TOL = {"osqp": 1e-3, "quadprog": 1e-8}
MU = 0.6

_REFS: dict[str, tuple[Any, Reference]] = {}


def _reference(name: str) -> tuple[Any, Reference]:
    if name not in _REFS:
        robot = robots.load(name)
        plan = CrawlPlanner(robot, terrain_from_spec("flat"), CrawlOptions()).plan(
            start=(0.0, 0.0), goal=(0.3, 0.0)
        )
        assert plan.status == "reached", plan.reason
        _REFS[name] = (robot, Reference(robot, plan.to_dict()["frames"]))
    return _REFS[name]


def _state(robot: Any, s: Sample, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The planned configuration perturbed by a few mm / mrad, with a random small velocity."""
    rng = np.random.default_rng(seed)
    quat = pin.Quaternion(s.base_R)
    q = np.concatenate([s.base_p, quat.coeffs(), s.joints])
    q = pin.integrate(robot.model, q, 0.005 * rng.standard_normal(robot.nv))
    v = 0.1 * rng.standard_normal(robot.nv)
    return q, v


def _effort(robot: Any) -> np.ndarray:
    return np.asarray(robot.model.effortLimit[6:], dtype=float)


def _controller(robot: Any, solver: str, effort: np.ndarray | None = None) -> WholeBodyController:
    wbc = WholeBodyController(robot, _effort(robot) if effort is None else effort, solver=solver)
    for leg in robots.LEGS:
        wbc.set_contact(leg, np.array([0.0, 0.0, 1.0]), MU)
    return wbc


def _contact_jacobians(robot: Any, q: np.ndarray) -> dict[str, np.ndarray]:
    """World-aligned Jacobian (3, nv) of the point of each foot sphere that touches flat ground,
    from the foot frame's Jacobian shifted to that point (robot.model, fresh data)."""
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    centres = robot.sphere_centres(q)
    out = {}
    for leg in robots.LEGS:
        fid = robot.foot_frame_ids[leg]
        J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        point = np.asarray(centres[leg]) - robot.foot_radius[leg] * np.array([0.0, 0.0, 1.0])
        r = point - data.oMf[fid].translation
        skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        out[leg] = J[:3] - skew @ J[3:]
    return out


def _assert_dynamics_hold(robot, q, v, s, cmd, solver: str) -> None:
    """The command against Pinocchio's RNEA: M dv + h = S^T (tau - joint friction) + sum J^T f."""
    comp = robot.model.damping[6:] * v[6:]
    comp = comp + robot.model.friction[6:] * np.tanh(s.joints_v / FRICTION_VELOCITY)
    Jc = _contact_jacobians(robot, q)
    rhs = np.concatenate([np.zeros(6), cmd.tau - comp])
    for leg in robots.LEGS:
        rhs = rhs + Jc[leg].T @ cmd.forces[leg]
    lhs = pin.rnea(robot.model, robot.model.createData(), q, v, cmd.dv)
    np.testing.assert_allclose(lhs, rhs, atol=DYNAMICS_TOL[solver] * robot.mass * GRAVITY)


def _sample_times(ref: Reference) -> list[float]:
    """A 4-foot instant, a 3-foot instant, and instants inside a lift-off's unloading ramp."""
    times = [0.2]
    for i in range(1, len(ref.t)):
        if len(ref.stance_at(ref.t[i])) == 3 and len(ref.stance_at(ref.t[i - 1])) == 4:
            times += [float(ref.t[i]) - 0.15, float(ref.t[i]) - 0.03, float(ref.t[i]) + 0.1]
            break
    return times


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("name", ["a1", "hyq"])
def test_qp_satisfies_the_rigid_body_dynamics_cones_and_limits(name: str, solver: str) -> None:
    robot, ref = _reference(name)
    wbc = _controller(robot, solver)
    effort = _effort(robot)
    weight = robot.mass * GRAVITY
    for k, t in enumerate(_sample_times(ref)):
        s = ref.sample(t)
        q, v = _state(robot, s, k)
        cmd = wbc.compute(q, v, s)
        assert cmd.status == "solved", (t, cmd.status)
        assert np.all(np.abs(cmd.tau) <= effort + 1e-9)
        _assert_dynamics_hold(robot, q, v, s, cmd, solver)
        for leg in robots.LEGS:
            f = cmd.forces[leg]
            if leg not in s.stance:
                assert np.all(f == 0.0)
                continue
            fn, ft = f[2], math.hypot(f[0], f[1])
            slack = DYNAMICS_TOL[solver] * weight
            assert ft <= wbc.gains.friction_fraction * MU * fn + slack, (t, leg, f)
            assert fn <= s.fmax[leg] * wbc.gains.fmax_weights * weight + slack, (t, leg, f)


@pytest.mark.parametrize("solver", SOLVERS)
def test_torque_limits_bind_without_breaking_the_dynamics(solver: str) -> None:
    """With limits at 60 % of what the unconstrained step uses on the busiest joint, the QP
    redistributes the forces: torques within the new limits, dynamics still exact."""
    robot, ref = _reference("a1")
    s = ref.sample(_sample_times(ref)[2])  # three feet, one unloading
    q, v = _state(robot, s, 7)
    free = _controller(robot, solver).compute(q, v, s)
    effort = _effort(robot).copy()
    j = int(np.argmax(np.abs(free.tau) / effort))
    effort[j] = 0.6 * abs(free.tau[j])
    cmd = _controller(robot, solver, effort).compute(q, v, s)
    assert cmd.status == "solved", cmd.status
    assert abs(cmd.tau[j]) <= effort[j] * (1 + 1e-6)
    _assert_dynamics_hold(robot, q, v, s, cmd, solver)


@pytest.mark.parametrize("solver", SOLVERS)
def test_tiny_torque_limits_still_give_a_consistent_step(solver: str) -> None:
    """Limits of 1 mN m cannot carry the robot, but the QP stays feasible (no contact force and
    free joints: the robot falls, tau = 0 solves the dynamics). quadprog must find such a step;
    OSQP may stop at its iteration limit, and then the step is solved again without the limits
    and says so. Either way the torques sent stay within the limits."""
    robot, ref = _reference("a1")
    s = ref.sample(0.2)
    q, v = _state(robot, s, 3)
    effort = np.full(robot.nv - 6, 1e-3)
    cmd = _controller(robot, solver, effort).compute(q, v, s)
    assert np.all(np.abs(cmd.tau) <= effort + 1e-12)
    if solver == "quadprog":
        assert cmd.status == "solved"
    else:
        assert cmd.status in ("solved", "torque limits relaxed")
    if cmd.status == "solved":
        _assert_dynamics_hold(robot, q, v, s, cmd, solver)


@pytest.mark.parametrize("solver", SOLVERS)
def test_compiled_step_equals_the_numpy_step(solver: str) -> None:
    robot, ref = _reference("solo12")
    fast, slow = _controller(robot, solver), _controller(robot, solver)
    if fast._kernels is None:
        pytest.skip("numba is off or missing: only the numpy step exists")
    slow._kernels = None
    for k, t in enumerate(_sample_times(ref)):
        s = ref.sample(t)
        q, v = _state(robot, s, 11 + k)
        a, b = fast.compute(q, v, s), slow.compute(q, v, s)
        assert a.status == b.status == "solved"
        scale = max(1.0, float(np.max(np.abs(b.tau))))
        np.testing.assert_allclose(a.tau, b.tau, atol=1e-7 * scale)


def test_tabulated_reference_equals_the_splines() -> None:
    ref = _reference("a1")[1]
    ref.tabulate(1e-3)
    for i in np.random.default_rng(0).integers(0, len(ref._table), 40):
        a, b = ref.sample(i * 1e-3), ref._evaluate(i * 1e-3)
        assert a.stance == b.stance and a.fmax == pytest.approx(b.fmax, abs=1e-12)
        for key in ("base_p", "base_v", "base_a", "base_R", "base_w", "base_dw", "joints"):
            np.testing.assert_allclose(getattr(a, key), getattr(b, key), atol=1e-9)
        for leg in robots.LEGS:
            np.testing.assert_allclose(a.feet_p[leg], b.feet_p[leg], atol=1e-12)
            np.testing.assert_allclose(a.feet_a[leg], b.feet_a[leg], atol=1e-9)
