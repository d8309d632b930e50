"""The sweep spec: ranges, grids and samples against hand-computed expansions; bad specs."""

from __future__ import annotations

import numpy as np
import pytest

from planner.sweep import cell_id, load_spec, parse_spec
from stability.errors import InputError


def _spec(**kw):
    base = {"robots": ["solo12"], "goals": [[1.0, 0.0]]}
    base.update(kw)
    return parse_spec(base)


def test_integer_grid_is_every_combination_in_order():
    spec = _spec(terrains=["rough:seed=0..2,amplitude=0.03", "slope:angle=5..6", "flat"])
    cells = spec.cells()
    want = [
        "rough:seed=0,amplitude=0.03",
        "rough:seed=1,amplitude=0.03",
        "rough:seed=2,amplitude=0.03",
        "slope:angle=5",
        "slope:angle=6",
        "flat",
    ]
    assert [c.terrain for c in cells] == want
    assert [c.index for c in cells] == list(range(6))
    assert [c.params for c in cells[:4]] == [
        {"rough.seed": 0.0}, {"rough.seed": 1.0}, {"rough.seed": 2.0}, {"slope.angle": 5.0},
    ]  # fmt: skip
    assert spec.count() == 6
    assert spec.param_columns == ("rough.seed", "slope.angle")


def test_two_ranges_make_a_product_grid():
    cells = _spec(terrains=["stairs:rise=0..1,run=2..3"]).cells()
    assert [c.terrain for c in cells] == [
        "stairs:rise=0,run=2", "stairs:rise=0,run=3", "stairs:rise=1,run=2", "stairs:rise=1,run=3",
    ]  # fmt: skip


def test_samples_follow_a_seeded_rng_drawn_by_hand():
    spec = _spec(terrains=["rough:seed=0..9,amplitude=0.02..0.06"], samples=5, seed=7)
    cells = spec.cells()
    rng = np.random.default_rng([7, 0])
    want = []
    for _ in range(5):
        s = int(rng.integers(0, 10))
        a = float(f"{rng.uniform(0.02, 0.06):.6g}")
        want.append(f"rough:seed={s},amplitude={a!r}")
    assert [c.terrain for c in cells] == want
    assert all(0.02 <= c.params["rough.amplitude"] <= 0.06 for c in cells)
    assert [c.terrain for c in spec.cells()] == want  # the same again
    other = _spec(terrains=["rough:seed=0..9,amplitude=0.02..0.06"], samples=5, seed=8)
    assert [c.terrain for c in other.cells()] != want


def test_the_issue_example_expands_to_80_cells(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        'robots = ["solo12", "a1"]\n'
        'terrains = ["rough:seed=0..9,amplitude=0.02..0.06", "slope:angle=5..20"]\n'
        "goals = [[1.0, 0.0]]\nsamples = 20\n"
    )
    spec = load_spec(path)
    cells = spec.cells()
    assert spec.count() == 2 * (20 + 20)
    # 20 integer draws among the 16 angles of 5..20 repeat some: a repeated draw is one cell
    rng = np.random.default_rng([0, 1])
    angles = sorted({int(rng.integers(5, 21)) for _ in range(20)})
    slopes = [c.params["slope.angle"] for c in cells if c.template.startswith("slope")]
    assert sorted(slopes) == sorted(2 * angles) and len(angles) < 20
    rough = [c for c in cells if c.template.startswith("rough")]
    assert len(rough) == 2 * 20  # 20 (seed, amplitude) draws: no repeat
    assert len(cells) == 2 * (20 + len(angles))
    assert [c.index for c in cells] == list(range(len(cells)))
    assert len({c.id for c in cells}) == len(cells) == len({(c.robot, c.terrain) for c in cells})


def test_axes_multiply_and_friction_joins_the_terrain_spec():
    spec = _spec(
        robots=["solo12", "a1"], terrains=["flat", "slope:angle=10"], friction=[0.4, 0.8],
        goals=[[0.5, 0.0], [0.0, 0.5, 90]], margins=["default", 0.02],
        region_methods=["exact", "polyhedral"],
    )  # fmt: skip
    cells = spec.cells()
    assert len(cells) == 2 * 2 * 2 * 2 * 2 * 2
    assert cells[0].terrain == "flat:mu=0.4" and cells[0].margin is None
    assert cells[1].region_method == "polyhedral" and cells[2].margin == 0.02
    assert cells[4].goal == (0.0, 0.5, 90.0)
    assert cells[8].terrain == "flat:mu=0.8"
    assert cells[16].terrain == "slope:angle=10,mu=0.4"
    assert len({c.id for c in cells}) == len(cells)


def test_cell_id_is_a_hash_of_the_inputs_only():
    a = _spec(terrains=["flat", "slope:angle=3"]).cells()[1]
    b = _spec(terrains=["slope:angle=3"], seed=5).cells()[0]
    assert a.index != b.index and a.id == b.id == cell_id(a.inputs())
    c = _spec(terrains=["slope:angle=3"], margins=[0.02]).cells()[0]
    assert c.id != a.id


_B = {"robots": ["solo12"], "goals": [[1, 0]]}


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        (_B | {"colour": 1}, ["'colour'", "accepted"]),
        ({"goals": [[1, 0]]}, ["'robots'", "required"]),
        ({"robots": ["robby"], "goals": [[1, 0]]}, ["robots[0]", "'robby'", "known"]),
        (_B | {"terrains": ["rough:seed=3..1"]}, ["terrains[0]", "seed=3..1"]),
        (
            _B | {"terrains": ["rough:amplitude=0.02..0.06"]},
            ["terrains[0]", "float range", "samples"],
        ),
        (_B | {"terrains": ["rough:seed=a..b"]}, ["terrains[0]", "a..b"]),
        (_B | {"terrains": ["bumpy:seed=0..3"]}, ["terrains[0]", "unknown kind", "bumpy"]),
        (_B | {"terrains": ["slope:angle=5..200"]}, ["terrains[0]", "angle"]),
        (_B | {"terrains": ["slope:tilt=1..2"]}, ["terrains[0]", "'tilt'"]),
        ({"robots": ["solo12"], "goals": [[1]]}, ["goals[0]"]),
        (_B | {"samples": 0}, ["samples", "0"]),
        (_B | {"region_methods": ["magic"]}, ["region_methods[0]", "'magic'"]),
        (_B | {"margins": ["big"]}, ["margins[0]", "'big'"]),
        (_B | {"simulate": "yes"}, ["simulate", "'yes'"]),
        (_B | {"friction": [0.5], "terrains": ["flat:mu=0.3"]}, ["terrains[0]", "friction"]),
    ],
)
def test_bad_specs_name_the_key_and_the_value(spec, words):
    with pytest.raises(InputError) as info:
        parse_spec(spec)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_bad_toml_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("robots = [\n")
    with pytest.raises(InputError, match=r"bad\.toml"):
        load_spec(path)
