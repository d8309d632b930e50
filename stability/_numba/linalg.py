"""Small dense linear algebra for the compiled (numba) kernels: one Gaussian elimination with
partial pivoting, shared by the polyhedral kernels (``polyhedral.py``) and the exact method's
kernels (``critical_kernels.py``). No LAPACK call: the systems are 3x3 to 7x7 and called millions
of times.
"""

from __future__ import annotations

import math
import sys

from numba import njit


@njit(cache=True)
def small_solve(Bm, X):
    """``X <- Bm^-1 X`` in place (Gaussian elimination with partial pivoting; ``Bm`` is
    overwritten). Returns the determinant of ``Bm``: 0.0 (falsy) when a pivot is zero or not
    finite, ``X`` then undefined."""
    n = Bm.shape[0]
    k2 = X.shape[1]
    det = 1.0
    for k in range(n):
        p = k
        big = abs(Bm[k, k])
        for i in range(k + 1, n):
            if abs(Bm[i, k]) > big:
                big = abs(Bm[i, k])
                p = i
        if not (big > 0.0) or not math.isfinite(big):
            return 0.0
        if p != k:
            det = -det
            for j in range(n):
                Bm[k, j], Bm[p, j] = Bm[p, j], Bm[k, j]
            for j in range(k2):
                X[k, j], X[p, j] = X[p, j], X[k, j]
        det *= Bm[k, k]
        for i in range(k + 1, n):
            f = Bm[i, k] / Bm[k, k]
            if f != 0.0:
                for j in range(k, n):
                    Bm[i, j] -= f * Bm[k, j]
                for j in range(k2):
                    X[i, j] -= f * X[k, j]
    for k in range(n - 1, -1, -1):
        for j in range(k2):
            s = X[k, j]
            for i in range(k + 1, n):
                s -= Bm[k, i] * X[i, j]
            X[k, j] = s / Bm[k, k]
    return det


@njit(cache=True, error_model="numpy")
def solve3(Bm, x):
    """``small_solve`` for a 3x3 system and one right-hand side ``x`` (3,): the same operations
    in the same order (bitwise the same answer), its sizes known to the compiler (twice as fast
    in the seeds' loop)."""
    det = 1.0
    for k in range(3):
        p = k
        big = abs(Bm[k, k])
        for i in range(k + 1, 3):
            if abs(Bm[i, k]) > big:
                big = abs(Bm[i, k])
                p = i
        if not (big > 0.0) or not math.isfinite(big):
            return 0.0
        if p != k:
            det = -det
            for j in range(3):
                Bm[k, j], Bm[p, j] = Bm[p, j], Bm[k, j]
            x[k], x[p] = x[p], x[k]
        det *= Bm[k, k]
        for i in range(k + 1, 3):
            f = Bm[i, k] / Bm[k, k]
            if f != 0.0:
                for j in range(k, 3):
                    Bm[i, j] -= f * Bm[k, j]
                x[i] -= f * x[k]
    for k in range(2, -1, -1):
        s = x[k]
        for i in range(k + 1, 3):
            s -= Bm[k, i] * x[i]
        x[k] = s / Bm[k, k]
    return det


@njit(cache=True, error_model="numpy")
def solve7(Bm, x):
    """``small_solve`` for a 7x7 system and one right-hand side ``x`` (7,) (the Newton step of
    the exact method): the same operations in the same order, bitwise the same answer, about a
    third faster than the general loop."""
    det = 1.0
    for k in range(7):
        p = k
        big = abs(Bm[k, k])
        for i in range(k + 1, 7):
            if abs(Bm[i, k]) > big:
                big = abs(Bm[i, k])
                p = i
        if not (big > 0.0) or not math.isfinite(big):
            return 0.0
        if p != k:
            det = -det
            for j in range(7):
                Bm[k, j], Bm[p, j] = Bm[p, j], Bm[k, j]
            x[k], x[p] = x[p], x[k]
        det *= Bm[k, k]
        for i in range(k + 1, 7):
            f = Bm[i, k] / Bm[k, k]
            if f != 0.0:
                for j in range(k, 7):
                    Bm[i, j] -= f * Bm[k, j]
                x[i] -= f * x[k]
    for k in range(6, -1, -1):
        s = x[k]
        for i in range(k + 1, 7):
            s -= Bm[k, i] * x[i]
        x[k] = s / Bm[k, k]
    return det


# Every kernel module imports this one first: before any kernel runs, drop cached kernels built
# from other sources (numba checks a cached function against its own file only; see
# cache.sync_cache).
from stability._numba.cache import sync_cache  # noqa: E402

sync_cache(sys.modules[__name__])
