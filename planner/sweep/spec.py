"""The sweep spec (a TOML file) and its expansion into cells (docs/sweep.md, "The spec").

A spec lists robots, terrain specs whose option values may be ranges ``a..b``, frictions, goals,
margins and region methods; every combination is a cell. A range's ends are integers (``0..9``)
or floats (``0.02..0.06``). Without ``samples`` a terrain's ranges are an inclusive integer grid
(every integer of every range, all combinations; a float range is refused); with ``samples = N``
each terrain spec with ranges gives N terrains, every range drawn by a seeded RNG (integers
uniformly among the integers of the range, floats uniformly in it, printed to 6 significant
digits), the same N terrains for the same ``seed``.

Every bad key or value raises :class:`stability.errors.InputError` naming the key and the value;
a terrain spec that ``planner.terrain.terrain_from_spec`` refuses keeps its message, prefixed with
the key (``terrains[1]``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stability.errors import InputError
from stability.io import integer, read_text, real

#: Every key a spec may hold, with its default (``None``: required, or no default value).
KEYS: dict[str, Any] = {
    "robots": None,
    "terrains": ["flat"],
    "goals": None,
    "start": [0.0, 0.0],
    "friction": [],
    "margins": ["default"],
    "region_methods": ["auto"],
    "route": "auto",
    "samples": None,
    "seed": 0,
    "simulate": False,
    "timeout": 600.0,
    "max_steps": None,
    "faults": ["none"],
}
#: The route choices (``crawlstance plan --route``).
ROUTES = ("auto", "straight")
#: Injected faults, a testing aid (docs/sweep.md, "Faults"): what a cell does instead of planning.
FAULTS = ("none", "raise", "hang", "exit", "segfault")
#: Most cells one spec may expand to (a guard against a typo like ``seed=0..99999999``).
MAX_CELLS = 10_000_000

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*\.\.\s*({_NUMBER})\s*$")
_INT = re.compile(r"^\s*[+-]?\d+\s*$")


@dataclass(frozen=True)
class Range:
    """One ``key=a..b`` of a terrain spec: inclusive ends, integer when both ends are."""

    key: str
    low: float
    high: float
    integral: bool

    def grid(self) -> list[int]:
        """Every integer of the range."""
        return list(range(int(self.low), int(self.high) + 1))

    def draw(self, rng: np.random.Generator) -> float | int:
        """One value drawn uniformly (an integer of the range, or a float in it)."""
        if self.integral:
            return int(rng.integers(int(self.low), int(self.high) + 1))
        return float(f"{rng.uniform(self.low, self.high):.6g}")


@dataclass(frozen=True)
class TerrainTemplate:
    """A terrain spec as written, split around its ranges (``parts[i]`` text before range i)."""

    text: str
    kind: str
    parts: tuple[str, ...]
    ranges: tuple[Range, ...]

    def fill(self, values: tuple[float | int, ...]) -> str:
        """The spec with the ranges replaced by ``values``."""
        out = [self.parts[0]]
        for value, part in zip(values, self.parts[1:], strict=True):
            out.append(_format(value) + part)
        return "".join(out)


@dataclass(frozen=True)
class Cell:
    """One plan to make: every input of it (``id``: a stable hash of them, for resume).

    ``goal`` and ``start``: (x, y) or (x, y, yaw) in m, m, degrees (world frame); ``margin``:
    the CoM margin in m, None for the robot's default; ``friction``: the mu appended to the
    terrain spec (None: the spec's own); ``params``: the sampled or grid values of the terrain's
    ranges, keyed ``<kind>.<key>``."""

    index: int
    robot: str
    terrain: str
    template: str
    sample: int
    params: dict[str, float]
    friction: float | None
    goal: tuple[float, ...]
    start: tuple[float, ...]
    margin: float | None
    region_method: str
    route: str
    simulate: bool
    max_steps: int | None
    fault: str
    seed: int
    id: str = ""

    def inputs(self) -> dict[str, Any]:
        """What the cell's result depends on (its identity): not its index nor its sample."""
        return {
            "robot": self.robot,
            "terrain": self.terrain,
            "goal": list(self.goal),
            "start": list(self.start),
            "margin": self.margin,
            "region_method": self.region_method,
            "route": self.route,
            "simulate": self.simulate,
            "max_steps": self.max_steps,
            "fault": self.fault,
        }


@dataclass(frozen=True)
class SweepSpec:
    """A parsed spec: its values (defaults filled in) and its terrain templates."""

    robots: tuple[str, ...]
    templates: tuple[TerrainTemplate, ...]
    goals: tuple[tuple[float, ...], ...]
    start: tuple[float, ...]
    friction: tuple[float, ...]
    margins: tuple[float | None, ...]
    region_methods: tuple[str, ...]
    route: str
    samples: int | None
    seed: int
    simulate: bool
    timeout: float
    max_steps: int | None
    faults: tuple[str, ...]
    source: str = ""
    param_columns: tuple[str, ...] = field(default=())

    def cells(self) -> list[Cell]:
        """Every cell, in order: robots, terrains (their samples or grid points), frictions,
        goals, margins, region methods, faults (the last varies fastest). Samples that draw
        the same values make the same cell: it is listed once (at its first place)."""
        terrains = [t for i, tpl in enumerate(self.templates) for t in _instances(self, i, tpl)]
        frictions: list[float | None] = list(self.friction) or [None]
        out: list[Cell] = []
        combos = itertools.product(
            self.robots, terrains, frictions, self.goals, self.margins, self.region_methods,
            self.faults,
        )  # fmt: skip
        seen: set[str] = set()
        for robot, (tpl, sample, spec, params), mu, goal, margin, method, fault in combos:
            cell = Cell(
                index=len(out), robot=robot, terrain=_with_mu(spec, mu), template=tpl.text,
                sample=sample, params=params, friction=mu, goal=goal, start=self.start,
                margin=margin, region_method=method, route=self.route, simulate=self.simulate,
                max_steps=self.max_steps, fault=fault, seed=self.seed,
            )  # fmt: skip
            cell = _with_id(cell)
            if cell.id not in seen:  # a repeated draw is the same experiment: one cell
                seen.add(cell.id)
                out.append(cell)
        return out

    def count(self) -> int:
        """How many cells the spec expands to at most (without building them): repeated
        samples are counted each time."""
        per_terrain = sum(_instance_count(self, t) for t in self.templates)
        return (
            len(self.robots) * per_terrain * max(1, len(self.friction)) * len(self.goals)
            * len(self.margins) * len(self.region_methods) * len(self.faults)
        )  # fmt: skip


def cell_id(inputs: dict[str, Any]) -> str:
    """The stable identity of a cell: 16 hex digits of the SHA-256 of its inputs' canonical
    JSON (sorted keys, floats by repr)."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a spec file (TOML)."""
    import tomllib

    text = read_text(path, "sweep spec")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"sweep spec {path}: not valid TOML: {exc}") from None
    return parse_spec(data, source=str(path))


