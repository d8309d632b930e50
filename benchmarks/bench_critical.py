"""The paper's exact method (stability.critical, "exact-critical") against crawlstance's conic exact
method (stability.socp, "exact-socp"), same tolerance, same run: medians per stance.

    .venv/bin/python benchmarks/bench_critical.py [--tolerance 1e-5] [--random 10] [--sweep]

Stances: the public 3-contact stances of examples/stances/ plus seeded random uneven stances
(mu ~ U[0.2, 1], heights in +-0.3 m, normal tilts up to 90 deg - atan(mu) - 8 deg, as in
docs/math.md §12). For each: median wall time of a full region at the tolerance, the certified
tolerance reached, the vertex count and the Hausdorff distance between the two regions. Prints a
markdown table. ``--sweep`` adds the fallback sweep: 60 more random stances (seeds 2, 3, 4), each
region once against a 1e-6 m conic reference: how many the conic method had to answer, why
(empty, degenerate, not certified), the median and worst wall time, and the worst Hausdorff
distance beyond the two stated tolerances.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# Time the compiled kernels (compiled here if the cache is cold), not the numpy fallback.
os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import median_seconds  # noqa: E402

from stability import Contact, load_stance  # noqa: E402
from stability.critical import critical_region, supports  # noqa: E402
from stability.geometry import hausdorff  # noqa: E402
from stability.socp import socp_region  # noqa: E402
from stability.stance import random_uneven_stances  # noqa: E402


def random_stances(n: int, seed: int = 1) -> list[tuple[str, list[Contact]]]:
    """``stability.stance.random_uneven_stances`` with names for the table."""
    return [
        (f"R{k} (mu {cs[0].mu:.2f})", cs) for k, cs in enumerate(random_uneven_stances(n, seed))
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tolerance", type=float, default=1e-5)
    ap.add_argument("--random", type=int, default=10)
    ap.add_argument("--sweep", action="store_true", help="also run the 60-stance fallback sweep")
    args = ap.parse_args()
    tol = args.tolerance
    stances = []
    for f in sorted((ROOT / "examples" / "stances").glob("*.json")):
        cs = load_stance(f)
        if len(cs) == 3 and supports(cs):
            stances.append((f.stem, cs))
    stances += random_stances(args.random)

    print(f"### Exact 3-contact regions at tolerance {tol:g} m (medians, one process)\n")
    print(
        "| stance | exact-critical ms | vertices | certified tol (m) | exact-socp ms "
        "| socp tol (m) | speed-up | Hausdorff(crit, socp) (m) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    tc_all, ts_all, sp_all = [], [], []
    for name, cs in stances:
        rc = critical_region(cs, tol)
        rs = socp_region(cs, tol)
        tc = median_seconds(lambda cs=cs: critical_region(cs, tol), budget=0.6, min_reps=3)
        ts = median_seconds(lambda cs=cs: socp_region(cs, tol), budget=0.6, min_reps=3)
        tc_all.append(tc)
        ts_all.append(ts)
        sp_all.append(ts / tc)
        h = hausdorff(rc.vertices, rs.vertices)
        print(
            f"| {name} | {tc * 1e3:.1f} ({rc.method}) | {len(rc.vertices)} | {rc.tolerance:.1e} "
            f"| {ts * 1e3:.1f} | {rs.tolerance:.1e} | {ts / tc:.1f}x | {h:.1e} |"
        )
    print(
        f"| **median** | **{np.median(tc_all) * 1e3:.1f}** | | | **{np.median(ts_all) * 1e3:.1f}** "
        f"| | **{np.median(sp_all):.1f}x** | |"
    )
    print(
        "\nTarget (issue 3): <= 2 ms per region and >= 10x faster than exact-socp. "
        f"Machine: {json.dumps({'cpus': os.cpu_count()})}, load "
        f"{os.getloadavg()[0]:.1f}."
    )
    if args.sweep:
        sweep(tol)


def sweep(tol: float) -> None:
    """Fallbacks and wall times over 60 random stances (each region once, after a warm-up)."""
    from stability.geometry import polygon_area

    stances = [cs for seed in (2, 3, 4) for _, cs in random_stances(20, seed=seed)]
    critical_region(stances[0], tol)
    socp_region(stances[0], 1e-6)
    times, why, excess = [], {"empty": 0, "degenerate": 0, "not certified": 0}, 0.0
    for cs in stances:
        t0 = time.perf_counter()
        r = critical_region(cs, tol)
        times.append(time.perf_counter() - t0)
        ref = socp_region(cs, 1e-6)
        if r.method != "exact-critical":
            if ref.is_empty:
                why["empty"] += 1
            elif len(ref.vertices) < 3 or polygon_area(ref.vertices) <= 1e-6:
                why["degenerate"] += 1
            else:
                why["not certified"] += 1
        if not r.is_empty and not ref.is_empty:
            h = hausdorff(r.vertices, ref.vertices)
            excess = max(excess, h - r.tolerance - ref.tolerance)
    n_fb = sum(why.values())
    print(
        f"\n### Fallback sweep: {len(stances)} random stances at {tol:g} m\n\n"
        f"exact-critical median {np.median(times) * 1e3:.2f} ms, worst {max(times) * 1e3:.1f} ms; "
        f"{n_fb} answered by the conic method ({why['empty']} empty, {why['degenerate']} "
        f"degenerate, {why['not certified']} not certified); worst Hausdorff distance beyond "
        f"the two stated tolerances: {max(excess, 0.0):.1e} m."
    )


if __name__ == "__main__":
    main()
