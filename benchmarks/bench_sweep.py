"""Sweep throughput: the cost of a cell (its distribution over the issue's example spec and over
a cheap spec), plans per second on 1 and 2 local workers, the per-cell overhead of the local and
Ray backends, the cost of writing a row, and the arithmetic for a 10,000-cell sweep and for 100
Ray nodes; with ``--cells N``, an N-cell sweep run for real.

    PYTHONPATH=. python benchmarks/bench_sweep.py [--throughput 6] [--trivial 40] [--sample 6]
                                                  [--no-ray]
    PYTHONPATH=. nice -n 19 python benchmarks/bench_sweep.py --cells 1000 [--workers 2]
    PYTHONPATH=. nice -n 10 python benchmarks/bench_sweep.py --spec benchmarks/sweep_10k.toml \
        --out runs/10k [--workers 2]          # resumable: re-run the same line to go on
    PYTHONPATH=. python benchmarks/bench_sweep.py --summarize runs/10k

Cost: cells run one by one in this process after warm-up (CPU and wall per cell), a sample of
the issue's example spec (solo12 and a1, 1 m on rough and sloped ground) and of the cheap spec
(solo12, 0.1 m on rough ground). Throughput: 0.3 m solo12 crawls on rough ground through the
local backend with 1 and 2 workers, timed from the first row to the last (start-up printed
apart). Overhead: cells that raise at once (``faults = ["raise"]``, no planning). ``--cells N``:
``run_sweep`` over N cheap cells into a fresh directory: wall time, cells/s, the driver's CPU per
row, the table's size, the resume time (a re-run with every cell done) and the driver's RSS
along the run. ``--spec FILE --out DIR``: one segment of a resumable sweep of any spec (the
cells already in DIR are skipped): its wall time, cells/s, the cells' CPU (``cpu_seconds``),
cells per CPU second, failures and errors, a line every 1 % of the cells. ``--summarize DIR``:
the table's summary (status per robot, steps, margins, CPU per cell, by swept parameter).
On a loaded machine compare the ratios of one run (and cells per CPU second), not wall times.
"""

from __future__ import annotations

import argparse
import itertools
import os
import statistics
import tempfile
import time
from pathlib import Path

from planner.sweep import (
    CellOptions,
    load_spec,
    parse_spec,
    prepare,
    read_results,
    run_cell,
    run_sweep,
)
from planner.sweep.local import run_local
from planner.sweep.table import JOURNAL, ResultTable

EXAMPLE = {
    "robots": ["solo12", "a1"],
    "terrains": ["rough:seed=0..9,amplitude=0.02..0.06", "slope:angle=5..20"],
    "goals": [[1.0, 0.0]],
    "samples": 20,
}


def cheap(cells: int) -> dict:
    """The cheap spec: ``cells`` solo12 crawls of 0.1 m on rough ground (seeds 0..cells-1)."""
    return {
        "robots": ["solo12"],
        "terrains": [f"rough:seed=0..{cells - 1},amplitude=0.02"],
        "goals": [[0.1, 0.0]],
    }


def _rough(cells: int, faults: tuple[str, ...] = ("none",)) -> list:
    return parse_spec(
        {
            "robots": ["solo12"],
            "terrains": [f"rough:seed=0..{cells - 1},amplitude=0.02"],
            "goals": [[0.3, 0.0]],
            "faults": list(faults),
        }
    ).cells()


