"""The planner's compiled (numba) kernel modules, imported on first use.

``kernel_module(name)`` returns the module (its kernels compile on their first call and are
cached on disk by numba), or None when numba is off (``CRAWLSTANCE_NUMBA=off``) or cannot be
imported: the caller then answers by its numpy/Python path, the reference the kernels are tested
against (the same numbers).
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

_LOADED: dict[str, ModuleType | None] = {}


def kernel_module(name: str) -> Any:
    """The kernel module ``name`` (dotted, e.g. ``"robots.ik_kernels"``), or None when numba is
    off or missing. Imported once per process."""
    from stability._numba.loader import mode

    if mode() == "off":
        return None
    if name not in _LOADED:
        try:
            _LOADED[name] = importlib.import_module(name)
        except ImportError:
            _LOADED[name] = None
    return _LOADED[name]


__all__ = ["kernel_module"]
