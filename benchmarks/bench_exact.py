"""Exact (true Coulomb cone) regions, feasibility test and force witness: medians per public
stance, the two support oracles of stability/socp.py side by side in the same run.

    .venv/bin/python benchmarks/bench_exact.py

Both feed the same certified incremental projection (stability/projection.py):
  * clarabel (default): one clarabel SOCP per direction, the problem built once per stance and
    only the objective updated; its dual point is pushed into the dual cones for the bound;
  * barrier: a batched numpy log-barrier on the 4-variable dual, all directions of a refinement
    round at once.
The peers (hpp-centroidal-dynamics, pypoman, jet-leg) are in bench_stability.py. Prints markdown.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import median_seconds  # noqa: E402

import stability.socp as socp  # noqa: E402
from stability import force_witness, is_feasible, load_stance  # noqa: E402


def region(cs: list, tol: float, oracle: str):  # type: ignore[no-untyped-def]
    old = socp.ORACLE
    socp.ORACLE = oracle
    try:
        return socp.socp_region(cs, tol)
    finally:
        socp.ORACLE = old


def main() -> None:
    stances = sorted((ROOT / "examples" / "stances").glob("*.json"))
    rows = []
    for path in stances:
        cs = load_stance(path)
        ref = json.loads(path.read_text())["reference"]["exact_area_m2"]
        r4 = region(cs, 1e-4, "clarabel")
        r6 = region(cs, 1e-6, "clarabel")
        t4 = median_seconds(lambda cs=cs: region(cs, 1e-4, "clarabel"), budget=1.0)
        t6 = median_seconds(lambda cs=cs: region(cs, 1e-6, "clarabel"), budget=2.0, min_reps=3)
        tb = median_seconds(lambda cs=cs: region(cs, 1e-4, "barrier"), budget=1.0)
        c, _ = r4.inscribed_circle()
        tf = median_seconds(lambda cs=cs, c=c: is_feasible(cs, c), budget=0.5)
        tp = median_seconds(lambda cs=cs, c=c: is_feasible(cs, c, method="polyhedral"), budget=0.5)
        tw = median_seconds(lambda cs=cs, c=c: force_witness(cs, c, mass=10.0), budget=0.5)
        rows.append((path.stem, len(cs), len(r4.vertices), r4.tolerance, r4.area / ref,
                     t4, len(r6.vertices), t6, tb, tf, tp, tw))  # fmt: skip
    print("## Exact region (true cones), certified Hausdorff gap <= tolerance\n")
    print("| stance | k | vertices 1e-4 | gap 1e-4 (m) | area/ref | clarabel oracle 1e-4 (ms) "
          "| barrier oracle 1e-4 (ms) | barrier/clarabel | vertices 1e-6 "
          "| clarabel oracle 1e-6 (ms) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, k, v4, g4, ar, t4, v6, t6, tb, *_ in rows:
        print(f"| {n} | {k} | {v4} | {g4:.1e} | {ar:.6f} | {t4 * 1e3:.1f} | {tb * 1e3:.1f} "
              f"| {tb / t4:.2f} | {v6} | {t6 * 1e3:.0f} |")  # fmt: skip
    med = np.median([r[5] for r in rows]) * 1e3
    medb = np.median([r[8] for r in rows]) * 1e3
    print(
        f"\nmedians (tolerance 1e-4): clarabel oracle {med:.1f} ms, barrier oracle {medb:.1f} ms\n"
    )
    print("## Direct feasibility test and force witness (CoM at the inscribed-circle centre)\n")
    print("| stance | is_feasible exact (us) | is_feasible polyhedral 8 (us) "
          "| force_witness exact, newtons (us) |")  # fmt: skip
    print("|---|---|---|---|")
    for n, *_, tf, tp, tw in rows:
        print(f"| {n} | {tf * 1e6:.0f} | {tp * 1e6:.0f} | {tw * 1e6:.0f} |")
    print(f"\nmedians: {np.median([r[9] for r in rows]) * 1e6:.0f} us, "
          f"{np.median([r[10] for r in rows]) * 1e6:.0f} us, "
          f"{np.median([r[11] for r in rows]) * 1e6:.0f} us")  # fmt: skip


if __name__ == "__main__":
    main()
