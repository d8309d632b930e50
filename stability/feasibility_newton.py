"""Exact-cone CoM feasibility test (true Coulomb cones) for ``is_feasible``."""

from __future__ import annotations

from collections.abc import Sequence

from .contact import Contact, FloatArray


def exact_feasible(contacts: Sequence[Contact], com_xy: FloatArray) -> bool:
    """Whether forces in the true cones hold the CoM above ``com_xy`` (one clarabel SOCP)."""
    from .feasibility import max_margin_equilibrium

    got = max_margin_equilibrium(contacts, com_xy, correct=False)
    return got is not None and got[1] >= -1e-9
