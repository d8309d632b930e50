"""Stance files: ``{"contacts": [{"position": [x, y, z], "normal": [nx, ny, nz], "mu": m}, ...]}``.

Positions in metres, world frame (z up). Validated on load; errors name the bad field.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stability.contact import Contact, as_contacts, check_not_collinear


def stance_from_dict(data: Any, source: str = "stance") -> list[Contact]:
    """Contacts of a stance dict; ``ValueError`` naming the file and field on bad input."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a JSON object with a 'contacts' list")
    if "contacts" not in data:
        raise ValueError(f"{source}: missing field 'contacts'")
    raw = data["contacts"]
    if not isinstance(raw, list) or not raw:
        raise ValueError(f"{source}: field 'contacts' must be a non-empty list")
    for i, c in enumerate(raw):
        if not isinstance(c, dict):
            raise ValueError(f"{source}: contacts[{i}] must be an object")
    try:
        return as_contacts(raw)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None


def load_stance(path: str | Path) -> list[Contact]:
    """Read and validate a stance JSON file."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ValueError(f"{p}: cannot read: {exc.strerror}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: not valid JSON: {exc.msg} (line {exc.lineno})") from None
    return stance_from_dict(data, str(p))


def stance_to_dict(contacts: Sequence[Contact]) -> dict[str, Any]:
    """The stance JSON dict of a list of contacts."""
    return {"contacts": [c.to_dict() for c in contacts]}


def random_uneven_stances(n: int, seed: int = 1) -> list[list[Contact]]:
    """``n`` random uneven three-contact stances (MATH.md section 12), for fuzzing and benchmarks.

    One mu ~ U[0.2, 1] per stance; contacts at radii U[0.25, 0.5] m around the origin, azimuths
    120 deg apart +- 0.4 rad, heights U[-0.3, 0.3] m, normals tilted by up to
    ``90 deg - atan(mu) - 8 deg`` towards a random azimuth (so every cone is upward). Stances
    with collinear projections are skipped. Deterministic for a given ``seed``.
    """
    rng = np.random.default_rng(seed)
    out: list[list[Contact]] = []
    while len(out) < n:
        mu = rng.uniform(0.2, 1.0)
        limit = np.pi / 2 - np.arctan(mu) - np.radians(8)
        a0 = rng.uniform(0, 2 * np.pi)
        cs = []
        for i in range(3):
            r = rng.uniform(0.25, 0.5)
            a = a0 + 2 * np.pi * i / 3 + rng.uniform(-0.4, 0.4)
            tilt, az = rng.uniform(0, limit), rng.uniform(0, 2 * np.pi)
            nrm = [np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)]
            cs.append(Contact([r * np.cos(a), r * np.sin(a), rng.uniform(-0.3, 0.3)], nrm, mu))
        try:
            check_not_collinear(cs)
        except ValueError:
            continue
        if all(c.is_upward for c in cs):
            out.append(cs)
    return out
