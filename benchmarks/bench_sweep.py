"""Sweep throughput: plans per second on 1 and 2 local workers, per-cell cost and overhead of the
local and Ray backends, and the arithmetic for a 10,000-cell sweep and for 100 Ray nodes.

    PYTHONPATH=. python benchmarks/bench_sweep.py [--cells 6] [--trivial 40] [--no-ray]

The cells are solo12 crawls of 0.3 m on rough ground (seeds 0..N-1). Cost: one cell run in this
process after warm-up (CPU and wall). Throughput: the same cells through the local backend with
1 and 2 workers, timed from the first row to the last (start-up excluded; printed apart).
Overhead: cells that raise at once (``faults = ["raise"]``, no planning), whose rows arrive as
fast as the backend can hand cells out and collect them. On a loaded machine compare the ratios
of one run, not the wall times.
"""

from __future__ import annotations

import argparse
import os
import time

from planner.sweep import CellOptions, parse_spec, prepare, run_cell
from planner.sweep.local import run_local


def _spec(cells: int, faults: tuple[str, ...] = ("none",)) -> list:
    return parse_spec(
        {
            "robots": ["solo12"],
            "terrains": [f"rough:seed=0..{cells - 1},amplitude=0.02"],
            "goals": [[0.3, 0.0]],
            "faults": list(faults),
        }
    ).cells()


def _timed(rows) -> tuple[float, float, list[dict]]:
    """(seconds to the first row, seconds from the first row to the last, the rows)."""
    t0 = time.perf_counter()
    out, first = [], None
    for row in rows:
        out.append(row)
        if first is None:
            first = time.perf_counter()
    end = time.perf_counter()
    assert first is not None
    return first - t0, end - first, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cells", type=int, default=6)
    ap.add_argument("--trivial", type=int, default=40)
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()
    cells = _spec(args.cells)
    opts = CellOptions()
    prepare(("solo12",))
    run_cell(cells[0], opts)  # warm this process
    c0, w0 = time.process_time(), time.perf_counter()
    rows = [run_cell(c, opts) for c in cells]
    cpu = (time.process_time() - c0) / len(cells)
    wall = (time.perf_counter() - w0) / len(cells)
    assert all(r["status"] == "reached" for r in rows), [r["reason"] for r in rows]
    print(f"cell cost in-process: {cpu:.3f} s CPU, {wall:.3f} s wall per 0.3 m plan "
          f"(CPU/wall {cpu / wall:.2f}: the machine's load)")  # fmt: skip
    rates = {}
    for n in (1, 2):
        start, span, out = _timed(run_local(cells, opts, ("solo12",), 600.0, workers=n))
        assert all(r["status"] == "reached" for r in out)
        rates[n] = (len(out) - 1) / span
        print(f"local {n} worker(s): start-up {start:.1f} s, then {rates[n]:.3f} plans/s")
    eff = rates[2] / (2 * rates[1])
    print(f"scaling 1 -> 2 workers: x{rates[2] / rates[1]:.2f}, efficiency {100 * eff:.0f} %")
    trivial = _spec(args.trivial, ("raise",))
    _, span, out = _timed(run_local(trivial, opts, ("solo12",), 600.0, workers=2))
    local_over = 2 * span / (len(out) - 1)
    print(f"local overhead: {1000 * local_over:.1f} ms per cell per worker (no-op cells)")
    ray_over = None
    if not args.no_ray:
        import ray

        from planner.sweep.cluster import run_ray

        t = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        print(f"ray start: {time.perf_counter() - t:.1f} s")
        try:
            start, span, out = _timed(run_ray(trivial, opts, ("solo12",), 600.0))
            ray_over = 2 * span / (len(out) - 1)
            print(f"ray overhead: {1000 * ray_over:.1f} ms per cell per worker (no-op cells; "
                  f"start-up and warm-up {start:.1f} s)")  # fmt: skip
            start, span, out = _timed(run_ray(cells, opts, ("solo12",), 600.0))
            assert all(r["status"] == "reached" for r in out)
            print(f"ray 2 CPUs: {(len(out) - 1) / span:.3f} plans/s (local 2 workers: "
                  f"{rates[2]:.3f})")  # fmt: skip
        finally:
            ray.shutdown()
    cores = os.cpu_count() or 1
    n = 10_000
    loaded = n / (rates[2] if cores >= 2 else rates[1])
    idle = n * cpu / (cores * eff)
    print(f"\n10,000 cells on this machine: {loaded / 3600:.1f} h at the rate measured now "
          f"(2 workers); idle, {n} x {cpu:.2f} s CPU / ({cores} cores x {eff:.2f}) = "
          f"{idle / 3600:.1f} h")  # fmt: skip
    over = ray_over if ray_over is not None else local_over
    driver = 2.0 / over  # rows per second one driver handed out and collected, 2 workers
    nodes, per_node = 100, 16
    compute = n * (cpu + over) / (nodes * per_node)
    print(f"100 Ray nodes x {per_node} cores: compute {n} x ({cpu:.2f} s + {1000 * over:.0f} ms) "
          f"/ {nodes * per_node} = {compute:.0f} s; the driver at {driver:.0f} rows/s (measured) "
          f"needs {n / driver:.0f} s: about {max(compute, n / driver):.0f} s plus the cluster's "
          f"start-up and each worker's warm-up")  # fmt: skip


if __name__ == "__main__":
    main()
