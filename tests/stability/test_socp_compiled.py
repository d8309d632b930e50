"""The compiled dual-barrier oracle of the conic method with force limits
(stability/_numba/socp_kernels.py through stability/socp.py) against an independent conic
formulation written here (support values with the limits, newtons) and the independent max-margin
test of limits_reference.py; against the clarabel oracle on the same stances; the fallback."""

from __future__ import annotations

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from limits_reference import ReferenceFailure, reference_margin
from stances_strategies import uneven_stances

import stability.socp as socp
from stability import GRAVITY, Contact, ForceLimits, feasible_region
from stability.stance import random_uneven_stances

MASS = 20.0
W = MASS * GRAVITY
DIRS = np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 48, endpoint=False)])


def limited_support(contacts, d) -> float:
    """``max d . (x, y)`` over CoMs held by forces in the Coulomb cones and within every
    contact's ``A f <= b`` (newtons, weight ``W``): variables (f_1..f_k, x, y), the six wrench
    equations written out, tangents from an SVD null space, clarabel at 1e-11. Forces in units
    of the weight first, then in newtons; only a ``Solved`` status counts (an ``AlmostSolved``
    answer was 1.1e-6 m off the true support 0 on a drawn stance, pinned below)."""
    statuses = []
    for unit in (W, 1.0):
        status, value = _limited_support(contacts, d, unit)
        if status == "Solved":
            return value
        statuses.append(status)
    raise ReferenceFailure(f"limited_support in direction {d}: clarabel {statuses}")


def _limited_support(contacts, d, unit) -> tuple[str, float]:
    """(clarabel status, support value in metres) with the forces in units of ``unit`` N."""
    k = len(contacts)
    nv = 3 * k + 2
    w = W / unit
    A_eq = np.zeros((6, nv))
    for i, c in enumerate(contacts):
        p = np.asarray(c.position, dtype=float)
        A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i : 3 * i + 3] = [[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]]
    # net torque about the origin: sum p_i x f_i = (x, y, 0) x (0, 0, w) = (w y, -w x, 0)
    A_eq[3, 3 * k + 1] = -w
    A_eq[4, 3 * k] = w
    b_eq = np.array([0.0, 0.0, w, 0.0, 0.0, 0.0])
    rows, rhs, cones = [A_eq], [b_eq], [clarabel.ZeroConeT(6)]
    lin = []
    for i, c in enumerate(contacts):
        if c.force_limits is None:
            continue
        blk = np.zeros((len(c.force_limits.b), nv))
        blk[:, 3 * i : 3 * i + 3] = c.force_limits.A
        lin.append((blk, c.force_limits.b / unit))
    if lin:
        rows.append(np.vstack([a for a, _ in lin]))
        rhs.append(np.concatenate([b for _, b in lin]))
        cones.append(clarabel.NonnegativeConeT(len(rhs[-1])))
    for i, c in enumerate(contacts):
        n = np.asarray(c.normal, dtype=float)
        _, _, vt = np.linalg.svd(n.reshape(1, 3))
        blk = np.zeros((3, nv))
        blk[0, 3 * i : 3 * i + 3] = -c.mu * n
        blk[1:, 3 * i : 3 * i + 3] = -vt[1:]
        rows.append(blk)
        rhs.append(np.zeros(3))
        cones.append(clarabel.SecondOrderConeT(3))
    q = np.zeros(nv)
    q[3 * k :] = -np.asarray(d, dtype=float)
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-11
    A = sp.csc_matrix(np.vstack(rows))
    sol = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, A, np.concatenate(rhs), cones, s)
    res = sol.solve()
    return str(res.status), float(-res.obj_val)


def _support(poly, d) -> float:
    return float(np.max(np.asarray(poly) @ d))


@st.composite
def limited_stances(draw):
    """Uneven three-contact stances whose contacts carry limits that bind: a box (|f_x|, |f_y|
    <= a W, f_z <= c W) or a leg-like polytope ``|g - J^T f| <= tau`` (random 3x3 J), in newtons."""
    cs = draw(uneven_stances())
    out = []
    for c in cs:
        if draw(st.booleans()):
            a = draw(st.floats(0.08, 0.4))
            cap = draw(st.floats(0.45, 0.9))
            A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
            b = np.array([a, a, a, a, cap]) * W
        else:
            J = np.array([[draw(st.floats(-0.4, 0.4)) for _ in range(3)] for _ in range(3)])
            J = 0.3 * np.eye(3) + 0.5 * J  # diagonal >= 0.1: no zero row
            tau = np.array([draw(st.floats(0.3, 1.0)) for _ in range(3)]) * 0.3 * W
            g = np.array([draw(st.floats(-0.05, 0.05)) for _ in range(3)]) * W
            A = np.vstack((-J.T, J.T))
            b = np.concatenate((tau - g, tau + g))
        out.append(Contact(c.position, c.normal, c.mu, c.name, force_limits=ForceLimits(A, b)))
    return out


def check_region(cs, r):
    """Inner vertices feasible (independent max margin, cones and rows), the true support
    within the tolerance of the inner polygon, the outer polygon above the true support."""
    lims = [(c.force_limits.A, c.force_limits.b) for c in cs]
    for v in r.vertices:
        assert reference_margin(cs, lims, MASS, v) >= -1e-7 * W, v
    for d in DIRS:
        h = limited_support(cs, d)
        assert _support(r.vertices, d) <= h + 1e-8
        assert h - _support(r.vertices, d) <= r.tolerance + 1e-8
        assert _support(r.outer_vertices, d) >= h - 1e-8


