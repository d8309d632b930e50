"""Two walks of the issue-12 height-map benchmark (benchmarks/bench_maps.py, maps.md) that
used to stop short, rebuilt here at the same 4 cm cells: a1 over three 8 cm x 6 cm hurdles
(stuck at step 12: every RF spot the search offered lay 8 cm past the first bar with the shin
in it at touchdown; now the spots on the bar's top are tried) and go2 over 20 cm stones with
8 cm gaps (stuck at step 30: RH left at x = 0.35 for 13 steps while every leg's capped lag
read one stride; now the leg furthest behind its nominal place steps first). Both reach the
goal and every frame holds by the independent frame check (Pinocchio CoM, exact regions,
feet still, joint limits, links outside the terrain)."""

from __future__ import annotations

import numpy as np
import pytest
from frame_checks import check_frames

import robots
from planner.crawl import CrawlOptions, CrawlPlanner
from planner.crawl.kinematics import CrawlKinematics
from planner.terrain import terrain_from_spec

RES = 0.04  #: m, the benchmark's cells
X0, X1, Y0, Y1 = -0.8, 2.6, -0.8, 0.8  #: m, its map extent


def _cells(length: float) -> int:
    return max(1, int(np.rint(length / RES)))


def _heights(kind: str, scale: float, x_first: float) -> np.ndarray:
    """The benchmark's map (bench_maps.build_map): 3 hurdles 8 x 6 cm, 40 cm apart, or 5 rows
    of 18 cm stones with 7 cm gaps 30 cm deep, sizes times ``scale``, from ``x_first``."""
    nx, ny = round((X1 - X0) / RES) + 1, round((Y1 - Y0) / RES) + 1
    i0 = int(np.ceil((x_first - X0) / RES))
    ix = np.arange(nx)
    if kind == "hurdles":
        w, p = _cells(0.08 * scale), _cells(0.40 * scale)
        row = np.zeros(nx)
        for k in range(3):
            row[(ix >= i0 + k * p) & (ix < i0 + k * p + w)] = 0.06 * scale
        return np.tile(row, (ny, 1))
    a, g = _cells(0.18 * scale), _cells(0.07 * scale)
    j0 = int(np.rint(-Y0 / RES)) - a // 2
    gx, gy = np.meshgrid(ix, np.arange(ny))
    field = (gx >= i0) & (gx < i0 + 5 * (a + g))
    on = ((gx - i0) % (a + g) < a) & ((gy - j0) % (a + g) < a)
    return np.where(field & ~on, -0.30, 0.0)


@pytest.mark.parametrize(("name", "kind"), [("a1", "hurdles"), ("go2", "stones")])
def test_an_issue12_walk_that_stopped_short_reaches(name, kind, tmp_path):
    robot = robots.load(name)
    kin = CrawlKinematics(robot)
    front = max(p[0] for p in kin.centres(robot.q_standing, tuple(robot.chains)).values())
    heights = _heights(kind, kin.leg_length / 0.40, float(front) + 0.10)
    path = tmp_path / f"{name}_{kind}.npz"
    np.savez(path, heights=heights, resolution=RES, origin=[X0, Y0])
    terrain = terrain_from_spec(f"heightmap:path={path}")
    plan = CrawlPlanner(robot, terrain, CrawlOptions(cpu_budget=60.0)).plan((0, 0), (1.2, 0))
    assert plan.status == "reached", plan.reason
    report = check_frames(plan, robot, terrain, every=3)
    assert report.ok, report.violations[:3]
