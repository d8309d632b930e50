"""The (r, zeta) parametrization against the equilibrium equations it must satisfy (docs/math.md
§12).

Each identity is checked against independent code: the 6x9 wrench matrix of
``stability.equilibrium`` (equation (14)), plain barycentric solves, and a direct cone test.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stability import Contact
from stability.critical.parametrization import (
    Stance3,
    angle_chart,
    com_of_forces,
    forces,
    in_P,
    lambdas,
    offsets,
    phi_map,
    zeta_star,
    zeta_star_u,
)
from stability.equilibrium import gravity_wrench, wrench_matrix


def _normal(tilt: float, azim: float) -> np.ndarray:
    return np.array([np.sin(tilt) * np.cos(azim), np.sin(tilt) * np.sin(azim), np.cos(tilt)])


@st.composite
def stances(draw):
    mu = draw(st.floats(0.2, 1.0))
    limit = np.pi / 2 - np.arctan(mu)
    cs = []
    a0 = draw(st.floats(0, 2 * np.pi))
    for i in range(3):
        r = draw(st.floats(0.2, 0.5))
        a = a0 + 2 * np.pi * i / 3 + draw(st.floats(-0.4, 0.4))
        z = draw(st.floats(-0.5, 0.5))
        n = _normal(draw(st.floats(0.05, 0.95)) * limit, draw(st.floats(0, 2 * np.pi)))
        cs.append(Contact([r * np.cos(a), r * np.sin(a), z], n, mu))
    return cs


def _random_r(rng, n=200):
    return rng.uniform(-1.0, 1.0, size=(n, 2))


@settings(max_examples=25, deadline=None)
@given(stances(), st.integers(0, 2**31 - 1))
def test_forces_satisfy_equilibrium_14_and_phi_is_4c(cs, seed):
    rng = np.random.default_rng(seed)
    s3 = Stance3.from_contacts(cs)
    r = _random_r(rng)
    zeta = rng.uniform(-1.0, 1.0, size=(len(r), 3))
    lam = lambdas(s3, r)
    keep = np.abs(np.sum(lam * zeta, axis=1)) > 1e-3
    r, zeta = r[keep], zeta[keep]
    f = forces(s3, r, zeta)
    x = phi_map(s3, r, zeta)
    G = wrench_matrix(s3.p)
    for fk, xk in zip(f, x, strict=True):
        w = gravity_wrench(xk)
        res = G @ fk.reshape(-1) - w
        assert np.max(np.abs(res)) <= 1e-12 * (1 + np.max(np.abs(fk)))  # (7) in (14)
        # (4a): zero horizontal force and zero vertical torque
        assert np.allclose(fk[:, :2].sum(0), 0, atol=1e-12 * (1 + np.abs(fk).max()))
    # (10) against (4c')
    np.testing.assert_allclose(x, com_of_forces(s3, f), atol=1e-12 * (1 + np.abs(x).max()))


@settings(max_examples=25, deadline=None)
@given(stances(), st.integers(0, 2**31 - 1))
def test_lambda_barycentric_identities(cs, seed):
    rng = np.random.default_rng(seed)
    s3 = Stance3.from_contacts(cs)
    r = _random_r(rng)
    lam = lambdas(s3, r)
    u = offsets(s3, r)
    np.testing.assert_allclose(np.sum(lam[..., None] * u, axis=1), 0, atol=1e-13)
    np.testing.assert_allclose(lam.sum(1), s3.area2, atol=1e-13)
    T = np.vstack((s3.xt.T, np.ones(3)))
    bary = np.linalg.solve(T, np.vstack((r.T, np.ones(len(r))))).T
    np.testing.assert_allclose(lam / s3.area2, bary, atol=1e-11)


def _cone_quadratic_residual(s3: Stance3, v: np.ndarray) -> np.ndarray:
    """(|v_t|^2 - mu^2 v_n^2) / |v|^2 per contact: 0 on the double cone's boundary."""
    vn = np.einsum("...ij,ij->...i", v, s3.n)
    vt2 = np.einsum("...ij,...ij->...i", v, v) - vn**2
    return (vt2 - s3.mu**2 * vn**2) / np.einsum("...ij,...ij->...i", v, v)


@settings(max_examples=25, deadline=None)
@given(stances(), st.integers(0, 2**31 - 1))
def test_corrected_zeta_star_is_on_cone_boundary(cs, seed):
    rng = np.random.default_rng(seed)
    s3 = Stance3.from_contacts(cs)
    r = _random_r(rng, 400)
    zs = zeta_star(s3, r)  # (N, 3, 2)
    u = offsets(s3, r)
    for root in range(2):
        z = zs[..., root]
        ok = np.isfinite(z)
        v = np.concatenate((u, z[..., None]), axis=-1)
        res = _cone_quadratic_residual(s3, v)
        assert np.all(np.abs(res[ok]) <= 1e-10)
    # Negative discriminant exactly where the vertical line misses the double cone.


