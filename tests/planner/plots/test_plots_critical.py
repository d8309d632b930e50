"""Smoke tests: the critical-curve plots and the region CLI's --curves flag write real PNGs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from stability import load_stance

STANCE = Path(__file__).resolve().parents[3] / "examples" / "stances" / "ii_uneven_mu0.2.json"
PNG = b"\x89PNG\r\n\x1a\n"


def test_write_curve_plots(tmp_path):
    from planner.plots.critical import write_curve_plots

    paths = write_curve_plots(load_stance(STANCE), tmp_path / "s.png")
    assert [p.name for p in paths] == ["s-P.png", "s-curves.png", "s-polyhedral.png"]
    for p in paths:
        assert p.read_bytes()[:8] == PNG


def test_region_cli_curves_flag(tmp_path):
    out = tmp_path / "r.png"
    cmd = [
        sys.executable,
        "-m",
        "planner.cli.main",
        "region",
        str(STANCE),
        "--plot",
        str(out),
        "--curves",
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    for suffix in ("-P.png", "-curves.png", "-polyhedral.png"):
        assert (tmp_path / f"r{suffix}").read_bytes()[:8] == PNG
