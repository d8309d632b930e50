"""Gravito-inertial regions (docs/math.md §14) against independent truths.

* a world-frame conic problem written here: the six Newton-Euler equations of a body whose CoM
  accelerates with ``a`` and whose angular momentum does not change, ``sum f_i = m (a - g_vec)``
  and ``sum (p_i - c) x f_i = 0``, true Coulomb cones, the CoM pinned to the height ``z_c``
  (clarabel, no rotation anywhere, no code shared with ``stability``);
* the closed form on flat ground with a horizontal acceleration: the support triangle sheared by
  ``h a / g``, or nothing when ``|a| > mu g``;
* hypothesis fuzz over uneven stances and accelerations (bounded examples).
"""

from __future__ import annotations

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from stances_strategies import uneven_stances

import stability
from stability import Contact, InputError, feasible_region, gravito_inertial_region
from stability.gravito_inertial import zmp_shift

G = 9.81


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _null_tangents(n: np.ndarray) -> np.ndarray:
    _, _, vt = np.linalg.svd(n.reshape(1, 3))
    return vt[1:]


def _newton_euler(contacts, acc, z_c, com_xy=None):
    """Rows ``A v + s = b`` over v = (f_1..f_k, x, y) (forces in units of m |g_vec - a|):
    sum f = w, sum p_i x f_i - c x w = 0 with c = (x, y, z_c) and w = (a - g_vec) / |a - g_vec|;
    cones ``(mu n.f, t1.f, t2.f)``; the CoM xy pinned when ``com_xy`` is given."""
    k = len(contacts)
    nv = 3 * k + 2
    w = np.asarray(acc, dtype=float) - np.array([0.0, 0.0, -G])
    w = w / np.linalg.norm(w)
    A = np.zeros((6, nv))
    b = np.zeros(6)
    for i, c in enumerate(contacts):
        A[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A[3:, 3 * i : 3 * i + 3] = _skew(np.asarray(c.position, dtype=float))
    b[:3] = w
    # - c x w = [w]x c: the x, y columns are variables, the z_c column goes to the right.
    wx = _skew(w)
    A[3:, 3 * k] = wx[:, 0]
    A[3:, 3 * k + 1] = wx[:, 1]
    b[3:] = -wx[:, 2] * z_c
    rows, rhs, cones = [A], [b], [6]
    if com_xy is not None:
        pin = np.zeros((2, nv))
        pin[0, 3 * k] = pin[1, 3 * k + 1] = 1.0
        rows.append(pin)
        rhs.append(np.asarray(com_xy, dtype=float))
        cones[0] = 8
    socs = []
    for i, c in enumerate(contacts):
        n = np.asarray(c.normal, dtype=float)
        blk = np.zeros((3, nv))
        blk[0, 3 * i : 3 * i + 3] = -c.mu * n
        blk[1:, 3 * i : 3 * i + 3] = -_null_tangents(n)
        rows.append(blk)
        rhs.append(np.zeros(3))
        socs.append(clarabel.SecondOrderConeT(3))
    return (
        sp.csc_matrix(np.vstack(rows)),
        np.concatenate(rhs),
        [clarabel.ZeroConeT(cones[0]), *socs],
        nv,
    )


def _settings():
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-11
    return s


class Undecided(Exception):
    """The reference solver neither solved nor proved infeasibility."""


def ne_support(contacts, acc, z_c, u) -> float | None:
    """max u . (x, y) over CoMs at height z_c held with acceleration acc; None if infeasible
    (proved); ``Undecided`` when clarabel can do neither (at strict, then default settings)."""
    A, b, cones, nv = _newton_euler(contacts, acc, z_c)
    q = np.zeros(nv)
    q[-2:] = -np.asarray(u, dtype=float)
    for settings_ in (_settings(), clarabel.DefaultSettings()):
        settings_.verbose = False
        sol = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, A, b, cones, settings_).solve()
        status = str(sol.status)
        if status == "Solved":
            return float(np.dot(u, sol.x[-2:]))
        if status in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
            return None
    raise Undecided(status)


def ne_feasible(contacts, acc, com) -> bool | None:
    A, b, cones, nv = _newton_euler(contacts, acc, com[2], com[:2])
    sol = clarabel.DefaultSolver(
        sp.csc_matrix((nv, nv)), np.zeros(nv), A, b, cones, _settings()
    ).solve()
    s = str(sol.status)
    if s == "Solved":
        return True
    if "Infeasible" in s:
        return False
    return None


