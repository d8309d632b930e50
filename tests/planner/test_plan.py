"""Plan JSON: round trip and validation errors that name the bad field."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.plan import Frame, FrameContact, Plan, Step, load_plan

NQ = 19


def _frame(i: int, phase: str = "stand") -> Frame:
    legs = ["LF", "RF", "LH", "RH"] if phase != "swing" else ["LF", "RF", "LH"]
    q = np.zeros(NQ)
    q[6] = 1.0
    q[2] = 0.23
    contacts = [
        FrameContact(leg, np.array([0.1 * k, 0.2, 0.0]), np.array([0, 0, 1.0]), 0.6)
        for k, leg in enumerate(legs)
    ]
    return Frame(
        0.02 * i,
        q,
        phase,
        legs,
        contacts,
        np.array([0.0, 0.0, 0.2]),
        0.03,
        np.array([0.1, 0.1, 0.02]) if phase == "swing" else None,
    )


def _plan() -> Plan:
    frames = [_frame(0), _frame(1, "shift"), _frame(2, "swing"), _frame(3, "stand")]
    steps = [Step("RH", np.array([0.05, -0.15, 0.0]), lift_off_margin=0.03)]
    return Plan(
        "solo12",
        "flat",
        0.02,
        0.02,
        np.zeros(2),
        np.array([0.3, 0.0]),
        "reached",
        None,
        frames,
        steps,
    )


def test_round_trip_through_a_file(tmp_path):
    plan = _plan()
    path = plan.save(tmp_path / "sub" / "plan.json")
    raw = json.loads(path.read_text())
    # The contract's top-level and frame fields are all there.
    assert {
        "robot",
        "terrain",
        "margin",
        "dt",
        "start",
        "goal",
        "status",
        "reason",
        "frames",
        "steps",
    } <= set(raw)
    assert {"t", "q", "phase", "stance", "contacts", "com", "margin"} <= set(raw["frames"][0])
    assert set(raw["steps"][0]) >= {"leg", "foothold"}
    back = Plan.load(path, nq=NQ)
    assert back.to_dict() == raw
    assert back.frames[2].swing_foot is not None
    assert load_plan(raw).to_dict() == raw


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d.pop("robot"), "'robot'"),
        (lambda d: d.__setitem__("dt", -1), "plan.dt"),
        (lambda d: d.__setitem__("status", "done"), "plan.status"),
        (lambda d: d.__setitem__("start", [0.0]), "plan.start"),
        (
            lambda d: (d.__setitem__("status", "failed"), d.__setitem__("reason", None)),
            "plan.reason",
        ),
        (lambda d: d["frames"][1].__setitem__("t", 0.5), "plan.frames[1].t"),
        (lambda d: d["frames"][1]["q"].pop(), "plan.frames[1].q"),
        (lambda d: d["frames"][1]["q"].__setitem__(6, 2.0), "plan.frames[1].q"),
        (lambda d: d["frames"][0].__setitem__("phase", "walk"), "plan.frames[0].phase"),
        (lambda d: d["frames"][2]["stance"].append("RH"), "plan.frames[2].stance"),
        (lambda d: d["frames"][0]["stance"].__setitem__(0, "XX"), "plan.frames[0].stance[0]"),
        (
            lambda d: d["frames"][0]["contacts"][1].__setitem__("mu", 0),
            "plan.frames[0].contacts[1].mu",
        ),
        (
            lambda d: d["frames"][0]["contacts"][1].__setitem__("normal", [0, 0, 2]),
            "plan.frames[0].contacts[1].normal",
        ),
        (lambda d: d["frames"][0]["contacts"].pop(), "plan.frames[0].contacts"),
        (lambda d: d["frames"][3].__setitem__("com", [0, "a", 0]), "plan.frames[3].com"),
        (lambda d: d["frames"][3].__setitem__("margin", float("nan")), "plan.frames[3].margin"),
        (lambda d: d["steps"][0].__setitem__("foothold", [1, 2]), "plan.steps[0].foothold"),
        (lambda d: d["steps"][0].pop("leg"), "plan.steps[0]"),
    ],
)
def test_bad_fields_are_named(mutate, field):
    d = copy.deepcopy(_plan().to_dict())
    mutate(d)
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        Plan.from_dict(d, nq=NQ)


def test_not_json_and_not_object(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        Plan.load(p)
    with pytest.raises(ValueError, match="JSON object"):
        Plan.from_dict([1, 2])


@settings(max_examples=30, deadline=None)
@given(
    st.integers(0, 3), st.sampled_from(["t", "q", "phase", "stance", "contacts", "com", "margin"])
)
def test_any_missing_frame_field_is_named(i, key):
    d = copy.deepcopy(_plan().to_dict())
    del d["frames"][i][key]
    with pytest.raises(ValueError, match=rf"plan\.frames\[{i}\]: missing field '{key}'"):
        Plan.from_dict(d)


# --- hostile files (issue 11): one strict reader ------------------------------------------


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[" * 100_000 + "]" * 100_000, "nested deeper"),  # RecursionError
        (None, "digits"),  # a 400-digit margin: OverflowError
        (None, "margin: expected a finite number"),  # NaN is not JSON: the field is named
    ],
)
def test_plan_files_are_read_strictly(tmp_path, text, needle):
    d = _plan().to_dict()
    if text is None and needle == "digits":
        text = json.dumps(d).replace('"margin": 0.03', '"margin": ' + "1" * 400)
        assert "1" * 400 in text
    elif text is None:
        text = json.dumps(d).replace('"margin": 0.03', '"margin": NaN')
        assert "NaN" in text
    p = tmp_path / "p.json"
    p.write_text(text)
    with pytest.raises(ValueError, match=needle) as info:
        Plan.load(p)
    assert str(p) in str(info.value)


def test_binary_plan_file_names_the_file(tmp_path):
    p = tmp_path / "p.json"
    p.write_bytes(b"\xff\xfe\x00plan")
    with pytest.raises(ValueError, match="UTF-8") as info:
        Plan.load(p)
    assert str(p) in str(info.value)


def test_numbers_too_large_for_a_float_are_a_field_error():
    d = _plan().to_dict()
    d["frames"][0]["contacts"][0]["mu"] = 10**400
    with pytest.raises(ValueError, match=r"frames\[0\]\.contacts\[0\]\.mu"):
        Plan.from_dict(d)
