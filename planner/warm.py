"""``python -m planner.warm``: compile the planner's and the robots' numba kernels into numba's
cache now, by planning three short crawls (solo12, 0.15 m on low stairs, on rough ground and
on a height map).

The stability kernels have their own step (``python -m stability._numba.warm``, run first). The
planner's kernels (leg IK and the held-feet samples in ``robots.ik_kernels``; the pose SQP's
rows, the collision pass, the swing and shift samples, the foothold roughness and the terrain
heights of analytic kinds and height maps in ``planner/crawl/*_kernels.py`` and
``planner/terrain/height_kernels.py``) compile on their first call in every mode; without this
step, two test workers that start cold compile the same kernels at the same moment. The set-up
of a checkout (``make``) runs it once. Prints what it did (``--quiet``: nothing). Exit status 0
when the plans ran.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

#: (terrain spec, goal x in m): a short walk over each kind of kernel input (stairs: edges and
#: rims; rough: the analytic surface of sines; ``{map}``: a height map with a 3 cm step and a
#: hole of unknown cells, written to a temporary file: the bicubic, edge and known kernels).
WALKS: tuple[tuple[str, float], ...] = (
    ("stairs:rise=0.03,run=0.3,start=0.12", 0.15),
    ("rough:seed=1,amplitude=0.015,flat=0.2", 0.15),
    ("heightmap:path={map}", 0.15),
)


def _warm_map(folder: str) -> str:
    """Write the warm-up height map (4 cm cells, 1.6 m x 1.2 m) into ``folder``; its path."""
    import numpy as np

    h = np.zeros((30, 40))
    h[:, 22:] = 0.03  # a step 0.48 m ahead of the start
    h[2:4, 2:4] = np.nan  # unknown cells far from the path
    path = os.path.join(folder, "warm.npz")
    np.savez(path, heights=h, resolution=0.04, origin=[-0.4, -0.6])
    return path


def warm_walks(robot_name: str = "solo12") -> list[str]:
    """Plan each of ``WALKS`` with ``robot_name`` from (0, 0) to (goal x, 0); returns one line
    per walk (its status and seconds). Raises what the planner raises."""
    import robots
    from planner.crawl import CrawlPlanner
    from planner.terrain import terrain_from_spec

    robot = robots.load(robot_name)
    lines = []
    with tempfile.TemporaryDirectory() as folder:
        for spec, goal in WALKS:
            t0 = time.perf_counter()
            spec = spec.format(map=_warm_map(folder))
            plan = CrawlPlanner(robot, terrain_from_spec(spec)).plan([0.0, 0.0], [goal, 0.0])
            seconds = time.perf_counter() - t0
            lines.append(f"{robot_name} on {spec}: {plan.status}, {seconds:.1f} s")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Compile the planner's kernels; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m planner.warm", description=__doc__)
    ap.add_argument("--quiet", action="store_true", help="print nothing")
    args = ap.parse_args(argv)
    os.environ["CRAWLSTANCE_NUMBA"] = "sync"
    os.environ.pop("CRAWLSTANCE_NO_NUMBA", None)
    try:
        lines = warm_walks()
    except Exception as exc:  # report: the numpy paths stay correct, the kernels compile later
        if not args.quiet:
            print(f"failed: planner kernels: {type(exc).__name__}: {exc}", flush=True)
        return 1
    if not args.quiet:
        for line in lines:
            print(f"ready: {line} (kernels compiled or loaded from cache)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
