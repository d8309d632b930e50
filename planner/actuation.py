"""The stance's actuation limits: each stance leg's torque limits as force limits on its contact.

At a configuration q, the forces the ground may apply to a stance foot (on the robot, world
frame, newtons) are those inside the friction cone **and** inside the leg's force polytope
``A f <= b`` (``robots.force_polytope``: ``|g_leg(q) - J(q)^T f| <= tau_max``). This module is
the one place the planner turns a robot and a configuration into ``stability.ForceLimits`` on
the stance's contacts (docs/actuation.md). The limits depend on q:
a region computed with them holds for that configuration only.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import robots
from stability import Contact, FeasibleRegion, ForceLimits, feasible_region, force_witness
from stability.errors import InputError

__all__ = [
    "BIND_TOL",
    "ActuationReport",
    "actuation_check",
    "actuation_contacts",
    "limits_name",
    "nearest_boundary_point",
    "stance_force_limits",
    "torque_table",
]

FloatArray = NDArray[np.float64]


def limits_name(leg: str) -> str:
    """The ``ForceLimits.name`` of a leg's torque limits (``"LF torque limits"``)."""
    return f"{leg} torque limits"


def stance_force_limits(
    robot: robots.Robot,
    q: ArrayLike,
    legs: Iterable[str],
    *,
    normals: Mapping[str, ArrayLike] | None = None,
    effort_scale: float = 1.0,
) -> dict[str, ForceLimits]:
    """leg -> ``stability.ForceLimits`` of each of ``legs`` at ``q``.

    Args:
        robot: a ``robots.Robot`` (its payload, if any, is in its model: the leg torques do not
            change with it, the weight the stance holds does).
        q: configuration (nq,), base quaternion x y z w.
        legs: stance legs (``robots.LEGS`` names).
        normals: leg -> unit surface normal at the foot (where the foot sphere touches; default
            +z).
        effort_scale: multiplies every torque limit (0.8 keeps 20 % in reserve).

    Raises ``robots.RobotError`` (a ``ValueError``) for an unknown leg or a joint without a
    known torque limit (named).
    """
    out: dict[str, ForceLimits] = {}
    for leg, lim in robot.force_limits(
        q, tuple(legs), effort_scale=effort_scale, normals=normals
    ).items():
        out[leg] = ForceLimits(lim.A, lim.b, limits_name(leg))
    return out


def actuation_contacts(
    robot: robots.Robot,
    q: ArrayLike,
    contacts: Sequence[Contact],
    *,
    effort_scale: float = 1.0,
) -> list[Contact]:
    """The ``contacts`` (each named by its leg, as ``planner.posture`` builds them) with their
    leg's torque limits at ``q`` as ``force_limits`` (any limits they carried are replaced).
    The foot's surface normal is the contact's normal. Regions and witnesses of the result need
    ``mass=robot.mass`` (kg; the payload included).

    Raises ``InputError`` naming a contact whose name is not a leg.
    """
    legs = [c.name for c in contacts]
    bad = [n for n in legs if n not in robots.LEGS]
    if bad:
        raise InputError(
            f"contacts: names {bad} are not legs ({', '.join(robots.LEGS)}); actuation limits "
            "need each contact named by its leg"
        )
    normals = {c.name: c.normal for c in contacts}
    limits = stance_force_limits(robot, q, legs, normals=normals, effort_scale=effort_scale)
    return [c.with_limits(limits[c.name]) for c in contacts]


#: m: a point of the actuation-aware boundary this close to the frictional region's boundary is
#: where friction binds (both regions are certified to ``tolerance``; this is a few times it).
BIND_TOL = 5e-4