def parse_spec(data: dict[str, Any], source: str = "") -> SweepSpec:
    """Check a spec given as a dict (the TOML's tables) and fill in the defaults."""
    if not isinstance(data, dict):
        raise InputError(f"sweep spec: expected a table of keys, got {type(data).__name__}")
    for key in data:
        if key not in KEYS:
            raise InputError(f"sweep spec: unknown key {key!r}; accepted: {', '.join(KEYS)}")
    for key in ("robots", "goals"):
        if key not in data:
            raise InputError(f"sweep spec: {key!r} is required")
    v = {k: data.get(k, default) for k, default in KEYS.items()}
    samples = None if v["samples"] is None else integer(v["samples"], "samples", minimum=1)
    templates = tuple(
        _template(t, f"terrains[{i}]") for i, t in enumerate(_list(v["terrains"], "terrains"))
    )
    spec = SweepSpec(
        robots=tuple(_robot(r, f"robots[{i}]") for i, r in enumerate(_list(v["robots"], "robots"))),
        templates=templates,
        goals=tuple(_pose(g, f"goals[{i}]") for i, g in enumerate(_list(v["goals"], "goals"))),
        start=_pose(v["start"], "start"),
        friction=tuple(
            real(m, f"friction[{i}]", positive=True)
            for i, m in enumerate(_list(v["friction"], "friction", empty=True))
        ),
        margins=tuple(
            _margin(m, f"margins[{i}]") for i, m in enumerate(_list(v["margins"], "margins"))
        ),
        region_methods=tuple(
            _choice(m, f"region_methods[{i}]", _region_methods())
            for i, m in enumerate(_list(v["region_methods"], "region_methods"))
        ),
        route=_choice(v["route"], "route", ROUTES),
        samples=samples,
        seed=integer(v["seed"], "seed", minimum=0),
        simulate=_bool(v["simulate"], "simulate"),
        timeout=real(v["timeout"], "timeout", positive=True),
        max_steps=None
        if v["max_steps"] is None
        else integer(v["max_steps"], "max_steps", minimum=1),
        faults=tuple(
            _choice(f, f"faults[{i}]", FAULTS) for i, f in enumerate(_list(v["faults"], "faults"))
        ),
        source=source,
        param_columns=_param_columns(templates),
    )
    for i, tpl in enumerate(templates):
        _check_template(spec, i, tpl)
    n = spec.count()
    if n > MAX_CELLS:
        raise InputError(f"sweep spec: expands to {n} cells, more than {MAX_CELLS}")
    return spec


