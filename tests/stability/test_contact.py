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
    with pytest.raises(ValueError, match=r"missing\.json: no such file"):
        load_stance(tmp_path / "missing.json")


@pytest.mark.parametrize(
    "contact, field",
    [
        ({"position": ["0", "0", "0"], "normal": [0, 0, 1], "mu": 0.5}, "position"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "mu": "0.2"}, "mu"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "mu": True}, "mu"),
        ({"position": [0, 0, 0], "normal": [0, 0, True], "mu": 0.5}, "normal"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "mu": None}, "mu"),
        ({"position": [0, 0], "normal": [0, 0, 1], "mu": 0.5}, "position"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.5, "name": 3}, "name"),
    ],
)
def test_stance_json_values_are_never_coerced(tmp_path, contact, field):
    """Before: positions as strings, "mu": "0.2" and "mu": true (run as 1.0) were accepted."""
    from stability import InputError

    good = {"position": [1, 0, 0], "normal": [0, 0, 1], "mu": 0.5}
    p = tmp_path / "s.json"
    p.write_text(json.dumps({"contacts": [good, contact]}))
    with pytest.raises(InputError, match=rf"contacts\[1\].*{field}"):
        load_stance(p)


def test_one_tangent_frame_everywhere():
    """Contact.frame, cones.frames and the pyramid generators use cones.tangent_frame."""
    from stability.cones import frames, generators, tangent_frame

    rng = np.random.default_rng(4)
    for n in [*rng.normal(size=(20, 3)), [0, 0, 1], [1, 0, 0], [0, -1, 0], [1, 1, 1]]:
        c = Contact([0, 0, 0], n, 0.7)
        s, t = tangent_frame(c.normal)
        R = np.column_stack((s, t, c.normal))
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_array_equal(c.frame(), R)
        np.testing.assert_allclose(frames(c.normal)[0], R, atol=1e-15)
        g = generators([c], 4)[0]  # generator j = n + mu (cos th_j s + sin th_j t)
        np.testing.assert_allclose(g[:, 0], c.normal + 0.7 * s, atol=1e-12)
        np.testing.assert_allclose(g[:, 1], c.normal + 0.7 * t, atol=1e-12)
