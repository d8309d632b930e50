"""Posture feasibility: can this robot configuration stand still on this terrain?

``check_posture`` finds where each foot touches the terrain, picks the stance (given, or every
foot within ``contact_tol`` of the ground), builds the frictional contacts, the feasible CoM
region (``stability.feasible_region``), the whole-body CoM and its signed margin, the contact
forces that hold it (``stability.force_witness``, newtons) and lists every violation: a stance
foot off the ground or in it, a joint beyond its limits, a CoM outside the region. With
``actuation=True`` (the default) it also computes the actuation-aware region (each stance leg's
torque limits at q as force limits, ``planner.actuation``), the torque use and the binding limit,
and a CoM outside that region is a violation too (docs/actuation.md).

World frame, z up, metres, newtons.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import robots
from planner.actuation import ActuationReport, actuation_check
from planner.terrain import MAX_COORDINATE, Terrain, terrain_from_spec
from stability import Contact, FeasibleRegion, feasible_region, force_witness
from stability.errors import InputError
from stability.io import real, real_array

FloatArray = NDArray[np.float64]

CONTACT_TOL = 0.005  #: m: a foot this close to the surface (above or in it) is on the ground
PROJECTION_ITERATIONS = 30
PROJECTION_TOL = 1e-11  #: m, horizontal step at which the foot projection stops
MAX_CONTACT_TOL = 1.0  #: m, the largest contact tolerance taken
MAX_ANGLE = 100.0  #: rad, the largest |roll|, |pitch|, |yaw| taken for a standing base


@dataclass(frozen=True)
class FootContact:
    """Where a foot sphere meets the terrain.

    Attributes:
        leg: canonical leg name.
        centre: sphere centre (3,), world.
        point: the surface point nearest the centre (3,): the contact point.
        normal: the surface normal there (unit, (3,)).
        mu: friction there.
        gap: signed distance (m) from the sphere to the surface: > 0 above, < 0 inside.
        edge_distance: horizontal distance (m) from the point to the nearest height jump.
        converged: False when the projection's iteration did not settle (a surface curved
            more tightly than the foot, or a foot far from the surface).
    """

    leg: str
    centre: FloatArray
    point: FloatArray
    normal: FloatArray
    mu: float
    gap: float
    edge_distance: float
    converged: bool = True


def foot_contact(terrain: Terrain, leg: str, centre: ArrayLike, radius: float) -> FootContact:
    """Project a foot sphere onto the terrain along the surface normal.

    Solves ``centre = p + s n(p)`` for the surface point ``p = (x, y, h(x, y))`` by fixed-point
    iteration on (x, y) (exact in one step on flat pieces; converges while the sphere is small
    against the surface's radius of curvature); ``gap = s - radius``.
    """
    return foot_contacts(terrain, {leg: centre}, {leg: radius})[leg]


def foot_contacts(
    terrain: Terrain, centres: Mapping[str, ArrayLike], radii: Mapping[str, float]
) -> dict[str, FootContact]:
    """``foot_contact`` for several feet at once (one terrain evaluation per iteration)."""
    legs = list(centres)
    c = np.array([np.asarray(centres[leg], dtype=float).reshape(3) for leg in legs])
    xy = c[:, :2].copy()
    step = np.full(len(legs), np.inf)
    for _ in range(PROJECTION_ITERATIONS):
        h, n = terrain.surface(xy[:, 0], xy[:, 1])
        s = (c[:, 2] - h) / n[:, 2]
        new = c[:, :2] - s[:, None] * n[:, :2]
        step = np.max(np.abs(new - xy), axis=1)
        xy = new
        if float(np.max(step)) < PROJECTION_TOL:
            break
    h, n = terrain.surface(xy[:, 0], xy[:, 1])
    points = np.column_stack((xy, h))
    mu = terrain.friction(xy[:, 0], xy[:, 1])
    edge = terrain.edge_distance(xy[:, 0], xy[:, 1])
    out = {}
    for i, leg in enumerate(legs):
        gap = float((c[i] - points[i]) @ n[i]) - float(radii[leg])
        ok = bool(step[i] < 1e-6)
        out[leg] = FootContact(
            leg, c[i], points[i], n[i], float(mu[i]), gap, float(edge[i]), converged=ok
        )
    return out


@dataclass
class PostureReport:
    """The result of ``check_posture``.

    Attributes:
        robot, terrain: names (the terrain as its spec).
        q: the configuration checked (nq,).
        stance: legs in contact, canonical order.
        contacts: one ``Contact`` per stance leg (named by the leg).
        feet: every leg's ``FootContact`` (stance or not).
        region: the feasible CoM region of the stance (None if it could not be computed).
        com: whole-body CoM (3,), world.
        margin: signed distance (m) of the CoM's horizontal position to the region's
            boundary, positive inside; -inf when the region is empty or missing.
        forces: stance leg -> contact force (3,) in newtons that holds the CoM (empty when
            the CoM is infeasible).
        violations: one sentence per problem; empty when the posture can stand.
        warnings: things worth knowing that do not make the posture infeasible.
        method: the region method; seconds: time taken.
        actuation: the actuation-aware region and torque use (``planner.actuation``), None
            when not asked for (``check_posture(..., actuation=False)``) or without contacts.
    """

    robot: str
    terrain: str
    q: FloatArray
    stance: tuple[str, ...]
    contacts: list[Contact]
    feet: dict[str, FootContact]
    region: FeasibleRegion | None
    com: FloatArray
    margin: float
    forces: dict[str, FloatArray]
    violations: list[str]
    warnings: list[str] = field(default_factory=list)
    method: str = "exact"
    mass: float = 0.0
    seconds: float = 0.0
    actuation: ActuationReport | None = None

    @property
    def feasible(self) -> bool:
        """True when there is no violation."""
        return not self.violations

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (a -inf margin becomes null)."""
        return {
            "robot": self.robot,
            "terrain": self.terrain,
            "feasible": self.feasible,
            "stance": list(self.stance),
            "com": [float(v) for v in self.com],
            "margin": self.margin if math.isfinite(self.margin) else None,
            "mass": self.mass,
            "violations": list(self.violations),
            "warnings": list(self.warnings),
            "method": self.method,
            "seconds": self.seconds,
            "contacts": [c.to_dict() for c in self.contacts],
            "feet": {
                leg: {
                    "point": [float(v) for v in f.point],
                    "normal": [float(v) for v in f.normal],
                    "mu": f.mu,
                    "gap": f.gap,
                    "in_stance": leg in self.stance,
                }
                for leg, f in self.feet.items()
            },
            "forces": {leg: [float(v) for v in f] for leg, f in self.forces.items()},
            "region": None if self.region is None else self.region.to_dict(),
            "q": [float(v) for v in self.q],
            "actuation": None if self.actuation is None else self.actuation.to_dict(),
        }

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    def __str__(self) -> str:
        verdict = "FEASIBLE" if self.feasible else f"INFEASIBLE ({len(self.violations)} problems)"
        lines = [f"{self.robot} on {self.terrain}: {verdict}"]
        if self.region is None:
            region = "no region"
        elif self.region.is_empty:
            region = f"region {self.region.method}: empty"
        else:
            region = (
                f"region {self.region.method}: {len(self.region.vertices)} vertices, "
                f"area {self.region.area:.4f} m^2"
            )
        lines.append(
            f"stance {' '.join(self.stance) or '-'} ({len(self.contacts)} contacts), {region}"
        )
        margin = f"{self.margin * 1000:+.1f} mm" if math.isfinite(self.margin) else "-inf"
        c = self.com
        lines.append(
            f"CoM ({c[0]:+.4f}, {c[1]:+.4f}, {c[2]:+.4f}) m, mass {self.mass:.2f} kg, "
            f"margin {margin}"
        )
        lines.append(
            "leg  stance  contact point (m)             normal                 mu    "
            "gap (mm)  force (N)"
        )
        for leg, f in self.feet.items():
            p, n = f.point, f.normal
            force = self.forces.get(leg)
            ftxt = (
                "" if force is None else f"({force[0]:+7.1f}, {force[1]:+7.1f}, {force[2]:+7.1f})"
            )
            lines.append(
                f"{leg:<4} {'yes' if leg in self.stance else 'no':<7} "
                f"({p[0]:+.3f}, {p[1]:+.3f}, {p[2]:+.3f})  "
                f"({n[0]:+.2f}, {n[1]:+.2f}, {n[2]:+.2f})  {f.mu:4.2f}  "
                f"{f.gap * 1000:+8.1f}  {ftxt}"
            )
        if self.actuation is not None:
            lines.extend(self.actuation.lines())
        for title, items in (("violations", self.violations), ("warnings", self.warnings)):
            if items:
                lines.append(f"{title}:")
                lines.extend(f"  - {v}" for v in items)
        return "\n".join(lines)


def check_posture(
    robot: robots.Robot | str,
    q: ArrayLike,
    terrain: Terrain | str,
    stance: Iterable[str] | None = None,
    method: str = "exact",
    contact_tol: float = CONTACT_TOL,
    edges: int = 8,
    tolerance: float = 1e-4,
    actuation: bool = True,
    effort_scale: float = 1.0,
) -> PostureReport:
    """Check whether configuration ``q`` of ``robot`` can stand still on ``terrain``.

    Args:
        robot: a ``robots.Robot`` or its name.
        q: configuration (nq,), base quaternion x y z w.
        terrain: a ``Terrain`` or a terrain spec.
        stance: the legs meant to be in contact; default every foot whose sphere is within
            ``contact_tol`` of the surface (above it or in it).
        method: region method for ``stability.feasible_region`` ("exact", "polyhedral" or
            "outer"); the force witness uses the exact cones except for "polyhedral".
        contact_tol: metres.
        edges, tolerance: passed to ``feasible_region``.
        actuation: also compute the actuation-aware region (``PostureReport.actuation``); a
            CoM inside the frictional region but outside it is a violation; a robot without
            known torque limits gets a warning instead.
        effort_scale: multiplies every torque limit (> 0; 0.8 keeps 20 % in reserve).
    """
    t0 = time.perf_counter()
    rob = robots.load(robot) if isinstance(robot, str) else robot
    terr = terrain_from_spec(terrain) if isinstance(terrain, str) else terrain
    qq = rob.check_q(q)
    far = float(np.max(np.abs(qq[:3])))
    if far > MAX_COORDINATE:
        raise InputError(
            f"q: base position {qq[:3].tolist()} is outside the coordinate range "
            f"+-{MAX_COORDINATE:g} m"
        )
    tol = real(contact_tol, "contact_tol", nonnegative=True)
    scale = real(effort_scale, "effort_scale", positive=True)
    if tol > MAX_CONTACT_TOL:
        raise InputError(f"contact_tol: {tol:g} m is more than {MAX_CONTACT_TOL:g} m")
    centres = rob.sphere_centres(qq)
    feet = foot_contacts(terr, centres, rob.foot_radius)
    if stance is None:
        legs = tuple(leg for leg in robots.LEGS if feet[leg].gap <= tol)
    else:
        given = [str(s).strip().upper() for s in stance]
        unknown = [s for s in given if s not in robots.LEGS]
        if unknown:
            raise InputError(f"stance: unknown legs {unknown}; legs are {', '.join(robots.LEGS)}")
        if len(set(given)) != len(given):
            raise InputError(f"stance: a leg is listed twice: {given}")
        legs = tuple(leg for leg in robots.LEGS if leg in given)

    violations: list[str] = []
    warnings: list[str] = []
    for leg in legs:
        gap = feet[leg].gap
        if gap > tol:
            violations.append(f"stance foot {leg} is {gap * 1000:.1f} mm above the ground")
        elif gap < -tol:
            violations.append(f"stance foot {leg} is {-gap * 1000:.1f} mm under the ground")
        if feet[leg].edge_distance < rob.foot_radius[leg]:
            warnings.append(
                f"stance foot {leg} is {feet[leg].edge_distance * 1000:.1f} mm from a terrain "
                "edge (less than its radius)"
            )
    for leg in robots.LEGS:
        if not feet[leg].converged:
            warnings.append(
                f"foot {leg}: the projection onto the terrain did not converge (gap uncertain)"
            )
        if leg not in legs and feet[leg].gap < -tol:
            violations.append(
                f"swing foot {leg} is {-feet[leg].gap * 1000:.1f} mm under the ground"
            )
    for joint, excess in rob.joint_limit_violations(qq).items():
        side = "upper" if excess > 0 else "lower"
        violations.append(f"joint {joint} is {abs(excess):.3f} rad beyond its {side} limit")

    contacts = [Contact(feet[leg].point, feet[leg].normal, feet[leg].mu, name=leg) for leg in legs]
    com = rob.com(qq)
    region: FeasibleRegion | None = None
    margin = -math.inf
    forces: dict[str, FloatArray] = {}
    if not contacts:
        violations.append("no foot is on the ground")
    else:
        try:
            region = feasible_region(contacts, method=method, edges=edges, tolerance=tolerance)
        except ValueError as exc:
            violations.append(f"no feasible region for stance {' '.join(legs)}: {exc}")
        if region is not None:
            if region.is_empty:
                violations.append(
                    f"no CoM position is feasible for stance {' '.join(legs)} (empty region)"
                )
            else:
                margin = float(region.margin(com[:2]))
                if margin < 0:
                    violations.append(
                        f"CoM ({com[0]:+.3f}, {com[1]:+.3f}) is {-margin * 1000:.1f} mm outside "
                        f"the feasible region of stance {' '.join(legs)}"
                    )
        if margin >= 0:
            wmethod = "polyhedral" if method == "polyhedral" else "exact"
            witness = force_witness(contacts, com[:2], mass=rob.mass, method=wmethod, edges=edges)
            if witness is None and method == "outer":
                # The outer region over-approximates: the true cones may not hold this CoM.
                violations.append(
                    "no contact forces within the friction cones hold the CoM (it is inside "
                    "the outer bound only)"
                )
            elif witness is None:
                warnings.append("the CoM is on the region's boundary: no force witness found")
            else:
                forces = {leg: np.array(f) for leg, f in zip(legs, witness.forces, strict=True)}
    act = None
    if actuation and contacts:
        act = actuation_check(rob, qq, contacts, com, region, forces, method=method,
                              edges=edges, tolerance=tolerance, effort_scale=scale)  # fmt: skip
        _actuation_findings(act, legs, com, margin >= 0, violations, warnings)
    return PostureReport(
        robot=rob.name,
        terrain=terr.spec,
        q=qq,
        stance=legs,
        contacts=contacts,
        feet=feet,
        region=region,
        com=com,
        margin=margin,
        forces=forces,
        violations=violations,
        warnings=warnings,
        method=method,
        mass=rob.mass,
        seconds=time.perf_counter() - t0,
        actuation=act,
    )


def _actuation_findings(
    act: ActuationReport,
    legs: tuple[str, ...],
    com: FloatArray,
    frictional_ok: bool,
    violations: list[str],
    warnings: list[str],
) -> None:
    """The actuation report's violations (only where the frictional check passed: outside
    the frictional region is outside the actuation-aware one too) and warnings."""
    stance = " ".join(legs)
    if act.region is None:
        warnings.append(f"torque limits not checked: {act.error}")
    elif not frictional_ok:
        return
    elif act.region.is_empty:
        violations.append(
            f"no CoM position is feasible within the torque limits for stance {stance} (empty "
            "actuation-aware region)"
        )
    elif act.margin < 0:
        violations.append(
            f"CoM ({com[0]:+.3f}, {com[1]:+.3f}) is {-act.margin * 1000:.1f} mm outside the "
            f"actuation-aware region of stance {stance} (the motors cannot hold it; "
            f"{act.binding_text()} binds, max torque use {act.max_use * 100:.0f} %)"
        )


def standing_on(
    robot: robots.Robot | str,
    terrain: Terrain | str,
    base: ArrayLike | None = None,
    height: float | None = None,
) -> FloatArray:
    """A standing configuration on the terrain: the standing pose's horizontal layout of foot
    sphere centres moved with the base (x, y, yaw), each sphere lowered onto the surface
    (tangent to it), the joints found by leg IK.

    Args:
        base: (x, y), (x, y, z) or (x, y, z, roll, pitch, yaw); z defaults to the mean
            contact height plus ``height``, angles to 0.
        height: base height above the mean contact height (default: the standing one).

    Raises ``InputError`` (a ``ValueError``) with the IK's report when a foot cannot reach, or
    for a base outside the sane range (``standing_base``).
    """
    rob = robots.load(robot) if isinstance(robot, str) else robot
    terr = terrain_from_spec(terrain) if isinstance(terrain, str) else terrain
    b = standing_base(base)
    if height is not None:
        height = real(height, "height")
        if abs(height) > MAX_COORDINATE:
            raise InputError(f"height: {height:g} m is outside +-{MAX_COORDINATE:g} m")
    centres = rob.sphere_centres(rob.q_standing)
    yaw = b[5]
    rz = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    targets: dict[str, FloatArray] = {}
    normals: dict[str, FloatArray] = {}
    for leg, c in centres.items():
        cxy = b[:2] + rz @ (c[:2] - rob.q_standing[:2])
        # The surface point whose normal passes through the centre's vertical line at the
        # sphere's radius: p_xy = c_xy - r n_xy(p_xy) (fixed point).
        r = rob.foot_radius[leg]
        pxy = cxy.copy()
        for _ in range(PROJECTION_ITERATIONS):
            n = terr.normal(pxy[0], pxy[1]).reshape(3)
            new = cxy - r * n[:2]
            if float(np.max(np.abs(new - pxy))) < PROJECTION_TOL:
                pxy = new
                break
            pxy = new
        contact = terr.contact(float(pxy[0]), float(pxy[1]), name=leg)
        targets[leg], normals[leg] = np.array(contact.position), np.array(contact.normal)
    if math.isnan(b[2]):
        h = rob.q_standing[2] if height is None else float(height)
        b[2] = float(np.mean([t[2] for t in targets.values()])) + h
    res = rob.leg_ik(b[:3], b[3:], targets, normals=normals)
    if not res.success:
        raise InputError(f"{rob.name} cannot stand at base {b.round(4).tolist()}: {res.message}")
    return res.q


def standing_base(base: ArrayLike | None) -> FloatArray:
    """``base`` ((x, y), (x, y, z) or (x, y, z, roll, pitch, yaw); m and rad) as 6 values, z NaN
    when not given; an ``InputError`` for anything else or outside the sane range (positions
    within ``MAX_COORDINATE``, angles within +-``MAX_ANGLE`` rad)."""
    b = np.zeros(6)
    b[2] = math.nan
    if base is None:
        return b
    try:
        vals = real_array(base, "base").reshape(-1)
    except InputError as exc:
        raise InputError(f"{exc}; base must be x,y or x,y,z or x,y,z,roll,pitch,yaw") from None
    if vals.size not in (2, 3, 6):
        raise InputError(
            f"base must be x,y or x,y,z or x,y,z,roll,pitch,yaw, got {vals.size} numbers"
        )
    pos = vals[:3]
    if np.any(np.abs(pos) > MAX_COORDINATE):
        raise InputError(
            f"base: position {pos.tolist()} is outside the coordinate range +-{MAX_COORDINATE:g} m"
        )
    if vals.size == 6 and np.any(np.abs(vals[3:]) > MAX_ANGLE):
        raise InputError(f"base: angles {vals[3:].tolist()} rad are outside +-{MAX_ANGLE:g} rad")
    b[: vals.size] = vals
    return b


def stance_contacts(report: PostureReport) -> Mapping[str, Contact]:
    """The report's contacts by leg."""
    return {c.name: c for c in report.contacts}
