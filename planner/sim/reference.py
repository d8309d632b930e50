"""A plan's frames as smooth reference trajectories for a controller.

From the plan's configurations (world frame, Pinocchio's q with the base quaternion x y z w) this
builds cubic splines of the base position, the base orientation (rotation vector relative to the
first frame's attitude), the joint angles and each foot's sphere centre, so that a controller gets
positions, velocities (m/s, rad/s) and accelerations (m/s^2, rad/s^2) at any time, plus the
contact schedule: which legs are in stance at time t, and the normal-force bound that hands the
load over smoothly at lift-off and touchdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import robots
from robots import Robot
from robots.rotations import exp_so3, log_so3, quat_xyzw_to_matrix, skew

FloatArray = NDArray[np.float64]

#: Seconds over which a lifting foot's normal-force bound falls to zero before lift-off.
UNLOAD_TIME = 0.2
#: Seconds over which a landing foot's normal-force bound rises to full after touchdown.
LOAD_TIME = 0.1


@dataclass
class Sample:
    """The reference at one instant (world frame)."""

    base_p: FloatArray  #: base position (3,), m
    base_v: FloatArray  #: base velocity (3,), m/s
    base_a: FloatArray  #: base acceleration (3,), m/s^2
    base_R: FloatArray  #: base rotation matrix (3, 3)
    base_w: FloatArray  #: base angular velocity (3,), rad/s, world frame
    base_dw: FloatArray  #: base angular acceleration (3,), rad/s^2, world frame
    joints: FloatArray  #: joint angles (nq - 7,), rad
    joints_v: FloatArray  #: joint velocities (nq - 7,), rad/s
    joints_a: FloatArray  #: joint accelerations (nq - 7,), rad/s^2
    feet_p: dict[str, FloatArray]  #: sphere centres, m
    feet_v: dict[str, FloatArray]
    feet_a: dict[str, FloatArray]
    stance: tuple[str, ...]  #: legs that carry load
    fmax: dict[str, float]  #: normal-force bound as a fraction of the full bound (0..1)
    # The same numbers stacked for the controller's compiled step (set by ``Reference``):
    #: base_p, base_v, base_a, base_w, base_dw (5, 3)
    base_stack: FloatArray | None = None
    #: joints, joints_v, joints_a (3, nq - 7)
    joints_stack: FloatArray | None = None
    #: feet_p, feet_v, feet_a (3, 4, 3) in ``robots.LEGS`` order
    feet_pva: FloatArray | None = None
    #: fmax (4,) in ``robots.LEGS`` order (0 for a swing foot)
    load: FloatArray | None = None


class Reference:
    """Splines through a plan's frames; ``sample(t)`` for any t in [0, duration]."""

    def __init__(self, robot: Robot, frames: list[dict[str, Any]]) -> None:
        from scipy.interpolate import CubicSpline

        if len(frames) < 2:
            raise ValueError("a plan needs at least two frames to be executed")
        self.robot = robot
        t = np.array([float(f["t"]) for f in frames])
        qs = np.array([np.asarray(f["q"], dtype=float) for f in frames])
        self.t = t
        self.duration = float(t[-1])
        self.R0 = quat_xyzw_to_matrix(qs[0, 3:7])
        rotvec = np.array([log_so3(self.R0.T @ quat_xyzw_to_matrix(q[3:7])) for q in qs])
        self._pos = CubicSpline(t, qs[:, :3], bc_type="clamped")
        self._rot = CubicSpline(t, rotvec, bc_type="clamped")
        self._joints = CubicSpline(t, qs[:, 7:], bc_type="clamped")
        centres = [robot.sphere_centres(q) for q in qs]
        self._feet = {
            leg: CubicSpline(t, np.array([c[leg] for c in centres]), bc_type="clamped")
            for leg in robots.LEGS
        }
        self._stance = _interval_stances([tuple(f["stance"]) for f in frames])
        self._events = _contact_events(t, self._stance)
        self._table: list[Sample] = []
        self._table_dt = 0.0

    def tabulate(self, dt: float) -> None:
        """Precompute :meth:`sample` on a grid of step ``dt`` (s); later calls look it up (the
        controller's hot path: one lookup instead of a dozen spline evaluations). The splines
        are evaluated on the whole grid at once (a per-instant evaluation costs about 0.6 ms)."""
        n = math.floor(self.duration / dt) + 1
        ts = np.arange(n, dtype=np.float64) * dt
        rots = self.R0 @ _exp_so3_many(self._rot(ts))
        w = self._omega_many(ts)
        h = 1e-4
        dw = (
            self._omega_many(np.minimum(ts + h, self.duration))
            - self._omega_many(np.maximum(ts - h, 0.0))
        ) / (2 * h)
        pos, vel, acc = self._pos(ts), self._pos(ts, 1), self._pos(ts, 2)
        joints, joints_v, joints_a = self._joints(ts), self._joints(ts, 1), self._joints(ts, 2)
        feet = {leg: (s(ts), s(ts, 1), s(ts, 2)) for leg, s in self._feet.items()}
        pva = np.stack([np.stack([feet[leg][k] for leg in robots.LEGS], axis=1) for k in range(3)])
        pva = np.ascontiguousarray(pva.transpose(1, 0, 2, 3))  # (n, 3, 4, 3)
        index = np.clip(np.searchsorted(self.t, ts, side="right") - 1, 0, len(self.t) - 1)
        fractions = {leg: self._load_fraction_many(leg, ts) for leg in robots.LEGS}
        on = np.array([[leg in st for leg in robots.LEGS] for st in self._stance])[index]
        load = np.where(on, np.column_stack([fractions[leg] for leg in robots.LEGS]), 0.0)
        base = np.stack([pos, vel, acc, w, dw], axis=1)  # (n, 5, 3)
        jstack = np.stack([joints, joints_v, joints_a], axis=1)  # (n, 3, nj)
        table = []
        for i in range(n):
            stance = self._stance[int(index[i])]
            table.append(
                Sample(
                    base_p=base[i, 0],
                    base_v=base[i, 1],
                    base_a=base[i, 2],
                    base_R=rots[i],
                    base_w=base[i, 3],
                    base_dw=base[i, 4],
                    joints=jstack[i, 0],
                    joints_v=jstack[i, 1],
                    joints_a=jstack[i, 2],
                    feet_p={leg: f[0][i] for leg, f in feet.items()},
                    feet_v={leg: f[1][i] for leg, f in feet.items()},
                    feet_a={leg: f[2][i] for leg, f in feet.items()},
                    stance=stance,
                    fmax={leg: float(x) for leg, x in zip(robots.LEGS, load[i], strict=True)},
                    base_stack=base[i],
                    joints_stack=jstack[i],
                    feet_pva=pva[i],
                    load=load[i],
                )
            )
        self._table = table
        self._table_dt = dt

    def grid(self, dt: float) -> list[Sample]:
        """The samples at ``i * dt`` for ``i = 0 .. floor(duration / dt)`` (tabulated on first
        use): ``grid(dt)[i]`` is ``sample(i * dt)``."""
        if not self._table or abs(self._table_dt - dt) > 1e-15:
            self.tabulate(dt)
        return self._table

    def stance_at(self, t: float) -> tuple[str, ...]:
        """Legs the plan has on the ground at time t (the frame at or before t, less a leg
        that lifts before the next frame)."""
        i = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 1))
        return self._stance[i]

    def sample(self, t: float) -> Sample:
        """The reference at time ``t`` (clamped to the plan's time span)."""
        t = float(np.clip(t, 0.0, self.duration))
        table = self._table
        if table:
            i = round(t / self._table_dt)
            if abs(i * self._table_dt - t) < 1e-9 and i < len(table):
                return table[i]
        return self._evaluate(t)

    def _evaluate(self, t: float) -> Sample:
        rot = self.R0 @ exp_so3(self._rot(t))
        w = self._omega(t)
        h = 1e-4
        dw = (self._omega(min(t + h, self.duration)) - self._omega(max(t - h, 0.0))) / (2 * h)
        stance = self.stance_at(t)
        fmax = {leg: self._load_fraction(leg, t) if leg in stance else 0.0 for leg in robots.LEGS}
        feet = {leg: (s(t), s(t, 1), s(t, 2)) for leg, s in self._feet.items()}
        base = np.array([self._pos(t), self._pos(t, 1), self._pos(t, 2), w, dw])
        jstack = np.array([self._joints(t), self._joints(t, 1), self._joints(t, 2)])
        return Sample(
            base_p=base[0],
            base_v=base[1],
            base_a=base[2],
            base_R=rot,
            base_w=base[3],
            base_dw=base[4],
            joints=jstack[0],
            joints_v=jstack[1],
            joints_a=jstack[2],
            feet_p={leg: f[0] for leg, f in feet.items()},
            feet_v={leg: f[1] for leg, f in feet.items()},
            feet_a={leg: f[2] for leg, f in feet.items()},
            stance=stance,
            fmax=fmax,
            base_stack=base,
            joints_stack=jstack,
            feet_pva=np.array([[feet[leg][k] for leg in robots.LEGS] for k in range(3)]),
            load=np.array([fmax[leg] for leg in robots.LEGS]),
        )

    def _omega(self, t: float) -> FloatArray:
        """World angular velocity of R(t) = R0 Exp(phi(t)): R0 J_l(phi) dphi/dt."""
        phi, dphi = self._rot(t), self._rot(t, 1)
        return self.R0 @ (_left_jacobian(phi) @ dphi)

    def _omega_many(self, ts: FloatArray) -> FloatArray:
        """:meth:`_omega` at every time of ``ts`` (n, 3)."""
        phi, dphi = self._rot(ts), self._rot(ts, 1)
        return np.einsum("ij,njk,nk->ni", self.R0, _left_jacobian_many(phi), dphi)

    def _load_fraction_many(self, leg: str, ts: FloatArray) -> FloatArray:
        """:meth:`_load_fraction` at every time of ``ts``."""
        frac = np.ones_like(ts)
        for kind, te in self._events[leg]:
            if kind == "lift":
                on = (te - UNLOAD_TIME <= ts) & (ts < te)
                frac = np.where(on, np.minimum(frac, (te - ts) / UNLOAD_TIME), frac)
            else:
                on = (te <= ts) & (ts < te + LOAD_TIME)
                frac = np.where(on, np.minimum(frac, (ts - te) / LOAD_TIME), frac)
        return np.maximum(frac, 0.02)

    def _load_fraction(self, leg: str, t: float) -> float:
        """1 in steady stance; ramps to 0 before a lift-off and from 0 after a touchdown."""
        frac = 1.0
        for kind, te in self._events[leg]:
            if kind == "lift" and te - UNLOAD_TIME <= t < te:
                frac = min(frac, (te - t) / UNLOAD_TIME)
            elif kind == "land" and te <= t < te + LOAD_TIME:
                frac = min(frac, (t - te) / LOAD_TIME)
        return float(max(frac, 0.02))


