"""The examples folder must not shadow an import package when a script in it runs."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_no_example_folder_is_named_like_a_package() -> None:
    packages = {"stability", "robots", "planner"}
    clashes = [p.name for p in (ROOT / "examples").iterdir() if p.is_dir() and p.name in packages]
    assert not clashes, f"examples/{clashes[0]} shadows the {clashes[0]} package for the scripts"
