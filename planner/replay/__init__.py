"""meshcat scenes and replays, live or as one self-contained HTML file."""

from planner.replay.frame import ReplayFrame, RobotTrack
from planner.replay.html import replay_plan_html, write_html
from planner.replay.live import show_live
from planner.replay.overlays import PlanMarks, plan_marks
from planner.replay.sim_replay import replay_simulation_html

__all__ = [
    "PlanMarks",
    "ReplayFrame",
    "RobotTrack",
    "plan_marks",
    "replay_plan_html",
    "replay_simulation_html",
    "show_live",
    "write_html",
]
