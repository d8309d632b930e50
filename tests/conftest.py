"""Shared fixtures: the public stances shipped in examples/stances/."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

# The tests exercise the compiled kernels: compile them in the test process when the cache is
# cold instead of answering with the numpy reference while a background process compiles.
os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")

ROOT = Path(__file__).resolve().parents[1]
STANCE_DIR = ROOT / "examples" / "stances"


def stance_files() -> list[Path]:
    return sorted(STANCE_DIR.glob("*.json"))


@pytest.fixture(params=stance_files(), ids=lambda p: p.stem)
def public_stance(request: pytest.FixtureRequest) -> dict:
    """A public stance dict with its ``contacts`` and ``reference.exact_area_m2``."""
    return json.loads(request.param.read_text())
