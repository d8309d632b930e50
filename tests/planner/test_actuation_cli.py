"""`crawlstance check` and `crawlstance scene` with the actuation-aware region: the text, the
JSON, ``--no-actuation``, and the scene's own prism (its cross-section checked against the
conic formulation of ``test_actuation.py``, written out from Pinocchio)."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import robots
from planner.cli import main

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent / "replay"))
from replay_support import decode_commands
from test_actuation import REGION_TOL, conic_support, directions

PAYLOAD = "6.0@0.18,0,0"  # solo12: inside the frictional region, outside the actuation-aware one


def run(capsys, *argv: str) -> tuple[int, str]:
    rc = main(list(argv))
    out, _ = capsys.readouterr()
    return rc, out


def test_check_prints_the_actuation_region_torque_table_and_binding_limit(capsys) -> None:
    rc, out = run(capsys, "check", "--robot", "solo12", "--standing", "--payload", PAYLOAD)
    assert rc == 1  # the motors cannot hold it
    assert "actuation-aware region exact" in out and "CoM OUTSIDE it" in out
    # A front knee (the posture is symmetric: either may be named).
    assert re.search(r"binding limit: torque of F[LR]_KFE \((LF|RF)\)", out)
    assert "torque use at the frictional witness forces" in out
    for joint in robots.load("solo12").joint_names:
        assert joint in out
    assert "outside the actuation-aware region" in out  # the violation


def test_check_json_and_no_actuation(capsys) -> None:
    rc, out = run(capsys, "check", "--robot", "solo12", "--standing", "--json")
    d = json.loads(out)
    assert rc == 0 and d["feasible"]
    a = d["actuation"]
    assert a["inside"] and a["area"] <= d["region"]["area"] + REGION_TOL
    assert a["margin"] > 0 and a["use_forces"] == "actuation"
    assert set(a["torque_use"]) == {"LF", "RF", "LH", "RH"}
    assert 0 < a["max_use"] < 1 and a["binding"] in ("friction", "torque")
    total = np.sum([a["forces"][leg] for leg in d["stance"]], axis=0)
    assert total[2] == pytest.approx(robots.load("solo12").mass * 9.81, rel=1e-6)
    rc, out = run(capsys, "check", "--robot", "solo12", "--standing", "--json", "--no-actuation")
    d2 = json.loads(out)
    assert d2["actuation"] is None
    # Everything else is as before.
    for key in ("feasible", "stance", "com", "margin", "forces", "mass", "violations"):
        assert d2[key] == d[key]
    assert d2["region"]["vertices"] == d["region"]["vertices"]


def test_scene_draws_the_actuation_prism_in_its_own_colour(capsys, tmp_path) -> None:
    from planner.replay.scene import ACTUATION, PRISM

    html = tmp_path / "s.html"
    rc, _ = run(
        capsys, "scene", "--robot", "solo12", "--payload", "3.0@0.1,0,0", "--html", str(html)
    )
    assert rc == 0
    cmds = decode_commands(html)
    objs = {c["path"]: c for c in cmds if c["type"] == "set_object"}
    prism = objs["/meshcat/crawlstance/actuation/a0/prism"]
    assert "/meshcat/crawlstance/actuation/a0/outline" in objs
    assert prism["object"]["materials"][0]["color"] == ACTUATION != PRISM
    frictional = objs["/meshcat/crawlstance/region/r0/prism"]
    assert frictional["object"]["materials"][0]["color"] == PRISM

    def xy(obj):
        arr = obj["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
        buf = arr.data if hasattr(arr, "data") else arr
        return np.frombuffer(buf, dtype=np.float32).reshape(-1, 3)[:, :2].astype(float)

    robot = robots.load("solo12").with_payload(3.0, (0.1, 0.0, 0.0))
    from planner.replay.stance import standing_q
    from planner.terrain import terrain_from_spec

    terrain = terrain_from_spec("flat")
    q = standing_q(robot, terrain)
    feet = robot.contact_points(q)
    contacts = [terrain.contact(float(p[0]), float(p[1]), name=leg) for leg, p in feet.items()]
    ds = directions()
    truth = conic_support(robot, q, contacts, ds, robot.mass)
    drawn = np.max(ds @ xy(prism).T, axis=1)
    assert np.all(np.abs(drawn - truth) <= REGION_TOL + 1e-5)  # float32 vertices
    assert np.max(ds @ xy(frictional).T, axis=1).min() > 0
    assert np.all(drawn <= np.max(ds @ xy(frictional).T, axis=1) + 2 * REGION_TOL)
