"""Does a plan's frame hold with its own CoM acceleration? An independent check for tests.

At each frame the contact forces f_i (world frame, newtons) must lie in their Coulomb cones and
produce the CoM's planned motion with no change of angular momentum about the CoM:

    sum_i f_i = m (a - g_vec),        sum_i (p_i - c) x f_i = 0,

with g_vec = (0, 0, -9.81) m/s^2 and a the CoM acceleration from finite differences of the plan's
CoM positions. Written out here with clarabel, sharing no code with ``stability`` or the planner.
The returned margin is the largest s with every force at least s * |m (a - g)| inside its cone
(the second-order cone of ``(mu n.f - s, t1.f, t2.f)``), negative when no forces exist.
The ZMP shift ``h |a_xy| / g`` (h the CoM height above the mean contact height) is returned too.
"""

from __future__ import annotations

import clarabel
import numpy as np
import scipy.sparse as sp

G = 9.81


def com_accelerations(times: np.ndarray, coms: np.ndarray) -> np.ndarray:
    """Central second differences of the CoM (m/s^2); zero at the ends."""
    a = np.zeros_like(coms)
    dt0 = np.diff(times)
    for i in range(1, len(times) - 1):
        h1, h2 = dt0[i - 1], dt0[i]
        a[i] = (
            2 * (h1 * coms[i + 1] - (h1 + h2) * coms[i] + h2 * coms[i - 1]) / (h1 * h2 * (h1 + h2))
        )
    return a


def _tangents(n: np.ndarray) -> np.ndarray:
    _, _, vt = np.linalg.svd(n.reshape(1, 3))
    return vt[1:]


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def dynamic_margin(contacts: list[dict], com: np.ndarray, acc: np.ndarray, mass: float) -> float:
    """Largest uniform cone margin (fraction of the gravito-inertial force) with which the
    contacts produce m (a - g) at ``com`` and no angular-momentum change; -inf if infeasible."""
    k = len(contacts)
    w = mass * (np.asarray(acc, dtype=float) - np.array([0.0, 0.0, -G]))
    scale = float(np.linalg.norm(w))
    nv = 3 * k + 1  # forces (in units of |w|), then s
    A_eq = np.zeros((6, nv))
    b_eq = np.zeros(6)
    for i, c in enumerate(contacts):
        p = np.asarray(c["position"], dtype=float) - com
        A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i : 3 * i + 3] = _skew(p)
    b_eq[:3] = w / scale
    rows, rhs, cones = [A_eq], [b_eq], [clarabel.ZeroConeT(6)]
    for i, c in enumerate(contacts):
        n = np.asarray(c["normal"], dtype=float)
        n = n / np.linalg.norm(n)
        t = _tangents(n)
        block = np.zeros((3, nv))
        # s_cone = (mu n.f - s, t1.f, t2.f) in SOC: A v + s = b with A = -rows, b = 0.
        block[0, 3 * i : 3 * i + 3] = -float(c["mu"]) * n
        block[0, -1] = 1.0
        block[1, 3 * i : 3 * i + 3] = -t[0]
        block[2, 3 * i : 3 * i + 3] = -t[1]
        rows.append(block)
        rhs.append(np.zeros(3))
        cones.append(clarabel.SecondOrderConeT(3))
    # s <= 1 keeps the problem bounded.
    cap = np.zeros((1, nv))
    cap[0, -1] = 1.0
    rows.append(cap)
    rhs.append(np.array([1.0]))
    cones.append(clarabel.NonnegativeConeT(1))
    A = sp.csc_matrix(np.vstack(rows))
    b = np.concatenate(rhs)
    q = np.zeros(nv)
    q[-1] = -1.0
    st = clarabel.DefaultSettings()
    st.verbose = False
    sol = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, A, b, cones, st).solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return -np.inf
    return float(sol.x[-1])


def zmp_shift(com: np.ndarray, acc: np.ndarray, contacts: list[dict]) -> float:
    """h |a_xy| / g: how far the CoM's horizontal acceleration moves the ZMP (m)."""
    zc = float(np.mean([c["position"][2] for c in contacts]))
    return float((com[2] - zc) * np.hypot(acc[0], acc[1]) / G)


def disc_held(
    contacts: list[dict], com: np.ndarray, acc: np.ndarray, mass: float, radius: float, k: int = 24
) -> bool:
    """True when every CoM of the horizontal disc of ``radius`` (m) around ``com`` (at its
    height) is held with the acceleration ``acc``: the vertices of the regular k-gon
    circumscribing the disc each have forces (``dynamic_margin >= 0``), and the set of CoMs held
    with one acceleration is convex (a prism cut by a plane), so it contains the disc."""
    ang = np.linspace(0.0, 2 * np.pi, k, endpoint=False)
    r = radius / np.cos(np.pi / k)
    for a in ang:
        p = np.asarray(com, dtype=float) + r * np.array([np.cos(a), np.sin(a), 0.0])
        if dynamic_margin(contacts, p, acc, mass) < 0.0:
            return False
    return True


def plan_dynamics(
    plan: dict,
    mass: float,
    every: int = 1,
    disc: bool | tuple[str, ...] = True,
    disc_every: int = 1,
) -> list[dict]:
    """Per checked frame of a plan dict: its index, phase, acceleration (m/s^2), ZMP shift (m),
    cone margin (``dynamic_margin``) and, with ``disc``, whether the disc of the plan's margin
    around the CoM is held with the frame's acceleration (``disc_held``; a tuple of phase
    names: only in those phases' frames; every ``disc_every``-th checked frame)."""
    frames = plan["frames"]
    t = np.array([f["t"] for f in frames], dtype=float)
    com = np.array([f["com"] for f in frames], dtype=float)
    acc = com_accelerations(t, com)
    out = []
    for i, f in enumerate(frames):
        if i % every and i != len(frames) - 1:
            continue
        row = {
            "frame": i,
            "phase": f["phase"],
            "acceleration": acc[i],
            "zmp_shift": zmp_shift(com[i], acc[i], f["contacts"]),
            "cone_margin": dynamic_margin(f["contacts"], com[i], acc[i], mass),
        }
        wanted = disc is True or (disc and f["phase"] in disc)
        if wanted and (i // max(every, 1)) % disc_every == 0:
            row["disc_held"] = disc_held(f["contacts"], com[i], acc[i], mass, plan["margin"])
        out.append(row)
    return out
