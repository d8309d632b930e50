"""check_posture against closed forms (support polygons on flat ground, plane distances),
an independent optimiser (foot-to-surface distance), Newton-Euler on the force witness, and the
stability module run on contacts built here from the terrain."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize

import robots
from planner.posture import check_posture, foot_contact, standing_on
from planner.terrain import terrain_from_spec
from stability import Contact, feasible_region
from stability.errors import InputError

REGION_TOL = 1e-4  # the exact region's certified tolerance (check_posture's default)
G = 9.81


def signed_distance_convex(poly: np.ndarray, p: np.ndarray) -> float:
    """Signed distance from p to the convex hull of ``poly`` (positive inside), by brute force
    over its edges (independent of stability.geometry)."""
    from scipy.spatial import ConvexHull

    hull = poly[ConvexHull(poly).vertices]  # CCW
    best_out = math.inf
    inside = True
    edge_dists = []
    for a, b in itertools.pairwise([*hull, hull[0]]):
        e = b - a
        n = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward for CCW
        s = float((p - a) @ n)
        edge_dists.append(-s)
        if s > 0:
            inside = False
        t = np.clip((p - a) @ e / (e @ e), 0, 1)
        best_out = min(best_out, float(np.linalg.norm(p - (a + t * e))))
    return min(edge_dists) if inside else -best_out


def triangle_contains(tri: np.ndarray, p: np.ndarray) -> bool:
    """Barycentric test."""
    a, b, c = tri
    m = np.column_stack((b - a, c - a))
    u, v = np.linalg.solve(m, p - a)
    return bool(u >= 0 and v >= 0 and u + v <= 1)


def check_newton_euler(report, robot: robots.Robot) -> None:
    """The witness forces hold the robot: sum f = m g e_z, sum (p - com) x f = 0, in cones."""
    f = np.array([report.forces[c.name] for c in report.contacts])
    p = np.array([c.position for c in report.contacts])
    weight = robot.mass * G
    np.testing.assert_allclose(f.sum(axis=0), [0, 0, weight], atol=1e-6 * weight)
    torque = np.cross(p - report.com, f).sum(axis=0)
    np.testing.assert_allclose(torque, 0, atol=1e-6 * weight)
    for c, fi in zip(report.contacts, f, strict=True):
        fn = fi @ c.normal
        ft = np.linalg.norm(fi - fn * c.normal)
        assert fn >= -1e-9 * weight and ft <= c.mu * fn + 1e-7 * weight


@pytest.mark.parametrize("name", robots.KNOWN + robots.WITH_ARMS)
def test_standing_on_flat_ground(name: str) -> None:
    robot = robots.load(name)
    q = robot.q_standing
    com_xy = robot.com(q)[:2]
    feet = robot.contact_points(q)
    rep = check_posture(robot, q, "flat")
    assert rep.stance == robots.LEGS, "every foot touches z = 0"
    assert rep.feasible, str(rep)
    poly = np.array([feet[leg][:2] for leg in robots.LEGS])
    true_margin = signed_distance_convex(poly, com_xy)
    assert rep.margin <= true_margin + 1e-9
    assert rep.margin >= true_margin - REGION_TOL - 1e-9
    check_newton_euler(rep, robot)
    # Every 3-foot stance: feasible exactly when its support triangle holds the CoM.
    for legs in itertools.combinations(robots.LEGS, 3):
        tri = np.array([feet[leg][:2] for leg in legs])
        rep3 = check_posture(robot, q, "flat", stance=legs)
        assert rep3.stance == legs
        true3 = signed_distance_convex(tri, com_xy)
        assert rep3.margin <= true3 + 1e-9
        assert rep3.margin >= true3 - REGION_TOL - 1e-9
        if triangle_contains(tri, com_xy) and true3 > REGION_TOL:
            assert rep3.feasible, str(rep3)
            check_newton_euler(rep3, robot)
        elif not triangle_contains(tri, com_xy):
            assert not rep3.feasible and rep3.margin < 0
            assert any("outside the feasible region" in v for v in rep3.violations)
            assert rep3.forces == {}


def place_feet(robot, terrain, base_xyz, rpy, offsets):
    """IK onto terrain contacts built here: returns q and the contacts."""
    contacts = {}
    for leg, (dx, dy) in offsets.items():
        contacts[leg] = terrain.contact(base_xyz[0] + dx, base_xyz[1] + dy, name=leg)
    res = robot.leg_ik(
        base_xyz,
        rpy,
        {leg: c.position for leg, c in contacts.items()},
        normals={leg: c.normal for leg, c in contacts.items()},
    )
    assert res.success, res.message
    return res.q, contacts


@pytest.mark.parametrize(
    ("name", "spec"),
    [
        ("solo12", "slope:angle=12,direction=30"),
        ("anymal", "slope:angle=15,mu=0.8"),
        ("a1", "rough:seed=3,amplitude=0.05"),
        ("hyq", "rough:seed=7,amplitude=0.06,mu=0.5"),
        ("go2", "flat:mu=0.6,patch=0,-1,1,0,0.2"),
    ],
)
def test_uneven_postures_against_stability(name: str, spec: str) -> None:
    robot = robots.load(name)
    terrain = terrain_from_spec(spec)
    stand = robot.contact_points(robot.q_standing)
    offsets = {
        leg: (p[0] - robot.q_standing[0], p[1] - robot.q_standing[1]) for leg, p in stand.items()
    }
    base = np.array([0.2, 0.05, 0.0])
    base[2] = float(np.mean([terrain.height(0.2 + dx, 0.05 + dy) for dx, dy in offsets.values()]))
    base[2] += robot.q_standing[2] - 0.01
    q, contacts = place_feet(robot, terrain, base, [0.0, 0.0, 0.05], offsets)
    for stance in (robots.LEGS, ("LF", "RF", "RH"), ("RF", "LH", "RH")):
        rep = check_posture(robot, q, terrain, stance=stance)
        # The same contacts as built here from the terrain.
        mine = [contacts[leg] for leg in stance]
        for got, want in zip(rep.contacts, mine, strict=True):
            np.testing.assert_allclose(got.position, want.position, atol=1e-6)
            np.testing.assert_allclose(got.normal, want.normal, atol=1e-6)
            assert got.mu == want.mu
            assert abs(rep.feet[got.name].gap) < 1e-6
        region = feasible_region(mine, method="exact")
        margin = float(region.margin(robot.com(q)[:2])) if not region.is_empty else -math.inf
        assert rep.margin == pytest.approx(margin, abs=1e-6)
        assert rep.feasible == (margin >= 0), str(rep)
        if rep.feasible:
            check_newton_euler(rep, robot)
    # And the same posture judged by a polyhedral region (inscribed pyramids: conservative).
    rep_p = check_posture(robot, q, terrain, stance=robots.LEGS, method="polyhedral")
    rep_e = check_posture(robot, q, terrain, stance=robots.LEGS)
    assert rep_p.margin <= rep_e.margin + REGION_TOL


def test_leaning_past_the_region_is_infeasible() -> None:
    """Feet fixed on flat ground, the base moved towards the lifted leg until the CoM leaves
    the support triangle: infeasible with the triangle's (negative) signed distance."""
    robot = robots.load("anymal")
    feet = robot.contact_points(robot.q_standing)
    stance = ("LF", "RF", "LH")
    tri = np.array([feet[leg][:2] for leg in stance])
    for shift, expect_feasible in (
        (np.array([0.06, 0.04]), True),
        (np.array([-0.06, -0.05]), False),
    ):
        base = robot.q_standing[:3] + np.array([*shift, 0.0])
        res = robot.leg_ik(base, [0, 0, 0], feet)
        assert res.success, res.message
        rep = check_posture(robot, res.q, "flat", stance=stance)
        true = signed_distance_convex(tri, robot.com(res.q)[:2])
        assert rep.margin == pytest.approx(true, abs=REGION_TOL + 1e-9)
        assert rep.feasible == expect_feasible, str(rep)
        if not expect_feasible:
            assert rep.margin < -0.01
            assert any("mm outside the feasible region" in v for v in rep.violations)


