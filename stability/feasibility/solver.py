"""clarabel plumbing shared by every conic problem of ``stability``: settings and dense ->
CSC conversion. Knows no contact and no problem."""

from __future__ import annotations

from typing import Any

import numpy as np

from stability.cones import FloatArray

_SETTINGS: dict[float, Any] = {}
_EMPTY_P: dict[int, Any] = {}


def settings(tol: float = 1e-10) -> Any:
    """clarabel settings (quiet, no presolve, gap and feasibility tolerances ``tol``), one
    object per tolerance, created on first use."""
    if tol not in _SETTINGS:
        import clarabel

        st = clarabel.DefaultSettings()
        st.verbose = False
        st.presolve_enable = False
        st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = tol
        _SETTINGS[tol] = st
    return _SETTINGS[tol]


def zero_csc(n: int) -> Any:
    """An n x n all-zero CSC matrix (the quadratic term of an LP/SOCP), cached."""
    if n not in _EMPTY_P:
        import scipy.sparse as sp

        _EMPTY_P[n] = sp.csc_matrix((n, n))
    return _EMPTY_P[n]


def csc(A: FloatArray) -> Any:
    """Dense -> CSC without scipy's generic conversion overhead."""
    import scipy.sparse as sp

    cols, rows = np.nonzero(A.T)
    indptr = np.zeros(A.shape[1] + 1, dtype=np.int64)
    np.cumsum(np.bincount(cols, minlength=A.shape[1]), out=indptr[1:])
    return sp.csc_matrix((A.T[cols, rows], rows, indptr), shape=A.shape)


def solved(solution: Any) -> bool:
    """Whether clarabel reports a (nearly) optimal solution."""
    return str(solution.status) in ("Solved", "AlmostSolved")


__all__ = ["csc", "settings", "solved", "zero_csc"]
