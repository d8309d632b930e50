"""Shared fixtures: the public stances shipped in examples/stances/."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STANCE_DIR = ROOT / "examples" / "stances"


def stance_files() -> list[Path]:
    return sorted(STANCE_DIR.glob("*.json"))


@pytest.fixture(params=stance_files(), ids=lambda p: p.stem)
def public_stance(request: pytest.FixtureRequest) -> dict:
    """A public stance dict with its ``contacts`` and ``reference.exact_area_m2``."""
    return json.loads(request.param.read_text())
