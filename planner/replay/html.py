"""Stance scenes and animated replays as one self-contained HTML file (no server, no network).

``write_html(robot_name, terrain, frames, path)`` draws the robot, the terrain, the contacts and
their friction cones, the force-witness arrows, the feasible prism with its exact and polyhedral
cross-sections, and the CoM (green inside the region, red outside) for a sequence of
``ReplayFrame`` (``planner.replay.draw``); with more than one frame the changes are a meshcat
animation (play control in the page's "Animations" menu). ``replay_plan_html`` does the same for
a plan JSON (docs/CONTRACTS.md), after ``planner.replay.plan_frames.check_plan``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from planner.replay.draw import draw_replay
from planner.replay.frame import ReplayFrame, RobotTrack
from planner.replay.overlays import PlanMarks, plan_marks
from planner.replay.plan_frames import check_plan, frames_from_plan

__all__ = ["ReplayFrame", "replay_plan_html", "write_html"]


def write_html(
    robot_name: str,
    terrain: Any,
    frames: Sequence[ReplayFrame],
    path: str | Path,
    polyhedral_edges: Sequence[int] = (8,),
    color_by: str = "height",
    title: str | None = None,
    caption: str = "",
    *,
    tracks: Sequence[RobotTrack] | None = None,
    marks: PlanMarks | None = None,
    chart: dict[str, Any] | None = None,
) -> Path:
    """Write a self-contained HTML page (no server, no network) of the frames.

    Args:
        robot_name: a name ``robots.load`` knows (for example ``"solo12"``).
        terrain: a ``planner.terrain.Terrain`` or a terrain spec string.
        frames: one frame for a still scene, several for an animation (times increasing, s).
        path: output file.
        polyhedral_edges: pyramid sizes whose polyhedral cross-sections are outlined.
        color_by: ``"height"`` or ``"friction"`` for the terrain colours.
        tracks: the robots drawn, each along its own timeline (default: the frames' robot).
        marks: a plan's route and footholds (``planner.replay.overlays.plan_marks``).
        chart: a timeline drawn in the page (``planner.replay.chart``), or None.
    Returns:
        The path written.
    """
    import meshcat

    from planner.replay.html_recorder import HtmlRecorder

    rec = HtmlRecorder()
    vis = meshcat.Visualizer(window=rec)
    info = draw_replay(
        vis, robot_name, terrain, frames, polyhedral_edges, color_by, tracks=tracks, marks=marks
    )
    name = title or f"crawlstance: {robot_name} on {info['terrain_spec']}"
    text = caption or f"{robot_name} | {info['terrain_spec']} | {len(info['frames'])} frame(s)"
    return rec.write(path, title=name, caption=text, chart=chart)


def replay_plan_html(plan: Any, path: str | Path, **kwargs: Any) -> Path:
    """Write the HTML replay of a plan (a dict, a ``planner.plan.Plan`` or a path to its JSON,
    read strictly by ``planner.plan.load_plan`` and checked by ``check_plan``); keyword
    arguments go to ``write_html``."""
    from planner.plan import load_plan

    p = load_plan(plan)
    check_plan(p)
    frames = frames_from_plan(p)
    kwargs.setdefault("marks", plan_marks(p))
    reason = f" ({p.reason})" if p.reason else ""
    caption = kwargs.pop(
        "caption", f"{p.robot} | {p.terrain} | {len(frames)} frames | {p.status}{reason}"
    )
    return write_html(p.robot, p.terrain, frames, path, caption=caption, **kwargs)
