"""Batch regions (``stability.feasible_regions``) per second per core, against the one-by-one
``feasible_region`` loop and hpp-centroidal-dynamics' loop, with 1 and 2 threads.

Everything in one run, on the same random uneven stances
(``stability.stance.random_uneven_stances``, seeded). Rates per core are regions per CPU second
(``time.process_time``, which adds up the CPU time of every thread of the process; hpp's loop is
timed the same way in its subprocess), so they stay meaningful on a loaded machine; wall times
are printed too, with the load average.
Targets (issue #16): 8-edge polyhedral at least 20,000 regions/s per core, exact (1e-4 m) at
least 3,000.

    python benchmarks/bench_batch.py [--polyhedral N] [--exact N] [--methods exact]
        [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")
# Idle OpenMP workers (numba's default layer here) otherwise spin and their spinning counts as
# CPU time of the process, which is what the per-core rates divide by.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from stability import feasible_region, feasible_regions  # noqa: E402
from stability.stance import random_uneven_stances  # noqa: E402

TARGETS = {"polyhedral": 20_000.0, "exact": 3_000.0}


def timed(fn: Any, reps: int = 1) -> tuple[float, float, Any]:
    """(CPU s, wall s, result): the medians over ``reps`` calls."""
    cpu, wall = [], []
    for _ in range(reps):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return float(np.median(cpu)), float(np.median(wall)), out


def as_arrays(stances: list[list[Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The batch input as arrays: positions, normals (N, k, 3), mu (N, k)."""
    p = np.array([[c.position for c in cs] for cs in stances])
    n = np.array([[c.normal for c in cs] for cs in stances])
    mu = np.array([[c.mu for c in cs] for cs in stances])
    return p, n, mu


