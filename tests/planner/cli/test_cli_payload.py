"""`--payload M@X,Y,Z`: the robot carries it (the check's forces hold the larger weight) and a
bad value is a one-line error naming it (exit 2); the plan JSON's payload field is strict."""

from __future__ import annotations

import json

import numpy as np
import pytest

import robots
from planner.cli import main
from planner.plan import Plan
from stability.errors import InputError


def test_check_with_a_payload_holds_its_weight(capsys) -> None:
    rc = main(["check", "--robot", "a1", "--standing", "--payload", "3.0@0.05,0,0.05", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["feasible"]
    total = np.sum([d["forces"][leg] for leg in d["stance"]], axis=0)
    assert total[2] == pytest.approx((robots.load("a1").mass + 3.0) * 9.81, rel=1e-6)


@pytest.mark.parametrize(
    "value, needle",
    [("-1@0,0,0", "-1"), ("3@0,nan,0", "nan"), ("3@0,0", "3@0,0"), ("abc", "abc")],
)
def test_bad_payload_is_a_one_line_error(capsys, value: str, needle: str) -> None:
    rc = main(["check", "--robot", "solo12", "--standing", "--payload", value])
    err = capsys.readouterr().err
    assert rc == 2
    assert "--payload" in err and needle in err


def test_plan_payload_field_is_strict() -> None:
    base = {
        "robot": "solo12", "terrain": "flat", "margin": 0.01, "dt": 0.1, "start": [0, 0],
        "goal": [1, 0], "status": "reached", "frames": [], "steps": [],
    }  # fmt: skip
    assert Plan.from_dict(base).payload is None
    ok = Plan.from_dict({**base, "payload": {"mass": 2, "point": [0.1, 0, 0]}})
    assert ok.payload == (2.0, (0.1, 0.0, 0.0))
    assert ok.to_dict()["payload"] == {"mass": 2.0, "point": [0.1, 0.0, 0.0]}
    for bad, field in [
        ({"mass": -1, "point": [0, 0, 0]}, "plan.payload.mass"),
        ({"mass": 1, "point": [0, 0]}, "plan.payload.point"),
        ({"mass": 1}, "plan.payload"),
        ("3@0,0,0", "plan.payload"),
    ]:
        with pytest.raises(InputError, match=field):
            Plan.from_dict({**base, "payload": bad})
