"""The MuJoCo static-stance checker against closed forms (planner/physics.py).

Independent truths: on flat ground the feasible CoM region is the support triangle whatever mu
(so the body tips exactly when the CoM crosses an edge); three contacts on one plane inclined at
angle a hold the body iff mu >= tan(a) (the classic friction angle).
"""

from __future__ import annotations

import subprocess
import sys

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

pytest.importorskip("mujoco")

from planner.sim.stance_check import (
    PhysicsResult,
    com_fall_distance,
    find_fall_threshold,
    stance_model_xml,
    stance_stands,
)
from stability import Contact

TRIANGLE = np.array([[0.0, 0.0], [0.5, 0.05], [0.15, 0.45]])
MASS = 10.0


def flat(mu: float = 0.5) -> list[Contact]:
    return [Contact([x, y, 0.0], [0, 0, 1], mu) for x, y in TRIANGLE]


def slope(angle_deg: float, mu: float) -> tuple[list[Contact], np.ndarray]:
    """Three contacts on the plane z = x tan(a) and a CoM 0.2 m above the plane at the centroid."""
    a = np.radians(angle_deg)
    n = [-np.sin(a), 0.0, np.cos(a)]
    cs = [Contact([x, y, x * np.tan(a)], n, mu) for x, y in TRIANGLE]
    cxy = TRIANGLE.mean(axis=0)
    return cs, np.array([cxy[0], cxy[1], cxy[0] * np.tan(a) + 0.2])


def test_module_imports_without_mujoco() -> None:
    code = (
        "import sys; sys.modules['mujoco'] = None; import planner.sim.stance_check as p\n"
        "try:\n    p.stance_stands([([0, 0, 0], [0, 0, 1], 0.5)], [0, 0, 0.1], 1.0)\n"
        "except ModuleNotFoundError as e:\n    assert 'crawlstance[test]' in str(e), e\n"
        "else:\n    raise SystemExit('no error without mujoco')"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_flat_centroid_stands_still() -> None:
    com = np.r_[TRIANGLE.mean(axis=0), 0.3]
    r = stance_stands(flat(), com, MASS, stop_on_fall=False)
    assert isinstance(r, PhysicsResult)
    assert r.stood and r.fall_time is None
    assert r.displacement < 1e-4  # soft-contact sink only
    assert r.rotation < 1e-4
    assert abs(r.sink) < 1e-5  # starts at the soft contacts' static penetration (about 1 um)
    assert r.simulated == pytest.approx(0.6, abs=1e-3)


@pytest.mark.parametrize("edge", [0, 1, 2])
def test_flat_tips_exactly_at_the_support_triangle_edge(edge: int) -> None:
    """From the centroid along an edge's outward normal the body must start tipping where the
    CoM crosses that edge (closed form: the support triangle), within 1.5 mm."""
    a, b = TRIANGLE[edge], TRIANGLE[(edge + 1) % 3]
    e = b - a
    n = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward for a CCW triangle
    g = TRIANGLE.mean(axis=0)
    to_edge = float((a - g) @ n)
    s = com_fall_distance(flat(0.5), np.r_[g, 0.3], n, MASS, to_edge + 0.03, tol=5e-4)
    assert s == pytest.approx(to_edge, abs=1.5e-3)


def test_flat_outside_tips_over() -> None:
    com = np.array([0.25, -0.03, 0.3])  # 5 cm outside the edge from (0,0) to (0.5,0.05)
    r = stance_stands(flat(), com, MASS, stop_on_fall=False)
    assert not r.stood
    assert r.rotation > 0.1  # it rotated over the edge, not a few micro-radians
    assert r.fall_time is not None and r.fall_time < 0.3


def test_flat_four_contacts_stand() -> None:
    cs = [*flat(), Contact([0.55, 0.5, 0.0], [0, 0, 1], 0.5)]
    assert stance_stands(cs, [0.3, 0.25, 0.25], MASS).stood


@pytest.mark.parametrize("mu", [0.3, 0.6, 1.0])
def test_slope_stands_below_and_slides_above_the_friction_angle(mu: float) -> None:
    angle = np.degrees(np.arctan(mu))
    assert stance_stands(*slope(angle - 1.0, mu), MASS).stood
    r = stance_stands(*slope(angle + 1.0, mu), MASS)
    # It slid (the feet moved along the slope as far as the CoM did) rather than tipped.
    assert not r.stood
    assert r.rotation < 1e-3
    assert r.max_slip == pytest.approx(r.displacement, rel=0.2)
    assert r.sink > 0  # downhill


@pytest.mark.parametrize("mu", [0.5, 0.8])
def test_slope_friction_angle_threshold(mu: float) -> None:
    """Bisection on the slope angle: physics' threshold is atan(mu) within 0.25 degree."""
    th = find_fall_threshold(
        lambda ang: stance_stands(*slope(ang, mu), MASS).stood, 5.0, 60.0, tol=0.05
    )
    assert th == pytest.approx(np.degrees(np.arctan(mu)), abs=0.25)


@pytest.mark.parametrize("mass", [1.0, 100.0])
def test_outcome_does_not_depend_on_mass(mass: float) -> None:
    cs, com = slope(25.0, 0.5)  # atan(0.5) = 26.6 deg: stands
    assert stance_stands(cs, com, mass).stood
    cs, com = slope(28.0, 0.5)
    assert not stance_stands(cs, com, mass).stood


def test_model_mass_and_com() -> None:
    import mujoco

    com = [0.2, 0.1, 0.35]
    m = mujoco.MjModel.from_xml_string(stance_model_xml(flat(), com, 12.5))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert float(m.body_subtreemass[0]) == pytest.approx(12.5)
    assert d.subtree_com[0] == pytest.approx(com)
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.opt.noslip_iterations > 0 and m.opt.impratio >= 10
    assert m.npair == 3  # one sphere-patch pair per contact, nothing else collides
    mujoco.mj_step(m, d)
    assert d.ncon == 3  # in contact from the first step


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mass": 0.0}, "mass"),
        ({"mass": float("nan")}, "mass"),
        ({"com": [0.1, 0.2]}, "com"),
        ({"com": [0.1, np.inf, 0.2]}, "com"),
        ({"duration": -1.0}, "duration"),
        ({"inertia": [1.0, 1.0, 3.0]}, "triangle"),
        ({"inertia": [1.0, -1.0, 1.0]}, "inertia"),
        ({"contacts": []}, "contact"),
        ({"timestep": 0.0}, "timestep"),
        ({"bogus": 1.0}, "bogus"),
    ],
)
def test_bad_input_raises(kwargs: dict, match: str) -> None:
    args = {"contacts": flat(), "com": [0.2, 0.15, 0.3], "mass": MASS, **kwargs}
    with pytest.raises(ValueError, match=match):
        stance_stands(**args)