def _left_jacobian(phi: FloatArray) -> FloatArray:
    """SO(3) left Jacobian: d/dt Exp(phi) = [J_l(phi) dphi]x Exp(phi)."""
    th = float(np.linalg.norm(phi))
    k = skew(phi)
    if th < 1e-6:
        return np.eye(3) + 0.5 * k
    return np.eye(3) + (1 - np.cos(th)) / th**2 * k + (th - np.sin(th)) / th**3 * (k @ k)


def _skew_many(phi: FloatArray) -> FloatArray:
    k = np.zeros((len(phi), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -phi[:, 2], phi[:, 1], -phi[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = phi[:, 2], -phi[:, 1], phi[:, 0]
    return k


def _left_jacobian_many(phi: FloatArray) -> FloatArray:
    """:func:`_left_jacobian` of every row of ``phi`` (n, 3) -> (n, 3, 3)."""
    th = np.linalg.norm(phi, axis=1)
    small = th < 1e-6
    ts = np.where(small, 1.0, th)
    a = np.where(small, 0.5, (1 - np.cos(ts)) / ts**2)
    b = np.where(small, 0.0, (ts - np.sin(ts)) / ts**3)
    k = _skew_many(phi)
    return np.eye(3) + a[:, None, None] * k + b[:, None, None] * (k @ k)


def _exp_so3_many(phi: FloatArray) -> FloatArray:
    """Rodrigues' formula for every row of ``phi`` (n, 3) -> (n, 3, 3)."""
    th = np.linalg.norm(phi, axis=1)
    small = th < 1e-8
    ts = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th**2 / 6.0, np.sin(ts) / ts)
    b = np.where(small, 0.5 - th**2 / 24.0, (1 - np.cos(ts)) / ts**2)
    k = _skew_many(phi)
    return np.eye(3) + a[:, None, None] * k + b[:, None, None] * (k @ k)


def _interval_stances(stances: list[tuple[str, ...]]) -> list[tuple[str, ...]]:
    """The legs in stance over each frame interval [t_i, t_i+1): frame i's, less a leg that is
    off the ground at frame i + 1. A plan's last stance frame before a swing has the foot down
    at rest and the swing starts there (the next frame has it in the air: go2 on stairs 11.7 mm
    up after 0.04 s); held as a stance foot over that interval, the foot was 13.6 mm behind its
    reference when it was let go, and the catch-up spiked a hind foot's force to 212 N."""
    out = []
    for i, st in enumerate(stances):
        nxt = stances[i + 1] if i + 1 < len(stances) else st
        out.append(tuple(leg for leg in st if leg in nxt))
    return out


def _contact_events(
    t: FloatArray, stances: list[tuple[str, ...]]
) -> dict[str, list[tuple[str, float]]]:
    events: dict[str, list[tuple[str, float]]] = {leg: [] for leg in robots.LEGS}
    for i in range(1, len(t)):
        for leg in robots.LEGS:
            was, now = leg in stances[i - 1], leg in stances[i]
            if was and not now:
                events[leg].append(("lift", float(t[i])))
            elif now and not was:
                events[leg].append(("land", float(t[i])))
    return events
