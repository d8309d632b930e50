"""Terrains: closed-form heights, normals against finite differences, friction patches,
height maps, meshes, specs that round-trip and bad specs that say what is accepted."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from planner.terrain import Terrain, terrain_from_spec
from stability import Contact
from stability.errors import InputError

SMOOTH = [
    "flat",
    "flat:z=0.3",
    "slope:angle=15",
    "slope:angle=25,direction=130,z=0.1,x0=0.5,y0=-0.2",
    "slope:angle=-10,direction=45",
    "rough:seed=3,amplitude=0.05",
    "rough:seed=11,amplitude=0.08,wavelength=0.3,waves=5",
    "rough:seed=1,amplitude=0.05,flat=0.4,x0=0.2,y0=0.1",
]
PIECEWISE = [
    "stairs:rise=0.08,run=0.25",
    "stairs:rise=-0.05,run=0.3,start=0.2,steps=4,direction=30",
    "stones:size=0.2,gap=0.08",
    "stones:size=0.15,gap=0.05,jitter=0.03,seed=4,start=0.3,end=2",
    "gaps:width=0.1,spacing=0.4",
    "gaps:width=0.05,spacing=0.3,start=0.2,count=2,depth=0.3,direction=90",
]
coords = st.floats(-2.0, 3.0, allow_nan=False)


def fd_normal(t: Terrain, x: float, y: float, h: float = 1e-6) -> np.ndarray:
    gx = (float(t.height(x + h, y)) - float(t.height(x - h, y))) / (2 * h)
    gy = (float(t.height(x, y + h)) - float(t.height(x, y - h))) / (2 * h)
    n = np.array([-gx, -gy, 1.0])
    return n / np.linalg.norm(n)


@pytest.mark.parametrize("spec", SMOOTH)
@settings(max_examples=40, deadline=None)
@given(x=coords, y=coords)
def test_normal_is_the_normalised_gradient(spec: str, x: float, y: float) -> None:
    t = terrain_from_spec(spec)
    n = t.normal(x, y)
    assert n.shape == (3,)
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(n, fd_normal(t, x, y), atol=2e-6)


@pytest.mark.parametrize("spec", PIECEWISE)
@settings(max_examples=40, deadline=None)
@given(x=coords, y=coords)
def test_piecewise_flat_terrains(spec: str, x: float, y: float) -> None:
    """Normals are vertical; within edge_distance of a point the height does not change."""
    t = terrain_from_spec(spec)
    np.testing.assert_allclose(t.normal(x, y), [0, 0, 1], atol=0)
    d = float(t.edge_distance(x, y))
    assert d >= 0
    r = min(0.99 * d, 0.5)
    if r > 1e-9:
        a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        ring = t.height(x + r * np.cos(a), y + r * np.sin(a))
        np.testing.assert_array_equal(ring, float(t.height(x, y)))
    # ... and just past it it does somewhere (tight), except at a stone field's end border
    # which may cut a stone without a jump.
    if d < 0.4 and "end=" not in spec:
        a = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        r2 = 1.05 * d + 1e-5  # a corner is touched only by a short arc
        ring = t.height(x + r2 * np.cos(a), y + r2 * np.sin(a))
        assert np.any(ring != float(t.height(x, y)))


@settings(max_examples=60, deadline=None)
@given(
    angle=st.floats(-60, 60),
    direction=st.floats(-360, 360),
    x=coords,
    y=coords,
)
def test_slope_closed_form(angle: float, direction: float, x: float, y: float) -> None:
    t = terrain_from_spec(f"slope:angle={angle!r},direction={direction!r}")
    a, d = math.radians(angle), math.radians(direction)
    expected = math.tan(a) * (x * math.cos(d) + y * math.sin(d))
    assert float(t.height(x, y)) == pytest.approx(expected, abs=1e-12)
    n = t.normal(x, y)
    tilt = math.degrees(math.atan2(math.hypot(n[0], n[1]), n[2]))
    assert tilt == pytest.approx(abs(angle), abs=1e-9)
    if abs(angle) > 1e-3:
        # The normal leans away from the uphill direction.
        uphill = np.array([math.cos(d), math.sin(d)]) * np.sign(angle)
        assert float(n[:2] @ uphill) < 0


@settings(max_examples=60, deadline=None)
@given(
    rise=st.floats(-0.2, 0.2),
    run=st.floats(0.05, 0.6),
    start=st.floats(-1, 1),
    steps=st.integers(0, 6),
    s=st.floats(-3, 5),
)
@example(rise=0.125, run=0.05, start=-1.0, steps=0, s=-0.9)  # on a riser, rounded down
def test_stairs_closed_form(rise: float, run: float, start: float, steps: int, s: float) -> None:
    t = terrain_from_spec(f"stairs:rise={rise!r},run={run!r},start={start!r},steps={steps}")
    # Count the risers at or behind s: riser k is at start + k * run.
    risers = 0
    k = 0
    while start + k * run <= s and (steps == 0 or k < steps):
        risers += 1
        k += 1
    h = float(t.height(s, 0.3))
    n = steps if steps else risers + 1
    near = [j for j in range(n) if abs(s - (start + j * run)) < 1e-9]
    if near:
        # On riser j the height is either tread's (a vertical face; rounding picks one).
        assert min(abs(h - near[0] * rise), abs(h - (near[0] + 1) * rise)) < 1e-12
    else:
        assert h == pytest.approx(risers * rise, abs=1e-12)


def test_stones_and_gaps_layout() -> None:
    t = terrain_from_spec("stones:size=0.2,gap=0.1,depth=0.5,start=0.4")
    assert float(t.height(0.0, 0.0)) == 0.0  # solid ground before the stones
    assert float(t.height(0.45, 0.0)) == -0.5  # the first gap
    assert float(t.height(0.6, 0.0)) == 0.0  # the centre of stone (0, 0): x 0.5..0.7
    assert float(t.height(0.6, 0.3)) == 0.0  # stone (0, 1): y 0.2..0.4
    assert float(t.height(0.6, 0.15)) == -0.5  # between them
    g = terrain_from_spec("gaps:width=0.1,spacing=0.4,start=0.5,count=2,depth=0.3")
    np.testing.assert_array_equal(
        g.height([0.4, 0.55, 0.65, 0.95, 1.05, 1.35, 1.45], 0.0),
        [0, -0.3, 0, -0.3, 0, 0, 0],
    )


def test_stone_jitter_is_seeded() -> None:
    a = terrain_from_spec("stones:jitter=0.03,seed=1")
    b = terrain_from_spec("stones:jitter=0.03,seed=1")
    c = terrain_from_spec("stones:jitter=0.03,seed=2")
    x = 0.4 + 0.08 + 0.1 + 0.28 * np.arange(6)
    ha, hb, hc = a.height(x, 0.0), b.height(x, 0.0), c.height(x, 0.0)
    np.testing.assert_array_equal(ha, hb)
    assert np.any(ha != hc)
    assert np.all(np.abs(ha) <= 0.03) and np.ptp(ha) > 0.005


def test_rough_is_seeded_and_scaled() -> None:
    t = terrain_from_spec("rough:seed=3,amplitude=0.05")
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-50, 50, (2, 20000))
    h = t.height(x, y)
    assert np.std(h) == pytest.approx(0.025, rel=0.15)
    np.testing.assert_array_equal(h, terrain_from_spec("rough:seed=3,amplitude=0.05").height(x, y))
    assert np.any(h != terrain_from_spec("rough:seed=4,amplitude=0.05").height(x, y))
    flat = terrain_from_spec("rough:seed=3,amplitude=0.05,flat=0.5")
    assert float(flat.height(0.3, -0.3)) == 0.0
    np.testing.assert_allclose(flat.normal(0.1, 0.2), [0, 0, 1])
    assert float(flat.height(5.0, 1.0)) == float(t.height(5.0, 1.0))


def test_vectorised_shapes() -> None:
    t = terrain_from_spec("rough:seed=2,amplitude=0.05")
    x = np.linspace(0, 1, 12).reshape(3, 4)
    assert t.height(x, 0.5).shape == (3, 4)
    assert t.normal(x, x).shape == (3, 4, 3)
    assert t.friction(x, 0.0).shape == (3, 4)
    # Vectorised values equal point-by-point values.
    np.testing.assert_allclose(
        t.normal(x, 0.5).reshape(-1, 3), [t.normal(v, 0.5) for v in x.ravel()], atol=1e-15
    )


@pytest.mark.parametrize("spec", SMOOTH + PIECEWISE)
def test_surface_is_height_and_normal(spec: str) -> None:
    t = terrain_from_spec(spec)
    x = np.linspace(-1, 2, 7)
    h, n = t.surface(x, 0.3)
    np.testing.assert_array_equal(h, t.height(x, 0.3))
    np.testing.assert_allclose(n, t.normal(x, 0.3), atol=1e-15)


def test_friction_patches() -> None:
    t = terrain_from_spec("flat:mu=0.8,patch=0,0,1,1,0.3,patch=0.5,0.5,2,2,0.1")
    np.testing.assert_allclose(
        t.friction([-0.5, 0.2, 0.7, 1.5, 1.0], [0.0, 0.2, 0.7, 1.5, 0.0]),
        [0.8, 0.3, 0.1, 0.1, 0.3],
    )
    c = t.contact(0.2, 0.2, name="LF")
    assert isinstance(c, Contact) and c.mu == 0.3 and c.name == "LF"


def test_contact_on_the_surface() -> None:
    t = terrain_from_spec("slope:angle=20,direction=45")
    c = t.contact(0.4, -0.1)
    assert c.position[2] == pytest.approx(float(t.height(0.4, -0.1)))
    np.testing.assert_allclose(c.normal, t.normal(0.4, -0.1))
    assert c.mu == 0.6
    with pytest.raises(ValueError, match="finite"):
        t.contact(float("nan"), 0.0)


def test_heightmap_npz_and_npy(tmp_path) -> None:
    def f(x, y):
        return 0.05 * np.sin(3 * x) * np.cos(2 * y)

    res = 0.02
    xs = -0.5 + res * np.arange(101)
    ys = -0.4 + res * np.arange(41)
    gx, gy = np.meshgrid(xs, ys)
    heights = f(gx, gy)
    path = tmp_path / "map.npz"
    np.savez(path, heights=heights, resolution=res, origin=[-0.5, -0.4])
    t = terrain_from_spec(f"heightmap:path={path}")
    assert t.bounds == pytest.approx((-0.5, 1.5, -0.4, 0.4))
    # Interpolating: exact at the nodes; close to the smooth function between them.
    np.testing.assert_allclose(t.height(gx, gy), heights, atol=1e-12)
    rng = np.random.default_rng(1)
    px, py = rng.uniform(-0.45, 1.45, 200), rng.uniform(-0.35, 0.35, 200)
    np.testing.assert_allclose(t.height(px, py), f(px, py), atol=1e-5)
    for x, y in zip(px[:30], py[:30], strict=True):
        np.testing.assert_allclose(t.normal(x, y), fd_normal(t, x, y), atol=1e-6)
        gxa = 0.15 * np.cos(3 * x) * np.cos(2 * y)
        gya = -0.1 * np.sin(3 * x) * np.sin(2 * y)
        n = np.array([-gxa, -gya, 1.0])
        np.testing.assert_allclose(t.normal(x, y), n / np.linalg.norm(n), atol=2e-4)
    # Outside the grid the edge continues, flat.
    assert float(t.height(5.0, 0.0)) == pytest.approx(float(t.height(1.5, 0.0)))
    assert t.normal(5.0, 0.0)[0] == 0.0
    assert t.normal(5.0, 0.0)[1] == pytest.approx(t.normal(1.5, 0.0)[1], abs=1e-12)
    assert terrain_from_spec(t.spec).spec == t.spec
    # A bare .npy needs the resolution in the spec.
    npy = tmp_path / "map.npy"
    np.save(npy, heights)
    with pytest.raises(ValueError, match="resolution"):
        terrain_from_spec(f"heightmap:path={npy}")
    t2 = terrain_from_spec(f"heightmap:path={npy},resolution=0.02,origin=-0.5,-0.4")
    np.testing.assert_allclose(t2.height(px, py), t.height(px, py), atol=1e-12)
    assert "origin=-0.5,-0.4" in t2.spec
    np.testing.assert_allclose(terrain_from_spec(t2.spec).height(px, py), t2.height(px, py))


def test_heightmap_bad_files(tmp_path) -> None:
    with pytest.raises(ValueError, match="no such file"):
        terrain_from_spec(f"heightmap:path={tmp_path / 'missing.npz'}")
    bad = tmp_path / "bad.npz"
    np.savez(bad, other=np.zeros((5, 5)))
    with pytest.raises(ValueError, match="'heights'"):
        terrain_from_spec(f"heightmap:path={bad}")
    small = tmp_path / "small.npz"
    np.savez(small, heights=np.zeros((2, 5)), resolution=0.1)
    with pytest.raises(ValueError, match="4 x 4"):
        terrain_from_spec(f"heightmap:path={small}")
    # NaN cells are unknown ground (tests/planner/terrain/test_maps.py); a map with no known
    # cell, or with an infinite height, is refused.
    nan = tmp_path / "nan.npz"
    np.savez(nan, heights=np.full((5, 5), np.nan), resolution=0.1)
    with pytest.raises(ValueError, match="all NaN"):
        terrain_from_spec(f"heightmap:path={nan}")
    inf = tmp_path / "inf.npz"
    np.savez(inf, heights=np.where(np.eye(5) > 0, np.inf, 0.0), resolution=0.1)
    with pytest.raises(ValueError, match="not inf"):
        terrain_from_spec(f"heightmap:path={inf}")


@pytest.mark.parametrize("spec", SMOOTH + PIECEWISE)
def test_mesh(spec: str) -> None:
    t = terrain_from_spec(spec)
    v, f = t.mesh(resolution=0.05)
    assert v.ndim == 2 and v.shape[1] == 3 and f.shape[1] == 3
    assert f.min() >= 0 and f.max() < len(v)
    np.testing.assert_allclose(v[:, 2], t.height(v[:, 0], v[:, 1]))
    xmin, xmax, ymin, ymax = t.bounds
    assert v[:, 0].min() == pytest.approx(xmin) and v[:, 0].max() == pytest.approx(xmax)
    assert v[:, 1].min() == pytest.approx(ymin) and v[:, 1].max() == pytest.approx(ymax)
    a, b, c = v[f[:, 0], :2], v[f[:, 1], :2], v[f[:, 2], :2]
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert np.all(cross > 0), "faces counter-clockwise seen from above"
    with pytest.raises(ValueError, match="resolution"):
        t.mesh(resolution=0)


@pytest.mark.parametrize(
    "spec", SMOOTH + PIECEWISE + ["flat:mu=0.3,patch=0,0,1,1,0.1,bounds=-1,1,-2,2"]
)
def test_spec_round_trips(spec: str) -> None:
    t = terrain_from_spec(spec)
    t2 = terrain_from_spec(t.spec)
    assert t2.spec == t.spec
    assert type(t2) is type(t)
    rng = np.random.default_rng(5)
    x, y = rng.uniform(-2, 3, (2, 300))
    np.testing.assert_array_equal(t2.height(x, y), t.height(x, y))
    np.testing.assert_array_equal(t2.friction(x, y), t.friction(x, y))
    assert t2.bounds == t.bounds


@settings(max_examples=40, deadline=None)
@given(
    angle=st.floats(-70, 70),
    direction=st.floats(-180, 180),
    mu=st.floats(0.05, 2.0),
    patch=st.tuples(
        st.floats(-2, 0),
        st.floats(-2, 0),
        st.floats(0.1, 2),
        st.floats(0.1, 2),
        st.floats(0.05, 1.5),
    ),
)
def test_spec_round_trips_fuzzed(angle, direction, mu, patch) -> None:
    spec = f"slope:angle={angle!r},direction={direction!r},mu={mu!r},patch=" + ",".join(
        repr(v) for v in patch
    )
    t = terrain_from_spec(spec)
    t2 = terrain_from_spec(t.spec)
    assert t2.spec == t.spec
    x, y = np.linspace(-2, 2, 50), np.linspace(2, -2, 50)
    np.testing.assert_array_equal(t2.height(x, y), t.height(x, y))
    np.testing.assert_array_equal(t2.friction(x, y), t.friction(x, y))


def test_canonical_specs() -> None:
    assert terrain_from_spec("flat").spec == "flat"
    assert terrain_from_spec(" Slope:angle=15 ").spec == "slope:angle=15"
    assert terrain_from_spec("stairs:run=0.25,rise=0.08").spec == "stairs:rise=0.08,run=0.25"
    assert terrain_from_spec("rough:seed=3,amplitude=0.05").spec == "rough:seed=3,amplitude=0.05"


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        ("", "non-empty"),
        ("hill", "unknown kind 'hill'.*flat, slope, stairs"),
        ("slope:angle=abc", "angle='abc' is not a number"),
        ("slope:foo=1", "no option 'foo'; accepted: angle, direction"),
        ("slope:angle=85", "angle must be in"),
        ("stairs:rise=0.1,run=0", "run must be > 0"),
        ("stairs:steps=1.5", "whole number"),
        ("flat:patch=1,2,3", "patch needs 5 number"),
        ("flat:patch=1,1,0,2,0.5", "x0 < x1"),
        ("flat:mu=0", "mu must be finite and > 0"),
        ("flat:mu=nan", "must be finite"),
        ("rough:seed=-1", "seed must be a whole number"),
        ("rough:waves=0", "waves"),
        ("gaps:width=0.5,spacing=0.4", "width < spacing"),
        ("stones:size=0", "size > 0"),
        ("heightmap", "path=FILE"),
        ("slope:angle=15,angle=3", "given twice"),
        ("slope:,angle=3", "expected key=value"),
        ("flat:bounds=1,0,0,1", "bounds must be"),
        ("flat:=3", "empty option name"),
    ],
)
def test_bad_specs(spec: str, needle: str) -> None:
    with pytest.raises(ValueError, match=needle):
        terrain_from_spec(spec)


# --- hostile input (issue 11) ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ("flat:z=1e300", "z"),
        ("flat:z=-2e4", "z"),
        ("slope:angle=10,x0=1e300", "x0"),
        ("stones:start=1e300", "start"),
        ("flat:patch=0,0,1e300,1,0.5", "patch"),
        ("flat:bounds=-1e300,1,0,1", "bounds"),
        ("flat:mu=1e300", "mu"),
        ("flat:mu=2e6", "mu"),
    ],
)
def test_terrain_values_outside_the_sane_range_are_refused(spec: str, field: str) -> None:
    """Heights and coordinates beyond 1e4 m, friction beyond 1e6: an InputError naming the
    option (they used to give terrains whose millimetres were lost, '16 mm under the ground')."""
    with pytest.raises(InputError, match=field):
        terrain_from_spec(spec)


def test_terrain_heights_at_the_edge_of_the_range_keep_millimetres() -> None:
    t = terrain_from_spec("flat:z=10000")
    c = t.contact(9999.0, -9999.0)
    assert c.position.tolist() == [9999.0, -9999.0, 10000.0]
    assert float(t.height(9999.0, -9999.0) + 0.001) - 10000.0 == pytest.approx(0.001, abs=1e-9)
    with pytest.raises(InputError, match="contact x"):
        t.contact(1e300, 0.0)


@pytest.mark.parametrize("digits", [40, 400])
@pytest.mark.parametrize("key", ["z", "seed", "steps", "count", "mu"])
def test_huge_integer_literals_give_a_short_clear_error(key: str, digits: int) -> None:
    kind = {"z": "flat", "seed": "rough", "steps": "stairs", "count": "gaps", "mu": "flat"}[key]
    with pytest.raises(InputError, match=key) as err:
        terrain_from_spec(f"{kind}:{key}=" + "1" * digits)
    assert len(str(err.value)) < 300, str(err.value)


def test_terrain_constructed_directly_checks_its_options() -> None:
    from planner.terrain import Flat, Stairs

    with pytest.raises(InputError, match="z"):
        Flat({"z": 1e300})
    with pytest.raises(InputError, match="z"):
        Flat({"z": "0.1"})
    with pytest.raises(InputError, match="z"):
        Flat({"z": True})
    with pytest.raises(InputError, match="steps"):
        Stairs({"steps": 2.5})
    with pytest.raises(InputError, match="no option"):
        Flat({"height": 1.0})


@pytest.mark.parametrize(
    ("heights", "needle"),
    [
        (np.ones((5, 5), dtype=bool), "dtype bool"),
        (np.ones((5, 5), dtype=complex), "dtype complex"),
        (np.array([["a"] * 5] * 5), "dtype <U1"),
        (np.full((5, 5), 1e300), "heights must be within"),
    ],
)
def test_heightmap_heights_must_be_real_numbers(tmp_path, heights, needle) -> None:
    """Boolean heights used to become 1 m and complex ones were accepted."""
    path = tmp_path / "map.npz"
    np.savez(path, heights=heights, resolution=0.1)
    with pytest.raises(InputError, match=r"map\.npz") as err:
        terrain_from_spec(f"heightmap:path={path}")
    assert needle in str(err.value)


@pytest.mark.parametrize(
    ("resolution", "needle"),
    [
        (np.array([0.1, 0.1, 0.1]), "resolution must be one number or two"),
        (np.zeros((2, 2)), "resolution must be one number or two"),
        (np.array("a"), "resolution"),
        (np.array(True), "resolution"),
        (np.array([0.1, -0.1]), "resolution must be > 0"),
        (np.array(1e300), "reaches beyond"),
    ],
)
def test_heightmap_bad_resolution_names_the_file_and_field(tmp_path, resolution, needle) -> None:
    """A bad resolution used to give a raw numpy broadcast error (or "could not convert string
    to float: np.str_('a')")."""
    path = tmp_path / "map.npz"
    np.savez(path, heights=np.zeros((5, 5)), resolution=resolution)
    with pytest.raises(InputError, match=r"map\.npz") as err:
        terrain_from_spec(f"heightmap:path={path}")
    assert needle in str(err.value)


def test_heightmap_bad_origin_names_the_file_and_field(tmp_path) -> None:
    path = tmp_path / "map.npz"
    np.savez(path, heights=np.zeros((5, 5)), resolution=0.1, origin=np.array(["a", "b"]))
    with pytest.raises(InputError, match=r"map\.npz.*origin"):
        terrain_from_spec(f"heightmap:path={path}")


def test_corrupt_heightmap_files_give_an_input_error(tmp_path) -> None:
    """A corrupt .npz used to raise zipfile.BadZipFile."""
    npz = tmp_path / "corrupt.npz"
    npz.write_bytes(b"PK\x03\x04 this is not a zip archive")
    with pytest.raises(InputError, match=r"corrupt\.npz"):
        terrain_from_spec(f"heightmap:path={npz}")
    npy = tmp_path / "corrupt.npy"
    npy.write_bytes(b"\x93NUMPY garbage")
    with pytest.raises(InputError, match=r"corrupt\.npy"):
        terrain_from_spec(f"heightmap:path={npy},resolution=0.1")
    pickled = tmp_path / "objects.npy"
    np.save(pickled, np.array([{"a": 1}] * 16, dtype=object).reshape(4, 4), allow_pickle=True)
    with pytest.raises(InputError, match=r"objects\.npy"):
        terrain_from_spec(f"heightmap:path={pickled},resolution=0.1")


def test_grammar_is_generated_from_every_registered_kind() -> None:
    from planner.terrain import GRAMMAR, KINDS

    for name, cls in KINDS.items():
        line = next(x for x in GRAMMAR.splitlines() if x.strip().startswith(name + " "))
        for o in cls.options:
            assert f"{o.name}=" in line, (name, o.name)
        if name != "heightmap":  # (a heightmap needs a file)
            spec = (
                name
                + ":"
                + ",".join(f"{o.name}={o.default}" for o in cls.options if o.name not in ("end",))
            )
            assert terrain_from_spec(spec).kind == name, spec
