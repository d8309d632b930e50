"""``python -m stability._numba.warm``: compile every kernel into numba's cache now.

Runs each compiled path once, synchronously, with the argument types of the library's own calls
(the exact-method pipeline on a tilted and a flat stance; the polyhedral region, the outer
approximation and the polygon tests; the conic method's kernel on regions with force limits),
then writes the warm marker (``cache.mark_warm``) that lets ``CRAWLSTANCE_NUMBA=background``
(the default) use the compiled kernels. Prints what it did (``--quiet``: nothing). Started
detached by ``loader.start_warming`` on a cold cache; the set-up
of a checkout can run it once to leave the cache warm. Exit status 0 when every kernel compiled.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

#: A three-contact stance with tilted normals (position m, normal, mu) and a flat one (numba
#: compiles every branch of a kernel on its first call, so one call per argument type suffices).
TILTED: list[tuple[list[float], list[float], float]] = [
    ([0.0, 0.0, 0.0], [0.3, 0.1, 0.95], 0.6),
    ([0.5, 0.05, 0.12], [-0.25, 0.2, 0.95], 0.6),
    ([0.15, 0.45, -0.08], [0.05, -0.35, 0.94], 0.6),
]
FLAT: list[tuple[list[float], list[float], float]] = [
    ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5),
    ([0.5, 0.05, 0.0], [0.0, 0.0, 1.0], 0.5),
    ([0.15, 0.45, 0.0], [0.0, 0.0, 1.0], 0.5),
]


def warm_critical() -> str:
    """Compile the exact-method pipeline (``critical_pipeline.region``)."""
    from stability._numba import loader
    from stability.contact import as_contacts
    from stability.critical import critical_region

    if loader.critical_pipeline() is None:
        raise RuntimeError("the compiled exact-method pipeline is not available (numba?)")
    for cs in (TILTED, FLAT):
        critical_region(as_contacts(cs), 1e-5)
    return "exact-method pipeline (critical_pipeline.region)"


def warm_polyhedral() -> str:
    """Compile the polyhedral kernels through the public calls that use them."""
    from stability import feasible_region
    from stability._numba import loader

    if loader.polyhedral_kernels() is None:
        raise RuntimeError("the compiled polyhedral kernels are not available (numba?)")
    for cs in (TILTED, FLAT):
        for method in ("polyhedral", "outer"):
            r = feasible_region(cs, method)
            r.margin(np.array([0.2, 0.15]))
            r.margin(np.array([[0.2, 0.15], [5.0, 5.0]]))
            r.contains(np.array([[0.2, 0.15], [5.0, 5.0]]))
    return "polyhedral kernels (contour tracking, polygon tests)"


def warm_batch() -> str:
    """Compile the batch kernels (``batch.py``) through ``feasible_regions``."""
    from stability.batch import batch_kernels, feasible_regions

    if batch_kernels() is None:
        raise RuntimeError("the compiled batch kernels are not available (numba?)")
    for method in ("exact", "polyhedral"):
        feasible_regions([TILTED, FLAT], method)
    return "batch kernels (feasible_regions)"


def warm_gravito() -> str:
    """Compile the fused gravito-inertial checks (``gravito_kernels.pyramid_margins``) through
    ``gravito_inertial_batch.pyramid_checks``, with and without the corner bound."""
    from stability.contact import as_contacts, contact_arrays
    from stability.gravito_inertial_batch import fused, pyramid_checks

    if not fused():
        raise RuntimeError("the compiled gravito-inertial checks are not available (numba?)")
    p, n, mu = contact_arrays(as_contacts(TILTED))
    acc = np.array([[0.0, 0.0, 0.0], [0.5, -0.3, 0.2], [-0.4, 0.2, -0.1]])
    coms = np.array([[0.2, 0.15, 0.4]] * 3)
    for at_least in (None, 0.01):
        pyramid_checks(p, n, mu, acc, coms, 16, 0.4, at_least)
    return "gravito-inertial checks (gravito_kernels.pyramid_margins)"


def warm_socp() -> str:
    """Compile the conic method's dual-barrier kernel (``socp_kernels.region``) through a
    region with force limits."""
    from stability import ForceLimits, feasible_region
    from stability._numba import loader
    from stability.contact import as_contacts

    if loader.socp_kernels() is None:
        raise RuntimeError("the compiled conic-method kernel is not available (numba?)")
    box = ForceLimits(np.vstack((np.eye(3), -np.eye(3))), np.full(6, 60.0))
    for cs in (TILTED, FLAT):
        lcs = [c.with_limits(box) for c in as_contacts(cs)]
        feasible_region(lcs, "exact", tolerance=1e-4, mass=10.0)
    return "conic-method kernel (socp_kernels.region)"


def main(argv: list[str] | None = None) -> int:
    """Compile every kernel; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m stability._numba.warm", description=__doc__)
    ap.add_argument("--quiet", action="store_true", help="print nothing")
    ap.add_argument("--lock", type=Path, help="lock file to remove when done (internal)")
    args = ap.parse_args(argv)
    os.environ["CRAWLSTANCE_NUMBA"] = "sync"
    os.environ.pop("CRAWLSTANCE_NO_NUMBA", None)
    say = (lambda _msg: None) if args.quiet else (lambda msg: print(msg, flush=True))
    status = 0
    try:
        for step in (warm_critical, warm_polyhedral, warm_batch, warm_gravito, warm_socp):
            t0 = time.perf_counter()
            try:
                what = step()
            except Exception as exc:  # report and go on: the numpy paths stay correct
                say(f"failed: {step.__name__}: {type(exc).__name__}: {exc}")
                status = 1
                continue
            say(f"ready: {what}, {time.perf_counter() - t0:.1f} s (compiled or loaded from cache)")
        if status == 0:
            from stability._numba import cache, critical_pipeline

            folder = cache.mark_warm(critical_pipeline)
            say(f"numba cache warm: {folder}" if folder else "numba cache folder not writable")
            status = 0 if folder else 1
    finally:
        # A failed warm-up keeps its lock: the loader then retries only once the lock is stale
        # (loader.LOCK_STALE_SECONDS), not at every call.
        if args.lock is not None and status == 0:
            args.lock.unlink(missing_ok=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
