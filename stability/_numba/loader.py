"""Which implementation answers a call: the compiled kernels, or the numpy reference paths.

No command waits on compilation. The environment variable ``CRAWLSTANCE_NUMBA`` chooses:

* ``background`` (default): the compiled kernels answer when numba's cache holds them for the
  current sources (``cache.is_warm``); otherwise the numpy reference answers (same certified
  results, slower) while ``python -m stability._numba.warm`` compiles every kernel in a detached
  background process for later calls (one at a time, see ``start_warming``).
* ``sync``: the compiled kernels always answer, compiling in this process when needed (the test
  suite and benchmarks use it, so that they test and time the compiled kernels).
* ``off`` (or ``CRAWLSTANCE_NO_NUMBA=1``): numpy only; numba is never imported.

numba is imported on the first call only, so ``import stability`` stays about as fast as numpy.
Without numba every loader returns None.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from types import ModuleType

from stability._numba import cache
from stability.errors import InputError

#: The environment variable and its values.
ENV = "CRAWLSTANCE_NUMBA"
MODES = ("off", "background", "sync")
#: Printed (stderr) when a call starts the background compilation (at most once per process).
WARMING_NOTICE = (
    "crawlstance: compiling the fast kernels in the background (numba, about a minute, once per "
    "install); until then the numpy paths answer (same results, slower)"
)
#: A warm-up lock older than this (seconds) is considered abandoned.
LOCK_STALE_SECONDS = 900.0
#: Seconds between two checks of a cold cache in one process.
RECHECK_SECONDS = 1.0

_ready: dict[str, ModuleType] = {}
_broken: set[str] = set()
_next_check: dict[str, float] = {}
_spawned: list[bool] = []


def mode() -> str:
    """The current mode (``CRAWLSTANCE_NUMBA``, read at every call; ``CRAWLSTANCE_NO_NUMBA=1``
    means ``off``). ``InputError`` for an unknown value."""
    if os.environ.get("CRAWLSTANCE_NO_NUMBA", "") not in ("", "0"):
        return "off"
    value = os.environ.get(ENV, "").strip().lower() or "background"
    if value not in MODES:
        raise InputError(f"{ENV} must be one of {', '.join(MODES)}, got {value!r}")
    return value


def polyhedral_kernels() -> ModuleType | None:
    """The compiled polyhedral kernels (``polyhedral.py``), or None (use the numpy path)."""
    return _load("polyhedral")


def critical_pipeline() -> ModuleType | None:
    """The compiled exact-method pipeline (``critical_pipeline.py``), or None (use the numpy
    reference of ``stability.critical``)."""
    return _load("critical_pipeline")


def socp_kernels() -> ModuleType | None:
    """The compiled dual-barrier kernel of the conic method (``socp_kernels.py``), or None (use
    the clarabel oracle of ``stability.socp``)."""
    return _load("socp_kernels")


def _import(name: str) -> ModuleType:
    if name == "polyhedral":
        from stability._numba import polyhedral

        return polyhedral
    if name == "socp_kernels":
        from stability._numba import socp_kernels

        return socp_kernels
    from stability._numba import critical_pipeline as pipeline

    return pipeline


def _load(name: str) -> ModuleType | None:
    how = mode()
    if how == "off" or name in _broken:
        return None
    mod = _ready.get(name)
    if mod is not None:
        return mod
    if how == "background" and time.monotonic() < _next_check.get(name, 0.0):
        return None
    try:
        mod = _import(name)
    except Exception:  # numba missing or broken: the numpy paths stay correct
        _broken.add(name)
        return None
    if how == "sync" or cache.is_warm(mod):
        _ready[name] = mod
        return mod
    _next_check[name] = time.monotonic() + RECHECK_SECONDS
    if not _spawned:  # at most one background compilation per process
        _spawned.append(start_warming(mod))
        if _spawned[0]:
            print(WARMING_NOTICE, file=sys.stderr, flush=True)
    return None


def start_warming(kmod: ModuleType) -> bool:
    """Start ``python -m stability._numba.warm`` detached (its own session, no terminal), unless
    one is already running for this cache (a lock file next to the cache files, holding its
    process id; the warm process removes it). Returns whether it was started."""
    import subprocess

    folder = cache.cache_folder(kmod)
    if folder is None:
        return False
    lock = folder / "crawlstance-warm.lock"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if lock.exists() and time.time() - lock.stat().st_mtime < LOCK_STALE_SECONDS:
            return False
        lock.unlink(missing_ok=True)
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except OSError:
        return False
    os.close(fd)
    root = str(Path(__file__).resolve().parents[2])  # the folder holding ``stability``
    env = {k: v for k, v in os.environ.items() if k != "CRAWLSTANCE_NO_NUMBA"}
    env[ENV] = "sync"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "stability._numba.warm", "--quiet", "--lock", str(lock)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            close_fds=True,
            env=env,
            cwd=root,
        )
    except OSError:
        lock.unlink(missing_ok=True)
        return False
    try:
        lock.write_text(f"{proc.pid}\n")  # (who is compiling: for tests and curious users)
    except OSError:
        pass
    return True


cache.register_loader("polyhedral", polyhedral_kernels)

__all__ = [
    "ENV",
    "MODES",
    "WARMING_NOTICE",
    "critical_pipeline",
    "mode",
    "polyhedral_kernels",
    "socp_kernels",
    "start_warming",
]