def _list(value: Any, key: str, empty: bool = False) -> list[Any]:
    if not isinstance(value, list):
        raise InputError(f"{key}: expected a list, got {value!r}")
    if not value and not empty:
        raise InputError(f"{key}: the list is empty")
    return value


def _robot(name: Any, key: str) -> str:
    import robots

    if not isinstance(name, str) or not name:
        raise InputError(f"{key}: expected a robot name, got {name!r}")
    if name in robots.KNOWN:
        return name
    if name.endswith(".toml"):
        if not Path(name).is_file():
            raise InputError(f"{key}: robot description {name!r}: no such file")
        return str(Path(name).resolve())
    raise InputError(f"{key}: unknown robot {name!r}; known: {', '.join(robots.KNOWN)}")


def _region_methods() -> tuple[str, ...]:
    from planner.crawl.options import REGION_METHODS

    return tuple(REGION_METHODS)


def _choice(value: Any, key: str, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{key}: expected one of {', '.join(choices)}, got {value!r}")
    return value


def _bool(value: Any, key: str) -> bool:
    if not isinstance(value, bool):
        raise InputError(f"{key}: expected true or false, got {value!r}")
    return value


def _pose(value: Any, key: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) not in (2, 3):
        raise InputError(f"{key}: expected [x, y] or [x, y, yaw_deg], got {value!r}")
    return tuple(real(x, f"{key}[{i}]") for i, x in enumerate(value))


def _margin(value: Any, key: str) -> float | None:
    if value == "default":
        return None
    if isinstance(value, str):
        raise InputError(f'{key}: expected a margin in m or "default", got {value!r}')
    return real(value, key, nonnegative=True)


def _template(text: Any, key: str) -> TerrainTemplate:
    """Split a terrain spec around its ``key=a..b`` ranges."""
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"{key}: expected a terrain spec, got {text!r}")
    kind, colon, rest = text.strip().partition(":")
    parts: list[str] = [kind + colon]
    ranges: list[Range] = []
    for i, token in enumerate(rest.split(",") if colon else []):
        sep = "," if i else ""
        name, eq, value = token.partition("=")
        if ".." not in token:
            parts[-1] += sep + token
            continue
        m = _RANGE.match(value) if eq else None
        if m is None:
            raise InputError(
                f"{key}: {token.strip()!r} in {text!r}: a range is a whole option value, "
                f"key=a..b with numbers a <= b"
            )
        low, high = float(m.group(1)), float(m.group(2))
        if not (math.isfinite(low) and math.isfinite(high)) or low > high:
            raise InputError(f"{key}: {token.strip()!r} in {text!r}: expected a <= b, finite")
        integral = bool(_INT.match(m.group(1)) and _INT.match(m.group(2)))
        ranges.append(Range(name.strip(), low, high, integral))
        parts[-1] += sep + name + "="
        parts.append("")
    return TerrainTemplate(text.strip(), kind.strip().lower(), tuple(parts), tuple(ranges))