def test_bad_bracket_raises() -> None:
    with pytest.raises(ValueError, match="bracket"):
        find_fall_threshold(lambda s: False, 0.0, 1.0, 0.1)
    with pytest.raises(ValueError, match="direction"):
        com_fall_distance(flat(), [0.2, 0.15, 0.3], [0, 0, 1], MASS, 0.1)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    pts=hnp.arrays(np.float64, (3, 2), elements=st.floats(-0.3, 0.3)),
    com=hnp.arrays(np.float64, (2,), elements=st.floats(-0.35, 0.35)),
    height=st.floats(0.05, 0.8),
    mu=st.floats(0.2, 1.2),
    z=st.floats(-0.5, 0.5),
)
def test_flat_ground_stands_iff_inside_the_support_triangle(
    pts: np.ndarray, com: np.ndarray, height: float, mu: float, z: float
) -> None:
    """Property (closed form): on level ground, whatever mu and CoM height, the body stands iff
    the CoM is inside the support triangle; points within 3 mm of an edge are not asserted."""
    from stability.geometry import convex_hull, signed_distance

    hull = convex_hull(pts)
    assume(len(hull) == 3)
    area = 0.5 * abs(np.cross(np.r_[hull[1] - hull[0], 0.0], np.r_[hull[2] - hull[0], 0.0])[2])
    assume(area > 0.01)
    margin = float(signed_distance(hull, com[None])[0])
    assume(abs(margin) > 3e-3)
    cs = [Contact([x, y, z], [0, 0, 1], mu) for x, y in hull]
    r = stance_stands(cs, [*com, z + height], MASS)
    assert r.stood == (margin > 0), f"margin {margin:.4f} m: {r}"
