"""Stance files: ``{"contacts": [{"position": [x, y, z], "normal": [nx, ny, nz], "mu": m}, ...]}``.

Positions in metres, world frame (z up). Validated on load; errors name the bad field.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .contact import Contact, as_contacts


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
