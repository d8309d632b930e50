"""The exact-critical region against an independent conic solve written here (clarabel).

The reference solves the support-function SOCP of docs/math.md §9 directly with clarabel; it
shares no code with ``stability.critical`` or ``stability.socp``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stability import Contact, feasible_region
from stability.critical import critical_region, supports
from stability.two_contact import two_contact_region, two_contact_segment

STANCES = Path(__file__).resolve().parents[3] / "examples" / "stances"


# ---------------------------------------------------------------- independent reference (clarabel)


def _frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = np.cross(n, a)
    s /= np.linalg.norm(s)
    return s, np.cross(n, s)


def _socp(contacts: list[Contact], q: np.ndarray, fix_com: np.ndarray | None = None):
    sol, x = _socp_once(contacts, q, fix_com, 1e-11)
    if "NumericalError" in str(sol.status) or "Insufficient" in str(sol.status):
        sol, x = _socp_once(contacts, q, fix_com, 1e-9)  # looser retry
    return sol, x


def _socp_once(contacts, q, fix_com, tol):
    """Solve min q.(f, x) over equilibria with Coulomb cones; variables f (3k) and x (2).
    With ``fix_com`` the CoM is fixed and a residual slack r >= |G f - w|_inf is minimised."""
    import clarabel
    from scipy import sparse

    k = len(contacts)
    nv = 3 * k + 2 + (1 if fix_com is not None else 0)
    G = np.zeros((6, 3 * k))
    for i, c in enumerate(contacts):
        p = c.position
        G[:3, 3 * i : 3 * i + 3] = np.eye(3)
        G[3:, 3 * i : 3 * i + 3] = [[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]]
    # Gravity wrench at x: (e, x x e) = (0, 0, 1, y, -x, 0)
    T = np.zeros((6, 2))
    T[3, 1], T[4, 0] = 1.0, -1.0
    w0 = np.array([0, 0, 1.0, 0, 0, 0])
    rows, rhs, cones = [], [], []
    if fix_com is None:
        A_eq = np.hstack((G, -T))
        rows.append(A_eq)
        rhs.append(w0)
        cones.append(clarabel.ZeroConeT(6))
    else:
        w = w0 + T @ fix_com
        # |G f - w| <= r  ->  G f - r <= w, -G f - r <= -w ; and x fixed to fix_com
        A1 = np.hstack((G, np.zeros((6, 2)), -np.ones((6, 1))))
        A2 = np.hstack((-G, np.zeros((6, 2)), -np.ones((6, 1))))
        rows += [A1, A2]
        rhs += [w, -w]
        cones.append(clarabel.NonnegativeConeT(12))
        A3 = np.zeros((2, nv))
        A3[:, 3 * k : 3 * k + 2] = np.eye(2)
        rows.insert(0, A3)
        rhs.insert(0, fix_com)
        cones.insert(0, clarabel.ZeroConeT(2))
    for i, c in enumerate(contacts):
        s, t = _frame(c.normal)
        A = np.zeros((3, nv))
        A[0, 3 * i : 3 * i + 3] = -c.mu * c.normal
        A[1, 3 * i : 3 * i + 3] = -s
        A[2, 3 * i : 3 * i + 3] = -t
        rows.append(A)
        rhs.append(np.zeros(3))
        cones.append(clarabel.SecondOrderConeT(3))
    A = np.vstack(rows)
    A[np.abs(A) < 1e-14] = 0.0  # hypothesis likes 1e-199: denormals upset the equilibration
    A = sparse.csc_matrix(A)
    b = np.concatenate(rhs)
    settings_ = clarabel.DefaultSettings()
    settings_.verbose = False
    settings_.tol_gap_abs = settings_.tol_gap_rel = tol
    settings_.tol_feas = tol
    solver = clarabel.DefaultSolver(sparse.csc_matrix((nv, nv)), q, A, b, cones, settings_)
    sol = solver.solve()
    return sol, np.array(sol.x)


def support_reference(contacts: list[Contact], d: np.ndarray) -> float:
    """h(d) = max d.x over the true region (clarabel)."""
    k = len(contacts)
    q = np.zeros(3 * k + 2)
    q[3 * k :] = -d
    sol, x = _socp(contacts, q)
    if "Solved" not in str(sol.status):
        return float("nan")  # the reference itself failed (nearly degenerate region)
    return float(d @ x[3 * k :])


def equilibrium_gap(contacts: list[Contact], com: np.ndarray) -> float:
    """Smallest max-abs equilibrium residual over forces in the cones with the CoM at ``com``."""
    k = len(contacts)
    q = np.zeros(3 * k + 3)
    q[-1] = 1.0
    _sol, x = _socp(contacts, q, fix_com=com)
    return float(x[-1])


def check_against_reference(contacts, region, n_dirs: int = 24, slack: float = 2e-8) -> float:
    """Assert the region is inside the true one and within its tolerance of it (sampled support
    function, plus every outer-polygon vertex direction). Returns the worst support gap."""
    v = region.vertices
    th = np.linspace(0, 2 * np.pi, n_dirs, endpoint=False) + 0.123
    dirs = list(np.column_stack((np.cos(th), np.sin(th))))
    # Edge normals of the returned polygon: where the gap to the true region is largest.
    e = np.roll(v, -1, axis=0) - v
    length = np.linalg.norm(e, axis=1)
    e, length = e[length > 0], length[length > 0]  # point and segment regions repeat vertices
    nrm = np.column_stack((e[:, 1], -e[:, 0])) / length[:, None]
    pick = np.argsort(-length)[:8]
    dirs += list(nrm[pick])
    worst = 0.0
    failed = 0
    for d in dirs:
        h_true = support_reference(contacts, d)
        if not np.isfinite(h_true):
            failed += 1
            continue
        h_poly = float(np.max(v @ d))
        assert h_poly <= h_true + slack, (h_poly, h_true)  # inner
        worst = max(worst, h_true - h_poly)
    assert failed <= len(dirs) // 4, f"reference failed on {failed} of {len(dirs)} directions"
    assert worst <= region.tolerance + slack, (worst, region.tolerance)
    for p in v[:: max(1, len(v) // 6)]:
        assert equilibrium_gap(contacts, p) <= 1e-7
    return worst


# ---------------------------------------------------------------- random uneven stances


def _tilted(rng_angle: float, tilt: float, azim: float) -> np.ndarray:
    return np.array([np.sin(tilt) * np.cos(azim), np.sin(tilt) * np.sin(azim), np.cos(tilt)])


@st.composite
def uneven_stances(draw):
    mu = draw(st.floats(0.2, 1.0))
    limit = np.pi / 2 - np.arctan(mu)
    contacts = []
    ang0 = draw(st.floats(0, 2 * np.pi))
    for i in range(3):
        r = draw(st.floats(0.2, 0.5))
        a = ang0 + 2 * np.pi * i / 3 + draw(st.floats(-0.5, 0.5))
        z = draw(st.floats(-0.3, 0.3))
        tilt = draw(st.floats(0.0, 0.97)) * limit
        azim = draw(st.floats(0, 2 * np.pi))
        contacts.append(Contact([r * np.cos(a), r * np.sin(a), z], _tilted(0, tilt, azim), mu))
    return contacts


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(uneven_stances())
def test_random_uneven_against_conic_reference(contacts):
    assert supports(contacts)
    region = critical_region(contacts, 1e-4)
    # A fallback to the conic method is allowed by the contract; it is checked the same way.
    assert region.method in ("exact-critical", "exact-socp")
    if region.is_empty:
        # No equilibrium: the reference must agree (its support problem is infeasible).
        k = 3
        q = np.zeros(3 * k + 2)
        sol, _ = _socp(contacts, q)
        assert "Infeasible" in str(sol.status)
        return
    assert region.tolerance <= 1e-4
    check_against_reference(contacts, region)


# ---------------------------------------------------------------- public stances


def _public_three():
    out = []
    for f in sorted(STANCES.glob("*.json")):
        d = json.loads(f.read_text())
        if len(d["contacts"]) == 3:
            out.append(pytest.param(d, id=f.stem))
    return out


@pytest.mark.parametrize("stance", _public_three())
def test_public_stances_reference_area(stance):
    cs = [Contact(c["position"], c["normal"], c["mu"]) for c in stance["contacts"]]
    region = feasible_region(cs, method="exact", tolerance=1e-5, exact_algorithm="critical")
    assert region.method == "exact-critical"
    ref = stance["reference"]["exact_area_m2"]
    # Inner polygon within `tolerance` of the true region: area deficit <= perimeter * tol.
    e = np.roll(region.vertices, -1, axis=0) - region.vertices
    perim = float(np.sum(np.linalg.norm(e, axis=1)))
    assert region.area <= ref * (1 + 2e-6) + 1e-9
    assert ref - region.area <= perim * region.tolerance + 2e-6 * ref
    assert region.tolerance <= 1e-5
    # The outer polygon contains the inner one, up to the vertices' own equilibrium residual
    # (Newton points are equilibria to <= 1e-11 in weight-scaled forces, i.e. ~1e-11 m here).
    from stability.geometry import contains

    assert np.all(contains(region.outer_vertices, region.vertices, 1e-10))


def test_public_stance_against_reference_support():
    d = json.loads((STANCES / "ii_uneven_mu0.2.json").read_text())
    cs = [Contact(c["position"], c["normal"], c["mu"]) for c in d["contacts"]]
    region = critical_region(cs, 1e-5)
    check_against_reference(cs, region, n_dirs=32)


# ---------------------------------------------------------------- flat ground (docs/math.md §8)


def _flat(mu: float, pts=((0.0, 0.0), (0.5, 0.05), (0.15, 0.45))) -> list[Contact]:
    return [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in pts]


@pytest.mark.parametrize("mu", [0.2, 0.5, 1.0])
def test_flat_ground_is_support_triangle(mu):
    from stability.geometry import hausdorff

    cs = _flat(mu)
    region = critical_region(cs, 1e-6)
    tri = np.array([c.position[:2] for c in cs])
    assert region.method == "exact-critical"
    assert hausdorff(region.vertices, tri) <= 1e-9


def test_dropping_type1_and_vertical_pieces_breaks_flat_ground():
    """Without E1 and V only Phi(B3) is left, which lies in the medial triangle: the region
    shrinks by far more than the tolerance, and the certificate says so honestly."""
    from stability.critical.parametrization import Stance3, angle_chart
    from stability.geometry import hausdorff

    cs = _flat(0.5)
    tri = np.array([c.position[:2] for c in cs])
    g = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    A, B = np.meshgrid(g, g)
    st3 = Stance3.from_contacts(cs)
    com = np.concatenate([angle_chart(st3, A, B, k).com for k in range(3)])
    # Barycentric coordinates of Phi(B3) samples: all <= 1/2 (the medial triangle).
    T = np.vstack((tri.T, np.ones(3)))
    bary = np.linalg.solve(T, np.vstack((com.T, np.ones(len(com)))))
    assert np.max(bary) <= 0.5 + 1e-9
    broken = critical_region(cs, 1e-4, max_directions=300, include_candidates=False)
    dist = hausdorff(broken.vertices, tri)
    assert dist > 0.05
    assert broken.tolerance >= dist - 1e-9  # still an honest bound
    full = critical_region(cs, 1e-4)
    assert hausdorff(full.vertices, tri) <= 1e-9


# ---------------------------------------------------------------- assumptions and dispatch


def test_supports_rejects_downward_cone_and_collinear():
    ok = _flat(0.5)
    assert supports(ok)
    steep = list(ok)
    # tilt 70 deg with mu 0.5: 90 - atan(0.5) = 63.4 deg, so the cone reaches below horizontal
    steep[0] = Contact([0, 0, 0], _tilted(0, np.radians(70), 0.3), 0.5)
    assert not supports(steep)
    line = [Contact([x, 0.0, 0.0], [0, 0, 1], 0.5) for x in (0.0, 0.3, 0.6)]
    assert not supports(line)
    assert not supports(ok[:2])
    with pytest.raises(ValueError, match="upward"):
        critical_region(steep, 1e-4)


def test_dispatcher_uses_conic_method_outside_assumptions():
    cs = _flat(0.5)
    steep = list(cs)
    steep[0] = Contact([0, 0, 0], _tilted(0, np.radians(70), 0.3), 0.5)
    try:
        region = feasible_region(steep, method="exact", tolerance=1e-4)
    except ValueError:
        return  # the conic method may reject an unbounded region with a clear error
    assert region.method == "exact-socp"


def test_bad_tolerance_is_rejected():
    with pytest.raises(ValueError, match="tolerance"):
        critical_region(_flat(0.5), 0.0)


# ---------------------------------------------------------------- two contacts (docs/math.md §7)


@settings(max_examples=15, deadline=None)
@given(
    st.floats(0.2, 1.0),
    st.floats(-0.3, 0.3),
    st.floats(0.0, 0.95),
    st.floats(0.0, 0.95),
    st.floats(0, 2 * np.pi),
    st.floats(0, 2 * np.pi),
)
def test_two_contact_closed_form_against_conic(mu, dz, t1, t2, a1, a2):
    limit = np.pi / 2 - np.arctan(mu)
    c1 = Contact([0.0, 0.0, 0.0], _tilted(0, t1 * limit, a1), mu)
    c2 = Contact([0.4, 0.1, dz], _tilted(0, t2 * limit, a2), mu)
    seg = two_contact_segment(c1, c2)
    h = np.array([0.4, 0.1]) / np.hypot(0.4, 0.1)
    q = np.zeros(8)
    q[6:] = -h
    sol, x = _socp([c1, c2], q)
    if seg is None:
        assert "Infeasible" in str(sol.status)
        return
    assert "Solved" in str(sol.status)
    hi = float(h @ x[6:])
    q[6:] = h
    _sol2, x2 = _socp([c1, c2], q)
    lo = float(h @ x2[6:])
    assert abs(seg.s[1] - hi) <= 1e-7
    assert abs(seg.s[0] - lo) <= 1e-7
    for end in range(2):
        p = seg.endpoints[end]
        assert equilibrium_gap([c1, c2], p) <= 1e-7
    reg = two_contact_region([c1, c2])
    assert reg.method == "exact-planar"


def test_two_contact_flat_is_full_edge():
    seg = two_contact_segment(*_flat(0.3)[:2])
    assert seg is not None
    np.testing.assert_allclose(seg.endpoints, [[0, 0], [0.5, 0.05]], atol=1e-12)


# ---------------------------------------------------------------- critical curves (section 6)


def test_critical_curve_images_are_equilibria_and_inside_the_region():
    from stability import critical_curves
    from stability.geometry import signed_distance

    d = json.loads((STANCES / "iii_uneven_mu0.6.json").read_text())
    cs = [Contact(c["position"], c["normal"], c["mu"]) for c in d["contacts"]]
    cc = critical_curves(cs, resolution=61)
    kinds = {p.kind for p in cc.pieces}
    assert {"3A", "1"} <= kinds
    region = critical_region(cs, 1e-5)
    for p in cc.pieces:
        # inside the true region: at most `tolerance` outside the inner polygon
        assert np.min(signed_distance(region.vertices, p.x)) >= -region.tolerance - 1e-9
        for x in p.x[:: max(1, len(p.x) // 2)][:2]:
            assert equilibrium_gap(cs, x) <= 1e-7
