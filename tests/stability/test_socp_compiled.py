"""The compiled dual-barrier oracle of the conic method with force limits
(stability/_numba/socp_kernels.py through stability/socp.py) against the independent conic
formulations of limits_reference.py (support values with the limits, the max-margin test);
against the clarabel oracle on the same stances; the fallback."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from limits_reference import limited_support as reference_support
from limits_reference import reference_margin
from stances_strategies import uneven_stances

import stability.socp as socp
from stability import GRAVITY, Contact, ForceLimits, feasible_region
from stability.stance import random_uneven_stances

MASS = 20.0
W = MASS * GRAVITY
DIRS = np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 48, endpoint=False)])


def limited_support(contacts, d) -> float:
    """The support value (m) of the region with the limits, weight ``W``: limits_reference.py."""
    return reference_support(contacts, d, W)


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


# 3 (drawn): only c1 can carry a force in any equilibrium (its cone holds the vertical), so
# the region is the single point above it (the reference support agrees to 1e-13 m in every
# direction) and no oracle runs: the test had asked every region for the compiled oracle's note.
_PINNED_3 = [
    Contact(
        [-0.004305700784364874, 1.303650656102224e-234, 0.16642650075963344],
        [0.8101406248244443, 2.771467274293263e-75, 0.5862355908754254],
        0.5745179546641728,
        force_limits=ForceLimits(
            [
                [-0.3, -2.9802322387695312e-08, -0.03524411016876905],
                [5.877471754111438e-39, -0.39420740085725287, 0.016000027788568655],
                [0.03086130430121048, -0.08045633045014794, -0.3],
                [0.3, 2.9802322387695312e-08, 0.03524411016876905],
                [-5.877471754111438e-39, 0.39420740085725287, -0.016000027788568655],
                [-0.03086130430121048, 0.08045633045014794, 0.3],
            ],
            [
                *(65.04690109861066, 19.799672946736617, 31.843135490083846),
                *(46.69429830351149, 19.799672946736617, 49.44785379597928),
            ],
        ),
    ),
    Contact(
        [-5.258486540419418e-187, -0.32577279430553907, -0.2127700458735646],
        [0.6355632524583844, 0.22006603210220158, 0.7400204683921335],
        0.9237874063534757,
        force_limits=ForceLimits(
            [
                [-0.3000000000000005, 6.162654045810659e-217, 0.2],
                [1.0374233666385114e-213, -0.31844919386227444, 1.104527071631389e-12],
                [-0.03633726827904932, 3.913886097808508e-265, -0.1],
                [0.3000000000000005, -6.162654045810659e-217, -0.2],
                [-1.0374233666385114e-213, 0.31844919386227444, -1.104527071631389e-12],
                [0.03633726827904932, -3.913886097808508e-265, 0.1],
            ],
            [
                *(46.70017770422886, 26.69280740290641, 20.581465997200077),
                *(62.22409131994366, 35.795440597027834, 20.581465997200077),
            ],
        ),
    ),
    Contact(
        [0.5, 6.103515625e-05, 2.026305801265011e-147],
        [0.154888104043813, -0.48519214665907123, 0.8605801857154715],
        0.2768721401884767,
        force_limits=ForceLimits(
            [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
            [67.77293133848842] * 4 + [138.04114978865385],
        ),
    ),
]
# 4 (built): c2's limit f_z <= 0 leaves it no force, so the region is the segment of the two
# others, projected along their line with the clarabel oracle (socp._segment).
_PINNED_4 = [
    _box_contact([0.0, 0.0, 0.0], 0.25, 0.9),
    _box_contact([0.4, 0.1, 0.0], 0.25, 0.9),
    Contact([0.1, 0.5, 0.0], [0.0, 0.0, 1.0], 0.8, force_limits=ForceLimits([[0, 0, 1.0]], [0.0])),
]


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cs=limited_stances(), tol=st.sampled_from([1e-3, 1e-4]))
@example(cs=_PINNED_1, tol=1e-4)
@example(cs=_PINNED_2, tol=1e-3)
@example(cs=_PINNED_3, tol=1e-3)
@example(cs=_PINNED_4, tol=1e-4)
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
    if len(r.vertices) >= 3:
        assert socp.COMPILED_NOTE in r.notes, r.notes
    # else one or two contacts carry every equilibrium (the others none): a point needs no
    # oracle, a segment takes the clarabel one along the line; checked all the same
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
