"""A plan's frames as smooth reference trajectories for a controller.

From the plan's configurations (world frame, Pinocchio's q with the base quaternion x y z w) this
builds cubic splines of the base position, the base orientation (rotation vector relative to the
first frame's attitude), the joint angles and each foot's sphere centre, so that a controller gets
positions, velocities (m/s, rad/s) and accelerations (m/s^2, rad/s^2) at any time, plus the
contact schedule: which legs are in stance at time t, and the normal-force bound that hands the
load over smoothly at lift-off and touchdown.

The contact schedule is the plan's: a swing starts at the last frame with the leg down (the
swing's s = 0, the lift-off pose) and ends at its last swing frame (s = 1, the foot on its
foothold), so the stance set changes where the foot starts and stops moving. Each swing foot
follows a quintic spline through its swing's frames with zero velocity and acceleration at both
ends: the swing task's target starts and ends at rest, continuous with the stance task's zero
acceleration (docs/simulation.md "Lift-off and touchdown").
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
#: The bound's fraction never falls below this (a stance foot keeps a force variable).
MIN_FRACTION = 0.02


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
    #: (4,) in ``robots.LEGS`` order: 1.0 where the foot is unloading before a lift-off (its
    #: bound then falls from the load it carried when the ramp began, :mod:`planner.sim.wbc`)
    unload: FloatArray | None = None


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
        self._stance = [tuple(f["stance"]) for f in frames]
        #: each frame's planned friction per contact (plan files carry ``contacts``)
        self._mu = [
            {str(c["leg"]): float(c["mu"]) for c in f.get("contacts", ()) if "mu" in c}
            for f in frames
        ]
        self._swings = _swings(t, self._stance)
        self._events = _contact_events(t, self._swings)
        self._swing_paths = _swing_paths(t, centres, self._swings)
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
        feet = {leg: self._feet_many(leg, ts) for leg in robots.LEGS}
        pva = np.stack([np.stack([feet[leg][k] for leg in robots.LEGS], axis=1) for k in range(3)])
        pva = np.ascontiguousarray(pva.transpose(1, 0, 2, 3))  # (n, 3, 4, 3)
        on = np.column_stack([~self._swinging_many(leg, ts) for leg in robots.LEGS])
        fractions = [self._load_fraction_many(leg, ts) for leg in robots.LEGS]
        load = np.where(on, np.column_stack([f for f, _ in fractions]), 0.0)
        unload = np.where(on, np.column_stack([u for _, u in fractions]), 0.0)
        codes = on @ (1 << np.arange(4))
        stances = {
            int(c): tuple(leg for k, leg in enumerate(robots.LEGS) if c >> k & 1)
            for c in set(codes.tolist())
        }
        base = np.stack([pos, vel, acc, w, dw], axis=1)  # (n, 5, 3)
        jstack = np.stack([joints, joints_v, joints_a], axis=1)  # (n, 3, nj)
        table = []
        for i in range(n):
            stance = stances[int(codes[i])]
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
                    unload=unload[i],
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

    def planned_friction(self, t: float) -> dict[str, float]:
        """Leg -> the friction coefficient the plan gives its contact for the stance at time
        ``t`` (s): from the first frame at or after ``t`` that lists the leg's contact (a
        landing foot's contact appears in the frame after its touchdown); legs without one
        (frames without ``contacts``) are absent."""
        out: dict[str, float] = {}
        i = int(np.searchsorted(self.t, float(t) - 1e-9))
        for mu in self._mu[i:]:
            for leg, m in mu.items():
                out.setdefault(leg, m)
            if len(out) == 4:
                break
        return out

    def stance_at(self, t: float) -> tuple[str, ...]:
        """Legs on the ground at time t: all but those between a swing's lift-off (the last
        frame with the leg down) and its touchdown (its last swing frame), ``robots.LEGS``
        order."""
        ts = np.array([float(t)])
        return tuple(leg for leg in robots.LEGS if not self._swinging_many(leg, ts)[0])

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
        ts = np.array([t])
        fractions = {leg: self._load_fraction_many(leg, ts) for leg in robots.LEGS}
        fmax = {leg: float(fractions[leg][0][0]) if leg in stance else 0.0 for leg in robots.LEGS}
        unload = [float(fractions[leg][1][0]) if leg in stance else 0.0 for leg in robots.LEGS]
        feet = {leg: tuple(x[0] for x in self._feet_many(leg, ts)) for leg in robots.LEGS}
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
            unload=np.array(unload),
        )

    def _omega(self, t: float) -> FloatArray:
        """World angular velocity of R(t) = R0 Exp(phi(t)): R0 J_l(phi) dphi/dt."""
        phi, dphi = self._rot(t), self._rot(t, 1)
        return self.R0 @ (_left_jacobian(phi) @ dphi)

    def _omega_many(self, ts: FloatArray) -> FloatArray:
        """:meth:`_omega` at every time of ``ts`` (n, 3)."""
        phi, dphi = self._rot(ts), self._rot(ts, 1)
        return np.einsum("ij,njk,nk->ni", self.R0, _left_jacobian_many(phi), dphi)

    def _load_fraction_many(self, leg: str, ts: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The normal-force bound's fraction at every time of ``ts``: 1 in steady stance; ramps
        to 0 before a lift-off and from 0 after a touchdown (at least ``MIN_FRACTION``); and
        1.0 where the ramp is a lift-off's (else 0)."""
        frac = np.ones_like(ts)
        unload = np.zeros_like(ts)
        for kind, te in self._events[leg]:
            if kind == "lift":
                on = (te - UNLOAD_TIME <= ts) & (ts < te)
                frac = np.where(on, np.minimum(frac, (te - ts) / UNLOAD_TIME), frac)
                unload = np.where(on, 1.0, unload)
            else:
                on = (te <= ts) & (ts < te + LOAD_TIME)
                frac = np.where(on, np.minimum(frac, (ts - te) / LOAD_TIME), frac)
        return np.maximum(frac, MIN_FRACTION), unload

    def _swinging_many(self, leg: str, ts: FloatArray) -> NDArray[np.bool_]:
        """Whether ``leg`` is in a swing (lift-off <= t < touchdown) at every time of ``ts``."""
        out = np.zeros(ts.shape, dtype=bool)
        for ta, tb, _ in self._swing_paths[leg]:
            out |= (ta <= ts) & (ts < tb)
        return out

    def _feet_many(self, leg: str, ts: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The sphere centre's position, velocity and acceleration (n, 3) at ``ts``: the cubic
        spline through every frame, and in each swing the swing's rest-to-rest quintic."""
        spl = self._feet[leg]
        p, v, a = spl(ts), spl(ts, 1), spl(ts, 2)
        for ta, tb, path in self._swing_paths[leg]:
            on = (ta <= ts) & (ts <= tb)
            if on.any():
                x = ts[on]
                p[on], v[on], a[on] = path(x), path(x, 1), path(x, 2)
        return p, v, a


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


def _swings(
    t: FloatArray, stances: list[tuple[str, ...]]
) -> dict[str, list[tuple[int, int, bool]]]:
    """Each leg's swings as frame indices ``(a, b, lands)``: ``a`` the last frame with the leg
    down before the swing (the lift-off pose; -1 for a leg up from the start), ``b`` its last
    swing frame (the foot on its foothold) and whether a frame with the leg down follows."""
    out: dict[str, list[tuple[int, int, bool]]] = {leg: [] for leg in robots.LEGS}
    n = len(t)
    for leg in robots.LEGS:
        down = [leg in st for st in stances]
        i = 0
        while i < n:
            if down[i]:
                i += 1
                continue
            j = i
            while j + 1 < n and not down[j + 1]:
                j += 1
            out[leg].append((i - 1, j, j + 1 < n))
            i = j + 1
    return out


def _contact_events(
    t: FloatArray, swings: dict[str, list[tuple[int, int, bool]]]
) -> dict[str, list[tuple[str, float]]]:
    """Each leg's ("lift", t) and ("land", t) events (s), from its swings."""
    events: dict[str, list[tuple[str, float]]] = {leg: [] for leg in robots.LEGS}
    for leg, legs_swings in swings.items():
        for a, b, lands in legs_swings:
            if a >= 0:
                events[leg].append(("lift", float(t[a])))
            if lands:
                events[leg].append(("land", float(t[b])))
    return events


def _swing_paths(
    t: FloatArray,
    centres: list[dict[str, FloatArray]],
    swings: dict[str, list[tuple[int, int, bool]]],
) -> dict[str, list[tuple[float, float, Any]]]:
    """Each leg's swings as (lift-off time, touchdown time, path): -inf for a leg up from the
    start, inf for one that does not land; the path is :func:`_rest_to_rest` through the sphere
    centres of the swing's frames, lift-off and touchdown frames included."""
    out: dict[str, list[tuple[float, float, Any]]] = {}
    for leg, legs_swings in swings.items():
        out[leg] = []
        for a, b, lands in legs_swings:
            first = max(a, 0)
            path = _rest_to_rest(
                t[first : b + 1], np.array([c[leg] for c in centres[first : b + 1]])
            )
            out[leg].append(
                (float(t[a]) if a >= 0 else -math.inf, float(t[b]) if lands else math.inf, path)
            )
    return out


def _rest_to_rest(t: FloatArray, p: FloatArray) -> Any:
    """A quintic spline through the points ``p`` (n, 3) at times ``t`` with zero velocity and
    acceleration at both ends (``path(t, nu)``: position or its ``nu``-th derivative)."""
    from scipy.interpolate import make_interp_spline

    if len(t) < 2:
        return lambda x, nu=0: np.broadcast_to(p[0] if nu == 0 else np.zeros(3), (len(x), 3))
    zero = np.zeros(3)
    return make_interp_spline(t, p, k=5, bc_type=([(1, zero), (2, zero)], [(1, zero), (2, zero)]))