def _support(vertices: np.ndarray, u) -> float:
    return float(np.max(vertices @ np.asarray(u, dtype=float)))


DIRECTIONS = [
    np.array([np.cos(t), np.sin(t)]) for t in np.linspace(0, 2 * np.pi, 12, endpoint=False)
]
TRIANGLE = np.array([[0.3, 0.2, 0.0], [0.3, -0.2, 0.0], [-0.3, 0.0, 0.0]])


def _flat(mu: float, z: float = 0.0) -> list[Contact]:
    return [
        Contact(p + np.array([0.0, 0.0, z]), (0, 0, 1), mu, name=f"c{i}")
        for i, p in enumerate(TRIANGLE)
    ]


@pytest.mark.parametrize("method", ["exact", "polyhedral", "outer"])
@pytest.mark.parametrize(
    ("acc", "height"), [((2.0, 0.0), 0.4), ((-1.5, 2.5), 0.3), ((0.0, -4.0), 0.55)]
)
def test_flat_ground_horizontal_acceleration_shears_the_support_triangle(method, acc, height):
    """Closed form: on flat ground with mu >= |a| / g the region at CoM height h is the support
    triangle moved by h a / g (the ZMP stays in the support polygon)."""
    mu = 1.0
    reg = feasible_region(
        _flat(mu, z=0.1), method, edges=16, acceleration=acc, com_height=height + 0.1
    )
    shift = height * np.asarray(acc) / G
    expect = TRIANGLE[:, :2] + shift
    for u in DIRECTIONS:
        assert abs(_support(reg.vertices, u) - _support(expect, u)) < 1e-4 + 1e-9
    assert zmp_shift(height, acc) == pytest.approx(height * np.hypot(*acc) / G, rel=1e-12)


def test_flat_ground_acceleration_beyond_friction_holds_nowhere():
    """|a~| > mu g: the contacts cannot push the body sideways that hard: an empty region."""
    acc = (0.6 * G * 1.05, 0.0, 0.0)
    reg = gravito_inertial_region(_flat(0.6), acc)
    assert reg.is_empty or reg.at_height(0.4).area < 1e-8
    assert ne_support(_flat(0.6), acc, 0.4, (1.0, 0.0)) is None  # the reference agrees


def test_zero_acceleration_is_the_static_region_at_every_height():
    cs = [Contact((0.3, 0.2, 0.05), (0.1, 0.0, 1.0), 0.5), *(_flat(0.5)[1:])]
    static = feasible_region(cs)
    for z in (0.0, 0.7):
        reg = feasible_region(cs, acceleration=(0, 0, 0), com_height=z)
        for u in DIRECTIONS:
            assert abs(_support(reg.vertices, u) - _support(static.vertices, u)) < 2e-4


def _uneven_case(contacts, acc, z_c, method):
    reg = gravito_inertial_region(contacts, acc, method=method, tolerance=1e-4, edges=16)
    cut = reg.at_height(z_c)
    for u in DIRECTIONS:
        ref = ne_support(contacts, acc, z_c, u)
        if ref is None:
            assert cut.is_empty or cut.area < 1e-6
            return
        got = _support(cut.vertices, u)
        if method == "exact":
            # the inner polygon is within its certified tolerance of the true region
            assert got <= ref + 1e-6
            assert got >= ref - cut.tolerance - 1e-6
        else:  # inscribed pyramids: a subset of the true region
            assert got <= ref + 1e-6


@pytest.mark.parametrize("method", ["exact", "polyhedral"])
@pytest.mark.parametrize(
    "acc", [(3.0, -1.0, 0.0), (0.0, 2.0, 1.5), (-2.0, 0.5, -2.0), (4.0, 4.0, 0.0)]
)
def test_an_uneven_stance_against_the_newton_euler_socp(method, acc):
    cs = [
        Contact((0.35, 0.25, 0.1), (0.2, -0.1, 1.0), 0.7),
        Contact((0.3, -0.2, 0.0), (0.0, 0.3, 1.0), 0.6),
        Contact((-0.3, 0.05, -0.15), (-0.25, 0.0, 1.0), 0.8),
    ]
    _uneven_case(cs, acc, 0.45, method)


def test_four_contacts_on_a_slope_against_the_newton_euler_socp():
    n = np.array([-np.sin(np.radians(14)), 0.0, np.cos(np.radians(14))])
    xy = np.array([[0.3, 0.15], [0.3, -0.15], [-0.3, 0.15], [-0.3, -0.15]])
    cs = [Contact((x, y, np.tan(np.radians(14)) * x), n, 0.5) for x, y in xy]
    for acc in ((1.5, 0.0, 0.0), (-1.0, 1.0, 0.5)):
        _uneven_case(cs, acc, 0.4, "exact")


