"""Direct CoM feasibility test ``is_feasible``: per-query medians with the certified warm-start
caches (stability/feasibility_certificates.py) and the plain clarabel path in the same run.

    .venv/bin/python benchmarks/bench_feasibility.py

Per public stance and method (exact cones; inscribed pyramids, 8 edges):
  * stream: 2000 random CoMs in the region's bounding box padded by 30 % (about half feasible),
    one warm cache from the first query on; median and mean per query, share solved by clarabel;
  * repeat: the same CoM (the inscribed-circle centre) over and over;
  * first: the first query at a new stance (cache cleared before each timed call);
  * clarabel only: the same stream with the certificates off (one clarabel solve per query,
    the problem cached per stance: the previous implementation).
Prints markdown.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

# Time the compiled paths: wait for the kernels to compile rather than timing the numpy
# fallbacks that answer meanwhile (the first run after an install or a kernel change).
os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import median_seconds  # noqa: E402

from stability import feasible_region, is_feasible, load_stance  # noqa: E402
from stability.feasibility import conic as fc  # noqa: E402
from stability.feasibility.inputs import validated_query  # noqa: E402

N_STREAM = 2000


def stream_times(cs, pts, method, certificates=True):  # type: ignore[no-untyped-def]
    kind = "exact" if method == "exact" else "pyramid"
    fc.clear_cache()
    is_feasible(cs, pts[0], method=method)  # build the stance problem
    fc.clear_cache()
    out = np.empty(len(pts))
    s0 = fc.SOLVES[0]
    for i, p in enumerate(pts):
        t0 = time.perf_counter()
        if certificates:
            is_feasible(cs, p, method=method)
        else:  # the public validation, then the plain clarabel path
            c, xy, _ = validated_query(cs, p, method, 8)
            fc.feasible(c, xy, kind, 8, certificates=False)
        out[i] = time.perf_counter() - t0
    return out, fc.SOLVES[0] - s0


def first_query(cs, p, method, reps=30):  # type: ignore[no-untyped-def]
    ts = []
    for _ in range(reps):
        fc.clear_cache()
        t0 = time.perf_counter()
        is_feasible(cs, p, method=method)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []
    for path in sorted((ROOT / "examples" / "stances").glob("*.json")):
        cs = load_stance(path)
        for method in ("exact", "polyhedral"):
            reg = feasible_region(cs, method=method, edges=8)
            v = reg.vertices
            lo, hi = v.min(axis=0), v.max(axis=0)
            pts = rng.uniform(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo), size=(N_STREAM, 2))
            c, _ = reg.inscribed_circle()
            warm, solves = stream_times(cs, pts, method)
            cold, _ = stream_times(cs, pts, method, certificates=False)
            fc.clear_cache()
            rep = median_seconds(lambda cs=cs, c=c, m=method: is_feasible(cs, c, method=m), 0.3)
            first = first_query(cs, c, method)
            rows.append((path.stem, len(cs), method, np.median(warm), np.mean(warm),
                         solves / N_STREAM, rep, first, np.median(cold)))  # fmt: skip
    print("## `is_feasible`: certified warm-start caches vs. plain clarabel (us per query)\n")
    print("| stance | k | method | stream median | stream mean | solved share | repeat median "
          "| first query | clarabel only median | speed-up (median) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, k, m, wm, wa, sh, rp, fq, cm in rows:
        print(f"| {n} | {k} | {m} | {wm * 1e6:.1f} | {wa * 1e6:.1f} | {sh:.1%} | {rp * 1e6:.1f} "
              f"| {fq * 1e6:.0f} | {cm * 1e6:.1f} | {cm / wm:.1f} |")  # fmt: skip
    for method in ("exact", "polyhedral"):
        sel = [r for r in rows if r[2] == method and r[1] == 3]
        print(f"\n{method}, 3 contacts, medians over the stances: stream "
              f"{np.median([r[3] for r in sel]) * 1e6:.1f} us, repeat "
              f"{np.median([r[6] for r in sel]) * 1e6:.1f} us, first query "
              f"{np.median([r[7] for r in sel]) * 1e6:.0f} us, clarabel only "
              f"{np.median([r[8] for r in sel]) * 1e6:.1f} us")  # fmt: skip


if __name__ == "__main__":
    main()
