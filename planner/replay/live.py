"""``show_live``: a replay drawn into a meshcat server bound to 127.0.0.1."""

from __future__ import annotations

import contextlib
import io
import signal
from collections.abc import Callable, Sequence
from typing import Any

from planner.replay.draw import draw_replay
from planner.replay.frame import ReplayFrame
from planner.replay.overlays import PlanMarks


def show_live(
    robot_name: str,
    terrain: Any,
    frames: Sequence[ReplayFrame],
    polyhedral_edges: Sequence[int] = (8,),
    color_by: str = "height",
    seconds: float | None = None,
    open_browser: bool = False,
    announce: Callable[[str], Any] = print,
    marks: PlanMarks | None = None,
) -> None:
    """Draw the frames into a meshcat server bound to 127.0.0.1, print its URL and block for
    ``seconds`` (None: until Ctrl-C); the server process is stopped on the way out (normal
    end, Ctrl-C, SIGTERM or an error). ``marks``: a plan's route and footholds
    (``planner.replay.overlays.plan_marks``)."""
    import meshcat

    from planner.replay.live_server import local_server, wait

    def _terminate(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    import zmq
    from meshcat.visualizer import ViewerWindow

    # Sockets made after this never block the interpreter's exit on unsent messages once the
    # server is gone (meshcat's class-wide context uses zmq's default infinite linger).
    ViewerWindow.context.setsockopt(zmq.LINGER, 0)
    previous = signal.signal(signal.SIGTERM, _terminate)
    # A shell starts background jobs with SIGINT ignored, and Python then keeps it ignored: ask
    # for Ctrl-C explicitly so the promise "Ctrl-C stops the server" holds everywhere.
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with local_server() as server:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL too
                vis = meshcat.Visualizer(zmq_url=server.zmq_url)
            draw_replay(vis, robot_name, terrain, frames, polyhedral_edges, color_by, marks=marks)
            announce(f"meshcat: {server.web_url}  (zmq {server.zmq_url}; Ctrl-C to stop)")
            if open_browser:
                import webbrowser

                webbrowser.open(server.web_url, new=2)
            wait(seconds)
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
