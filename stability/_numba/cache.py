"""numba's on-disk cache of the compiled kernels: its folder, staleness and the warm marker.

This module serves the kernel modules (``KERNEL_MODULES``) and imports none of them: they call
``sync_cache`` when imported, and ``stability._numba.loader`` (which imports them) asks
``is_warm`` before using them.

numba checks a cached function against its own source file only: a kernel that calls kernels
of another file, or compiles in a constant of ``critical/constants.py``, would keep running stale
code after only that other file changed. ``sync_cache`` (run when the first kernel module is
imported) therefore drops every cached kernel of this package when the digest of
``KERNEL_SOURCES`` differs from the one the cache was built from. ``is_warm`` tells whether
``python -m stability._numba.warm`` compiled every kernel for the current sources (its marker).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

#: The files whose contents the compiled kernels depend on (relative to the ``stability`` folder).
KERNEL_SOURCES = (
    "_numba/linalg.py",
    "_numba/polyhedral.py",
    "_numba/critical_kernels.py",
    "_numba/critical_setup.py",
    "_numba/critical_certify.py",
    "_numba/critical_pipeline.py",
    "_numba/batch.py",
    "_numba/socp_kernels.py",
    "_numba/gravito_kernels.py",
    "critical/constants.py",
)
#: The kernel modules whose cache files are dropped together.
KERNEL_MODULES = (
    "linalg",
    "polyhedral",
    "critical_kernels",
    "critical_setup",
    "critical_certify",
    "critical_pipeline",
    "batch",
    "socp_kernels",
    "gravito_kernels",
)
#: Marker of the sources the cache files were built from.
SOURCES_MARKER = "crawlstance-kernels.sha1"
#: Marker written by ``stability._numba.warm`` once every kernel is compiled for these sources.
WARM_MARKER = "crawlstance-warm.sha1"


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


def cache_folder(kmod: ModuleType) -> Path | None:
    """The folder numba caches the kernels of ``kmod`` in (numba's private cache API), or None
    when it cannot be told."""
    for value in vars(kmod).values():
        try:
            return Path(value._cache._cache_path)
        except Exception:
            continue
    return None


def sync_cache(kmod: ModuleType) -> None:
    """Drop numba's cache files of ``KERNEL_MODULES`` (and the warm marker) when the kernel
    sources changed since they were written (a marker file next to them holds the digest).
    Called by the kernel modules when imported, before any kernel runs; does nothing when the
    cache folder cannot be found or written."""
    folder = cache_folder(kmod)
    if folder is None:
        return
    digest = sources_digest()
    marker = folder / SOURCES_MARKER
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
        (folder / WARM_MARKER).unlink(missing_ok=True)
        folder.mkdir(parents=True, exist_ok=True)
        marker.write_text(digest + "\n")
    except OSError:
        return


def is_warm(kmod: ModuleType) -> bool:
    """Whether the warm marker says every kernel is compiled for the current sources and the
    cache files of ``kmod`` are there."""
    folder = cache_folder(kmod)
    if folder is None:
        return False
    try:
        if (folder / WARM_MARKER).read_text().strip() != sources_digest():
            return False
    except OSError:
        return False
    name = kmod.__name__.rsplit(".", 1)[-1]
    return any(folder.glob(f"{name}.*.nbi"))


def mark_warm(kmod: ModuleType) -> Path | None:
    """Write the warm marker next to the cache files of ``kmod``; returns the folder (None when
    it cannot be written)."""
    folder = cache_folder(kmod)
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / WARM_MARKER).write_text(sources_digest() + "\n")
    except OSError:
        return None
    return folder


# Compatibility for callers of the former ``_jit.kernels()`` (stability/polyhedral.py,
# stability/geometry.py): ``stability._numba.loader`` registers its loader here when the package
# is imported, so that this module imports no kernel module. New code calls
# ``stability._numba.loader.polyhedral_kernels()``.
_LOADERS: dict[str, Callable[[], ModuleType | None]] = {}


def register_loader(name: str, load: Callable[[], ModuleType | None]) -> None:
    """Register the function that returns the kernel module ``name`` (or None)."""
    _LOADERS[name] = load


def kernels() -> ModuleType | None:
    """The polyhedral kernels, or None (numba missing or disabled, or not compiled yet: see
    ``stability._numba.loader``); the callers then use their numpy paths."""
    load = _LOADERS.get("polyhedral")
    return load() if load is not None else None


__all__ = [
    "KERNEL_MODULES",
    "KERNEL_SOURCES",
    "SOURCES_MARKER",
    "WARM_MARKER",
    "cache_folder",
    "is_warm",
    "kernels",
    "mark_warm",
    "register_loader",
    "sources_digest",
    "sync_cache",
]
