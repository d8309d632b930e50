"""`crawlstance show`: a live meshcat server on 127.0.0.1 only, gone when the command ends.

Checked from outside the process: the kernel's socket tables (/proc/net/tcp, tcp6) for the
listening addresses, an HTTP request for the viewer page, the process table for the server.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(
    not Path("/proc/net/tcp").exists(), reason="needs Linux /proc to inspect sockets"
)


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as /proc shows them) listening on TCP ``port``."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            addr, hexport = f[1].split(":")
            if int(hexport, 16) == port and f[3] == "0A":  # 0A: LISTEN
                out.append(addr)
    return out


def _children(pid: int) -> list[int]:
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                kids.append(int(d.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_show_binds_localhost_only_and_stops_the_server(sig):
    cmd = [sys.executable, "-m", "planner.cli.main", "show", "--robot", "solo12"]
    cmd += ["--terrain", "flat"]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=os.getcwd()
    )
    try:
        line, deadline = "", time.monotonic() + 120
        while "meshcat:" not in line and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line and proc.poll() is not None:
                pytest.fail(f"show exited early: {proc.stderr.read()}")
        m = re.search(r"http://127\.0\.0\.1:(\d+)/static/.*tcp://127\.0\.0\.1:(\d+)", line)
        assert m, f"unexpected announcement: {line!r}"
        web_port, zmq_port = int(m.group(1)), int(m.group(2))
        servers = _children(proc.pid)
        assert len(servers) == 1
        for port in (web_port, zmq_port):
            addrs = _listening(port)
            assert addrs, f"nothing listens on port {port}"
            # 0100007F is 127.0.0.1; no 0.0.0.0 / :: (all interfaces) entry may exist.
            assert set(addrs) == {"0100007F"}, f"port {port} listens on {addrs}"
        with urllib.request.urlopen(f"http://127.0.0.1:{web_port}/static/", timeout=10) as r:
            assert r.status == 200 and b"meshcat" in r.read().lower()
        proc.send_signal(sig)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, proc.stderr.read()
    time.sleep(0.2)
    assert not any(_alive(pid) for pid in servers), "the meshcat server outlived the command"
    assert _listening(web_port) == [] and _listening(zmq_port) == []