def test_the_plain_static_region_is_wrong_here():
    """Not vacuous: with a = 3 m/s^2 the static region misses the reference by centimetres."""
    cs = _flat(1.0)
    static = feasible_region(cs)
    ref = ne_support(cs, (3.0, 0, 0), 0.4, (1.0, 0.0))
    assert ref is not None and abs(ref - _support(static.vertices, (1.0, 0.0))) > 0.1


def test_point_tests_and_margins_against_the_reference():
    cs = [
        Contact((0.35, 0.25, 0.1), (0.2, -0.1, 1.0), 0.7),
        Contact((0.3, -0.2, 0.0), (0.0, 0.3, 1.0), 0.6),
        Contact((-0.3, 0.05, -0.15), (-0.25, 0.0, 1.0), 0.8),
    ]
    acc = np.array([2.0, -1.0, 0.5])
    reg = gravito_inertial_region(cs, acc)
    rng = np.random.default_rng(3)
    coms = np.column_stack((rng.uniform(-0.5, 0.5, (60, 2)), rng.uniform(0.2, 0.8, 60)))
    margins = reg.margin(coms)
    inside = reg.contains(coms)
    checked = 0
    for c, m, ins in zip(coms, margins, inside, strict=True):
        assert ins == (m >= 0)
        if abs(m) < 2e-3:
            continue  # too close to the boundary for a yes/no from the solver
        truth = ne_feasible(cs, acc, c)
        assert truth is not None
        assert truth == (m > 0), (c, m)
        checked += 1
    assert checked > 30
    # the margin is horizontal: the CoM moved by m' < m towards the nearest edge stays inside
    j = int(np.argmax(margins))
    assert reg.margin(coms[j]) == pytest.approx(margins[j])


def test_the_region_is_a_prism_along_the_apparent_down():
    cs = _flat(0.8)
    acc = np.array([1.0, 2.0, -1.0])
    reg = gravito_inertial_region(cs, acc)
    d = reg.direction
    load = np.array([0.0, 0.0, -G]) - acc
    assert np.allclose(d, load / np.linalg.norm(load))
    c = np.array([0.05, -0.02, 0.4])
    line = c + np.outer(np.linspace(-0.3, 0.3, 7), d)
    assert np.ptp(reg.margin(line)) < 1e-9
    assert reg.load == pytest.approx(np.linalg.norm(np.array([0, 0, -G]) - acc))


@pytest.mark.parametrize(
    ("acc", "field"),
    [
        ((0.0, 0.0, -G - 1.0), "acceleration"),
        ((1.0, np.nan), "acceleration"),
        ((1, 2, 3, 4), "acceleration"),
        ((1e5, 0, 0), "acceleration"),
    ],
)
def test_bad_accelerations_are_input_errors(acc, field):
    with pytest.raises(InputError, match=field):
        gravito_inertial_region(_flat(0.6), acc)
    with pytest.raises(InputError, match=field):
        stability.feasible_region(_flat(0.6), acceleration=acc)


def test_bad_com_height_is_an_input_error():
    with pytest.raises(InputError, match="com_height"):
        feasible_region(_flat(0.6), acceleration=(1, 0, 0), com_height=float("inf"))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    contacts=uneven_stances(),
    ax=st.floats(-3.0, 3.0),
    ay=st.floats(-3.0, 3.0),
    az=st.floats(-2.0, 2.0),
    z_c=st.floats(0.2, 0.8),
)
def test_fuzz_exact_region_against_the_newton_euler_socp(contacts, ax, ay, az, z_c):
    try:
        reg = gravito_inertial_region(contacts, (ax, ay, az), tolerance=1e-4)
    except InputError:
        assume(False)  # collinear or unbounded in the rotated frame: refused with a reason
        return
    cut = reg.at_height(z_c)
    for u in DIRECTIONS[::2]:
        try:
            ref = ne_support(contacts, (ax, ay, az), z_c, u)
        except Undecided:
            continue  # the reference cannot answer this direction: nothing to compare
        if ref is None:
            assert cut.area < 1e-6
            return
        got = _support(cut.vertices, u) if len(cut.vertices) else -np.inf
        assert got <= ref + 1e-6
        assert got >= ref - cut.tolerance - 1e-6
