"""Compiled (numba) kernels of ``stability.batch.feasible_regions``: many regions in one call,
spread over the cores with ``prange``.

Each kernel runs, per stance, the same compiled per-region kernel as the one-by-one call:
``polyhedral.tracked_polygon`` (contour tracking, certificate and clean-up of the pyramid
projection) or ``critical_pipeline.region`` (the whole exact three-contact region). Nothing of
the algorithms is copied here: only the loop over stances, the per-thread work arrays and the
packing of the ragged results into fixed-size slots (``cap`` vertices per stance; a region
with more is reported as ``OVERFLOW`` and recomputed one by one by the caller).

Stances are cut into blocks (``block`` stances each) and the blocks are what ``prange``
schedules: a block allocates the per-region work arrays of ``tracked_polygon`` once.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit, prange

from stability._numba.critical_pipeline import region as critical_region
from stability._numba.polyhedral import tracked_polygon

#: Status of a slot whose region has more than ``cap`` vertices (the other codes are the
#: per-region kernels' own: ``polyhedral.OK/EMPTY/FAIL/RAY``, ``critical_pipeline`` 0..4).
OVERFLOW = 9


@njit(cache=True)
def _polyhedral_block(A, C, lo, hi, cap, verts, counts, status):
    nr = A.shape[1]
    m = A.shape[2]
    kcap = 60 + 20 * m
    bases = np.empty((kcap, nr), dtype=np.int64)
    starts = np.empty(kcap + 1)
    ends = np.empty(kcap)
    info = np.empty(nr + 1, dtype=np.int64)
    out = np.empty((kcap, 2))
    for i in range(lo, hi):
        st, nv = tracked_polygon(A[i], C[i], bases, starts, ends, info, out)
        if st == 0 and nv > cap:
            st = OVERFLOW
            nv = 0
        status[i] = st
        counts[i] = nv
        for j in range(nv):
            verts[i, j, 0] = out[j, 0]
            verts[i, j, 1] = out[j, 1]


@njit(cache=True, parallel=True)
def polyhedral_regions(A, C, cap, block, verts, counts, status):
    """Pyramid projections of N stances: ``A`` (N, 4, m) and ``C`` (N, 2, m) as
    ``cones.stacked`` builds them (normalised units). Writes per stance its status
    (``polyhedral.OK`` ...; ``OVERFLOW``), its vertex count and its polygon into ``verts`` (N,
    cap, 2)."""
    n = A.shape[0]
    nblocks = (n + block - 1) // block
    for b in prange(nblocks):
        lo = b * block
        hi = min(n, lo + block)
        _polyhedral_block(A, C, lo, hi, cap, verts, counts, status)


@njit(cache=True, parallel=True)
def critical_regions(P, N, MU, tol, limits, cap, inner, ninner, outer, nouter, bound, status):
    """Exact regions of N three-contact stances: ``P``, ``N`` (N, 3, 3) positions and unit
    normals, ``MU`` (N, 3), ``tol`` (N,) (all normalised as the one-by-one call does), ``limits``
    (initial directions, max directions, max rounds). Writes per stance ``critical_pipeline``'s
    status (``CERTIFIED``: 0 a polygon, 5 empty, 6 a point or segment; ``OVERFLOW``), the inner
    polygon and the certified outer polygon into ``cap``-vertex slots, and the proven bound."""
    n = P.shape[0]
    for i in prange(n):
        st, verts, _forces, out, b, _nd = critical_region(
            P[i], N[i], MU[i], tol[i], limits[0], limits[1], limits[2]
        )
        nv = verts.shape[0]
        no = out.shape[0]
        ok = st == 0 or st == 5 or st == 6  # critical_pipeline.CERTIFIED
        if ok and (nv > cap or no > cap):
            st = OVERFLOW
            ok = False
        if not ok:
            nv = 0
            no = 0
        status[i] = st
        ninner[i] = nv
        nouter[i] = no
        bound[i] = b
        for j in range(nv):
            inner[i, j, 0] = verts[j, 0]
            inner[i, j, 1] = verts[j, 1]
        for j in range(no):
            outer[i, j, 0] = out[j, 0]
            outer[i, j, 1] = out[j, 1]


# Before any kernel of this package runs: drop cached kernels built from other sources.
from stability._numba.cache import sync_cache  # noqa: E402

sync_cache(sys.modules[__name__])
