"""The navigation courses (issue 12): terrains, start and goal poses, sized for each robot.

World frame, z up, metres; yaws in radians. Every course is laid out in units of the robot's
standing footprint (``robot_footprint``: length ``fl`` along the body, width ``fw``) and leg
length ``L``, so a course asks the same of a small and a large robot: a U-turn (the goal
behind the robot), a slalom between tall blocks, a passage between two walls, a turn on a 15
degree cross slope, stairs approached at 30 degrees of yaw, a slippery patch to go around,
standing on stairs and on stones at the start, and a dead end (no route: the plan must fail
fast with a reason naming the wall). ``tests/planner/crawl/test_courses.py`` checks them,
``benchmarks/bench_navigation.py`` measures them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.crawl.route_search import robot_footprint
from robots import Robot

#: the robots of the course suite
COURSE_ROBOTS = ("solo12", "solo8", "anymal", "a1", "go2")
#: height (m) of a wall or a tall block: above every robot's step
WALL = 0.8


@dataclass(frozen=True)
class Course:
    """One course: ``spec`` (terrain spec), ``start`` and ``goal`` ((x, y, yaw); m, rad),
    ``reachable`` (False: there is no route and the plan must fail naming ``blocked``, a
    phrase its reason contains), ``obstacles`` (True when a fixed-heading walk straight at
    the goal is not expected to work: blocks, walls, keep-outs, slippery patches), ``turns``
    (True when the body must turn or move sideways on the way: a robot with sagittal legs,
    which can do neither with its feet down, must refuse it)."""

    name: str
    spec: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    reachable: bool = True
    obstacles: bool = False
    blocked: str = ""
    turns: bool = False


def _r(v: float) -> str:
    return f"{v:.3f}".rstrip("0").rstrip(".")


def _block(x0: float, y0: float, x1: float, y1: float, top: float) -> str:
    return "block=" + ",".join(_r(v) for v in (x0, y0, x1, y1, top))


def courses_for(robot: Robot) -> dict[str, Course]:
    """Every course, sized for ``robot`` (name -> ``Course``)."""
    fl, fw = robot_footprint(robot)
    chain = robot.foot_frames_positions(robot.q_standing)
    base_z = float(robot.q_standing[2])
    leg = base_z - min(float(p[2]) for p in chain.values())  # standing height of the base (m)
    deg = math.pi / 180.0
    out: dict[str, Course] = {}

    def add(c: Course) -> None:
        out[c.name] = c

    add(Course("u-turn", "flat", (0.0, 0.0, 0.0), (-1.2 * fl, 0.0, math.pi), turns=True))
    t = 0.15  # m, thickness of a block or a wall
    a = 1.0 * fl
    b = a + t + 1.8 * fl  # room to cross over between the blocks
    add(
        Course(
            "slalom",
            "flat:"
            + _block(a, -0.25 * fw, a + t, 4 * fw, WALL)
            + ","
            + _block(b, -4 * fw, b + t, 0.25 * fw, WALL),
            (0.0, 0.0, 0.0),
            (b + t + 1.0 * fl, 0.0, 0.0),
            obstacles=True,
            turns=True,
        )
    )
    half = 0.5 * fw + 0.08  # a passage 16 cm wider than the footprint
    x0, x1 = 1.0 * fl, 2.5 * fl
    add(
        Course(
            "passage",
            "flat:"
            + _block(x0, half, x1, half + t, WALL)
            + ","
            + _block(x0, -half - t, x1, -half, WALL)
            + f",keepout={_r(0.3 * fl)},{_r(-half - 0.4)},{_r(0.8 * fl)},{_r(-half - 0.1)}",
            (0.0, 0.6 * fw, 0.0),
            (x1 + 0.8 * fl, 0.0, 0.0),
            obstacles=True,
            turns=True,
        )
    )
    add(
        Course(
            "cross-slope-turn",
            "slope:angle=15,direction=90",
            (0.0, 0.0, 0.0),
            (1.0 * fl, 0.4 * fl, 90 * deg),
            turns=True,
        )
    )
    rise, run = round(0.15 * leg, 3), round(max(0.25, 0.9 * fl), 3)
    yaw = 30 * deg
    d = 0.6 * fl + 2.0 * run  # along the stairs' axis
    add(
        Course(
            "stairs-30deg",
            f"stairs:rise={_r(rise)},run={_r(run)},start={_r(0.6 * fl)},steps=2",
            (0.0, 0.0, yaw),
            (d, d * math.tan(yaw), yaw),
        )
    )
    p0, p1 = 0.8 * fl, 1.8 * fl
    add(
        Course(
            "slippery-patch",
            f"flat:patch={_r(p0)},{_r(-0.8 * fw)},{_r(p1)},{_r(0.8 * fw)},0.05",
            (0.0, 0.0, 0.0),
            (p1 + 0.8 * fl, 0.0, 0.0),
            obstacles=True,
            turns=True,
        )
    )
    # Standing on the stairs: the first riser under the robot's middle, walking on up.
    add(
        Course(
            "start-on-stairs",
            f"stairs:rise={_r(rise)},run={_r(run)},start=0,steps=3",
            (0.0, 0.0, 0.0),
            (1.0 * fl, 0.0, 0.0),
        )
    )
    size = round(max(0.12, 0.35 * fw), 3)
    add(
        Course(
            "start-on-stones",
            f"stones:size={_r(size)},gap=0.04,start=-5,end={_r(1.6 * fl)}",
            (0.0, 0.0, 0.0),
            (1.2 * fl, 0.0, 0.0),
        )
    )
    w = 1.8 * fl
    add(
        Course(
            "dead-end",
            f"flat:bounds=-1,{_r(w + 1.5)},-1.5,1.5,"
            + _block(w, -20, w + t, 20, WALL)
            + ","
            + _block(0.5 * fl, half, w, half + t, WALL)
            + ","
            + _block(0.5 * fl, -half - t, w, -half, WALL),
            (0.0, 0.0, 0.0),
            (w + t + 1.2 * fl, 0.0, 0.0),
            reachable=False,
            obstacles=True,
            blocked=f"a block {WALL:.2f} m tall",
        )
    )
    return out


COURSE_NAMES = (
    "u-turn",
    "slalom",
    "passage",
    "cross-slope-turn",
    "stairs-30deg",
    "slippery-patch",
    "start-on-stairs",
    "start-on-stones",
    "dead-end",
)

__all__ = ["COURSE_NAMES", "COURSE_ROBOTS", "WALL", "Course", "courses_for"]
