"""`crawlstance check`: wiring, exit codes, file formats and one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import robots
from planner.cli import main


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(["check", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_standing_on_flat_is_feasible(capsys) -> None:
    rc, out, _ = run(capsys, "--robot", "solo12", "--terrain", "flat", "--standing")
    assert rc == 0
    assert out.startswith("solo12 on flat: FEASIBLE")
    assert "stance LF RF LH RH (4 contacts)" in out


def test_json_and_stance(capsys) -> None:
    rc, out, _ = run(
        capsys, "--robot", "anymal", "--terrain", "slope:angle=10", "--standing",
        "--base", "0.1,0.0", "--stance", "LF,RF,RH", "--json",
    )  # fmt: skip
    d = json.loads(out)
    assert d["stance"] == ["LF", "RF", "RH"] and d["terrain"] == "slope:angle=10"
    assert rc == (0 if d["feasible"] else 1)
    # The JSON's forces hold the weight (newtons).
    total = np.sum([d["forces"][leg] for leg in d["stance"]], axis=0) if d["forces"] else None
    if d["feasible"]:
        assert total[2] == pytest.approx(robots.load("anymal").mass * 9.81, rel=1e-6)


def test_q_files(tmp_path, capsys) -> None:
    robot = robots.load("go1")
    q = robot.q_standing.copy()
    q[0] += 0.3
    (tmp_path / "q.json").write_text(json.dumps({"q": q.tolist()}))
    (tmp_path / "list.json").write_text(json.dumps(q.tolist()))
    np.save(tmp_path / "q.npy", q)
    outs = []
    for name in ("q.json", "list.json", "q.npy"):
        rc, out, _ = run(capsys, "--robot", "go1", "--q", str(tmp_path / name), "--json")
        assert rc == 0
        outs.append(json.loads(out))
    assert outs[0]["q"] == outs[1]["q"] == outs[2]["q"]
    assert outs[0]["com"][0] == pytest.approx(robot.com(q)[0])


def test_infeasible_exit_status(tmp_path, capsys) -> None:
    robot = robots.load("a1")
    q = robot.q_standing.copy()
    q[2] += 0.05  # flying
    (tmp_path / "q.json").write_text(json.dumps(q.tolist()))
    rc, out, _ = run(capsys, "--robot", "a1", "--q", str(tmp_path / "q.json"))
    assert rc == 1
    assert "INFEASIBLE" in out and "no foot is on the ground" in out


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--robot", "robodog", "--standing"], "unknown robot 'robodog'"),
        (["--robot", "solo12", "--terrain", "hill", "--standing"], "unknown kind 'hill'"),
        (["--robot", "solo12", "--standing", "--base", "1,2,3,4"], "--base: expected 2, 3 or 6"),
        (["--robot", "solo12", "--standing", "--base", "a,b"], "--base: expected comma"),
        (["--robot", "solo12", "--standing", "--stance", "LF,XX"], "unknown legs"),
        (["--robot", "solo12", "--q", "/nonexistent.json"], "no such file"),
        (["--robot", "solo12", "--standing", "--base", "0,0,3"], "cannot stand"),
    ],
)
def test_user_errors_exit_2(capsys, argv, needle) -> None:
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    assert needle in err and err.count("\n") == 1


def test_bad_q_file(tmp_path, capsys) -> None:
    (tmp_path / "short.json").write_text("[1, 2, 3]")
    (tmp_path / "bad.json").write_text("{nope")
    (tmp_path / "obj.json").write_text('{"x": 1}')
    for name, needle in (
        ("short.json", "expected 19 numbers"),
        ("bad.json", "not valid JSON"),
        ("obj.json", "no field 'q'"),
    ):
        rc, _, err = run(capsys, "--robot", "solo12", "--q", str(tmp_path / name))
        assert rc == 2 and needle in err


# --- hostile input (issue 11) ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        ("bools", "expected numbers"),  # booleans ran as 1.0 rad
        ("strings", "expected numbers"),  # "0.1" was read as 0.1
        ("nested", "expected shape"),  # [[...]] was flattened
        ("deep", "nested deeper"),  # RecursionError
        ("huge", "digits"),  # a 400-digit integer: OverflowError
        ("binary", "not UTF-8"),  # "'utf-8' codec can't decode byte 0xff", no file named
    ],
)
def test_q_files_are_read_strictly(tmp_path, capsys, content, needle) -> None:
    q = robots.load("solo12").q_standing.tolist()
    path = tmp_path / "q.json"
    if content == "bools":
        path.write_text(json.dumps([True] * 3 + q[3:]))
    elif content == "strings":
        path.write_text(json.dumps([str(v) for v in q]))
    elif content == "nested":
        path.write_text(json.dumps([[v] for v in q]))
    elif content == "deep":
        path.write_text("[" * 100_000 + "]" * 100_000)
    elif content == "huge":
        path.write_text(json.dumps(q[:-1])[:-1] + ", " + "9" * 400 + "]")
    else:
        path.write_bytes(b"\xff\xfe[1, 2]")
    rc, out, err = run(capsys, "--robot", "solo12", "--q", str(path))
    assert rc == 2 and out == ""
    assert needle in err and str(path) in err and err.count("\n") == 1


def test_complex_npy_q_is_refused(tmp_path, capsys) -> None:
    q = robots.load("solo12").q_standing.astype(complex)
    np.save(tmp_path / "q.npy", q)
    rc, _, err = run(capsys, "--robot", "solo12", "--q", str(tmp_path / "q.npy"))
    assert rc == 2 and "complex" in err and err.count("\n") == 1


def test_negative_base_coordinates_work_as_written(capsys) -> None:
    # argparse took "-0.05,0" for an option ("expected one argument").
    rc, out, _ = run(capsys, "--robot", "solo12", "--standing", "--base", "-0.05,0", "--json")
    d = json.loads(out)
    assert rc == (0 if d["feasible"] else 1)
    assert d["q"][0] == pytest.approx(-0.05, abs=1e-9)  # the base at x = -5 cm, as written


def test_every_robot_robots_load_knows_is_accepted(capsys) -> None:
    # `check --robot b1_z1` said "unknown robot" while `plan --robot b1_z1` worked.
    assert "b1_z1" in robots.WITH_ARMS
    rc, out, err = run(capsys, "--robot", "b1_z1", "--standing")
    assert rc in (0, 1) and out.startswith("b1_z1 on flat:"), err
