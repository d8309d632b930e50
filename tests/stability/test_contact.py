"""Contact validation and frames; stance file validation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stability import Contact, as_contacts, load_stance
from stability.contact import check_not_collinear


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"position": [np.nan, 0, 0]}, "position"),
        ({"position": [0, np.inf, 0]}, "position"),
        ({"position": [0, 0]}, "position"),
        ({"position": "abc"}, "position"),
        ({"normal": [0, 0, 0]}, "normal"),
        ({"normal": [0, np.nan, 1]}, "normal"),
        ({"normal": [1, 2]}, "normal"),
        ({"mu": 0.0}, "mu"),
        ({"mu": -0.5}, "mu"),
        ({"mu": np.nan}, "mu"),
        ({"mu": np.inf}, "mu"),
        ({"mu": "slippery"}, "mu"),
    ],
)
def test_bad_contact_fields_are_named(kwargs, field):
    args = {"position": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.5, "name": "LF"}
    args.update(kwargs)
    with pytest.raises(ValueError, match=field) as exc:
        Contact(**args)
    assert "LF" in str(exc.value)


@settings(max_examples=40, deadline=None)
@given(n=st.tuples(*[st.floats(-5, 5)] * 3).filter(lambda v: np.linalg.norm(v) > 1e-3))
def test_normal_is_normalised_and_frame_is_right_handed(n):
    c = Contact([0, 0, 0], n, 0.7)
    assert np.linalg.norm(c.normal) == pytest.approx(1.0)
    np.testing.assert_allclose(c.normal, np.array(n) / np.linalg.norm(n))
    R = c.frame()
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], c.normal)


@settings(max_examples=40, deadline=None)
@given(tilt=st.floats(0, np.pi), mu=st.floats(0.05, 3.0))
def test_upward_and_vertical_flags_against_angles(tilt, mu):
    c = Contact([0, 0, 0], [np.sin(tilt), 0, np.cos(tilt)], mu)
    half = np.arctan(mu)
    if abs(tilt - half) > 1e-9:
        assert c.holds_vertical == (tilt < half)
    if abs(tilt - (np.pi / 2 - half)) > 1e-9:
        assert c.is_upward == (tilt < np.pi / 2 - half)


def test_downward_normal_is_accepted():
    c = Contact([0, 0, 1], [0, 0, -1], 0.5)
    assert not c.is_upward and not c.holds_vertical


def test_as_contacts_names_the_index():
    with pytest.raises(ValueError, match="contact 1"):
        as_contacts([([0, 0, 0], [0, 0, 1], 0.5), {"position": [0, 0, 0], "mu": 1}])
    cs = as_contacts([([0, 0, 0], [0, 0, 2], 0.5), {"position": [1, 0, 0], "normal": [0, 0, 1],
                                                       "mu": 0.3, "name": "RF"}])  # fmt: skip
    assert cs[1].name == "RF" and cs[0].normal[2] == 1.0


def test_collinear_and_coincident_checks_are_relative():
    def cs(xy):
        return [Contact([x, y, 0], [0, 0, 1], 0.5) for x, y in xy]

    with pytest.raises(ValueError, match="collinear"):
        check_not_collinear(cs([(0, 0), (1, 1), (2, 2)]))
    with pytest.raises(ValueError, match="coincide"):
        check_not_collinear(cs([(0.2, 0.2)] * 3))
    # A 1 micrometre triangle is a valid (tiny) stance: no absolute threshold.
    check_not_collinear(cs([(0, 0), (1e-6, 0), (0, 1e-6)]))


def test_stance_files(tmp_path):
    p = tmp_path / "s.json"
    p.write_text(json.dumps({"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1], "mu": 1}]}))
    assert len(load_stance(p)) == 1
    for text, field in [
        ("{", "not valid JSON"),
        ('{"contacts": {}}', "contacts"),
        ('{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1]}]}', "mu"),
        ('{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1], "mu": [1]}]}', "mu"),
    ]:
        p.write_text(text)
        with pytest.raises(ValueError, match=field):
            load_stance(p)
    with pytest.raises(ValueError, match="cannot read"):
        load_stance(tmp_path / "missing.json")
