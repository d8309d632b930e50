"""A meshcat server that listens on 127.0.0.1 only, and stops with the command that started it.

meshcat 0.3.2's ``ZMQWebSocketBridge`` binds ZeroMQ to its ``host`` (127.0.0.1) but starts
tornado with ``app.listen(port)``, which listens on every interface. Here the bridge's
application listens with ``address=host``. ``python -m planner.replay.live_server`` runs such a
server
and prints ``zmq_url=...`` and ``web_url=...`` like meshcat's own; ``local_server()`` starts it as
a child process and kills it (its whole process group) on exit, Ctrl-C included.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass

HOST = "127.0.0.1"


@dataclass
class LocalServer:
    process: subprocess.Popen
    zmq_url: str
    web_url: str


def _bridge_class():
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen

            def listen_local(port, **kwargs):
                kwargs.setdefault("address", self.host)
                return listen(port, **kwargs)

            app.listen = listen_local  # used by the bridge's port search
            return app

    return LocalBridge


def main() -> None:
    """Run a 127.0.0.1-only meshcat server until SIGINT/SIGTERM."""
    bridge = _bridge_class()(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


@contextlib.contextmanager
def local_server(timeout: float = 30.0) -> Iterator[LocalServer]:
    """Start ``python -m planner.replay.live_server`` and yield its URLs; always stop it
    afterwards."""
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "planner.replay.live_server"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: a Ctrl-C reaches us, we stop it
    )
    try:
        zmq_url = web_url = None
        deadline = time.monotonic() + timeout
        assert proc.stdout is not None
        while (zmq_url is None or web_url is None) and time.monotonic() < deadline:
            line = proc.stdout.readline().decode("utf-8", "replace").strip()
            if not line and proc.poll() is not None:
                break
            if line.startswith("zmq_url="):
                zmq_url = line.split("=", 1)[1]
            elif line.startswith("web_url="):
                web_url = line.split("=", 1)[1]
        if zmq_url is None or web_url is None:
            raise RuntimeError(f"the meshcat server did not start (exit code {proc.poll()})")
        yield LocalServer(proc, zmq_url, web_url)
    finally:
        stop(proc)


def stop(proc: subprocess.Popen, grace: float = 3.0) -> None:
    """Terminate the server's process group, then kill it if it lingers."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(grace)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(grace)
    if proc.stdout is not None:
        proc.stdout.close()


def wait(seconds: float | None) -> None:
    """Block for ``seconds`` (None: forever); Ctrl-C raises KeyboardInterrupt as usual."""
    if seconds is None:
        while True:
            time.sleep(3600)
    time.sleep(max(0.0, float(seconds)))


if __name__ == "__main__":
    main()
