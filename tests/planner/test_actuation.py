"""The actuation-aware region of ``check_posture`` against independent truths.

- A separate conic formulation written here (clarabel directly): friction cones, the six
  equilibrium equations and every stance joint's torque limit ``|g_j(q) - J_j(q)^T f| <=
  tau_max_j`` written out from Pinocchio, with ``J`` the finite-difference Jacobian of the
  material point of the foot at the contact (forward kinematics only) and ``g`` Pinocchio's
  RNEA at zero velocity and acceleration; its support values in many directions are compared
  with the region's (certified to ``REGION_TOL``). Not through ``robots.force_polytope``.
- A closed form: three feet on flat ground with (almost) no friction carry vertical forces
  ``W * barycentric(c)``, so each leg's torque limits bound its share and the region is the
  support triangle cut by lines parallel to its edges.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import scipy.sparse as sp

import robots
from planner.actuation import actuation_check, actuation_contacts, stance_force_limits
from planner.posture import check_posture, standing_on

REGION_TOL = 1e-4  # check_posture's certified tolerance
G = 9.81
H = 1e-6  # rad, central finite differences


def material_jacobian(robot, q, leg, point):
    """(3, n) d(point fixed in the foot link)/d(leg joint angles), by central differences of
    Pinocchio's forward kinematics; and the leg's v indices."""
    model, data = robot.model, robot.data
    fid = robot.foot_frame_ids[leg]
    pin.framesForwardKinematics(model, data, q)
    local = data.oMf[fid].actInv(np.asarray(point, dtype=float))
    cols, ivs = [], []
    for jid in range(2, model.njoints):
        name = model.names[jid]
        if name not in robot.chains[leg].joint_names:
            continue
        iq, iv = model.joints[jid].idx_q, model.joints[jid].idx_v
        pts = []
        for s in (1.0, -1.0):
            qq = np.array(q, dtype=float)
            qq[iq] += s * H
            pin.framesForwardKinematics(model, data, qq)
            pts.append(data.oMf[fid].act(local))
        cols.append((pts[0] - pts[1]) / (2 * H))
        ivs.append(iv)
    pin.framesForwardKinematics(model, data, q)
    return np.column_stack(cols), ivs


def torque_rows(robot, q, contacts):
    """Per contact (J (3, n), g (n,), tau_max (n,)), written out independently."""
    g_all = pin.rnea(robot.model, robot.data, q, np.zeros(robot.nv), np.zeros(robot.nv))
    tau_all = robot.effort_limits
    out = []
    for c in contacts:
        J, ivs = material_jacobian(robot, q, c.name, c.position)
        iv = np.array(ivs)
        out.append((J, np.asarray(g_all)[iv], tau_all[iv - 6]))
    return out


def conic_support(robot, q, contacts, directions, mass):
    """max d . c_xy over forces in the true cones, equilibrium and the torque limits."""
    import clarabel

    k = len(contacts)
    W = mass * G
    nx = 3 * k + 2
    eq = np.zeros((6, nx))
    rhs = np.zeros(6)
    for i, c in enumerate(contacts):
        p = np.asarray(c.position, dtype=float)
        eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        eq[3:, 3 * i : 3 * i + 3] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    rhs[2] = W
    # sum p_i x f_i = c x (W e_z) = W (c_y, -c_x, 0)
    eq[3, -1] = -W
    eq[4, -2] = W
    lin, lin_b = [], []
    for i, (J, g, tmax) in enumerate(torque_rows(robot, q, contacts)):
        for j in range(J.shape[1]):
            row = np.zeros(nx)
            row[3 * i : 3 * i + 3] = -J[:, j]  # tau = g - J^T f <= tmax
            lin.append(row)
            lin_b.append(tmax[j] - g[j])
            lin.append(-row)  # tau >= -tmax
            lin_b.append(tmax[j] + g[j])
    socs = []
    for i, c in enumerate(contacts):
        n = np.asarray(c.normal, dtype=float)
        t1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        blk = np.zeros((3, nx))
        blk[0, 3 * i : 3 * i + 3] = -c.mu * n
        blk[1, 3 * i : 3 * i + 3] = -t1
        blk[2, 3 * i : 3 * i + 3] = -t2
        socs.append(blk)
    A = sp.csc_matrix(np.vstack([eq, np.array(lin), *socs]))
    b = np.concatenate([rhs, lin_b, np.zeros(3 * k)])
    cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(len(lin))]
    cones += [clarabel.SecondOrderConeT(3) for _ in range(k)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    out = []
    for d in directions:
        cost = np.zeros(nx)
        cost[-2:] = -np.asarray(d)
        sol = clarabel.DefaultSolver(sp.csc_matrix((nx, nx)), cost, A, b, cones, settings).solve()
        assert str(sol.status) == "Solved", sol.status
        out.append(float(np.asarray(d) @ np.asarray(sol.x)[-2:]))
    return np.array(out)


def directions(n=24):
    a = np.linspace(0, 2 * math.pi, n, endpoint=False) + 0.1
    return np.column_stack([np.cos(a), np.sin(a)])


POSTURES = [
    # robot, payload (kg, base-frame point), terrain, base, stance
    ("solo12", (2.0, (0.05, 0.0, 0.02)), "slope:angle=12,mu=0.6", (0.0, 0.0), None),
    ("solo12", (3.0, (0.1, 0.0, 0.0)), "flat:mu=0.7", (0.0, 0.0), ("LF", "RF", "RH")),
    ("go1", (6.0, (0.1, 0.02, 0.05)), "slope:angle=15,mu=0.7", (0.0, 0.0), ("LF", "RF", "LH")),
]


@pytest.mark.parametrize(("name", "payload", "spec", "base", "stance"), POSTURES)
def test_region_matches_an_independent_conic_formulation(name, payload, spec, base, stance):
    robot = robots.load(name).with_payload(*payload)
    q = standing_on(robot, spec, base=base)
    rep = check_posture(robot, q, spec, stance=stance)
    act = rep.actuation
    assert act is not None and act.region is not None and not act.region.is_empty
    assert act.mass == pytest.approx(robot.mass)
    ds = directions()
    truth = conic_support(robot, q, rep.contacts, ds, robot.mass)
    region = np.max(ds @ act.region.vertices.T, axis=1)
    # The exact region is an inner polygon certified within REGION_TOL of the true one.
    assert np.all(region <= truth + 1e-6), np.max(region - truth)
    assert np.all(truth - region <= REGION_TOL + 1e-6), np.max(truth - region)
    # It is never larger than the frictional region.
    fric = np.max(ds @ rep.region.vertices.T, axis=1)
    assert np.all(region <= fric + 2 * REGION_TOL)


@pytest.mark.parametrize(("name", "payload", "spec", "base", "stance"), POSTURES[:2])
def test_witness_forces_and_torque_use_recomputed_with_pinocchio(name, payload, spec, base, stance):
    robot = robots.load(name).with_payload(*payload)
    q = standing_on(robot, spec, base=base)
    rep = check_posture(robot, q, spec, stance=stance)
    act = rep.actuation
    assert act.inside and act.use_forces == "actuation"
    W = robot.mass * G
    f = np.array([act.forces[c.name] for c in rep.contacts])
    assert np.allclose(f.sum(axis=0), [0.0, 0.0, W], atol=1e-6 * W)
    moment = sum(np.cross(c.position, fi) for c, fi in zip(rep.contacts, f, strict=True))
    com = robot.com(q)
    assert np.allclose(moment[:2], W * np.array([com[1], -com[0]]), atol=1e-6 * W)
    for c, fi, (J, g, tmax) in zip(
        rep.contacts, f, torque_rows(robot, q, rep.contacts), strict=True
    ):
        n = np.asarray(c.normal)
        assert np.linalg.norm(fi - (fi @ n) * n) <= c.mu * (fi @ n) + 1e-7 * W
        tau = g - J.T @ fi
        joints = robot.chains[c.name].joint_names
        use = {j: abs(t) / m for j, t, m in zip(joints, tau, tmax, strict=True)}
        assert act.torque_use[c.name] == pytest.approx(use, abs=1e-6)
        assert max(use.values()) <= 1.0 + 1e-6


def barycentric_cut(robot, q, contacts, mass):
    """The closed-form region of three frictionless feet on flat ground (vertices (m, 2)) and
    per leg (lower, upper) vertical-force bounds with the joint giving the upper one."""
    W = mass * G
    P = np.array([c.position[:2] for c in contacts])
    bounds = []
    for J, g, tmax in torque_rows(robot, q, contacts):
        lo, hi, which = 0.0, math.inf, -1
        for j in range(J.shape[1]):
            jz = J[2, j]  # tau_j = g_j - jz fz in [-tmax, tmax]
            if abs(jz) <= 1e-9:
                continue  # fz does not load this joint
            a, b = sorted(((g[j] - tmax[j]) / jz, (g[j] + tmax[j]) / jz))
            lo = max(lo, a)
            if b < hi:
                hi, which = b, j
        bounds.append((lo, hi, which))
    # lambda_i(c) = fz_i / W, an affine function of c: half-planes lo/W <= lambda_i <= hi/W.
    M = np.vstack([P.T, np.ones(3)])  # M @ lambda = (c, 1)
    Minv = np.linalg.inv(M)
    halfplanes = []
    for i, (lo, hi, _) in enumerate(bounds):
        a, b0 = Minv[i, :2], Minv[i, 2]  # lambda_i = a . c + b0
        halfplanes.append((a, hi / W - b0))  # a . c <= hi/W - b0
        halfplanes.append((-a, b0 - lo / W))
    poly = P.copy()
    for a, rhs in halfplanes:
        poly = clip(poly, a, rhs)
    return poly, bounds


def clip(poly, a, rhs):
    """Sutherland-Hodgman: the convex polygon ``poly`` cut to ``a . x <= rhs``."""
    out = []
    for i in range(len(poly)):
        p, r = poly[i], poly[(i + 1) % len(poly)]
        sp_, sr = a @ p - rhs, a @ r - rhs
        if sp_ <= 0:
            out.append(p)
        if sp_ * sr < 0:
            out.append(p + (r - p) * (sp_ / (sp_ - sr)))
    return np.array(out)


def hausdorff(a, b):
    def one_way(x, y):
        from planner.actuation import nearest_boundary_point

        return max(np.linalg.norm(p - nearest_boundary_point(y, p)) for p in x)

    return max(one_way(a, b), one_way(b, a))


MU = 1e-4


def test_three_frictionless_feet_closed_form_boundary_and_binding_knee():
    robot = robots.load("solo12").with_payload(2.0, (0.0, 0.0, 0.0))
    q = robot.q_standing
    stance = ("LF", "RF", "LH")
    rep = check_posture(robot, q, f"flat:mu={MU}", stance=stance)
    poly, bounds = barycentric_cut(robot, q, rep.contacts, robot.mass)
    region = rep.actuation.region.vertices
    # Friction lets each force tilt by mu: the torque of a joint moves by at most
    # mu fz |J_t| and its share by mu fz |J_t| / |J_z|; over the support triangle's heights
    # that moves the boundary by at most this much.
    W = robot.mass * G
    ratio = 0.0
    for J, g, tmax in torque_rows(robot, q, rep.contacts):
        for j in range(J.shape[1]):
            jt = float(np.linalg.norm(J[:2, j]))
            if abs(J[2, j]) > 1e-9:
                ratio = max(ratio, jt / abs(J[2, j]))
            else:  # no bound without friction; with it the joint must still hold
                assert abs(g[j]) + MU * W * jt < tmax[j]
    P = np.array([c.position[:2] for c in rep.contacts])
    span = max(np.linalg.norm(P[i] - P[j]) for i in range(3) for j in range(3))
    slack = MU * ratio * span
    assert len(poly) > 3  # the torque limits really cut the triangle
    assert slack < 1e-3  # the bound is informative (the region spans ~0.2 m)
    assert hausdorff(poly, region) <= REGION_TOL + slack + 1e-6
    # The binding leg at a CoM near the LF share's cut: LF's joint giving its upper bound.
    _, hi, j = bounds[0]
    assert math.isfinite(hi) and hi < robot.mass * G  # LF cannot carry the whole weight
    joint = robot.chains["LF"].joint_names[j]
    assert joint.endswith("KFE")  # the knee binds
    Minv = np.linalg.inv(np.vstack([P.T, np.ones(3)]))
    # A CoM with LF's share 5 % below its bound, RF and LH sharing the rest.
    target = np.array([hi / W * 0.95, (1 - hi / W * 0.95) / 2, (1 - hi / W * 0.95) / 2])
    c = P.T @ target
    assert np.allclose(Minv[:, :2] @ c + Minv[:, 2], target)
    act = actuation_check(robot, q, rep.contacts, np.r_[c, 0.2], rep.region)
    assert act.inside
    assert act.binding == "torque" and act.binding_leg == "LF" and act.binding_joint == joint


def test_stance_force_limits_agree_with_the_torques_at_random_forces():
    robot = robots.load("solo12").with_payload(1.0, (0.0, 0.0, 0.0))
    spec = "slope:angle=10,mu=0.6"
    q = standing_on(robot, spec)
    rep = check_posture(robot, q, spec, actuation=False)
    assert rep.actuation is None
    limited = actuation_contacts(robot, q, rep.contacts)
    lims = stance_force_limits(robot, q, [c.name for c in rep.contacts],
                               normals={c.name: c.normal for c in rep.contacts})  # fmt: skip
    rng = np.random.default_rng(3)
    for c, lc, (J, g, tmax) in zip(
        rep.contacts, limited, torque_rows(robot, q, rep.contacts), strict=True
    ):
        assert lc.force_limits.name == lims[c.name].name == f"{c.name} torque limits"
        for _ in range(200):
            f = rng.normal(0.0, 20.0, 3)
            ok = bool(np.all(np.abs(g - J.T @ f) <= tmax))
            slack = float(np.min(tmax - np.abs(g - J.T @ f)))
            if abs(slack) < 1e-6:
                continue
            assert lc.force_limits.holds(f) == ok
            assert lims[c.name].holds(f) == ok


def test_ample_torques_leave_the_frictional_region_and_friction_binds():
    robot = robots.load("go1")  # 23.7 N m knees for 13 kg
    q = robot.q_standing
    rep = check_posture(robot, q, "flat")
    ds = directions()
    truth = conic_support(robot, q, rep.contacts, ds, robot.mass)
    fric = np.max(ds @ rep.region.vertices.T, axis=1)
    # The torque rows cut nothing (independently): the true region is the frictional one ...
    assert np.all(np.abs(truth - fric) <= REGION_TOL + 1e-6)
    act = rep.actuation
    assert np.all(np.abs(np.max(ds @ act.region.vertices.T, axis=1) - truth) <= REGION_TOL + 1e-6)
    # ... so friction is what stops the CoM, and the motors have room.
    assert act.binding == "friction" and act.binding_leg in rep.stance
    assert act.max_use < 1.0 and not rep.violations
