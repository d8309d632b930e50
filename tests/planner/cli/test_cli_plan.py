"""The plan and demo commands and the example script, run as a user would."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from planner.cli import main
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


# --- hostile input (issue 11) ---------------------------------------------------------------


def _plan(tmp_path, *extra: str) -> list[str]:
    return ["plan", "--robot", "solo12", "--goal", "0.1,0", "--quiet", *extra]


def test_plan_never_writes_over_its_heightmap(tmp_path, capsys):
    import numpy as np

    m = tmp_path / "m.npz"
    np.savez(m, heights=np.zeros((20, 20)), resolution=0.05, origin=np.array([-0.5, -0.5]))
    before = m.read_bytes()
    argv = _plan(tmp_path, "--terrain", f"heightmap:path={m}", "--out", str(m))
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "input" in err and err.count("\n") == 1
    assert m.read_bytes() == before


def test_plan_and_replay_cannot_be_the_same_file(tmp_path, capsys):
    x = tmp_path / "x.json"
    assert main(_plan(tmp_path, "--out", str(x), "--html", str(x))) == 2
    err = capsys.readouterr().err
    assert "--html" in err and "--out" in err and err.count("\n") == 1
    assert not x.exists()


@pytest.mark.parametrize("flag", ["--out", "--html"])
def test_unwritable_outputs_are_refused_before_planning(tmp_path, capsys, flag):
    # IsADirectoryError after the whole plan was computed.
    d = tmp_path / "a_dir"
    d.mkdir()
    out = str(d) if flag == "--out" else str(tmp_path / "p.json")
    html = str(d) if flag == "--html" else str(tmp_path / "r.html")
    t0 = time.perf_counter()
    assert main(_plan(tmp_path, "--out", out, "--html", html)) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "is a directory" in cap.err and cap.err.count("\n") == 1
    assert time.perf_counter() - t0 < 5.0  # refused up front, not after planning
    assert not (tmp_path / "p.json").exists()


def test_negative_goal_coordinates_work_as_written(tmp_path, capsys):
    # argparse took "-0.1,0" for an option: "expected one argument".
    out = tmp_path / "p.json"
    code = main(["plan", "--robot", "solo12", "--goal", "-0.1,0", "--out", str(out), "--quiet"])
    assert code in (0, 1), capsys.readouterr().err
    assert Plan.load(out).goal.tolist() == [-0.1, 0.0]


def test_a_plan_failing_at_the_start_says_so_and_has_no_replay(tmp_path, capsys):
    # It wrote a 0-frame plan, then "plan.frames: expected a non-empty list" and "planned in nan s".
    out, html = tmp_path / "p.json", tmp_path / "r.html"
    argv = ["plan", "--robot", "solo12", "--goal", "0.3,0", "--margin", "0.3", "--quiet"]
    code = main([*argv, "--out", str(out), "--html", str(html)])
    cap = capsys.readouterr()
    assert code == 1
    assert "nan" not in cap.out and "nan" not in cap.err
    assert "expected a non-empty list" not in cap.err
    assert "no frames" in cap.out and "no frames" in cap.err
    plan = Plan.load(out)
    assert plan.status == "failed" and plan.reason and plan.frames == []
    assert not html.exists()