@dataclass
class ActuationReport:
    """The actuation-aware part of a posture check (``check_posture(..., actuation=True)``).

    Attributes:
        region: the feasible CoM region of the stance with each leg's torque limits at q
            (``stability.feasible_region(..., mass=)``, same method as the frictional one);
            None when it could not be computed (``error`` says why).
        margin: signed distance (m) of the CoM's horizontal position to its boundary, positive
            inside; -inf when the region is empty or missing.
        mass: the weight's mass (kg, the payload included).
        forces: stance leg -> the force (3,) (on the robot, world frame, N) that holds the CoM
            within both the friction cones and the torque limits (the max-margin witness);
            empty when the CoM is outside.
        torques: leg -> joint name -> torque (N m) at ``use_forces``.
        torque_use: leg -> joint name -> |tau| / tau_max at ``use_forces`` (above 1 a limit
            is exceeded).
        use_forces: ``"actuation"`` (the forces above) or ``"frictional"`` (the frictional
            witness, when the CoM is outside the actuation-aware region: some use is then
            above 1), ``""`` when there are none.
        binding: what stops the CoM at the boundary point of the actuation-aware region
            nearest to it: ``"friction"`` (that point is on the frictional region's boundary
            too) or ``"torque"``; ``""`` when unknown.
        binding_leg, binding_joint: the joint with the largest use there (``binding ==
            "torque"``), else the leg whose friction cone is nearest its boundary (or ``""``).
        boundary_point: (2,) that nearest boundary point (m), or None.
        effort_scale: the factor the torque limits were multiplied by.
        error: why there is no region (for example no torque limit known), else ``""``.
    """

    region: FeasibleRegion | None
    margin: float
    mass: float
    forces: dict[str, FloatArray] = field(default_factory=dict)
    torques: dict[str, dict[str, float]] = field(default_factory=dict)
    torque_use: dict[str, dict[str, float]] = field(default_factory=dict)
    use_forces: str = ""
    binding: str = ""
    binding_leg: str = ""
    binding_joint: str = ""
    boundary_point: FloatArray | None = None
    effort_scale: float = 1.0
    error: str = ""
    seconds: float = 0.0

    @property
    def inside(self) -> bool:
        """True when the CoM is inside the actuation-aware region (margin >= 0)."""
        return self.margin >= 0.0

    @property
    def max_use(self) -> float:
        """The largest torque use (0 when there is none)."""
        return max((u for j in self.torque_use.values() for u in j.values()), default=0.0)

    def binding_text(self) -> str:
        """One phrase: ``"torque of LF_KFE (LF)"``, ``"friction (cone of RH)"`` or ``"-"``."""
        if self.binding == "torque":
            return f"torque of {self.binding_joint} ({self.binding_leg})"
        if self.binding == "friction":
            return f"friction (cone of {self.binding_leg})" if self.binding_leg else "friction"
        return "-"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (a -inf margin becomes null)."""
        bp = self.boundary_point
        return {
            "region": None if self.region is None else self.region.to_dict(),
            "area": None if self.region is None else self.region.area,
            "margin": self.margin if math.isfinite(self.margin) else None,
            "inside": self.inside,
            "mass": self.mass,
            "forces": {leg: [float(v) for v in f] for leg, f in self.forces.items()},
            "torques": self.torques,
            "torque_use": self.torque_use,
            "max_use": self.max_use,
            "use_forces": self.use_forces,
            "binding": self.binding,
            "binding_leg": self.binding_leg,
            "binding_joint": self.binding_joint,
            "boundary_point": None if bp is None else [float(v) for v in bp],
            "effort_scale": self.effort_scale,
            "error": self.error,
            "seconds": self.seconds,
        }

    def lines(self) -> list[str]:
        """The report's text lines (region, margin, binding limit, the torque-use table)."""
        if self.region is None:
            head = f"actuation-aware region: none ({self.error})"
        elif self.region.is_empty:
            head = f"actuation-aware region {self.region.method}: empty"
        else:
            head = (
                f"actuation-aware region {self.region.method}: {len(self.region.vertices)} "
                f"vertices, area {self.region.area:.4f} m^2"
            )
        out = [head]
        if self.region is not None:
            margin = f"{self.margin * 1000:+.1f} mm" if math.isfinite(self.margin) else "-inf"
            where = "inside" if self.inside else "OUTSIDE"
            out.append(
                f"CoM {where} it: margin {margin}; binding limit: {self.binding_text()}"
                + (f" (torque limits x {self.effort_scale:g})" if self.effort_scale != 1 else "")
            )
        if self.torque_use:
            src = "actuation-aware" if self.use_forces == "actuation" else "frictional"
            out.append(f"torque use at the {src} witness forces (|tau| / tau_max):")
            for leg, joints in self.torque_use.items():
                cells = "  ".join(
                    f"{j} {u * 100:5.1f} % ({self.torques[leg][j]:+.2f} N m)"
                    for j, u in joints.items()
                )
                out.append(f"  {leg:<3} {cells}")
        return out


