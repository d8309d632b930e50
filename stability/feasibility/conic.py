"""Fast repeated CoM feasibility tests for ``is_feasible``: one clarabel problem per stance,
kept in a small cache, with only the CoM-dependent right-hand side updated per query, and
certificates learnt from every solve (``certificates.py``) that answer later queries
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
from stability.feasibility.certificates import StanceCertificates
from stability.feasibility.max_margin import max_margin_problem
from stability.feasibility.solver import solved
from stability.force_limits import has_limits, limits_key
from stability.ranges import Normalisation, in_range

FEASIBILITY_SLACK = 1e-6  #: weight-scaled margin below which a CoM is called infeasible
_CACHE_SIZE = 32
_cache: OrderedDict[tuple[Any, ...], _Entry] = OrderedDict()
#: id-tuple of the Contact objects -> (the objects, value key): skips hashing arrays per query
_by_id: dict[tuple[Any, ...], tuple[tuple[Contact, ...], tuple[Any, ...]]] = {}


class _Entry:
    """A cached stance problem: clarabel solver, right-hand side, wrench matrix, certificates."""

    __slots__ = (
        "G",
        "b",
        "centre",
        "certs",
        "contacts",
        "inv_scale",
        "limited",
        "pending",
        "rows",
        "solver",
    )

    def __init__(
        self,
        solver: Any,
        b: FloatArray,
        G: FloatArray,
        contacts: list[Contact],
        norm: Normalisation,
    ) -> None:
        self.solver = solver
        self.b = b
        self.G = G
        self.contacts = contacts  # normalised into the numerical range (ranges.py)
        self.centre = np.ascontiguousarray(norm.centre[:2])
        self.inv_scale = 1.0 / norm.scale
        self.certs: StanceCertificates | None = None
        self.pending: tuple[FloatArray, bool, FloatArray] | None = None  # first solve's lesson
        self.rows: FloatArray | None = None  # pyramids' face rows (k, edges, 3)
        self.limited = has_limits(contacts)  # force limits: no certificates (see ``feasible``)


def clear_cache() -> None:
    """Forget every cached stance problem and certificate (for tests and benchmarks)."""
    _cache.clear()
    _by_id.clear()


def _key(contacts: Sequence[Contact], kind: str, edges: int, tol: float) -> tuple[Any, ...]:
    return (
        kind,
        edges,
        tol,
        limits_key(contacts),
        *((c.position.tobytes(), c.normal.tobytes(), c.mu) for c in contacts),
    )


def _build(contacts: Sequence[Contact], kind: str, edges: int, tol: float) -> _Entry:
    # The problem is posed for the stance normalised into the numerical range (centroid at the
    # origin, size 1, flat ground's friction; exact, see ranges.py); forces are unchanged by it
    # and every CoM is mapped into the same frame by ``_local``.
    cs, norm = in_range(contacts)
    prob = max_margin_problem(cs, kind, edges)
    entry = _Entry(prob.solver(tol), prob.b, prob.eq, cs, norm)
    entry.rows = prob.rows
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


def _local(entry: _Entry, com_xy: FloatArray) -> FloatArray:
    """A world CoM (2,) in the entry's normalised frame."""
    return (com_xy - entry.centre) * entry.inv_scale


def _solve(entry: _Entry, com_xy: FloatArray) -> Any:
    """One solve at a CoM given in the entry's normalised frame."""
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
    entry = _entry(contacts, kind, edges, tol)
    sol = _solve(entry, _local(entry, com_xy))
    if solved(sol):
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
    com_xy = _local(entry, com_xy)
    certs = entry.certs
    if not certificates or entry.limited:
        # the certificates know the cones only, not force limits: always solve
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
                certs = entry.certs = StanceCertificates(
                    entry.contacts, kind, edges, entry.G, FEASIBILITY_SLACK, entry.rows
                )
            if entry.pending is not None:
                _learn(certs, entry.pending)
                entry.pending = None
            _learn(certs, lesson)
    return answer


def _learn(certs: StanceCertificates, lesson: tuple[FloatArray, bool, FloatArray]) -> None:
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
