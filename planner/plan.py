"""Crawl plans: frames at a fixed time step plus the list of steps, saved as validated JSON.

The JSON layout is the one in docs/CONTRACTS.md ("Plan JSON"). Frame: world, z up; units: SI
(metres, seconds). ``q`` is in pinocchio order with the base quaternion as ``x y z w``.
Loading reads the file strictly (``stability.io``), validates every field and raises
``stability.errors.InputError`` naming the bad field (for example ``plan.frames[3].q: expected
shape (19), got (18,)``).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robots import LEGS
from stability.errors import CrawlstanceError, InputError
from stability.io import read_json, real, real_array

PHASES = ("shift", "swing", "stand")
STATUSES = ("reached", "failed")


@dataclass
class FrameContact:
    """One stance foot's contact: point on the terrain (m), unit normal into the robot, mu."""

    leg: str
    position: np.ndarray
    normal: np.ndarray
    mu: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "leg": self.leg,
            "position": _floats(self.position),
            "normal": _floats(self.normal),
            "mu": float(self.mu),
        }


@dataclass
class Frame:
    """One sample of the plan.

    Attributes:
        t: time, seconds from the start of the plan.
        q: configuration (nq,), pinocchio order, base quaternion x y z w.
        phase: ``"shift"`` (all feet down, body moving), ``"swing"`` (one foot in the air) or
            ``"stand"``.
        stance: legs on the ground.
        contacts: one ``FrameContact`` per stance leg, same order as ``stance``.
        com: whole-body CoM (3,), world frame, metres.
        margin: signed distance (m) of the CoM to the boundary of the feasible region of the
            stance contacts, as the planner computed it (positive inside).
        swing_foot: optional position (3,) of the swinging foot's lowest point (swing frames).
    """

    t: float
    q: np.ndarray
    phase: str
    stance: list[str]
    contacts: list[FrameContact]
    com: np.ndarray
    margin: float
    swing_foot: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "t": float(self.t),
            "q": _floats(self.q),
            "phase": self.phase,
            "stance": list(self.stance),
            "contacts": [c.to_dict() for c in self.contacts],
            "com": _floats(self.com),
            "margin": float(self.margin),
        }
        if self.swing_foot is not None:
            d["swing_foot"] = _floats(self.swing_foot)
        return d


@dataclass
class Step:
    """One crawl step: which leg moves and where it lands, and what the planner relied on.

    Only ``leg``, ``foothold`` and the scalar summary fields go into the JSON; the rich fields
    (regions, trajectories, poses) are filled by ``CrawlPlanner.next_step`` for callers that
    drive a robot step by step.

    Attributes:
        leg: the lift-off leg.
        foothold: touchdown contact point (3,), world frame, metres.
        normal: terrain normal at the foothold; mu: friction there.
        lift_off_margin: CoM margin (m) in the 3-contact region when the foot lifts off.
        min_swing_margin: smallest CoM margin (m) over every swing sample.
        region: the 3-contact ``FeasibleRegion`` the swing relies on (the stance without ``leg``).
        q_lift_off: configuration at lift-off (after the body shift).
        shift_q: configurations of the body shift before lift-off (all feet down).
        swing_q: configurations during the swing (body still, one leg moving).
        swing_feet: (n, 3) swing-foot contact-point samples, world frame.
        swing_coms, shift_coms: (n, 3) whole-body CoM at each sample.
        swing_margins, shift_margins: (n,) margins of those CoMs in the regions relied on.
        candidates: number of footholds considered; rejected: reason -> count.
        seconds: planning wall time of this step.
    """

    leg: str
    foothold: np.ndarray
    normal: np.ndarray | None = None
    mu: float | None = None
    lift_off_margin: float | None = None
    min_swing_margin: float | None = None
    region: Any = None
    shift_region: Any = None
    q_lift_off: np.ndarray | None = None
    shift_q: list[np.ndarray] = field(default_factory=list)
    swing_q: list[np.ndarray] = field(default_factory=list)
    swing_feet: np.ndarray | None = None
    shift_coms: np.ndarray | None = None
    swing_coms: np.ndarray | None = None
    shift_margins: np.ndarray | None = None
    swing_margins: np.ndarray | None = None
    candidates: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"leg": self.leg, "foothold": _floats(self.foothold)}
        if self.lift_off_margin is not None:
            d["lift_off_margin"] = float(self.lift_off_margin)
        if self.min_swing_margin is not None:
            d["min_swing_margin"] = float(self.min_swing_margin)
        return d