def hpp_loop(stances: list[list[Any]], edges: int) -> dict[str, Any] | str:
    """hpp's loop in a subprocess (``_hpp_loop.py``), or why it did not run."""
    site = Path(np.__file__).resolve().parents[1]
    lib = site / "cmeel.prefix" / "lib"
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = f"{lib}:{env.get('LD_LIBRARY_PATH', '')}".rstrip(":")
    job = {"stances": [[c.to_dict() for c in cs] for cs in stances], "edges": edges}
    try:
        proc = subprocess.run(
            [sys.executable, str(HERE / "_hpp_loop.py")],
            input=json.dumps(job),
            capture_output=True,
            text=True,
            env=env,
            timeout=900,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"failed: {exc}"
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        if "No module named 'hpp_centroidal_dynamics'" in last:
            return "not installed (pip install hpp-centroidal-dynamics)"
        return f"failed: {last[:80]}"
    return dict(json.loads(proc.stdout))


def bench_method(method: str, stances: list[list[Any]], rows: list[dict[str, Any]]) -> None:
    kw: dict[str, Any] = {"edges": 8} if method == "polyhedral" else {"tolerance": 1e-4}
    feasible_regions(stances[:4], method, **kw)  # compile or load the kernels
    n = len(stances)
    arrays = as_arrays(stances)
    base: dict[str, Any] = {}
    for threads in (1, 2):
        cpu, wall, res = timed(
            lambda t=threads: feasible_regions(arrays, method, threads=t, **kw), reps=3
        )
        counts = {s: res.count(s) for s in ("ok", "empty", "fallback", "invalid") if res.count(s)}
        row = {"method": method, "path": "feasible_regions", "threads": threads, "n": n}
        row.update(cpu=cpu, wall=wall, statuses=counts)
        rows.append(row)
        base[threads] = res
    # the one-by-one loop on the same input: the contacts a user builds from these arrays
    from stability import Contact

    p, nrm, mu = arrays
    same = [[Contact(p[i, j], nrm[i, j], mu[i, j]) for j in range(p.shape[1])] for i in range(n)]
    cpu, wall, one = timed(lambda: [feasible_region(cs, method, **kw) for cs in same])
    rows.append({"method": method, "path": "feasible_region loop", "threads": 1, "n": n,
                 "cpu": cpu, "wall": wall})  # fmt: skip
    worst = 0.0
    for i, r in enumerate(one):
        a, b = base[1].polygon(i), np.asarray(r.vertices)
        if a.shape != b.shape:
            worst = np.inf
        elif len(a):
            worst = max(worst, float(np.abs(a - b).max()))
    rows[-3]["max_vertex_difference_m"] = worst
    if method == "exact":
        # the compiled part alone: the stances the paper's method certifies
        keep = [s in ("ok", "empty") for s in base[1].statuses]
        ok = [cs for cs, k in zip(stances, keep, strict=True) if k]
        ok_arrays = as_arrays(ok)
        for threads in (1, 2):
            cpu, wall, _ = timed(
                lambda t=threads: feasible_regions(ok_arrays, method, threads=t, **kw), reps=3
            )
            rows.append({"method": method, "path": "feasible_regions, compiled stances only",
                         "threads": threads, "n": len(ok), "cpu": cpu, "wall": wall})  # fmt: skip
    else:
        h = hpp_loop(stances, 8)
        if isinstance(h, str):
            rows.append({"method": method, "path": "hpp-centroidal-dynamics loop", "skip": h})
        else:
            rows.append({"method": method, "path": "hpp-centroidal-dynamics loop (PP)",
                         "threads": 1, "n": h["n"], "cpu": h["cpu"], "wall": h["wall"],
                         "statuses": {"ok": h["ok"]}})  # fmt: skip


def table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| method | path | threads | stances | regions/s per core (CPU) | vs one-by-one "
        "| target per core | wall s | statuses |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    loop = {r["method"]: r["n"] / r["cpu"] for r in rows if r.get("path") == "feasible_region loop"}
    for r in rows:
        if "skip" in r:
            lines.append(f"| {r['method']} | {r['path']} | | | skipped: {r['skip']} | | | | |")
            continue
        rate = r["n"] / r["cpu"] if r["cpu"] > 0 else float("inf")
        vs = f"{rate / loop[r['method']]:.1f}x" if r["method"] in loop else ""
        target = TARGETS[r["method"]]
        mark = "met" if rate >= target else "missed"
        tgt = f"{target:,.0f} ({mark})" if r["path"].startswith("feasible_regions") else ""
        st = ", ".join(f"{v} {k}" for k, v in r.get("statuses", {}).items())
        lines.append(
            f"| {r['method']} | {r['path']} | {r['threads']} | {r['n']} | {rate:,.0f} | {vs} "
            f"| {tgt} | {r['wall']:.2f} | {st} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--polyhedral", type=int, default=4000, help="stances (default 4000)")
    ap.add_argument("--exact", type=int, default=400, help="stances (default 400)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument(
        "--methods", nargs="+", choices=("polyhedral", "exact"), default=["polyhedral", "exact"]
    )
    args = ap.parse_args()
    import numba

    stances = random_uneven_stances(max(args.polyhedral, args.exact), seed=args.seed)
    rows: list[dict[str, Any]] = []
    load0 = os.getloadavg()[0]
    if "polyhedral" in args.methods:
        bench_method("polyhedral", stances[: args.polyhedral], rows)
    if "exact" in args.methods:
        bench_method("exact", stances[: args.exact], rows)
    load1 = os.getloadavg()[0]
    print(f"# Batch regions (random uneven 3-contact stances, seed {args.seed})\n")
    print(
        f"python {sys.version.split()[0]}, numpy {np.__version__}, numba {numba.__version__} "
        f"(threading layer {numba.threading_layer()}, OMP_WAIT_POLICY "
        f"{os.environ.get('OMP_WAIT_POLICY')}), {os.cpu_count()} cores, load average "
        f"{load0:.1f} -> {load1:.1f}; polyhedral 8 edges, exact 1e-4 m\n"
    )
    print(table(rows))
    for r in rows:
        if "max_vertex_difference_m" in r:
            print(
                f"\n{r['method']}: largest vertex difference between feasible_regions and the "
                f"one-by-one loop: {r['max_vertex_difference_m']:.3g} m"
            )
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
