"""Route-search benchmark: CPU time of ``find_route`` (traversability grid included) over 5 m x
5 m courses at 2 cm cells, the route length, and its ratio to the shortest 8-connected path on
the same grid (cells whose clearance holds a disc of the robot's half width: a lower bound of
any route up to the 8-connected grid's 8 % detour).

Run:  .venv/bin/python benchmarks/bench_route.py [--quick]
Prints a markdown table. Times are CPU seconds (``time.process_time``), the median of a few
runs, so that a shared machine's load does not inflate them; the target is at most 1 s.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

# Time the compiled paths: wait for the kernels to compile rather than timing the numpy
# fallbacks that answer meanwhile (the first run after an install or a kernel change).
os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.crawl.route_blockage import RouteNotFound  # noqa: E402
from planner.crawl.route_search import find_route  # noqa: E402
from planner.terrain import terrain_from_spec  # noqa: E402
from planner.terrain.traversability import TraversabilityGrid, traversability_grid  # noqa: E402

FOOTPRINT = (0.5, 0.35)  # m: about solo12's standing feet with margins
AREA = "bounds=-0.5,4.5,-2.5,2.5"


def courses(tmp: Path) -> list[tuple[str, str, tuple[float, ...], tuple[float, ...]]]:
    xs = np.arange(-0.5, 4.5 + 1e-9, 0.02)
    ys = np.arange(-2.5, 2.5 + 1e-9, 0.02)
    h = np.zeros((len(ys), len(xs)))
    h[(np.abs(ys[:, None]) < 0.8) & (xs[None, :] > 1.5) & (xs[None, :] < 2.5)] = np.nan
    np.savez(tmp / "hole.npz", heights=h, resolution=0.02, origin=[xs[0], ys[0]])
    stones = terrain_from_spec("stones:size=0.2,gap=0.08,jitter=0.03,seed=2")
    gx, gy = np.meshgrid(xs, ys)
    np.savez(
        tmp / "stones.npz", heights=stones.height(gx, gy), resolution=0.02, origin=[xs[0], ys[0]]
    )
    s, g = (0.0, 0.0, 0.0), (4.0, 0.0, 0.0)
    return [
        ("open field", f"flat:{AREA}", s, g),
        ("U-turn", f"flat:{AREA}", s, (-0.2, 1.0, math.pi)),
        (
            "slalom",
            f"flat:{AREA},block=0.9,-2.6,1.2,0.6,0.4,block=2,-0.6,2.3,2.6,0.4,"
            "block=3.1,-2.6,3.4,0.6,0.4",
            s,
            (4.2, 0.0, 0.0),
        ),
        (
            "passage",
            f"flat:{AREA},block=1.9,-2.6,2.1,-0.3,0.5,block=1.9,0.35,2.1,2.6,0.5",
            s,
            g,
        ),
        ("slippery patch", f"flat:{AREA},patch=1,-1,3,2.6,0.05", s, (4.0, 0.5, math.pi / 2)),
        ("keep-out", f"flat:{AREA},keepout=1.5,-1.5,2.5,1.5", s, g),
        ("NaN hole (map)", f"heightmap:path={tmp / 'hole.npz'}", s, g),
        ("stone field (map)", f"heightmap:path={tmp / 'stones.npz'}", s, g),
        ("stairs", f"stairs:rise=0.08,run=0.3,start=1,steps=6,{AREA}", s, g),
        ("rough", f"rough:seed=3,amplitude=0.04,{AREA}", s, g),
        ("gaps 10 cm", f"gaps:width=0.1,spacing=0.5,start=1,count=4,{AREA}", s, g),
        (
            "dead end",
            f"flat:{AREA},block=-0.5,0.5,3,2.6,0.4,block=-0.5,-2.6,3,-0.5,0.4,"
            "block=2.5,-0.5,3,0.5,0.3",
            (0.5, 0.0, 0.0),
            g,
        ),
    ]


def shortest_grid_path(grid: TraversabilityGrid, start, goal, radius: float) -> float:
    """Shortest 8-connected path (m) over the cells whose clearance is at least ``radius``."""
    free = grid.clearance >= radius
    ny, nx = free.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, w = [], [], []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = idx[: ny - di, max(0, -dj) : nx - max(0, dj)]
        b = idx[di:, max(0, dj) : nx + min(0, dj) or None]
        ok = free.ravel()[a.ravel()] & free.ravel()[b.ravel()]
        rows += [a.ravel()[ok], b.ravel()[ok]]
        cols += [b.ravel()[ok], a.ravel()[ok]]
        w.append(np.full(2 * int(ok.sum()), grid.cell * math.hypot(di, dj)))
    g = coo_matrix(
        (np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(nx * ny,) * 2
    ).tocsr()
    si, sj = grid.index(start[0], start[1])
    gi, gj = grid.index(goal[0], goal[1])
    return float(dijkstra(g, indices=int(idx[si, sj]))[int(idx[gi, gj])])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="one run per course")
    p.add_argument("--png", type=Path, help="also draw the slalom and the stone-field routes here")
    args = p.parse_args(argv)
    reps = 1 if args.quick else 3
    drawn: list = []
    print("| course | cells | grid CPU s | route CPU s | length m | 8-conn m | ratio | result |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec, start, goal in courses(Path(tmp)):
            t = terrain_from_spec(spec)
            times, result, grid = [], None, None
            for _ in range(reps):
                c = time.process_time()
                try:
                    result = find_route(t, start, goal, FOOTPRINT)
                    grid = result.grid
                except RouteNotFound as e:
                    result, grid = e, e.grid
                times.append(time.process_time() - c)
            assert grid is not None
            c = time.process_time()
            traversability_grid(t, grid.extent[:2] + grid.extent[2:], grid.options)
            grid_s = time.process_time() - c
            cells = grid.shape[0] * grid.shape[1]
            if isinstance(result, RouteNotFound):
                ref = shortest_grid_path(grid, start, goal, FOOTPRINT[1] / 2)
                print(
                    f"| {name} | {cells} | {grid_s:.3f} | {statistics.median(times):.3f} | - | "
                    f"{ref:.2f} | - | {result.reason} |"
                )
                continue
            ref = shortest_grid_path(grid, start, goal, FOOTPRINT[1] / 2)
            if args.png is not None and name in ("slalom", "NaN hole (map)"):
                drawn.append((name, result))
            print(
                f"| {name} | {cells} | {grid_s:.3f} | {statistics.median(times):.3f} | "
                f"{result.length:.2f} | {ref:.2f} | {result.length / ref:.3f} | "
                f"{len(result.poses)} poses |"
            )
    if args.png is not None:
        draw(drawn, args.png)
    return 0


def draw(routes: list, path: Path) -> None:
    """The routes over their grids: blocked cells black, non-steppable grey, the footprint
    every 0.5 m."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(routes), figsize=(5 * len(routes), 5))
    for ax, (name, r) in zip(np.atleast_1d(axes), routes, strict=True):
        g = r.grid
        img = np.where(g.blocked, 0.0, np.where(g.steppable, 1.0, 0.6))
        ax.imshow(img, origin="lower", extent=g.extent, cmap="gray", vmin=0, vmax=1)
        ax.plot(r.poses[:, 0], r.poses[:, 1], "r-", lw=1.5)
        for x, y, yaw in r.poses[:: max(1, int(0.5 / r.options.lattice))]:
            c, s = math.cos(yaw), math.sin(yaw)
            u = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * np.array(FOOTPRINT) / 2
            ax.plot(x + c * u[:, 0] - s * u[:, 1], y + s * u[:, 0] + c * u[:, 1], "b-", lw=0.7)
        ax.set_title(f"{name}: {r.length:.2f} m, {r.seconds:.2f} s CPU")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    print(f"wrote {path}")


if __name__ == "__main__":
    raise SystemExit(main())