@dataclass
class Plan:
    """A whole crawl: the frames at a fixed ``dt`` and the steps, with the outcome.

    ``status`` is ``"reached"`` or ``"failed"``; a failed plan keeps every frame planned before
    the failure and says in ``reason`` which constraint failed where. ``start`` and ``goal`` are
    world xy (m); ``start_yaw`` and ``goal_yaw`` their yaws (rad), ``None`` when not given (a
    goal without a yaw is reached facing along the walk). ``extra`` holds the optional fields
    (``route``: the body route's poses ``[x, y, yaw]``; ``failures``: every failed attempt of
    a stuck step; ``stats``; ``planner``). ``payload`` is the point mass the robot carried,
    ``(kg, (x, y, z) m in the base frame)`` (``robots.Robot.payload``), or ``None``; in the
    JSON an optional ``"payload": {"mass": kg, "point": [x, y, z]}`` (absent: none).
    ``plan_robot(plan)`` rebuilds the robot the plan was made for.
    """

    robot: str
    terrain: str
    margin: float
    dt: float
    start: np.ndarray
    goal: np.ndarray
    status: str = "reached"
    reason: str | None = None
    frames: list[Frame] = field(default_factory=list)
    steps: list[Step] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    start_yaw: float | None = None
    goal_yaw: float | None = None
    payload: tuple[float, tuple[float, float, float]] | None = None

    @property
    def reached(self) -> bool:
        return self.status == "reached"

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "robot": self.robot,
            "terrain": self.terrain,
            "margin": float(self.margin),
            "dt": float(self.dt),
            "start": _floats(self.start),
            "goal": _floats(self.goal),
            "start_yaw": None if self.start_yaw is None else float(self.start_yaw),
            "goal_yaw": None if self.goal_yaw is None else float(self.goal_yaw),
            "status": self.status,
            "reason": self.reason,
            "frames": [f.to_dict() for f in self.frames],
            "steps": [s.to_dict() for s in self.steps],
        }
        if self.payload is not None:
            d["payload"] = {"mass": float(self.payload[0]), "point": _floats(self.payload[1])}
        d.update(self.extra)
        return d

    def to_json(self, indent: int | None = None) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    def save(self, path: str | Path) -> Path:
        """Write the plan JSON to ``path`` (parent directories are created)."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(self.to_json())
        return p

    @classmethod
    def from_dict(cls, d: Any, nq: int | None = None) -> Plan:
        """Validate a plan dict; ``nq`` (optional) is the configuration size to enforce."""
        return _parse_plan(d, nq)

    @classmethod
    def load(cls, path: str | Path, nq: int | None = None) -> Plan:
        """Load and validate a plan JSON file; errors name the file and the field."""
        data = read_json(path, "plan")
        try:
            return _parse_plan(data, nq)
        except InputError as exc:
            raise InputError(f"plan {Path(path)}: {exc}") from None


# --- validation -----------------------------------------------------------------------------


def _floats(v: Any) -> list[float]:
    return [float(x) for x in np.asarray(v, dtype=float).reshape(-1)]


def _require(d: dict[str, Any], key: str, where: str) -> Any:
    if key not in d:
        raise InputError(f"{where}: missing field {key!r}")
    return d[key]


def _number(v: Any, where: str, positive: bool = False, nonneg: bool = False) -> float:
    return real(v, where, positive=positive, nonnegative=nonneg)


def _vector(v: Any, n: int | None, where: str) -> np.ndarray:
    if not isinstance(v, list):
        raise InputError(f"{where}: expected a list of numbers, got {_short(v)}")
    return real_array(v, where, (-1,) if n is None else (n,))


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) < 60 else s[:57] + "..."


def _leg(v: Any, where: str) -> str:
    if v not in LEGS:
        raise InputError(f"{where}: expected one of {', '.join(LEGS)}, got {v!r}")
    return str(v)


def _parse_contact(c: Any, where: str) -> FrameContact:
    if not isinstance(c, dict):
        raise InputError(f"{where}: expected an object, got {_short(c)}")
    leg = _leg(_require(c, "leg", where), f"{where}.leg")
    pos = _vector(_require(c, "position", where), 3, f"{where}.position")
    normal = _vector(_require(c, "normal", where), 3, f"{where}.normal")
    norm = float(np.linalg.norm(normal))
    if abs(norm - 1.0) > 1e-6:
        raise InputError(f"{where}.normal: must be a unit vector, has norm {norm:.6g}")
    mu = _number(_require(c, "mu", where), f"{where}.mu", positive=True)
    return FrameContact(leg, pos, normal, mu)


def _parse_frame(f: Any, where: str, nq: int | None) -> Frame:
    if not isinstance(f, dict):
        raise InputError(f"{where}: expected an object, got {_short(f)}")
    t = _number(_require(f, "t", where), f"{where}.t", nonneg=True)
    q = _vector(_require(f, "q", where), nq, f"{where}.q")
    if q.size < 7:
        raise InputError(f"{where}.q: expected at least 7 numbers (base pose), got {q.size}")
    qn = float(np.linalg.norm(q[3:7]))
    if abs(qn - 1.0) > 1e-6:
        raise InputError(f"{where}.q: base quaternion q[3:7] (x y z w) must be unit, norm {qn:.6g}")
    phase = _require(f, "phase", where)
    if phase not in PHASES:
        raise InputError(f"{where}.phase: expected one of {', '.join(PHASES)}, got {phase!r}")
    stance_raw = _require(f, "stance", where)
    if not isinstance(stance_raw, list):
        raise InputError(f"{where}.stance: expected a list of leg names, got {_short(stance_raw)}")
    stance = [_leg(s, f"{where}.stance[{i}]") for i, s in enumerate(stance_raw)]
    if len(set(stance)) != len(stance):
        raise InputError(f"{where}.stance: repeated leg in {stance}")
    if phase == "swing" and len(stance) != 3:
        raise InputError(f"{where}.stance: a swing frame needs 3 stance legs, got {stance}")
    if phase in ("shift", "stand") and len(stance) != 4:
        raise InputError(f"{where}.stance: a {phase} frame needs 4 stance legs, got {stance}")
    contacts_raw = _require(f, "contacts", where)
    if not isinstance(contacts_raw, list):
        raise InputError(f"{where}.contacts: expected a list, got {_short(contacts_raw)}")
    contacts = [_parse_contact(c, f"{where}.contacts[{i}]") for i, c in enumerate(contacts_raw)]
    if [c.leg for c in contacts] != stance:
        raise InputError(
            f"{where}.contacts: legs {[c.leg for c in contacts]} do not match stance {stance}"
        )
    com = _vector(_require(f, "com", where), 3, f"{where}.com")
    margin = _number(_require(f, "margin", where), f"{where}.margin")
    swing_foot = None
    if f.get("swing_foot") is not None:
        swing_foot = _vector(f["swing_foot"], 3, f"{where}.swing_foot")
    return Frame(t, q, str(phase), stance, contacts, com, margin, swing_foot)


def _parse_step(s: Any, where: str) -> Step:
    if not isinstance(s, dict):
        raise InputError(f"{where}: expected an object, got {_short(s)}")
    leg = _leg(_require(s, "leg", where), f"{where}.leg")
    foothold = _vector(_require(s, "foothold", where), 3, f"{where}.foothold")
    step = Step(leg, foothold)
    for key in ("lift_off_margin", "min_swing_margin"):
        if s.get(key) is not None:
            setattr(step, key, _number(s[key], f"{where}.{key}"))
    return step


def _parse_plan(d: Any, nq: int | None) -> Plan:
    where = "plan"
    if not isinstance(d, dict):
        raise InputError(f"plan: expected a JSON object, got {type(d).__name__}")
    robot = _require(d, "robot", where)
    if not isinstance(robot, str) or not robot:
        raise InputError(f"plan.robot: expected a robot name, got {robot!r}")
    terrain = _require(d, "terrain", where)
    if not isinstance(terrain, str) or not terrain:
        raise InputError(f"plan.terrain: expected a terrain spec string, got {terrain!r}")
    margin = _number(_require(d, "margin", where), "plan.margin", nonneg=True)
    dt = _number(_require(d, "dt", where), "plan.dt", positive=True)
    start = _vector(_require(d, "start", where), 2, "plan.start")
    goal = _vector(_require(d, "goal", where), 2, "plan.goal")
    yaws = {}
    for key in ("start_yaw", "goal_yaw"):
        v = d.get(key)
        yaws[key] = None if v is None else _number(v, f"plan.{key}")
    status = _require(d, "status", where)
    if status not in STATUSES:
        raise InputError(f"plan.status: expected one of {', '.join(STATUSES)}, got {status!r}")
    reason = d.get("reason")
    if reason is not None and not isinstance(reason, str):
        raise InputError(f"plan.reason: expected null or text, got {_short(reason)}")
    if status == "failed" and not reason:
        raise InputError("plan.reason: a failed plan must say why")
    frames_raw = _require(d, "frames", where)
    if not isinstance(frames_raw, list):
        raise InputError(f"plan.frames: expected a list, got {_short(frames_raw)}")
    frames: list[Frame] = []
    for i, f in enumerate(frames_raw):
        fr = _parse_frame(f, f"plan.frames[{i}]", nq)
        if frames and fr.q.size != frames[0].q.size:
            raise InputError(
                f"plan.frames[{i}].q: expected {frames[0].q.size} numbers like frame 0, "
                f"got {fr.q.size}"
            )
        expected_t = i * dt
        if abs(fr.t - expected_t) > 1e-6 * max(1.0, expected_t):
            raise InputError(
                f"plan.frames[{i}].t: expected {expected_t:.6g} (fixed dt {dt:g}), got {fr.t:.6g}"
            )
        frames.append(fr)
    steps_raw = _require(d, "steps", where)
    if not isinstance(steps_raw, list):
        raise InputError(f"plan.steps: expected a list, got {_short(steps_raw)}")
    steps = [_parse_step(s, f"plan.steps[{i}]") for i, s in enumerate(steps_raw)]
    known = {"robot", "terrain", "margin", "dt", "start", "goal", "status", "reason"}
    known |= {"start_yaw", "goal_yaw"}
    known |= {"frames", "steps", "payload"}
    extra = {k: v for k, v in d.items() if k not in known}
    plan = Plan(
        str(robot), str(terrain), margin, dt, start, goal, str(status), reason, frames, steps, extra
    )
    plan.start_yaw, plan.goal_yaw = yaws["start_yaw"], yaws["goal_yaw"]
    plan.payload = payload_from_dict(d)
    return plan


def payload_from_dict(d: dict[str, Any]) -> tuple[float, tuple[float, float, float]] | None:
    """The optional ``payload`` of a plan dict (``{"mass": kg, "point": [x, y, z]}``), or
    ``None`` when absent; ``InputError`` naming the field when malformed."""
    raw = d.get("payload")
    if raw is None:
        return None
    if not isinstance(raw, dict) or set(raw) != {"mass", "point"}:
        raise InputError(
            f'plan.payload: expected {{"mass": kg, "point": [x, y, z]}}, got {_short(raw)}'
        )
    mass = _number(raw["mass"], "plan.payload.mass", nonneg=True)
    point = _vector(raw["point"], 3, "plan.payload.point")
    return mass, (float(point[0]), float(point[1]), float(point[2]))


def plan_robot(plan: Plan | dict[str, Any]) -> Any:
    """The robot a plan (a ``Plan`` or a plan dict) was made for: ``robots.load(plan.robot,
    payload=plan.payload)``. ``InputError`` naming ``plan.robot`` when it cannot be loaded."""
    import robots

    name, payload = (
        (plan.robot, plan.payload)
        if isinstance(plan, Plan)
        else (plan.get("robot"), payload_from_dict(plan))
    )
    try:
        return robots.load(name, payload=payload)  # type: ignore[arg-type]
    except CrawlstanceError:
        raise
    except ValueError as exc:
        raise InputError(f"plan.robot: {exc}") from None


def load_plan(plan: str | Path | dict[str, Any] | Plan, nq: int | None = None) -> Plan:
    """A ``Plan`` from a path, a dict or a ``Plan`` (validated)."""
    if isinstance(plan, Plan):
        return plan
    if isinstance(plan, dict):
        return Plan.from_dict(plan, nq)
    return Plan.load(plan, nq)


def frames_of_phase(plan: Plan, phases: Sequence[str]) -> list[Frame]:
    """The frames whose phase is one of ``phases``."""
    return [f for f in plan.frames if f.phase in phases]
