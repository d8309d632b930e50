"""Lazy access to the compiled kernels (``_kernels.py``, numba).

numba is imported on the first call only, so ``import stability`` stays about as fast as
numpy. Without numba (or with ``CRAWLSTANCE_NO_NUMBA=1`` in the environment) ``kernels()``
returns None and the callers use their numpy paths, which give the same results.
"""

from __future__ import annotations

import os
from types import ModuleType

_state: dict[str, ModuleType | None] = {}


def kernels() -> ModuleType | None:
    """The ``_kernels`` module, or None when numba is unavailable or disabled."""
    try:
        return _state["mod"]
    except KeyError:
        pass
    mod: ModuleType | None = None
    if os.environ.get("CRAWLSTANCE_NO_NUMBA", "") in ("", "0"):
        try:
            from . import _kernels

            mod = _kernels
        except Exception:  # numba missing or broken: the numpy paths stay correct
            mod = None
    _state["mod"] = mod
    return mod