def _check_template(spec: SweepSpec, i: int, tpl: TerrainTemplate) -> None:
    """Refuse float ranges without samples and specs the terrain parser refuses (both ends of
    every range tried)."""
    key = f"terrains[{i}]"
    if spec.samples is None:
        for r in tpl.ranges:
            if not r.integral:
                raise InputError(
                    f"{key}: {r.key}={_format(r.low)}..{_format(r.high)} in {tpl.text!r} is a "
                    f"float range: give `samples` to sample it (without, ranges are an integer "
                    f"grid)"
                )
    if spec.friction and "mu=" in tpl.text.replace(" ", ""):
        raise InputError(f"{key}: {tpl.text!r} sets mu= and the spec has a friction list")
    for ends in ((r.low for r in tpl.ranges), (r.high for r in tpl.ranges)):
        values = tuple(int(x) if r.integral else x for x, r in zip(ends, tpl.ranges, strict=True))
        _check_terrain(tpl.fill(values), key)


def _check_terrain(text: str, key: str) -> None:
    from planner.terrain import terrain_from_spec

    try:
        terrain_from_spec(text)
    except InputError as exc:
        raise InputError(f"{key}: {exc}") from None


def _instances(
    spec: SweepSpec, i: int, tpl: TerrainTemplate
) -> list[tuple[TerrainTemplate, int, str, dict[str, float]]]:
    """(template, sample index, terrain spec as run, range values) of a template."""
    names = [f"{tpl.kind}.{r.key}" for r in tpl.ranges]
    if not tpl.ranges:
        combos: list[tuple[float | int, ...]] = [()]
    elif spec.samples is None:
        combos = list(itertools.product(*(r.grid() for r in tpl.ranges)))
    else:
        rng = np.random.default_rng([spec.seed, i])
        combos = [tuple(r.draw(rng) for r in tpl.ranges) for _ in range(spec.samples)]
    return [
        (tpl, k, tpl.fill(c), {n: float(x) for n, x in zip(names, c, strict=True)})
        for k, c in enumerate(combos)
    ]


def _instance_count(spec: SweepSpec, tpl: TerrainTemplate) -> int:
    if not tpl.ranges:
        return 1
    if spec.samples is not None:
        return spec.samples
    return math.prod(int(r.high) - int(r.low) + 1 for r in tpl.ranges)


def _param_columns(templates: tuple[TerrainTemplate, ...]) -> tuple[str, ...]:
    out: list[str] = []
    for tpl in templates:
        for r in tpl.ranges:
            name = f"{tpl.kind}.{r.key}"
            if name not in out:
                out.append(name)
    return tuple(out)


def _with_mu(spec: str, mu: float | None) -> str:
    if mu is None:
        return spec
    return spec + ("," if ":" in spec else ":") + f"mu={_format(mu)}"


def _with_id(cell: Cell) -> Cell:
    import dataclasses

    return dataclasses.replace(cell, id=cell_id(cell.inputs()))


def _format(value: float | int) -> str:
    if isinstance(value, int) or (
        isinstance(value, float) and value.is_integer() and abs(value) < 1e15
    ):
        return str(int(value))
    return repr(float(value))