@pytest.mark.parametrize("spec", ["slope:angle=20,direction=60", "rough:seed=5,amplitude=0.06"])
def test_foot_gap_is_the_sphere_to_surface_distance(spec: str) -> None:
    """Against a general-purpose minimiser of |centre - (x, y, h(x, y))|."""
    terrain = terrain_from_spec(spec)
    rng = np.random.default_rng(2)
    for _ in range(8):
        x, y = rng.uniform(-0.5, 0.5, 2)
        centre = np.array([x, y, float(terrain.height(x, y)) + rng.uniform(-0.01, 0.04)])
        fc = foot_contact(terrain, "LF", centre, 0.02)

        def dist2(v, centre=centre):
            return float(np.sum((centre - [v[0], v[1], float(terrain.height(v[0], v[1]))]) ** 2))

        best = minimize(
            dist2, centre[:2], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-16}
        )
        d = math.sqrt(best.fun)
        above = centre[2] > float(terrain.height(*centre[:2]))
        assert fc.gap == pytest.approx((d if above else -d) - 0.02, abs=1e-7)
        np.testing.assert_allclose(fc.point[:2], best.x, atol=1e-5)


def test_violations() -> None:
    robot = robots.load("solo12")
    feet = robot.contact_points(robot.q_standing)
    # One foot lifted 2 cm: not in the automatic stance; an error when the stance says so.
    lifted = dict(feet)
    lifted["RH"] = feet["RH"] + [0, 0, 0.02]
    q = robot.leg_ik(robot.q_standing[:3], [0, 0, 0], lifted).q
    rep = check_posture(robot, q, "flat")
    assert rep.stance == ("LF", "RF", "LH")
    assert rep.feet["RH"].gap == pytest.approx(0.02, abs=1e-9)
    rep = check_posture(robot, q, "flat", stance=robots.LEGS)
    assert any("RH is 20.0 mm above the ground" in v for v in rep.violations)
    # A foot pushed 1 cm into the ground.
    sunk = dict(feet)
    sunk["LF"] = feet["LF"] - [0, 0, 0.01]
    q = robot.leg_ik(robot.q_standing[:3], [0, 0, 0], sunk).q
    rep = check_posture(robot, q, "flat")
    assert any("LF is 10.0 mm under the ground" in v for v in rep.violations)
    assert not rep.feasible
    # A joint beyond its limit.
    q = robot.q_standing.copy()
    i = robot.joint_names.index("FL_HAA")
    q[7 + i] = 1.2
    rep = check_posture(robot, q, "flat", stance=("RF", "LH", "RH"))
    assert any("FL_HAA is 0.300 rad beyond its upper limit" in v for v in rep.violations)
    # Flying.
    q = robot.q_standing.copy()
    q[2] += 0.5
    rep = check_posture(robot, q, "flat")
    assert rep.stance == () and "no foot is on the ground" in rep.violations
    assert rep.margin == -math.inf and rep.to_dict()["margin"] is None
    with pytest.raises(ValueError, match="unknown legs"):
        check_posture(robot, robot.q_standing, "flat", stance=["LF", "XX"])
    with pytest.raises(ValueError, match="unknown robot"):
        check_posture("robodog", robot.q_standing, "flat")


