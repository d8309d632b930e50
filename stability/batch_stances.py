"""The stances of ``stability.feasible_regions``, read and validated once: N stances of one
contact count as arrays (positions and normals (N, k, 3), metres, world frame z up; mu (N, k)),
with each stance's ``Contact`` list for the one-by-one path (built on demand).

``stance_arrays`` takes what ``feasible_regions`` takes (a list of contact lists, or arrays
``(positions, normals, mu)`` as a tuple or a dict) and raises ``InputError`` naming the field
and the stance index for anything it cannot read.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stability.cones import FloatArray
from stability.contact import MAX_CONTACTS, Contact, as_contacts
from stability.errors import InputError, OutOfRangeError


@dataclass
class BatchStances:
    """The validated stances of ``feasible_regions``: raw arrays (as given), unit normals, and
    each stance's contacts for the one-by-one path (built on demand from the arrays)."""

    positions: FloatArray  # (N, k, 3)
    normals: FloatArray  # (N, k, 3), as given
    unit: FloatArray  # (N, k, 3), normalised as ``Contact`` does
    mu: FloatArray  # (N, k)
    lists: list[list[Contact]] | None
    limited: NDArray[np.bool_] | None = None  # (N,) a contact carries force limits

    def contacts(self, i: int) -> list[Contact]:
        if self.lists is not None:
            return self.lists[i]
        p, n, mu = self.positions[i], self.normals[i], self.mu[i]
        return [Contact(p[j], n[j], float(mu[j])) for j in range(p.shape[0])]


def _float_array(value: Any, field: str) -> FloatArray:
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
        raise InputError(f"{field}: expected real numbers, got an array of dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def _first_bad(mask: Any, field: str, what: str) -> None:
    """``InputError`` naming the first (stance, contact) where ``mask`` is true."""
    if np.any(mask):
        idx = np.argwhere(mask)[0]
        where = f"stance {idx[0]}, contact {idx[1]}" if len(idx) > 1 else f"stance {idx[0]}"
        raise InputError(f"{field}: {where}: {what}")


def _from_arrays(positions: Any, normals: Any, mu: Any) -> BatchStances:
    p = _float_array(positions, "positions")
    if p.ndim != 3 or p.shape[2] != 3:
        raise InputError(f"positions: expected shape (N, k, 3), got {p.shape}")
    n_st, k = p.shape[0], p.shape[1]
    n = _float_array(normals, "normals")
    if n.shape != p.shape:
        raise InputError(f"normals: expected shape {p.shape} (as positions), got {n.shape}")
    m = _float_array(mu, "mu")
    if m.ndim == 1 and m.shape[0] == n_st and n_st != k:
        m = m[:, None]  # one friction coefficient per stance
    try:
        m = np.ascontiguousarray(np.broadcast_to(m, (n_st, k)), dtype=np.float64)
    except ValueError:
        raise InputError(
            f"mu: shape {np.shape(mu)} does not broadcast to (N, k) = {(n_st, k)}"
        ) from None
    if not 1 <= k <= MAX_CONTACTS and n_st > 0:
        raise OutOfRangeError(f"positions: {k} contacts per stance (1 to {MAX_CONTACTS})")
    _first_bad(~np.isfinite(p).all(axis=2), "positions", "not finite (NaN or infinity)")
    _first_bad(~np.isfinite(n).all(axis=2), "normals", "not finite (NaN or infinity)")
    _first_bad(~np.isfinite(m), "mu", "not finite (NaN or infinity)")
    _first_bad(~(m > 0.0), "mu", "must be > 0")
    # |n| exactly as ``Contact`` computes it (``np.linalg.norm``: sqrt(n.dot(n))), so that the
    # unit normals, and so the regions, are the ones of the one-by-one call to the last bit
    rows = n.reshape(-1, 3)
    norm = np.sqrt(np.fromiter((r.dot(r) for r in rows), float, len(rows))).reshape(n_st, k)
    _first_bad(~(norm >= 1e-12), "normals", "must be nonzero")
    return BatchStances(p, n, n / norm[:, :, None], m, None)


def _from_lists(stances: Sequence[Any]) -> BatchStances:
    lists: list[list[Contact]] = []
    k = -1
    for i, s in enumerate(stances):
        if isinstance(s, (str, bytes)) or not isinstance(s, Sequence):
            raise InputError(f"stances[{i}]: expected a list of contacts, got {type(s).__name__}")
        if all(type(c) is Contact for c in s):
            cs = list(s)
        else:
            try:
                cs = as_contacts(s)
            except InputError as exc:
                raise InputError(f"stances[{i}]: {exc}") from None
        if k < 0:
            k = len(cs)
        if len(cs) != k or not cs:
            raise InputError(
                f"stances[{i}]: {len(cs)} contacts, but stance 0 has {k} (one contact count "
                "per call, at least one)"
            )
        if k > MAX_CONTACTS:
            raise OutOfRangeError(f"stances[{i}]: more than {MAX_CONTACTS} contacts")
        lists.append(cs)
    if not lists:
        none = np.zeros((0, 1, 3))
        return BatchStances(none, none, none, np.zeros((0, 1)), lists)
    p = np.array([[c.position for c in cs] for cs in lists], dtype=float)
    n = np.array([[c.normal for c in cs] for cs in lists], dtype=float)
    m = np.array([[c.mu for c in cs] for cs in lists], dtype=float)
    lim = [any(getattr(c, "force_limits", None) is not None for c in cs) for cs in lists]
    return BatchStances(p, n, n, m, lists, np.array(lim, dtype=bool))


def stance_arrays(stances: Any) -> BatchStances:
    """The validated stances of ``feasible_regions`` (see there for the accepted forms)."""
    if isinstance(stances, Mapping):
        missing = [f for f in ("positions", "normals", "mu") if f not in stances]
        if missing:
            raise InputError(f"stances: missing field(s) {', '.join(missing)}")
        return _from_arrays(stances["positions"], stances["normals"], stances["mu"])
    if isinstance(stances, tuple) and len(stances) == 3 and isinstance(stances[0], np.ndarray):
        return _from_arrays(*stances)
    if isinstance(stances, np.ndarray) or isinstance(stances, (str, bytes)):
        raise InputError(
            "stances: expected a list of contact lists or (positions, normals, mu) arrays, got "
            f"{type(stances).__name__}"
        )
    if not isinstance(stances, Sequence):
        stances = list(stances)
    return _from_lists(stances)


__all__ = ["BatchStances", "stance_arrays"]
