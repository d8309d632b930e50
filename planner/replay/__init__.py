"""meshcat scenes and replays, live or as one self-contained HTML file."""

from planner.replay.html import *  # noqa: F403
from planner.replay.html import ReplayFrame, replay_plan_html, show_live, write_html

__all__ = ["ReplayFrame", "replay_plan_html", "show_live", "write_html"]