def rss_mb() -> float:
    """This process's resident set size (MB, /proc)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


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


def _spread(values: list[float]) -> str:
    q = statistics.quantiles(values, n=10, method="inclusive") if len(values) > 1 else values * 9
    return (f"min {min(values):.2f}, median {statistics.median(values):.2f}, "
            f"p90 {q[-1]:.2f}, max {max(values):.2f}")  # fmt: skip


def cost_distribution(name: str, cells: list, k: int) -> list[float]:
    """CPU seconds of ``k`` cells spread over ``cells`` (every len/k-th), one by one here."""
    picked = cells[:: max(1, len(cells) // k)][:k]
    prepare(tuple(dict.fromkeys(c.robot for c in picked)))
    cpu, wall, status = [], [], []
    for c in picked:
        c0, w0 = time.process_time(), time.perf_counter()
        row = run_cell(c, CellOptions())
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
        status.append(row["status"])
    print(f"| {name} | {len(cells)} | {len(picked)} | {_spread(cpu)} | "
          f"{statistics.median(cpu) / statistics.median(wall):.2f} | "
          f"{status.count('reached')}/{len(picked)} reached |")  # fmt: skip
    return cpu


def row_write_cost(n: int = 2000) -> dict[bool, float]:
    """Seconds per ``ResultTable.add`` of a real row, with and without fsync."""
    row = run_cell(parse_spec(cheap(1) | {"faults": ["raise"]}).cells()[0], CellOptions())
    out = {}
    for fsync in (True, False):
        with tempfile.TemporaryDirectory() as d:
            table = ResultTable(d, fsync=fsync)
            t0 = time.perf_counter()
            for i in range(n):
                table.add(dict(row, cell_id=f"{i:016x}", index=i))
            out[fsync] = (time.perf_counter() - t0) / n
            t0 = time.perf_counter()
            table.close()
            compaction = time.perf_counter() - t0
        kind = "fsync" if fsync else "no fsync"
        print(f"row write ({kind}): {1e3 * out[fsync]:.3f} ms per row ({1 / out[fsync]:.0f} "
              f"rows/s); compacting {n} rows {compaction:.2f} s")  # fmt: skip
    return out


def sweep_run(cells: int, workers: int, out: Path) -> None:
    """``run_sweep`` over ``cells`` cheap cells into ``out``: the numbers of ``--cells``."""
    spec = parse_spec(cheap(cells))
    rss: list[tuple[int, float]] = [(0, rss_mb())]
    journal = [0]
    cell_seconds: list[float] = []

    def on_row(row: dict) -> None:
        n = len(cell_seconds) + 1
        cell_seconds.append(row["seconds"])
        if n % max(1, cells // 10) == 0 or n == cells:
            rss.append((n, rss_mb()))
            at, cpu = time.perf_counter() - w0, time.process_time() - c0
            print(f"  {n} rows at {at:.0f} s, driver CPU {cpu:.1f} s, RSS {rss[-1][1]:.0f} MB",
                  flush=True)  # fmt: skip
        if n == cells:
            journal[0] = (out / JOURNAL).stat().st_size

    c0, w0 = time.process_time(), time.perf_counter()
    result = run_sweep(spec, out, workers=workers, progress=False, on_row=on_row)
    wall, driver = time.perf_counter() - w0, time.process_time() - c0
    assert result.ran == cells, result
    t0 = time.perf_counter()
    again = run_sweep(spec, out, workers=workers, progress=False)
    resume = time.perf_counter() - t0
    assert again.ran == 0 and again.skipped == cells
    size = (out / "results.parquet").stat().st_size
    worker = sum(cell_seconds)
    print(f"\n{cells}-cell sweep (cheap spec, {workers} workers, nice {os.nice(0)}): wall "
          f"{wall:.0f} s ({cells / wall:.2f} cells/s), {result.failed} failed, "
          f"{result.errors} errors")  # fmt: skip
    print(f"cells' own wall time in their workers: {worker:.0f} s in all, "
          f"{worker / cells:.2f} s per cell; the workers were busy {worker / (workers * wall):.0%} "
          f"of the run")  # fmt: skip
    print(f"driver: {driver:.1f} s CPU in all, {1e3 * driver / cells:.1f} ms per row (spec "
          f"expansion, hand-out, collection, journal write and fsync, progress bar)")  # fmt: skip
    print(f"table: results.parquet {size / 1e3:.0f} kB ({size / cells:.0f} B per row); journal "
          f"before compaction {journal[0] / 1e3:.0f} kB")  # fmt: skip
    print(f"resume with every cell done: {resume:.2f} s (expansion, reading the ids, no worker)")
    print("driver RSS (rows done: MB): " + ", ".join(f"{n}: {m:.0f}" for n, m in rss))
    print(f"10,000 such cells at this rate: {10_000 / (cells / wall) / 3600:.1f} h "
          f"(extrapolated from {cells} measured cells, not run)")  # fmt: skip


def spec_segment(path: Path, workers: int, out: Path) -> None:
    """One segment of the resumable sweep ``path`` into ``out`` (``--spec``)."""
    spec = load_spec(path)
    total = spec.count()
    cpu: list[float] = []
    status: dict[str, int] = {}
    every = max(1, total // 100)

    def on_row(row: dict) -> None:
        cpu.append(float(row.get("cpu_seconds") or 0.0))
        status[row["status"]] = status.get(row["status"], 0) + 1
        if len(cpu) % every == 0:
            at = time.perf_counter() - w0
            print(f"  {len(cpu)} rows at {at:.0f} s ({len(cpu) / at:.3f} cells/s), cells' CPU "
                  f"{sum(cpu):.0f} s ({len(cpu) / max(sum(cpu), 1e-9):.3f} cells/CPU s), "
                  f"{status}", flush=True)  # fmt: skip

    print(f"{path}: {total} cells into {out}, {workers} workers, nice {os.nice(0)}, "
          f"started {time.strftime('%H:%M:%S', time.gmtime())} UTC", flush=True)  # fmt: skip
    c0, w0 = time.process_time(), time.perf_counter()
    try:
        result = run_sweep(spec, out, workers=workers, progress=False, on_row=on_row)
    finally:
        wall, driver = time.perf_counter() - w0, time.process_time() - c0
        n, busy = len(cpu), sum(cpu)
        print(f"segment: {n} cells in {wall:.0f} s wall ({n / max(wall, 1e-9):.3f} cells/s), "
              f"cells' CPU {busy:.0f} s ({busy / max(n, 1):.3f} s per cell, "
              f"{n / max(busy, 1e-9):.3f} cells per CPU s), driver CPU {driver:.1f} s, "
              f"{status}, ended {time.strftime('%H:%M:%S', time.gmtime())} UTC",
              flush=True)  # fmt: skip
    print(f"sweep: {result.cells} cells, {result.skipped} done before, {result.ran} now, "
          f"{result.failed} failed, {result.errors} errors")  # fmt: skip


def summarize(out: Path) -> None:
    """A markdown summary of the table in ``out`` (``--summarize``)."""
    import numpy as np

    rows = read_results(out).to_pylist()
    print(f"{len(rows)} rows in {out}\n")
    print("| robot | cells | reached | failed | error | verified | steps (median, max) | "
          "min margin mm (min, median) | CPU s per cell (median, p90, sum) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for robot in sorted({r["robot"] for r in rows}):
        rs = [r for r in rows if r["robot"] == robot]
        st = [r["status"] for r in rs]
        ok = [r for r in rs if r["status"] == "reached"]
        steps = [r["steps"] for r in ok] or [0]
        mm = [1e3 * r["min_margin"] for r in ok if r["min_margin"] is not None] or [np.nan]
        cpu = [r["cpu_seconds"] for r in rs if r.get("cpu_seconds") is not None] or [np.nan]
        ver = sum(1 for r in rs if r.get("verified"))
        print(f"| {robot} | {len(rs)} | {st.count('reached')} | {st.count('failed')} | "
              f"{st.count('error')} | {ver} | {np.median(steps):.0f}, {max(steps)} | "
              f"{min(mm):.1f}, {np.median(mm):.1f} | {np.median(cpu):.3f}, "
              f"{np.quantile(cpu, 0.9):.3f}, {np.nansum(cpu):.0f} |")  # fmt: skip
    params = sorted({k for r in rows for k in r if k.startswith("param:")})
    for p in params:
        vals = np.array([r[p] for r in rows if r[p] is not None], dtype=float)
        if len(np.unique(vals)) < 2:
            continue
        edges = np.quantile(vals, np.linspace(0, 1, 6))
        print(f"\n| {p} bin | robot | cells | reached | median min margin mm |")
        print("|---|---|---|---|---|")
        for k, (lo, hi) in enumerate(itertools.pairwise(edges)):
            last = k == len(edges) - 2
            for robot in sorted({r["robot"] for r in rows}):
                rs = [r for r in rows if r["robot"] == robot and r[p] is not None
                      and lo <= r[p] and (r[p] < hi or (last and r[p] <= hi))]  # fmt: skip
                ok = [1e3 * r["min_margin"] for r in rs
                      if r["status"] == "reached" and r["min_margin"] is not None]  # fmt: skip
                med = f"{np.median(ok):.1f}" if ok else "-"
                print(f"| {lo:.4g}..{hi:.4g} | {robot} | {len(rs)} | "
                      f"{sum(r['status'] == 'reached' for r in rs)} | {med} |")  # fmt: skip
    reasons: dict[str, int] = {}
    for r in rows:
        if r["status"] != "reached":
            key = f"{r['robot']} {r['status']}: {(r['reason'] or r['error'] or '')[:80]}"
            reasons[key] = reasons.get(key, 0) + 1
    if reasons:
        print("\n| robot, status: reason or error | cells |\n|---|---|")
        for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])[:15]:
            print(f"| {k} | {v} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cells", type=int, default=None, help="run an N-cell sweep (cheap spec)")
    ap.add_argument("--workers", type=int, default=2, help="workers of --cells")
    ap.add_argument("--out", default=None, help="directory of --cells (default: a temporary one)")
    ap.add_argument("--throughput", type=int, default=6, help="cells of the 1/2-worker runs")
    ap.add_argument("--trivial", type=int, default=40, help="no-op cells of the overhead runs")
    ap.add_argument("--sample", type=int, default=6, help="cells of each cost distribution")
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--spec", default=None, help="run (or resume) this spec into --out")
    ap.add_argument("--summarize", default=None, help="summarise the table of this directory")
    args = ap.parse_args()
    if args.summarize is not None:
        summarize(Path(args.summarize))
        return
    if args.spec is not None:
        if args.out is None:
            ap.error("--spec needs --out (the directory a re-run resumes)")
        spec_segment(Path(args.spec), args.workers, Path(args.out))
        return
    if args.cells is not None:
        if args.out is not None:
            sweep_run(args.cells, args.workers, Path(args.out))
        else:
            with tempfile.TemporaryDirectory() as d:
                sweep_run(args.cells, args.workers, Path(d))
        return
    opts = CellOptions()
    print("| spec | cells | run | CPU s per cell | CPU/wall | status |\n|---|---|---|---|---|---|")
    example_cpu = cost_distribution("issue example (1 m)", parse_spec(EXAMPLE).cells(), args.sample)
    cheap_cpu = cost_distribution(
        "cheap (solo12 0.1 m)", parse_spec(cheap(200)).cells(), args.sample
    )
    cells = _rough(args.throughput)
    prepare(("solo12",))
    run_cell(cells[0], opts)  # warm this process
    c0, w0 = time.process_time(), time.perf_counter()
    rows = [run_cell(c, opts) for c in cells]
    cpu = (time.process_time() - c0) / len(cells)
    wall = (time.perf_counter() - w0) / len(cells)
    assert all(r["status"] == "reached" for r in rows), [r["reason"] for r in rows]
    print(f"\ncell cost in-process: {cpu:.3f} s CPU, {wall:.3f} s wall per 0.3 m plan "
          f"(CPU/wall {cpu / wall:.2f}: the machine's load)")  # fmt: skip
    write = row_write_cost()
    rates = {}
    for n in (1, 2):
        start, span, out = _timed(run_local(cells, opts, ("solo12",), 600.0, workers=n))
        assert all(r["status"] == "reached" for r in out)
        rates[n] = (len(out) - 1) / span
        print(f"local {n} worker(s): start-up {start:.1f} s, then {rates[n]:.3f} plans/s")
    eff = rates[2] / (2 * rates[1])
    print(f"scaling 1 -> 2 workers: x{rates[2] / rates[1]:.2f}, efficiency {100 * eff:.0f} %")
    trivial = _rough(args.trivial, ("raise",))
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
    print(f"\n10,000 cells on {cores} idle cores at {100 * eff:.0f} % efficiency (arithmetic, "
          f"not run): issue example {n} x {statistics.median(example_cpu):.2f} s = "
          f"{n * statistics.median(example_cpu) / (cores * eff) / 3600:.1f} h; cheap "
          f"{n} x {statistics.median(cheap_cpu):.2f} s = "
          f"{n * statistics.median(cheap_cpu) / (cores * eff) / 3600:.1f} h; 0.3 m plans "
          f"{n * cpu / (cores * eff) / 3600:.1f} h")  # fmt: skip
    over = (ray_over if ray_over is not None else local_over) + write[True]
    driver = 2.0 / over  # rows per second one driver handed out, collected and wrote, 2 workers
    nodes, per_node = 100, 16
    compute = n * (cpu + over) / (nodes * per_node)
    print(f"100 Ray nodes x {per_node} cores: compute {n} x ({cpu:.2f} s + {1000 * over:.0f} ms) "
          f"/ {nodes * per_node} = {compute:.0f} s; the driver at {driver:.0f} rows/s (measured, "
          f"with the fsynced row write) needs {n / driver:.0f} s: about "
          f"{max(compute, n / driver):.0f} s plus the cluster's start-up and each worker's "
          f"warm-up")  # fmt: skip


if __name__ == "__main__":
    main()
