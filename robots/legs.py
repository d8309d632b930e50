"""The canonical leg names, in the order every module of crawlstance uses: left front, right
front, left hind, right hind."""

from __future__ import annotations

__all__ = ["LEGS"]

LEGS: tuple[str, ...] = ("LF", "RF", "LH", "RH")