def test_paper_literal_btilde_is_wrong_on_tilted_contacts():
    """(9) with I3 in place of B^-1 (the extracted text) leaves a large cone residual."""
    cs = [
        Contact([0, 0, 0], _normal(0.6, 0.3), 0.5),
        Contact([0.5, 0.05, 0.15], _normal(0.4, 2.5), 0.5),
        Contact([0.15, 0.45, 0.3], _normal(0.5, 4.0), 0.5),
    ]
    s3 = Stance3.from_contacts(cs)
    rng = np.random.default_rng(0)
    r = _random_r(rng, 300)
    u = offsets(s3, r)
    worst = 0.0
    for i in range(3):
        B = s3.B[i]
        eBe = B[2, 2]
        EB = B[:2, :]
        lit = (EB @ (np.outer([0, 0, 1], [0, 0, 1]) - eBe * np.eye(3)) @ EB.T) / eBe**2
        D = np.einsum("nk,kl,nl->n", u[:, i], lit, u[:, i])
        ok = D >= 0
        z = np.einsum("nk,k->n", u[:, i], s3.bt[i]) + np.sqrt(np.where(ok, D, 0))
        v = np.concatenate((u[:, i], z[:, None]), axis=-1)
        vn = v @ s3.n[i]
        res = (np.sum(v * v, 1) - vn**2 - s3.mu[i] ** 2 * vn**2) / np.sum(v * v, 1)
        worst = max(worst, float(np.max(np.abs(res[ok]))))
    assert worst > 1e-2


@settings(max_examples=20, deadline=None)
@given(stances(), st.floats(0.2, 5.0), st.floats(0.2, 5.0), st.integers(0, 2**31 - 1))
def test_rescaled_chart_consistency(cs, alpha, beta, seed):
    """(lambda, u) -> (alpha lambda, beta u): f and Phi unchanged (zeta* is 1-homogeneous)."""
    rng = np.random.default_rng(seed)
    s3 = Stance3.from_contacts(cs)
    r = _random_r(rng, 100)
    lam = lambdas(s3, r)
    u = offsets(s3, r)
    z = zeta_star(s3, r)[..., 0]
    zs = zeta_star_u(s3, beta * u)[..., 0]
    np.testing.assert_allclose(zs, beta * z, rtol=1e-10, atol=1e-12)
    ok = np.all(np.isfinite(z), axis=1) & (np.abs(np.sum(lam * z, 1)) > 1e-3)
    if not np.any(ok):
        return
    f = forces(s3, r[ok], z[ok])
    la, ua, za = alpha * lam[ok], beta * u[ok], zs[ok]
    sg = 1.0 / np.sum(la * za, axis=1)
    f2 = (sg[:, None] * la)[..., None] * np.concatenate((ua, za[..., None]), axis=-1)
    np.testing.assert_allclose(f2, f, atol=1e-10 * (1 + np.abs(f).max()))


@settings(max_examples=20, deadline=None)
@given(stances())
def test_angle_chart_points_are_all_on_boundary_equilibria(cs):
    s3 = Stance3.from_contacts(cs)
    g = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    A, B = np.meshgrid(g, g)
    G = wrench_matrix(s3.p)
    for k in range(3):
        cp = angle_chart(s3, A, B, k)
        assert np.all(cp.t >= 0)
        for f, x in zip(cp.forces[:50], cp.com[:50], strict=True):
            assert np.max(np.abs(G @ f.reshape(-1) - gravity_wrench(x))) <= 1e-9
            fn = np.einsum("ij,ij->i", f, s3.n)
            ft = np.linalg.norm(f - fn[:, None] * s3.n, axis=1)
            nz = np.linalg.norm(f, axis=1) > 1e-12
            assert np.all(np.abs(ft - s3.mu * fn)[nz] <= 1e-9 * np.linalg.norm(f, axis=1)[nz])
            assert np.all(fn >= -1e-12)


def test_P_contains_r_of_feasible_forces():
    """The r of any all-on-boundary equilibrium (the common point of the horizontal force lines)
    lies in P+ or P- (6)."""
    cs = [
        Contact([0, 0, 0], _normal(0.3, 0.3), 0.6),
        Contact([0.5, 0.05, 0.15], _normal(0.4, 2.5), 0.6),
        Contact([0.15, 0.45, 0.3], _normal(0.2, 4.0), 0.6),
    ]
    s3 = Stance3.from_contacts(cs)
    g = np.linspace(0, 2 * np.pi, 20, endpoint=False)
    A, B = np.meshgrid(g, g)
    cp = angle_chart(s3, A, B, 2)
    assert len(cp.com) > 10
    n_checked = 0
    for f in cp.forces:
        ft = f[:, :2]
        if np.min(np.linalg.norm(ft, axis=1)) < 1e-6:
            continue
        # r on the line x~_i + s f~_i for i = 0, 1
        M = np.column_stack((ft[0], -ft[1]))
        if abs(np.linalg.det(M)) < 1e-9:
            continue
        s = np.linalg.solve(M, s3.xt[1] - s3.xt[0])
        r = s3.xt[0] + s[0] * ft[0]
        plus, minus = in_P(s3, r[None])
        assert plus[0] or minus[0]
        n_checked += 1
    assert n_checked > 5


def test_stance3_rejects_bad_input():
    with pytest.raises(ValueError, match="exactly 3"):
        Stance3.from_contacts([Contact([0, 0, 0], [0, 0, 1], 0.5)] * 2)
    line = [Contact([x, 0, 0], [0, 0, 1], 0.5) for x in (0, 1, 2)]
    with pytest.raises(ValueError, match="collinear"):
        Stance3.from_contacts(line)
