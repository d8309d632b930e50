"""Lazy access to the compiled kernels (``_kernels.py``, numba), and their on-disk cache.

numba is imported on the first call only, so ``import stability`` stays about as fast as
numpy. Without numba (or with ``CRAWLSTANCE_NO_NUMBA=1`` in the environment) ``kernels()``
returns None and the callers use their numpy paths, which give the same results.

numba checks a cached function against its own source file only: a kernel that calls kernels
of another file, or compiles in a constant of ``critical.py``, would keep running stale code
after only that other file changed. Importing ``_kernels`` (which every kernel module does)
therefore drops every cached kernel of this package when any of ``KERNEL_SOURCES`` differs from
the sources the cache was built from (``sync_cache``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from types import ModuleType

_state: dict[str, ModuleType | None] = {}

#: The files whose contents the compiled kernels depend on (this package's folder).
KERNEL_SOURCES = (
    "_numba/polyhedral.py",
    "_numba/critical_kernels.py",
    "_numba/critical_setup.py",
    "_numba/critical_pipeline.py",
    "critical/region.py",
)
#: The kernel modules whose cache files are dropped together.
KERNEL_MODULES = ("polyhedral", "critical_kernels", "critical_setup", "critical_pipeline")
_MARKER = "crawlstance-kernels.sha1"


def kernels() -> ModuleType | None:
    """The ``_kernels`` module, or None when numba is unavailable or disabled."""
    try:
        return _state["mod"]
    except KeyError:
        pass
    mod: ModuleType | None = None
    if os.environ.get("CRAWLSTANCE_NO_NUMBA", "") in ("", "0"):
        try:
            from stability._numba import polyhedral as _kernels

            mod = _kernels
        except Exception:  # numba missing or broken: the numpy paths stay correct
            mod = None
    _state["mod"] = mod
    return mod


def sources_digest() -> str:
    """SHA-1 of ``KERNEL_SOURCES`` (missing files count as empty)."""
    here = Path(__file__).resolve().parent.parent
    h = hashlib.sha1()
    for name in KERNEL_SOURCES:
        try:
            h.update((here / name).read_bytes())
        except OSError:
            pass
        h.update(b"\0")
    return h.hexdigest()


def sync_cache(kmod: ModuleType) -> None:
    """Drop numba's cache files of ``KERNEL_MODULES`` when the kernel sources changed since they
    were written (a marker file next to them holds the digest). Called before any kernel runs;
    does nothing when the cache folder cannot be found or written."""
    try:
        folder = Path(kmod._pivot._cache._cache_path)  # numba's private cache API
    except Exception:
        return
    digest = sources_digest()
    marker = folder / _MARKER
    try:
        if marker.read_text().strip() == digest:
            return
    except OSError:
        pass
    try:
        for mod in KERNEL_MODULES:
            for pattern in (f"{mod}.*.nbi", f"{mod}.*.nbc"):
                for f in folder.glob(pattern):
                    f.unlink(missing_ok=True)
        folder.mkdir(parents=True, exist_ok=True)
        marker.write_text(digest + "\n")
    except OSError:
        return
