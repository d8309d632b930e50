"""Can this robot stand here? A posture check on rough terrain, and a scene to look at.

Run:  .venv/bin/python examples/check_standing.py [--robot a1] [--out out/example]
Puts the robot's standing pose on rough terrain with a slippery patch, checks the posture with
all four feet and with three, and writes scene.html (open it in a browser).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import robots
from planner.posture import check_posture, standing_on
from planner.terrain import terrain_from_spec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="a1", choices=robots.KNOWN)
    ap.add_argument("--out", default="out/example")
    ap.add_argument("--no-html", action="store_true")
    args = ap.parse_args()

    robot = robots.load(args.robot)
    terrain = terrain_from_spec("rough:seed=3,amplitude=0.04,patch=0.1,-1,1,0,0.25")
    q = standing_on(robot, terrain, (0.0, 0.0))
    report = check_posture(robot, q, terrain)
    print(report)
    three = check_posture(robot, q, terrain, stance=("LF", "RF", "LH"))
    print(
        f"\nwith RH lifted: feasible {three.feasible}, CoM margin {1000 * three.margin:+.1f} mm"
        + ("" if three.feasible else f" ({'; '.join(three.violations)})")
    )

    if not args.no_html:
        from planner.replay.html import ReplayFrame, write_html

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        frame = ReplayFrame(
            0.0, q, report.contacts, report.com, region=report.region, forces=report.forces
        )
        print(f"scene: {write_html(robot.name, terrain, [frame], out / 'scene.html')}")


if __name__ == "__main__":
    main()
