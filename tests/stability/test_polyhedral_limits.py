"""The pyramid regions with per-contact force limits (``A f <= b``, newtons) against an LP
projection written here: scipy's HiGHS support function over the pyramid polytope in the
contact forces themselves (face rows of docs/math.md §10 in each contact's frame, the six
equilibrium rows with the CoM as two unknowns, the limits in newtons), and every vertex of
the polygon checked to be held by forces inside the true friction cones and the limits."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from stances_strategies import uneven_stances

from stability import GRAVITY, Contact, ForceLimits, feasible_region, polyhedral
from stability.cones import tangent_frame

MASS = 20.0
W = MASS * GRAVITY
_HIGHS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


def _pyramid_rows(c: Contact, edges: int, outer: bool) -> np.ndarray:
    """The pyramid's face rows in the world frame (docs/math.md §10: unnormalised in-plane
    normals, beta = mu sin(2 pi / n) inscribed, 2 mu sin(pi / n) circumscribed)."""
    s, t = tangent_frame(c.normal)  # the frame convention the pyramids are oriented by
    n = np.asarray(c.normal)
    beta = 2 * c.mu * math.sin(math.pi / edges) if outer else c.mu * math.sin(2 * math.pi / edges)
    rows = []
    for j in range(edges):
        a0, a1 = 2 * math.pi * j / edges, 2 * math.pi * (j + 1) / edges
        u, v = math.sin(a1) - math.sin(a0), math.cos(a0) - math.cos(a1)
        rows.append(u * s + v * t - beta * n)
    return np.array(rows)


def _lp(cs: list[Contact], edges: int, outer: bool):
    """Variables ``(f_1, ..., f_k, c_x, c_y)`` (newtons, metres): ``(A_ub, b_ub, A_eq, b_eq)``
    of the forces in the pyramids and the limits holding the weight ``W`` with the CoM at
    ``c`` (net force ``(0, 0, W)``; net moment about the CoM zero)."""
    k = len(cs)
    nv = 3 * k + 2
    ub, rhs = [], []
    A_eq = np.zeros((6, nv))
    for i, c in enumerate(cs):
        sl = slice(3 * i, 3 * i + 3)
        for row in _pyramid_rows(c, edges, outer):
            r = np.zeros(nv)
            r[sl] = row
            ub.append(r)
            rhs.append(0.0)
        if c.force_limits is not None:
            for row, b in zip(c.force_limits.A, c.force_limits.b, strict=True):
                r = np.zeros(nv)
                r[sl] = row
                ub.append(r)
                rhs.append(b)
        px, py, pz = c.position
        A_eq[:3, sl] = np.eye(3)
        A_eq[3:, sl] = [[0, -pz, py], [pz, 0, -px], [-py, px, 0]]  # p x f
    # sum p x f = c x (0, 0, W) = (W c_y, -W c_x, 0)
    A_eq[3, -1] = -W
    A_eq[4, -2] = W
    b_eq = np.array([0.0, 0.0, W, 0.0, 0.0, 0.0])
    return np.array(ub), np.array(rhs), A_eq, b_eq


def _support(lp, d):
    A_ub, b_ub, A_eq, b_eq = lp
    cost = np.zeros(A_ub.shape[1])
    cost[-2:] = -np.asarray(d)
    res = linprog(cost, A_ub, b_ub, A_eq, b_eq, bounds=(None, None), method="highs",
                  options=_HIGHS)  # fmt: skip
    if res.status == 2:
        return None
    assert res.status == 0, res.message
    return float(-res.fun)


def _held_by_true_cones(cs, lp, xy, tol=1e-7):
    """The distance (max norm, metres) from ``xy`` to a CoM held by forces in the pyramids
    (the LP with ``|c - xy| <= t``, minimising ``t``; a boundary point fixed exactly can be
    infeasible by round-off), and whether those forces are checked directly to lie in every
    true cone ``|f_t| <= mu f_n``, within every limit and in equilibrium (``tol`` of ``W``)."""
    A_ub, b_ub, A_eq, b_eq = lp
    nv = A_ub.shape[1]
    box = np.zeros((4, nv + 1))
    box[:, nv - 2 : nv] = [[1, 0], [-1, 0], [0, 1], [0, -1]]
    box[:, nv] = -1.0
    A = np.vstack((np.column_stack((A_ub, np.zeros(len(A_ub)))), box))
    b = np.concatenate((b_ub, [xy[0], -xy[0], xy[1], -xy[1]]))
    cost = np.zeros(nv + 1)
    cost[-1] = 1.0
    res = linprog(cost, A, b, np.column_stack((A_eq, np.zeros(6))), b_eq, bounds=(None, None),
                  method="highs", options=_HIGHS)  # fmt: skip
    if res.status != 0:
        return math.inf, False
    x = res.x[:nv]
    f = x[:-2].reshape(-1, 3)
    ok = np.abs(A_eq @ x - b_eq).max() <= tol * W
    for fi, c in zip(f, cs, strict=True):
        n = np.asarray(c.normal)
        fn = fi @ n
        ok &= np.linalg.norm(fi - fn * n) <= c.mu * fn + tol * W
        if c.force_limits is not None:
            ok &= bool(np.all(c.force_limits.A @ fi <= c.force_limits.b + tol * W))
    return float(res.x[-1]), bool(ok)


def _limits(rng, kind: str) -> ForceLimits:
    """A random leg-like torque polytope ``|J^T f + g| <= tau`` (6 rows), a box with a cap on
    the normal force, or a minimum load (``b < 0``) with a cap; newtons."""
    if kind == "torque":
        J = rng.normal(size=(3, 3)) * 0.3 + np.diag(rng.uniform(0.2, 0.4, 3))
        tau = rng.uniform(0.1, 0.3, 3) * W
        g = rng.uniform(-0.05, 0.05, 3) * W
        return ForceLimits(np.vstack((J.T, -J.T)), np.concatenate((tau - g, tau + g)), kind)
    if kind == "box":
        cap = rng.uniform(0.1, 0.4) * W
        A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
        return ForceLimits(A, np.array([cap, cap, cap, cap, rng.uniform(0.4, 0.9) * W]), kind)
    lo, hi = rng.uniform(0.0, 0.2) * W, rng.uniform(0.45, 0.9) * W
    return ForceLimits([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]], [-lo, hi], kind)


def _check(cs, edges, outer, n_dirs=24):
    region = feasible_region(cs, "outer" if outer else "polyhedral", edges=edges, mass=MASS)
    lp = _lp(cs, edges, outer)
    if region.is_empty:
        assert _support(lp, (1.0, 0.0)) is None  # the LP says empty too
        return
    V = region.vertices
    size = float(np.ptp(np.array([c.position for c in cs])[:, :2], axis=0).max())
    dirs = [np.array([math.cos(a), math.sin(a)]) for a in np.linspace(0, 2 * np.pi, n_dirs, False)]
    if len(V) >= 3:  # the edge normals: a vertex the polygon missed shows up beyond an edge
        e = np.roll(V, -1, axis=0) - V
        dirs += list(np.column_stack((e[:, 1], -e[:, 0])) / np.hypot(e[:, 0], e[:, 1])[:, None])
    for d in dirs:
        h = _support(lp, d)
        assert h is not None
        assert abs(float(np.max(V @ d)) - h) <= 1e-7 * size, (d, float(np.max(V @ d)), h)
    if not outer:
        for v in V:
            dist, held = _held_by_true_cones(cs, lp, v)
            assert dist <= 1e-9 * size and held, (v, dist, held)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    cs=st.one_of(uneven_stances(k=3), uneven_stances(k=4)),
    seed=st.integers(0, 2**31 - 1),
    kinds=st.lists(st.sampled_from(["torque", "box", "load", None]), min_size=4, max_size=4),
    outer=st.booleans(),
)
def test_limited_pyramid_region_is_the_lp_projection(cs, seed, kinds, outer):
    rng = np.random.default_rng(seed)
    if all(kd is None for kd in kinds[: len(cs)]):
        kinds[0] = "torque"
    lcs = [
        Contact(c.position, c.normal, c.mu, c.name, force_limits=kd and _limits(rng, kd))
        for c, kd in zip(cs, kinds, strict=False)
    ]
    _check(lcs, 8, outer)


def test_torque_polytopes_on_every_contact_use_the_compiled_tracking():
    # leg-like torque polytopes on all three contacts (the actuation benchmark's case): the
    # region is the LP projection, and the certified contour tracking answered (no fallback)
    from stability.stance import random_uneven_stances

    rng = np.random.default_rng(4)
    before = dict(polyhedral.STATS)
    for cs in random_uneven_stances(4, seed=41):
        lcs = [Contact(c.position, c.normal, c.mu, force_limits=_limits(rng, "torque")) for c in cs]
        _check(lcs, 8, False, n_dirs=12)
    assert polyhedral.STATS["limits"] - before["limits"] == 4
    assert polyhedral.STATS["fallback"] == before["fallback"]


def test_compiled_and_numpy_tracking_agree_with_limits():
    from stability._numba import cache as _jit
    from stability.force_limits import scaled_contacts
    from stability.geometry import hausdorff
    from stability.stance import random_uneven_stances

    if _jit.kernels() is None:
        return  # without numba the numpy path is the only one (the LP tests cover it)
    rng = np.random.default_rng(9)
    for cs in random_uneven_stances(4, seed=5):
        kinds = rng.choice(["torque", "box", "load"], size=3)
        lcs = [
            Contact(c.position, c.normal, c.mu, force_limits=_limits(rng, str(kd)))
            for c, kd in zip(cs, kinds, strict=True)
        ]
        sc = scaled_contacts(lcs, W)
        for outer in (False, True):
            a = polyhedral.polyhedral_region(sc, 8, outer).vertices
            polyhedral.USE_KERNEL = False
            try:
                b = polyhedral.polyhedral_region(sc, 8, outer).vertices
            finally:
                polyhedral.USE_KERNEL = True
            assert len(a) == len(b)
            if len(a):
                assert hausdorff(a, b) <= 1e-9


def test_scaled_limits_divide_b_and_keep_the_checks():
    import pytest

    from stability import InputError

    lim = ForceLimits([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]], [300.0, -20.0], "leg")
    s = lim.scaled(200.0)
    assert s.b.tolist() == [1.5, -0.1] and s.A is lim.A and s.name == "leg"
    assert not s.b.flags.writeable
    with pytest.raises(InputError, match="weight"):
        ForceLimits([[0.0, 0.0, 1.0]], [1e300]).scaled(1e-300)  # b / weight overflows
    with pytest.raises(InputError, match="weight"):
        lim.scaled(0.0)
