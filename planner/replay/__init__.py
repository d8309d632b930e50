"""meshcat scenes and replays, live or as one self-contained HTML file."""

from planner.replay.frame import ReplayFrame
from planner.replay.html import replay_plan_html, write_html
from planner.replay.live import show_live

__all__ = ["ReplayFrame", "replay_plan_html", "show_live", "write_html"]
