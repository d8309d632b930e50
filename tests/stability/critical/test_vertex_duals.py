"""The compiled ``a_i = 0`` duals (``_numba.critical_kernels.vertex_y4``: 24 bisections and a
polish) against the numpy reference's plain bisection (``critical.dual.vertex_duals_all``) run
to 80 steps: every dual point is a valid upper bound on ``h(d)`` (weak duality), so the
compiled one must be at least as tight, up to rounding."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from test_critical import uneven_stances

from stability.critical.constants import VERTEX_BISECTIONS
from stability.critical.dual import dual_data, dual_span, dual_values, vertex_duals_all
from stability.critical.parametrization import Stance3

pytest.importorskip("numba")


@settings(max_examples=20, deadline=None)
@given(uneven_stances())
def test_compiled_vertex_duals_as_tight_as_a_long_bisection(contacts):
    from stability._numba import critical_kernels, critical_setup
    from stability.contact import contact_arrays

    p, n, mu = contact_arrays(contacts)
    M, c, Jp, _B, _S, _T, scale = critical_setup.setup(p, n, mu)
    xt, z = p[:, :2].copy(), p[:, 2].copy()
    D = dual_data(Stance3.from_contacts(contacts))
    span = dual_span(D)
    th = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    d = np.stack((np.cos(th), np.sin(th)), axis=1)
    ref = np.max(dual_values(D, d[:, None, :], vertex_duals_all(D, d, iters=80)), axis=-1)
    for k in range(len(th)):
        for i in range(3):
            y4 = critical_kernels.vertex_y4(M, c, Jp, xt, z, span, d[k, 0], d[k, 1], i,
                                            VERTEX_BISECTIONS)  # fmt: skip
            y = np.array([-y4 * Jp[i, 0] - z[i] * d[k, 0], -y4 * Jp[i, 1] - z[i] * d[k, 1], y4])
            got = float(np.max(dual_values(D, d[k], y)))
            assert got <= ref[k, i] + 1e-12 * (1.0 + scale + abs(ref[k, i])), (k, i, got, ref[k, i])