def nearest_boundary_point(vertices: FloatArray, point: ArrayLike) -> FloatArray:
    """The point (2,) of the convex polygon's boundary (vertices (n, 2), n >= 1) nearest to
    ``point`` (2,), metres."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    p = np.asarray(point, dtype=float).reshape(2)
    if len(v) == 1:
        return v[0].copy()
    a, b = v, np.roll(v, -1, axis=0)
    d = b - a
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / dd, 0.0, 1.0)
    near = a + t[:, None] * d
    return np.asarray(near[int(np.argmin(np.linalg.norm(near - p, axis=1)))], dtype=float)


def torque_table(
    legs_limits: Mapping[str, robots.LegForceLimits], forces: Mapping[str, ArrayLike]
) -> tuple[dict[str, dict[str, float]], dict[str, dict[str, float]]]:
    """(torques, use): leg -> joint -> N m and |tau| / tau_max at ``forces`` (leg -> (3,) N,
    on the robot, world frame)."""
    torques: dict[str, dict[str, float]] = {}
    use: dict[str, dict[str, float]] = {}
    for leg, f in forces.items():
        lim = legs_limits[leg]
        tau, u = lim.torques(f), lim.usage(f)
        torques[leg] = {j: float(t) for j, t in zip(lim.joints, tau, strict=True)}
        use[leg] = {j: float(x) for j, x in zip(lim.joints, u, strict=True)}
    return torques, use


def _argmax_use(use: Mapping[str, Mapping[str, float]]) -> tuple[str, str]:
    best = max(((u, leg, j) for leg, js in use.items() for j, u in js.items()), default=None)
    return ("", "") if best is None else (best[1], best[2])


def actuation_check(
    robot: robots.Robot,
    q: ArrayLike,
    contacts: Sequence[Contact],
    com: ArrayLike,
    frictional: FeasibleRegion | None,
    frictional_forces: Mapping[str, ArrayLike] | None = None,
    *,
    method: str = "exact",
    edges: int = 8,
    tolerance: float = 1e-4,
    effort_scale: float = 1.0,
) -> ActuationReport:
    """The actuation-aware region of a stance at ``q`` and where the CoM is in it.

    Args:
        robot: a ``robots.Robot``; its ``mass`` (kg, payload included) scales the limits.
        q: configuration (nq,).
        contacts: the stance's frictional contacts, each named by its leg (world frame).
        com: whole-body CoM (3,) (m, world); its horizontal position is tested.
        frictional: the frictional region of the same stance (for which limit binds), or None.
        frictional_forces: leg -> the frictional witness (N), for the torque use when the CoM
            is outside the actuation-aware region.
        method, edges, tolerance: as ``stability.feasible_region``; the witness uses the exact
            cones except for ``"polyhedral"``.
        effort_scale: multiplies every torque limit.

    Never raises for a stance it cannot compute (no known torque limit, a solver failure):
    ``error`` says why and ``region`` is None.
    """
    t0 = time.perf_counter()
    qq = robot.check_q(q)
    c_xy = np.asarray(com, dtype=float).reshape(3)[:2]
    mass = float(robot.mass)
    rep = ActuationReport(region=None, margin=-math.inf, mass=mass, effort_scale=effort_scale)
    legs = [c.name for c in contacts]
    try:
        normals = {c.name: c.normal for c in contacts}
        lims = robot.force_limits(qq, legs, effort_scale=effort_scale, normals=normals)
        limited = [c.with_limits(ForceLimits(lims[c.name].A, lims[c.name].b, limits_name(c.name)))
                   for c in contacts]  # fmt: skip
        region = feasible_region(
            limited, method=method, edges=edges, tolerance=tolerance, mass=mass
        )
    except ValueError as exc:
        rep.error = str(exc)
        rep.seconds = time.perf_counter() - t0
        return rep
    rep.region = region
    wmethod = "polyhedral" if method == "polyhedral" else "exact"
    if not region.is_empty:
        rep.margin = float(region.margin(c_xy))
        if rep.margin >= 0:
            w = force_witness(limited, c_xy, mass=mass, method=wmethod, edges=edges)
            if w is not None:
                rep.forces = {leg: np.array(f) for leg, f in zip(legs, w.forces, strict=True)}
                rep.use_forces = "actuation"
        _binding(rep, limited, lims, frictional, c_xy, wmethod, edges)
    if not rep.forces and frictional_forces:
        rep.use_forces = "frictional"
        rep.torques, rep.torque_use = torque_table(lims, frictional_forces)
    elif rep.forces:
        rep.torques, rep.torque_use = torque_table(lims, rep.forces)
    rep.seconds = time.perf_counter() - t0
    return rep


def _binding(
    rep: ActuationReport,
    limited: Sequence[Contact],
    lims: Mapping[str, robots.LegForceLimits],
    frictional: FeasibleRegion | None,
    c_xy: FloatArray,
    wmethod: str,
    edges: int,
) -> None:
    """Fill ``rep.binding*``: at the actuation-aware boundary point nearest the CoM, friction
    binds when the frictional region's boundary passes there too; else the torque of the joint
    with the largest use at the max-margin forces just inside that point."""
    assert rep.region is not None
    verts = rep.region.vertices
    bp = nearest_boundary_point(verts, c_xy)
    rep.boundary_point = bp
    legs = [c.name for c in limited]
    if frictional is not None and not frictional.is_empty:
        if abs(float(frictional.margin(bp))) <= BIND_TOL:
            rep.binding = "friction"
    # Just inside the boundary the max-margin forces are nearly the boundary's forces: the
    # joint (or cone) that stops the CoM is the one at its limit there.
    centre = np.mean(verts, axis=0)
    gap = float(np.linalg.norm(centre - bp))
    probe = bp + (centre - bp) * min(1.0, 2 * BIND_TOL / gap) if gap > 0 else bp
    w = force_witness(limited, probe, mass=rep.mass, method=wmethod, edges=edges)
    if w is None:
        return
    forces = {leg: np.array(f) for leg, f in zip(legs, w.forces, strict=True)}
    if rep.binding == "friction":
        rep.binding_leg = legs[int(np.argmin(w.cone_margins))]
        return
    _, use = torque_table(lims, forces)
    rep.binding = "torque"
    rep.binding_leg, rep.binding_joint = _argmax_use(use)