def test_report_prints_and_serialises() -> None:
    rep = check_posture("go1", robots.load("go1").q_standing, "slope:angle=0.0001")
    text = str(rep)
    assert "go1 on slope:angle=0.0001: FEASIBLE" in text
    for leg in robots.LEGS:
        assert f"\n{leg} " in text
    d = json.loads(rep.to_json())
    assert d["feasible"] is True and d["stance"] == list(robots.LEGS)
    assert d["region"]["vertices"] and len(d["q"]) == 19
    assert set(d["forces"]) == set(robots.LEGS)
    total = np.sum([d["forces"][leg] for leg in robots.LEGS], axis=0)
    assert total[2] == pytest.approx(robots.load("go1").mass * G, rel=1e-6)


def test_standing_on_terrain() -> None:
    t = terrain_from_spec("rough:seed=3,amplitude=0.05")
    q = standing_on("b1", t, base=(0.5, -0.2, math.nan, 0.0, 0.0, 0.3)[:2])
    rep = check_posture("b1", q, t)
    assert rep.stance == robots.LEGS and rep.feasible, str(rep)
    q = standing_on("b1", t, base=(0.5, -0.2, 0.55, 0.0, 0.05, 0.3))
    np.testing.assert_allclose(robots.load("b1").base_pose(q)[1], [0, 0.05, 0.3], atol=1e-12)
    with pytest.raises(ValueError, match="cannot stand"):
        standing_on("b1", t, base=(0.0, 0.0, 1.5))
    with pytest.raises(ValueError, match="base must be"):
        standing_on("b1", t, base=(0.0, 0.0, 1.5, 0.0))


