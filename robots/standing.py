"""A standing configuration derived from the legs alone, for robots without an SRDF posture.

The base is level at the origin; each foot's sphere centre goes under its hip (the hip pitch
joint, or the first joint of a two-joint leg) at the lateral offset the leg has at zero
angles, at a height that is a fraction of the leg's reach (hip to foot with the knee as
straight as its limits allow); the base height puts every foot's lowest point on z = 0. Each
leg is solved by its chain's IK with the knee on the side the caller asks for. Frames: base
frame at the origin (= world), metres, radians.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robots.errors import RobotError
from robots.ik import LegChain
from robots.legs import LEGS

__all__ = ["FRACTIONS", "KNEES", "Standing", "derive_standing", "leg_reach"]

FloatArray = NDArray[np.float64]

#: Fractions of the shortest leg's reach tried in turn for the hip-to-foot height.
FRACTIONS: tuple[float, ...] = (0.8, 0.7, 0.85, 0.6, 0.5, 0.9)
#: Knee directions: every knee behind or in front of its hip-foot line, front knees behind
#: and hind knees in front (inward, as ANYmal), or the reverse (outward).
KNEES: tuple[str, ...] = ("backward", "forward", "inward", "outward")


@dataclass(frozen=True)
class Standing:
    """A derived standing configuration and how it was found.

    Attributes:
        q: (nq,) configuration: base at (0, 0, height), level; legs solved; other joints at 0
            (or the nearest limit).
        height: base height (m).
        fraction: hip-to-foot height over the shortest leg's reach.
        text: one sentence for ``Robot.derivations``.
    """

    q: FloatArray
    height: float
    fraction: float
    text: str


def hip_index(chain: LegChain) -> int:
    """Index in the chain of the hip pitch joint: the second of three or more, else the first."""
    return 1 if chain.n >= 3 else 0


def leg_reach(chain: LegChain, samples: int = 37) -> tuple[float, float]:
    """(shortest, longest) distance (m) from the hip joint to the foot sphere centre over the
    last joint's range (within its limits and one turn), the other joints at 0."""
    hip = chain.origins[hip_index(chain)]
    lo = max(float(chain.lower[-1]), -np.pi)
    hi = min(float(chain.upper[-1]), np.pi)
    q = np.zeros(chain.n)
    dists = []
    for k in np.linspace(lo, hi, samples):
        q[-1] = k
        dists.append(float(np.linalg.norm(chain.fk(q) - hip)))
    return min(dists), max(dists)


def _knee_behind(leg: str, knees: str) -> bool:
    front = leg.endswith("F")
    return {
        "backward": True,
        "forward": False,
        "inward": front,
        "outward": not front,
    }[knees]


def _solve(chain: LegChain, target: FloatArray, knee_behind: bool) -> FloatArray | None:
    """Joint angles (in limits) reaching ``target`` (base frame), the knee on the asked side
    if possible; None when no start reaches it."""
    knee_chain = LegChain(
        chain.leg, chain.joint_names, chain.q_index, chain.v_index, chain.origins, chain.axes,
        chain.origins[-1], chain.lower, chain.upper,
    )  # fmt: skip
    found: list[tuple[bool, FloatArray]] = []
    for bend in (0.6, -0.6, 1.2, -1.2):
        ref = np.clip(np.zeros(chain.n), chain.lower, chain.upper)
        ref[-1] = np.clip(bend, chain.lower[-1], chain.upper[-1])
        if chain.closed_form:
            q = chain.solve_closed_form(target, ref)
        else:
            q = chain.solve_dls(target, ref, max_iter=200)
        if np.any(q < chain.lower - 1e-9) or np.any(q > chain.upper + 1e-9):
            continue
        if float(np.linalg.norm(chain.fk(q) - target)) > 1e-7:
            continue
        hip = chain.origins[hip_index(chain)]
        knee = knee_chain.fk(q)
        # Behind: the knee's x is below the hip-foot line's x at the knee's height.
        s = (knee[2] - hip[2]) / (target[2] - hip[2]) if target[2] != hip[2] else 0.0
        line_x = hip[0] + s * (target[0] - hip[0])
        found.append((bool(knee[0] < line_x), q))
    for behind, q in found:
        if behind == knee_behind:
            return q
    return found[0][1] if found else None


def _in_plane(chain: LegChain, target: FloatArray) -> FloatArray:
    """``target`` projected on the leg's plane when all its joint axes are parallel (a leg
    without abduction moves its foot in one plane: through the hip, normal to the axes),
    moved sideways (along y) when the plane allows, so that its height stays."""
    axis = chain.axes[0] / np.linalg.norm(chain.axes[0])
    if any(np.linalg.norm(np.cross(axis, a)) > 1e-9 for a in chain.axes[1:]):
        return target
    off = float((target - chain.origins[0]) @ axis)
    if abs(axis[1]) > 0.5:  # move the foot sideways only: its height and x stay
        return target - np.array([0.0, off / axis[1], 0.0])
    return target - off * axis


def derive_standing(
    chains: Mapping[str, LegChain],
    foot_radius: Mapping[str, float],
    nq: int,
    lower: FloatArray,
    upper: FloatArray,
    knees: str = "backward",
) -> Standing:
    """A standing configuration: feet under the hips, touching z = 0 (see the module text).

    Args:
        chains: leg -> its chain (base frame at zero angles).
        foot_radius: leg -> foot sphere radius (m).
        nq: configuration size (7 base coordinates + joints).
        lower, upper: joint limits (rad), (nq - 7,), q order.
        knees: one of ``KNEES``.

    Raises:
        RobotError: no fraction of the reach gives a configuration within the limits.
    """
    if knees not in KNEES:
        raise RobotError(f"knees must be one of {', '.join(KNEES)}, got {knees!r}")
    reach = {leg: leg_reach(chains[leg])[1] for leg in LEGS}
    hips = {leg: chains[leg].origins[hip_index(chains[leg])] for leg in LEGS}
    # Lateral offset at zero angles: the leg's plane with the abduction at 0.
    side = {leg: float(chains[leg].fk(np.zeros(chains[leg].n))[1]) for leg in LEGS}
    q0 = np.zeros(nq)
    q0[6] = 1.0
    q0[7:] = np.clip(0.0, lower, upper)
    for fraction in FRACTIONS:
        # Every foot's lowest point at one height c below the base: the shortest leg sets it.
        c = max(float(hips[leg][2]) - fraction * reach[leg] - foot_radius[leg] for leg in LEGS)
        q = q0.copy()
        ok = True
        for leg in LEGS:
            chain = chains[leg]
            target = _in_plane(chain, np.array([hips[leg][0], side[leg], c + foot_radius[leg]]))
            sol = _solve(chain, target, _knee_behind(leg, knees))
            if sol is None:
                ok = False
                break
            q[chain.q_index] = sol
        if ok:
            q[2] = -c
            text = (
                f"standing configuration (no SRDF): feet under the hips, {-c:.3f} m base "
                f"height ({fraction:.2f} of the shortest leg's reach "
                f"{min(reach.values()):.3f} m), knees {knees}, solved by the legs' IK; "
                "feet touching z = 0"
            )
            return Standing(q, -c, fraction, text)
    raise RobotError(
        "standing: no configuration with the feet under the hips within the joint limits at "
        f"{', '.join(f'{f:.2f}' for f in FRACTIONS)} of the legs' reach "
        f"({', '.join(f'{leg} {reach[leg]:.3f} m' for leg in LEGS)}); check [limits] and "
        "[feet], or give an SRDF with a standing posture"
    )