def _leg(position, JT, tau) -> Contact:
    """A flat mu = 1 contact with the leg-like limits of ``limited_stances`` (g = 0)."""
    JT = np.asarray(JT, dtype=float)
    tau = np.asarray(tau, dtype=float) * 0.3 * W
    lim = ForceLimits(np.vstack((-JT, JT)), np.concatenate((tau, tau)))
    return Contact(position, [0.0, 0.0, 1.0], 1.0, force_limits=lim)


def _box_contact(position, a=0.25, cap=0.5) -> Contact:
    A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    lim = ForceLimits(A, np.array([a, a, a, a, cap]) * W)
    return Contact(position, [0.0, 0.0, 1.0], 1.0, force_limits=lim)


_I3 = 0.3 * np.eye(3)
# Drawn stances where the references, not the regions, were wrong (both regions proven right
# by explicit forces). 1: limited_support took clarabel's AlmostSolved -1.06e-6 m for the
# support in (-1, 0), whose true value is 0 (all the weight on c0 at its limit f_z = W; every
# x_i >= 0 and f_iz >= 0 give x >= 0). 2: reference_margin read clarabel's InsufficientProgress
# as infeasible (-inf) at the inner vertex (0.00099498, 0.24999997), whose margin is +2.3e-3 N
# (clarabel in weight units; cvxopt; forces checked by hand), and the same solve is Solved
# when the CoM moves by 1.5e-18 m.
_PINNED_1 = [
    _leg([0.0, 0.5, 0.0], [[0.3, 0, 0], [0, 0.3, 0], [0, 0.125, 0.3]], [1, 1, 1]),
    _leg([4.324261130899229e-06, 0.0, 0.0], _I3, [1, 1, 1]),
    _box_contact([0.5, 0.0, 0.0]),
]
_PINNED_2 = [
    _leg([0.0, 0.0, 0.25], [[0.3, 0, 0], [0, 0.3, 0], [0.125, 0, 0.3]], [1, 1, 1]),
    _leg([0.001953125, 0.5, 0.25], _I3, [1, 1, 0.5]),
    _box_contact([0.5, 0.0, 0.0]),
]


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cs=limited_stances(), tol=st.sampled_from([1e-3, 1e-4]))
@example(cs=_PINNED_1, tol=1e-4)
@example(cs=_PINNED_2, tol=1e-3)
def test_compiled_oracle_regions_are_certified(cs, tol):
    r = feasible_region(cs, "exact", tolerance=tol, mass=MASS)
    if r.is_empty:
        # then no CoM is held: the independent margin at the contacts' centroid says so too
        xy = np.mean([c.position[:2] for c in cs], axis=0)
        assert (
            reference_margin(cs, [(c.force_limits.A, c.force_limits.b) for c in cs], MASS, xy)
            < 1e-7 * W
        )
        return
    assert r.method == "exact-socp" and r.tolerance <= tol
    assert socp.COMPILED_NOTE in r.notes, r.notes
    check_region(cs, r)


def _box(cs, a=0.2, cap=0.55):
    A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    lim = ForceLimits(A, np.array([a, a, a, a, cap]) * W, "box")
    return [Contact(c.position, c.normal, c.mu, c.name, force_limits=lim) for c in cs]


@pytest.fixture
def oracle():
    """Restore ``socp.ORACLE`` after a test that changes it."""
    old = socp.ORACLE
    yield
    socp.ORACLE = old


@pytest.mark.usefixtures("oracle")
def test_compiled_and_clarabel_oracles_agree():
    from stability.geometry import hausdorff  # a measuring tool here, not the answer

    checked = 0
    for cs in random_uneven_stances(6, seed=21):
        lcs = _box(cs)
        socp.ORACLE = "auto"
        a = feasible_region(lcs, "exact", tolerance=1e-4, mass=MASS)
        if a.is_empty or checked == 3:  # an empty region never reaches an oracle
            continue
        checked += 1
        socp.ORACLE = "clarabel"
        b = feasible_region(lcs, "exact", tolerance=1e-4, mass=MASS)
        assert socp.COMPILED_NOTE in a.notes and socp.CLARABEL_NOTE in b.notes
        assert hausdorff(a.vertices, b.vertices) <= a.tolerance + b.tolerance + 1e-9
        assert abs(a.area - b.area) <= 1e-3 * b.area
    assert checked == 3


@pytest.mark.usefixtures("oracle")
def test_a_stance_the_kernel_cannot_certify_goes_to_clarabel(monkeypatch):
    from stability._numba import loader

    kern = loader.socp_kernels()
    assert kern is not None  # the test suite runs with CRAWLSTANCE_NUMBA=sync
    real = kern.region

    def stalled(*args):
        got = real(*args)
        return (kern.STALLED, *got[1:])

    monkeypatch.setattr(kern, "region", stalled)
    lcs = _box(random_uneven_stances(1, seed=7)[0])  # a non-empty region
    r = feasible_region(lcs, "exact", tolerance=1e-4, mass=MASS)
    assert socp.FALLBACK_NOTE in r.notes and r.tolerance <= 1e-4
    check_region(lcs, r)


@pytest.mark.usefixtures("oracle")
def test_compiled_oracle_without_limits_matches_the_reference():
    # ORACLE="compiled" also takes stances without limits (r = 0 rows): same certificate
    socp.ORACLE = "compiled"
    (cs,) = random_uneven_stances(1, seed=9)
    r = feasible_region(cs, "exact", tolerance=1e-4, exact_algorithm="socp")
    assert socp.COMPILED_NOTE in r.notes and r.tolerance <= 1e-4
    for d in DIRS[::4]:
        h = limited_support(cs, d)
        assert _support(r.vertices, d) <= h + 1e-8 <= _support(r.outer_vertices, d) + 2e-8
        assert h - _support(r.vertices, d) <= r.tolerance + 1e-8
