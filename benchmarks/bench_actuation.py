"""Regions with per-contact force limits (``A f <= b``, newtons; docs/stability.md "Force
limits") side by side with the same stances without limits, in one run.

    .venv/bin/python benchmarks/bench_actuation.py

Three-contact stances: the public ones with three contacts and seeded random uneven stances
(``random_uneven_stances``). Each contact gets a box ``|f_x|, |f_y| <= 0.2 W``, ``f_z <= 0.55 W``
(the shape of a leg's torque polytope; binding on part of every region). Medians of CPU time
(``time.process_time``: the machine is shared, wall time is not meaningful) per region, in ms:

* exact at 1e-4 m: without limits (``auto``: the paper's method; and ``socp``), with limits
  (the conic method with the linear rows, the only exact method that takes them);
* polyhedral at 8 edges: without limits (contour tracking), with limits (HiGHS projection).
Prints markdown.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stability import GRAVITY, Contact, ForceLimits, feasible_region, load_stance  # noqa: E402
from stability.stance import random_uneven_stances  # noqa: E402

MASS = 30.0  #: kg
W = MASS * GRAVITY


def cpu_median(fn: Callable[[], Any], budget: float = 0.5, min_reps: int = 5) -> float:
    """Median CPU time (s) of ``fn()`` after one warm-up call, within about ``budget`` CPU s."""
    fn()
    times: list[float] = []
    start = time.process_time()
    while len(times) < min_reps or (time.process_time() - start < budget and len(times) < 200):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def limited(cs: list[Contact]) -> list[Contact]:
    A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    b = np.array([0.2, 0.2, 0.2, 0.2, 0.55]) * W
    lim = ForceLimits(A, b, "box")
    return [Contact(c.position, c.normal, c.mu, c.name, force_limits=lim) for c in cs]


def main() -> None:
    stances: list[tuple[str, list[Contact]]] = []
    for path in sorted((ROOT / "examples" / "stances").glob("*.json")):
        cs = load_stance(path)
        if len(cs) == 3:
            stances.append((path.stem, cs))
    stances += [(f"random {i}", cs) for i, cs in enumerate(random_uneven_stances(8, seed=7))]
    cols = ("exact auto", "exact socp", "exact +limits", "poly8", "poly8 +limits")
    print("| stance | " + " | ".join(f"{c} (ms)" for c in cols) + " | area ratio limits/none |")
    print("|---|" + "---:|" * (len(cols) + 1))
    all_t: dict[str, list[float]] = {c: [] for c in cols}
    for name, cs in stances:
        lcs = limited(cs)
        calls = {
            "exact auto": lambda cs=cs: feasible_region(cs, "exact", tolerance=1e-4),
            "exact socp": lambda cs=cs: feasible_region(
                cs, "exact", tolerance=1e-4, exact_algorithm="socp"
            ),
            "exact +limits": lambda lcs=lcs: feasible_region(
                lcs, "exact", tolerance=1e-4, mass=MASS
            ),
            "poly8": lambda cs=cs: feasible_region(cs, "polyhedral", edges=8),
            "poly8 +limits": lambda lcs=lcs: feasible_region(lcs, "polyhedral", edges=8, mass=MASS),
        }
        ts = {c: cpu_median(f) * 1e3 for c, f in calls.items()}
        for c in cols:
            all_t[c].append(ts[c])
        a0 = feasible_region(cs, "exact").area
        a1 = feasible_region(lcs, "exact", mass=MASS).area
        ratio = a1 / a0 if a0 > 0 else float("nan")
        print(f"| {name} | " + " | ".join(f"{ts[c]:.2f}" for c in cols) + f" | {ratio:.3f} |")
    print("| **median** | " + " | ".join(f"**{np.median(all_t[c]):.2f}**" for c in cols) + " | |")


if __name__ == "__main__":
    main()
