"""Fast repeated CoM feasibility tests for ``is_feasible``: one clarabel problem per stance,
kept in a small cache, with only the CoM-dependent right-hand side updated per query, and
certificates learnt from every solve (feasibility_certificates.py) that answer later queries
without a solve.

The problem maximises the smallest cone margin ``s`` (capped at 1) subject to the six wrench
equations ``G f = (e, x x e)``: true Coulomb cones (SOC) or inscribed pyramids (LP). The CoM enters
only the torque rows of the right-hand side, so a query is ``update(b) + solve``. Feasible iff
``s >= -FEASIBILITY_SLACK``; points nearer the boundary than the solver tolerance (1e-6 of the
weight, a few 1e-7 m in CoM position) may go either way.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import numpy as np

from stability.contact import Contact, FloatArray

FEASIBILITY_SLACK = 1e-6  #: weight-scaled margin below which a CoM is called infeasible
_CACHE_SIZE = 32
_cache: OrderedDict[tuple[Any, ...], _Entry] = OrderedDict()
#: id-tuple of the Contact objects -> (the objects, value key): skips hashing arrays per query
_by_id: dict[tuple[Any, ...], tuple[tuple[Contact, ...], tuple[Any, ...]]] = {}


class _Entry:
    """A cached stance problem: clarabel solver, right-hand side, wrench matrix, certificates."""

    __slots__ = ("G", "b", "certs", "pending", "rows", "solver")

    def __init__(self, solver: Any, b: FloatArray, G: FloatArray) -> None:
        self.solver = solver
        self.b = b
        self.G = G
        self.certs: Any = None
        self.pending: tuple[FloatArray, bool, FloatArray] | None = None  # first solve's lesson
        self.rows: FloatArray | None = None  # pyramids' face rows (k, edges, 3)


def clear_cache() -> None:
    """Forget every cached stance problem and certificate (for tests and benchmarks)."""
    _cache.clear()
    _by_id.clear()


def _key(contacts: Sequence[Contact], kind: str, edges: int, tol: float) -> tuple[Any, ...]:
    return (kind, edges, tol, *((c.position.tobytes(), c.normal.tobytes(), c.mu) for c in contacts))


def _build(contacts: Sequence[Contact], kind: str, edges: int, tol: float) -> _Entry:
    import clarabel

    from stability.equilibrium import wrench_matrix
    from stability.feasibility.query import _cone_rows, _csc, _zero_csc

    p = np.array([c.position for c in contacts], dtype=float)
    k = len(p)
    nv = 3 * k + 1
    if kind == "exact":
        frames = _cone_rows(contacts)
        blocks = []
        for i, (rows, c) in enumerate(zip(frames, contacts, strict=True)):
            blk = np.zeros((3, nv))
            blk[0, 3 * i : 3 * i + 3] = -c.mu * rows[0]
            blk[0, -1] = np.sqrt(1.0 + c.mu * c.mu)
            blk[1:, 3 * i : 3 * i + 3] = -rows[1:]
            blocks.append(blk)
        cone_rows = np.vstack(blocks)
        cones_tail = [clarabel.SecondOrderConeT(3)] * k
    else:
        from stability.feasibility.lp import pyramid_rows_all

        rows = pyramid_rows_all(contacts, edges)
        cone_rows = np.zeros((k * edges, nv))
        for i in range(k):
            cone_rows[i * edges : (i + 1) * edges, 3 * i : 3 * i + 3] = rows[i]
        cone_rows[:, -1] = 1.0
        cones_tail = [clarabel.NonnegativeConeT(len(cone_rows))]
    A = np.zeros((7 + len(cone_rows), nv))
    G = wrench_matrix(p)
    A[:6, : 3 * k] = G
    A[6, -1] = 1.0  # s <= 1
    A[7:] = cone_rows
    b = np.zeros(len(A))
    b[2] = 1.0
    b[6] = 1.0
    q = np.zeros(nv)
    q[-1] = -1.0
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.presolve_enable = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = tol
    cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(1), *cones_tail]
    solver = clarabel.DefaultSolver(_zero_csc(nv), q, _csc(A), b, cones, st)
    entry = _Entry(solver, b, G)
    if kind != "exact":
        entry.rows = rows
    return entry


def _entry(contacts: Sequence[Contact], kind: str, edges: int, tol: float) -> _Entry:
    ids = (kind, edges, tol, *map(id, contacts))
    hit = _by_id.get(ids)
    if hit is not None and len(hit[0]) == len(contacts):
        key = hit[1]
        got = _cache.get(key)
        if got is not None:
            _cache.move_to_end(key)
            return got
    key = _key(contacts, kind, edges, tol)
    got = _cache.get(key)
    if got is None:
        got = _build(contacts, kind, edges, tol)
        _cache[key] = got
        if len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
    else:
        _cache.move_to_end(key)
    if len(_by_id) > 4 * _CACHE_SIZE:
        _by_id.clear()
    # Keep the Contact objects alive so that their ids stay theirs.
    _by_id[ids] = (tuple(contacts), key)
    return got


SOLVES = [0]  #: clarabel solves so far (benchmarks read it)


def _solve(entry: _Entry, com_xy: FloatArray) -> Any:
    SOLVES[0] += 1
    b = entry.b
    b[3] = com_xy[1]
    b[4] = -com_xy[0]
    entry.solver.update(b=b)
    return entry.solver.solve()


def solve_at(
    contacts: Sequence[Contact], com_xy: FloatArray, kind: str, edges: int, tol: float
) -> FloatArray | None:
    """Solution ``(f_1..f_k, s)`` of the max-margin problem at ``com_xy`` (weight-scaled forces,
    world frame), or None when clarabel reports infeasibility or fails. ``kind`` is ``"exact"``
    or ``"pyramid"``; ``tol`` the solver tolerance."""
    sol = _solve(_entry(contacts, kind, edges, tol), com_xy)
    if str(sol.status) in ("Solved", "AlmostSolved"):
        return np.asarray(sol.x, dtype=float)
    return None


def margin_at(contacts: Sequence[Contact], com_xy: FloatArray, kind: str, edges: int = 0) -> float:
    """Best smallest cone margin (weight-scaled) of an equilibrium holding the CoM at ``com_xy``;
    ``-inf`` when the solver reports infeasibility. Always solves (no certificates)."""
    x = solve_at(contacts, com_xy, kind, edges, FEASIBILITY_SLACK)
    return -np.inf if x is None else float(x[-1])


def feasible(
    contacts: Sequence[Contact],
    com_xy: FloatArray,
    kind: str,
    edges: int = 0,
    learn: bool = True,
    certificates: bool = True,
) -> bool:
    """Whether forces in the cones (``kind`` ``"exact"``) or inscribed ``edges``-pyramids
    (``"pyramid"``) hold the CoM above ``com_xy``: a cached certificate when one decides,
    else one clarabel solve (max-margin ``>= -FEASIBILITY_SLACK``) whose primal or dual
    solution is verified and kept as a new certificate (``learn``). ``certificates=False``
    (benchmarks) always solves and learns nothing: the plain clarabel path."""
    entry = _entry(contacts, kind, edges, FEASIBILITY_SLACK)
    certs = entry.certs
    if not certificates:
        learn = False
    elif certs is not None:
        got = certs.answer(com_xy)
        if got is not None:
            return got
    sol = _solve(entry, com_xy)
    status = str(sol.status)
    ok = status in ("Solved", "AlmostSolved")
    x = np.asarray(sol.x, dtype=float) if ok else None
    answer = x is not None and float(x[-1]) >= -FEASIBILITY_SLACK
    if learn and (ok or status == "PrimalInfeasible"):
        # What a solve certifies: the forces when feasible, the equality multipliers if not.
        lesson = (
            com_xy.copy(),
            answer,
            x[:-1] if answer and x is not None else np.asarray(sol.z)[:6],
        )
        if certs is None and entry.pending is None:
            # First solve at this stance: keep the lesson for later, so that a one-off query
            # does not pay for setting up the certificates.
            entry.pending = lesson
        else:
            if certs is None:
                from stability.feasibility.certificates import StanceCertificates

                certs = entry.certs = StanceCertificates(
                    contacts, kind, edges, entry.G, FEASIBILITY_SLACK, entry.rows
                )
            if entry.pending is not None:
                _learn(certs, entry.pending)
                entry.pending = None
            _learn(certs, lesson)
    return answer


def _learn(certs: Any, lesson: tuple[FloatArray, bool, FloatArray]) -> None:
    xy, answer, vec = lesson
    if answer:
        certs.learn_feasible(xy, vec)
    else:
        certs.learn_infeasible(xy, vec)


def exact_feasible(contacts: Sequence[Contact], com_xy: FloatArray) -> bool:
    """Whether forces in the true Coulomb cones hold the CoM above ``com_xy``."""
    return feasible(contacts, com_xy, "exact")


def pyramid_feasible(contacts: Sequence[Contact], com_xy: FloatArray, edges: int) -> bool:
    """Whether forces in the inscribed ``edges``-pyramids hold the CoM above ``com_xy``."""
    return feasible(contacts, com_xy, "pyramid", edges)
