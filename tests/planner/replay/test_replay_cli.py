"""`crawlstance scene` and `crawlstance replay` end to end (no browser: embedded commands)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from replay_support import decode_commands, plan_dict, walk_frames

import robots
from planner.cli import main
from planner.terrain import terrain_from_spec


def test_scene_standing_on_rough_terrain(tmp_path, capsys):
    out = tmp_path / "scene.html"
    spec = "rough:seed=3,amplitude=0.05"
    assert (
        main(["scene", "--robot", "solo12", "--terrain", spec, "--standing", "--html", str(out)])
        == 0
    )
    assert "wrote" in capsys.readouterr().out
    assert out.stat().st_size <= 5e6
    cmds = decode_commands(out)
    terrain = terrain_from_spec(spec)
    # The stance contacts are on the terrain surface (the terrain's own height function).
    points = [
        np.array(c["matrix"]).reshape(4, 4).T[:3, 3]
        for c in cmds
        if c["type"] == "set_transform" and c["path"].endswith("/point")
    ]
    assert len(points) == 4
    for p in points:
        assert p[2] == pytest.approx(float(terrain.height(p[0], p[1])), abs=1e-9)
    # The standing pose is feasible: the CoM is drawn green.
    vis = {
        c["path"]: c["value"]
        for c in cmds
        if c["type"] == "set_property" and c["property"] == "visible"
    }
    assert vis["/meshcat/crawlstance/com/inside"] is True


def test_scene_from_a_q_file_and_a_three_leg_stance(tmp_path):
    robot = robots.load("solo12")
    qfile = tmp_path / "q.json"
    qfile.write_text(json.dumps({"q": np.asarray(robot.q_standing).tolist()}))
    out = tmp_path / "q.html"
    args = [
        "scene",
        "--robot",
        "solo12",
        "--terrain",
        "flat",
        "--q",
        str(qfile),
        "--stance",
        "LF,RF,LH",
    ]
    assert main([*args, "--html", str(out), "--edges", "4,8", "--color-by", "friction"]) == 0
    paths = {c["path"] for c in decode_commands(out) if c["type"] == "set_object"}
    assert {p.split("/")[-2] for p in paths if p.endswith("/cone")} == {"LF", "RF", "LH"}
    assert any(p.endswith("/polyhedral4") for p in paths)
    assert any(p.endswith("/polyhedral8") for p in paths)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "nobody"], "--robot"),
        (["--robot", "solo12", "--terrain", "lava"], "terrain"),
        (["--robot", "solo12", "--edges", "2"], "--edges"),
        (["--robot", "solo12", "--at", "1"], "--at"),
    ],
)
def test_scene_user_errors_exit_2_with_one_line(tmp_path, capsys, args, message):
    assert main(["scene", *args, "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_scene_bad_q_file(tmp_path, capsys):
    qfile = tmp_path / "q.json"
    qfile.write_text("[1, 2, 3]")
    assert (
        main(["scene", "--robot", "solo12", "--q", str(qfile), "--html", str(tmp_path / "x.html")])
        == 2
    )
    assert "nq = 19" in capsys.readouterr().err


def test_replay_command_on_a_plan_json(tmp_path, capsys):
    robot = robots.load("solo12")
    frames = walk_frames(robot, n=6)
    plan = plan_dict(frames, status="failed", reason="test plan")
    src = tmp_path / "plan.json"
    src.write_text(json.dumps(plan))
    out = tmp_path / "plan.html"
    assert main(["replay", str(src), "--html", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    text = out.read_text()
    assert "failed (test plan)" in text
    anim = next(c for c in decode_commands(out) if c["type"] == "set_animation")
    base = next(a for a in anim["animations"] if "/robot/" in a["path"])
    times = [k["time"] / base["clip"]["fps"] for k in base["clip"]["tracks"][0]["keys"]]
    # Key frames are frames kept (never new times): the first, the last, some between.
    frame_t = np.array([fr.t for fr in frames])
    assert times[0] == pytest.approx(frame_t[0]) and times[-1] == pytest.approx(frame_t[-1])
    assert all(np.abs(frame_t - t).min() < 1e-5 for t in times)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["replay", str(bad), "--html", str(tmp_path / "b.html")]) == 2


# --- hostile input (issue 11) ---------------------------------------------------------------


def _edited_plan(edit: str) -> dict:
    robot = robots.load("a1")
    plan = plan_dict(walk_frames(robot, n=4), robot="a1")
    if edit == "robot":
        assert robots.load("go1").nq == robot.nq  # same nq: only the CoM check can tell
        plan["robot"] = "go1"
    elif edit == "com":
        for f in plan["frames"]:
            f["com"] = [100.0, 0.0, 0.0]
    elif edit == "q0":
        plan["frames"][0]["q"][0] = 1e300
    return plan


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        ("robot", "go1's CoM at frames[0].q"),
        ("com", "frames[0].com = (100, 0, 0)"),
        ("q0", "frames[0].q[0:3] = (1e+300"),
    ],
)
def test_replay_refuses_a_plan_that_contradicts_itself(tmp_path, capsys, edit, needle):
    # Each was drawn without a word: a plan must agree with itself (Pinocchio's CoM of its q,
    # values in a sane range).
    src = tmp_path / "plan.json"
    src.write_text(json.dumps(_edited_plan(edit)))
    out = tmp_path / "plan.html"
    assert main(["replay", str(src), "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert "contradicts itself" in err and needle in err and err.count("\n") == 1
    assert not out.exists()


def test_the_unedited_plan_replays(tmp_path, capsys):
    src = tmp_path / "plan.json"
    src.write_text(json.dumps(_edited_plan("none")))
    assert main(["replay", str(src), "--html", str(tmp_path / "p.html")]) == 0


def test_replay_never_writes_over_its_plan(tmp_path, capsys):
    src = tmp_path / "x.json"
    src.write_text(json.dumps(_edited_plan("none")))
    before = src.read_bytes()
    assert main(["replay", str(src), "--html", str(tmp_path / "." / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "input" in err and err.count("\n") == 1
    assert src.read_bytes() == before


def test_replay_to_a_directory_is_a_one_line_error(tmp_path, capsys):
    src = tmp_path / "x.json"
    src.write_text(json.dumps(_edited_plan("none")))
    assert main(["replay", str(src), "--html", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "is a directory" in err and err.count("\n") == 1


def test_replay_of_a_binary_file_names_it(tmp_path, capsys):
    src = tmp_path / "x.json"
    src.write_bytes(b"\xff\x00\x01")
    assert main(["replay", str(src), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert str(src) in err and "UTF-8" in err and err.count("\n") == 1


def test_scene_reads_q_files_like_check_does(tmp_path, capsys):
    # Two read_q: `check` took .npy, `scene` only JSON or text.
    robot = robots.load("solo12")
    np.save(tmp_path / "q.npy", robot.q_standing)
    out = tmp_path / "s.html"
    args = ["scene", "--robot", "solo12", "--q", str(tmp_path / "q.npy"), "--html", str(out)]
    assert main(args) == 0, capsys.readouterr().err
    assert out.stat().st_size > 10_000


def test_scene_accepts_every_robot_robots_load_knows(tmp_path, capsys):
    out = tmp_path / "s.html"
    assert main(["scene", "--robot", "b1_z1", "--html", str(out)]) == 0, capsys.readouterr().err
    assert out.stat().st_size > 10_000