def test_contact_type() -> None:
    rep = check_posture("solo8", robots.load("solo8").q_standing, "flat")
    assert all(isinstance(c, Contact) for c in rep.contacts)
    assert [c.name for c in rep.contacts] == list(robots.LEGS)


def test_edge_warning_on_stairs() -> None:
    robot = robots.load("solo12")
    q = robot.q_standing
    x_lf = float(robot.contact_points(q)["LF"][0])
    rep = check_posture(robot, q, f"stairs:rise=0.05,run=0.3,start={x_lf + 0.005!r}")
    assert rep.stance == robots.LEGS and rep.feasible
    assert rep.feet["LF"].edge_distance == pytest.approx(0.005, abs=1e-9)
    assert any("LF is 5.0 mm from a terrain edge" in w for w in rep.warnings)
    assert not any("RH" in w for w in rep.warnings)


def test_outer_region_without_witness_is_a_violation(monkeypatch: pytest.MonkeyPatch) -> None:
    """With method="outer" a CoM inside the (over-approximating) region that no forces in the
    true cones hold is infeasible; with the exact region it is a boundary warning."""
    import planner.posture as posture

    monkeypatch.setattr(posture, "force_witness", lambda *a, **k: None)
    robot = robots.load("a1")
    rep = check_posture(robot, robot.q_standing, "flat", method="outer")
    assert not rep.feasible and any("outer bound only" in v for v in rep.violations)
    rep = check_posture(robot, robot.q_standing, "flat")
    assert rep.feasible and any("no force witness" in w for w in rep.warnings)


# --- hostile input (issue 11) ---------------------------------------------------------------


@pytest.mark.parametrize(
    "base",
    [(1e300, 0.0), (0.0, -2e4), (0.0, 0.0, 1e300), (10**400, 0.0), (0.0, 0.0, 0.2, 0.0, 0.0, 1e9)],
)
def test_standing_base_outside_the_sane_range_is_refused(base) -> None:
    """--base=1e300,0 used to report '16 mm under the ground' four times; 400-digit integers
    an OverflowError."""
    with pytest.raises(InputError, match="base"):
        standing_on("solo12", "flat", base=base)


def test_configuration_far_away_is_refused() -> None:
    solo = robots.load("solo12")
    q = standing_on(solo, "flat")
    q[0] = 1e300
    with pytest.raises(InputError, match="q: base position"):
        check_posture(solo, q, "flat")


@pytest.mark.parametrize("spec", ["flat:z=1e300", "flat:mu=1e300", "flat:z=" + "1" * 400])
def test_check_with_absurd_terrain_values_is_a_clear_error(spec: str) -> None:
    """flat:z=1e300 gave four '16 mm under the ground', mu=1e300 an empty region."""
    solo = robots.load("solo12")
    with pytest.raises(InputError, match="terrain spec") as err:
        check_posture(solo, solo.q_standing, spec)
    assert len(str(err.value)) < 300


@pytest.mark.parametrize(("spec", "base"), [("flat:z=9000", None), ("flat", (9000.0, -9000.0))])
def test_standing_far_from_the_origin_keeps_millimetres(spec, base) -> None:
    """Inside the range: the feet put on the ground by leg IK are on it (gap 0 to a micron) and
    the posture is feasible, as at the origin."""
    solo = robots.load("solo12")
    rep = check_posture(solo, standing_on(solo, spec, base=base), spec)
    assert rep.feasible, str(rep)
    assert all(abs(f.gap) < 1e-6 for f in rep.feet.values())


@pytest.mark.parametrize("tol", [-1.0, math.nan, "0.01", True, 1e300])
def test_bad_contact_tolerance_is_refused(tol) -> None:
    solo = robots.load("solo12")
    with pytest.raises(InputError, match="contact_tol"):
        check_posture(solo, solo.q_standing, "flat", contact_tol=tol)
