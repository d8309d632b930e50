"""Replay HTML: size and write time per robot, ours against pinocchio's MeshcatVisualizer.

Ours: ``planner.replay.write_html`` (decimated visual meshes, terrain, cones, prism, forces) for
one standing frame. Peer: ``pinocchio.visualize.MeshcatVisualizer`` with the full visual
meshes (and an empty collision model) drawing the robot alone into the same in-process
recorder window. Times are medians of ``--repeat`` runs (warm mesh cache for ours; the cold
column is the one-off mesh loading and decimation that the cache saves). Prints a markdown table.

    .venv/bin/python benchmarks/bench_replay.py [--repeat 3] [--robots solo12,go2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--robots", default=None)
    args = p.parse_args()

    import example_robot_data
    import meshcat
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    import robots
    from planner.replay import ReplayFrame, write_html
    from planner.replay import robot as viz_robot
    from planner.replay.html_recorder import HtmlRecorder
    from stability import Contact

    names = args.robots.split(",") if args.robots else list(robots.KNOWN)
    tmp = Path(tempfile.mkdtemp(prefix="bench-replay-"))
    os.environ["CRAWLSTANCE_CACHE"] = str(tmp / "cache")
    rows = []
    for name in names:
        robot = robots.load(name)
        q = np.array(robot.q_standing)
        pts = robot.contact_points(q)
        contacts = [Contact(pts[leg], [0, 0, 1], 0.6, name=leg) for leg in pts]
        frame = ReplayFrame(0.0, q, contacts, robot.com(q))

        viz_robot.load_robot_visual.cache_clear()
        t = time.perf_counter()
        rv = viz_robot.load_robot_visual(name)
        cold = time.perf_counter() - t
        times = []
        for _ in range(args.repeat):
            viz_robot.load_robot_visual.cache_clear()  # the disk cache stays warm
            t = time.perf_counter()
            out = write_html(name, "flat", [frame], tmp / f"{name}.html")
            times.append(time.perf_counter() - t)
        ours_mb = out.stat().st_size / 1e6

        full = example_robot_data.load(name)
        peer_times = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            rec = HtmlRecorder()
            viz = MeshcatVisualizer(full.model, pin.GeometryModel(), full.visual_model)
            viz.initViewer(viewer=meshcat.Visualizer(window=rec))
            viz.loadViewerModel()
            viz.display(q)
            peer = rec.write(tmp / f"{name}-peer.html")
            peer_times.append(time.perf_counter() - t)
        full_faces = sum(
            g.geometry.num_tris
            for g in full.visual_model.geometryObjects
            if hasattr(g.geometry, "num_tris")
        )
        rows.append(
            (name, sum(len(p.faces) for p in rv.parts), full_faces, ours_mb,
             statistics.median(times), cold, peer.stat().st_size / 1e6,
             statistics.median(peer_times))
        )  # fmt: skip
        print(f"{name} done", file=sys.stderr, flush=True)

    print("| robot | faces shown | faces in meshes | ours: HTML MB | ours: write s | "
          "ours: cold mesh build s | pinocchio MeshcatVisualizer (full meshes): HTML MB | "
          "its write s |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.2f} | {r[4]:.2f} | {r[5]:.1f} | {r[6]:.1f} | "
              f"{r[7]:.2f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
