"""The plan and demo commands and the example script, run as a user would."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from planner.cli.main import main
from planner.plan import Plan

ROOT = Path(__file__).resolve().parents[3]


def test_plan_command_writes_a_valid_plan_and_replay(tmp_path, capsys):
    out = tmp_path / "plan.json"
    html = tmp_path / "replay.html"
    code = main(
        [
            "plan",
            "--robot",
            "a1",
            "--terrain",
            "rough:seed=4,amplitude=0.02",
            "--goal",
            "0.25,0",
            "--out",
            str(out),
            "--html",
            str(html),
            "--quiet",
        ]
    )
    assert code == 0
    plan = Plan.load(out, nq=19)
    assert plan.status == "reached" and plan.robot == "a1"
    text = capsys.readouterr().out
    assert "reached" in text and str(out) in text
    assert html.stat().st_size > 100_000 and "<html" in html.read_text()[:2000].lower()


def test_plan_command_reports_a_failure_with_status_1(tmp_path, capsys):
    out = tmp_path / "p.json"
    code = main(
        [
            "plan",
            "--robot",
            "solo12",
            "--terrain",
            "flat",
            "--goal",
            "0.3,0",
            "--margin",
            "0.3",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert code == 1
    d = json.loads(out.read_text())
    assert d["status"] == "failed" and "margin" in d["reason"]


def test_bad_user_input_exits_2(tmp_path, capsys):
    assert (
        main(["plan", "--robot", "nosuchbot", "--goal", "1,0", "--out", str(tmp_path / "x")]) == 2
    )
    assert "unknown robot" in capsys.readouterr().err
    assert (
        main(
            [
                "plan",
                "--robot",
                "solo12",
                "--terrain",
                "lava",
                "--goal",
                "1,0",
                "--out",
                str(tmp_path / "x"),
            ]
        )
        == 2
    )


def test_demo_command(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--no-html", "--quiet"]) == 0
    plan = Plan.load(tmp_path / "plan.json")
    assert plan.status == "reached" and plan.robot == "solo12"
    assert "plan.json" in capsys.readouterr().out


def test_example_script_runs(tmp_path):
    res = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "plan_crawl.py"),
            "--out",
            str(tmp_path),
            "--no-html",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert "lift LH" in res.stdout and "reached" in res.stdout
    assert Plan.load(tmp_path / "plan.json").status == "reached"
