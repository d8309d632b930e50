"""Stance files: ``{"contacts": [{"position": [x, y, z], "normal": [nx, ny, nz], "mu": m}, ...]}``.

A contact may also carry ``"force_limits": {"A": [[ax, ay, az], ...], "b": [...]}`` (``A f <=
b``, world frame, newtons; ``stability.force_limits``) and ``"name"``.

Positions in metres, world frame (z up). Read strictly (``stability.io``) and validated on load;
errors name the file and field.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stability.contact import Contact, check_not_collinear, validated_contacts
from stability.errors import InputError
from stability.force_limits import ForceLimits
from stability.io import read_json, real, real_array


def stance_from_dict(data: Any, source: str = "stance") -> list[Contact]:
    """Contacts of a stance dict (as parsed from JSON); ``InputError`` naming the file and the
    field on bad input. Numbers must be JSON numbers: strings (``"0.2"``), booleans and
    ``null`` are refused, never converted."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a JSON object with a 'contacts' list")
    if "contacts" not in data:
        raise InputError(f"{source}: missing field 'contacts'")
    raw = data["contacts"]
    if not isinstance(raw, list) or not raw:
        raise InputError(f"{source}: field 'contacts' must be a non-empty list")
    out: list[Contact] = []
    for i, c in enumerate(raw):
        where = f"{source}: contacts[{i}]"
        if not isinstance(c, dict):
            raise InputError(f"{where}: expected an object")
        missing = [k for k in ("position", "normal", "mu") if k not in c]
        if missing:
            raise InputError(f"{where}: missing field(s) {', '.join(missing)}")
        name = c.get("name", "")
        if not isinstance(name, str):
            raise InputError(f"{where}.name: expected a string, got {name!r}")
        position = real_array(c["position"], f"{where}.position", (3,))
        normal = real_array(c["normal"], f"{where}.normal", (3,))
        mu = real(c["mu"], f"{where}.mu", positive=True)
        limits = None
        if "force_limits" in c:
            limits = ForceLimits.from_dict(c["force_limits"], f"{where}.force_limits")
        try:
            out.append(Contact(position, normal, mu, name, force_limits=limits))
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
    return validated_contacts(out, f"{source}: contacts")


def load_stance(path: str | Path) -> list[Contact]:
    """Read and validate a stance JSON file (strictly, through ``stability.io``)."""
    return stance_from_dict(read_json(path, "stance file"), f"stance file {Path(path)}")


def stance_to_dict(contacts: Sequence[Contact]) -> dict[str, Any]:
    """The stance JSON dict of a list of contacts."""
    return {"contacts": [c.to_dict() for c in contacts]}


def random_uneven_stances(n: int, seed: int = 1) -> list[list[Contact]]:
    """``n`` random uneven three-contact stances (docs/math.md §12), for fuzzing and benchmarks.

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
        except InputError:
            continue
        if all(c.is_upward for c in cs):
            out.append(cs)
    return out
