"""Regions with per-contact force limits (``A f <= b``, newtons; docs/stability.md "Force
limits") side by side with the same stances without limits, in one run.

    .venv/bin/python benchmarks/bench_actuation.py

Three-contact stances: the public ones with three contacts and seeded random uneven stances
(``random_uneven_stances``). Each contact gets a box ``|f_x|, |f_y| <= 0.2 W``, ``f_z <= 0.55 W``
(the shape of a leg's torque polytope; binding on part of every region). Medians of CPU time
(``time.process_time``: the machine is shared, wall time is not meaningful) per region, in ms:

* exact at 1e-4 m: without limits (``auto``: the paper's method; and ``socp``), with limits
  (the conic method with the linear rows, the only exact method that takes them: its compiled
  dual-barrier oracle, and "clarabel", the former oracle of one SOCP per direction, same run);
* polyhedral at 8 edges: without limits (contour tracking), with limits (HiGHS projection).
Prints markdown.

    .venv/bin/python benchmarks/bench_actuation.py --jet-leg

jet-leg 0.4.0 (the bench extra; it also needs pypoman, cvxopt and pycddlib < 3 installed by
hand: it declares no dependencies) beside crawlstance on HyQ (example-robot-data; jet-leg's own
HyQ kinematics on its side) with jet-leg's example torque limits (50, 100, 100 N m): jet-leg's
example stances (each leg lifted, flat and uneven) and crawlstance's public three-contact
stances scaled under HyQ's hips (one mu: the smallest). Per stance: CPU ms of jet-leg's
iterative projection (4-sided pyramids), crawlstance's exact region with the torque polytopes
at 1e-4 m (compiled dual-barrier oracle, and the clarabel oracle) and its polyhedral one at 8
edges; areas; 150 points sampled in jet-leg's region tested with ``is_feasible`` (true cones,
the limits) and with an LP written here (64-sided circumscribed pyramids, torques from
Pinocchio's Jacobians), and 50 in the exact region with
that LP.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

# Time the compiled paths: wait for the kernels to compile rather than timing the numpy
# fallbacks that answer meanwhile (the first run after an install or a kernel change).
os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import stability.socp as socp  # noqa: E402
from stability import GRAVITY, Contact, ForceLimits, feasible_region, load_stance  # noqa: E402
from stability.geometry import convex_hull  # noqa: E402
from stability.stance import random_uneven_stances  # noqa: E402

MASS = 30.0  #: kg
W = MASS * GRAVITY


def cpu_median(fn: Callable[[], Any], budget: float = 0.5, min_reps: int = 5) -> float:
    """Median CPU time (s) of ``fn()`` after one warm-up call, within about ``budget`` CPU s."""
    fn()
    times: list[float] = []
    start = time.process_time()
    while len(times) < min_reps or (time.process_time() - start < budget and len(times) < 200):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def with_oracle(oracle: str, fn: Callable[[], Any]) -> Callable[[], Any]:
    """``fn`` run with ``stability.socp.ORACLE = oracle`` (``"auto"``: the compiled dual barrier
    for stances with limits; ``"clarabel"``: the former oracle, one SOCP per direction)."""

    def run() -> Any:
        old = socp.ORACLE
        socp.ORACLE = oracle
        try:
            return fn()
        finally:
            socp.ORACLE = old

    return run


def limited(cs: list[Contact]) -> list[Contact]:
    A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    b = np.array([0.2, 0.2, 0.2, 0.2, 0.55]) * W
    lim = ForceLimits(A, b, "box")
    return [Contact(c.position, c.normal, c.mu, c.name, force_limits=lim) for c in cs]


def main() -> None:
    stances: list[tuple[str, list[Contact]]] = []
    for path in sorted((ROOT / "examples" / "stances").glob("*.json")):
        cs = load_stance(path)
        if len(cs) == 3:
            stances.append((path.stem, cs))
    stances += [(f"random {i}", cs) for i, cs in enumerate(random_uneven_stances(8, seed=7))]
    cols = (
        "exact auto",
        "exact socp",
        "exact +limits",
        "exact +limits clarabel",
        "poly8",
        "poly8 +limits",
    )
    print("| stance | " + " | ".join(f"{c} (ms)" for c in cols) + " | area ratio limits/none |")
    print("|---|" + "---:|" * (len(cols) + 1))
    all_t: dict[str, list[float]] = {c: [] for c in cols}
    for name, cs in stances:
        lcs = limited(cs)
        calls = {
            "exact auto": lambda cs=cs: feasible_region(cs, "exact", tolerance=1e-4),
            "exact socp": lambda cs=cs: feasible_region(
                cs, "exact", tolerance=1e-4, exact_algorithm="socp"
            ),
            "exact +limits": lambda lcs=lcs: feasible_region(
                lcs, "exact", tolerance=1e-4, mass=MASS
            ),
            "exact +limits clarabel": with_oracle(
                "clarabel", partial(feasible_region, lcs, "exact", tolerance=1e-4, mass=MASS)
            ),
            "poly8": lambda cs=cs: feasible_region(cs, "polyhedral", edges=8),
            "poly8 +limits": lambda lcs=lcs: feasible_region(lcs, "polyhedral", edges=8, mass=MASS),
        }
        ts = {c: cpu_median(f) * 1e3 for c, f in calls.items()}
        for c in cols:
            all_t[c].append(ts[c])
        a0 = feasible_region(cs, "exact").area
        a1 = feasible_region(lcs, "exact", mass=MASS).area
        ratio = a1 / a0 if a0 > 0 else float("nan")
        print(f"| {name} | " + " | ".join(f"{ts[c]:.2f}" for c in cols) + f" | {ratio:.3f} |")
    print("| **median** | " + " | ".join(f"**{np.median(all_t[c]):.2f}**" for c in cols) + " | |")


if __name__ == "__main__" and "--jet-leg" not in sys.argv:
    main()


# --- side by side with jet-leg (``--jet-leg``) -----------------------------------------------
#: jet-leg's own HyQ example: feet relative to the CoM/base (m), LF RF LH RH, and its limits
#: (N m, HAA HFE KFE), which bind for an 87 kg HyQ (crawlstance's 150 N m barely do).
JL_FEET = np.array(
    [[0.36, 0.32, -0.5], [0.36, -0.32, -0.5], [-0.36, 0.32, -0.5], [-0.36, -0.32, -0.5]]
)
JL_TAU = np.array([50.0, 100.0, 100.0])
JL_LEGS = ("LF", "RF", "LH", "RH")


def hyq_stances() -> list[tuple[str, np.ndarray, np.ndarray, float, tuple[str, ...]]]:
    """(name, feet (3, 3) relative to the base, normals (3, 3), mu, legs): jet-leg's example
    with each leg lifted, the same on uneven feet, and crawlstance's public three-contact
    stances placed under HyQ's hips (each contact to the nearest nominal foot)."""
    out = []
    rng = np.random.default_rng(3)
    for lifted in JL_LEGS:
        idx = [i for i, x in enumerate(JL_LEGS) if x != lifted]
        legs = tuple(JL_LEGS[i] for i in idx)
        out.append(
            (f"jet-leg flat, {lifted} up", JL_FEET[idx], np.tile([0, 0, 1.0], (3, 1)), 0.5, legs)
        )
        f = JL_FEET[idx] + np.column_stack((np.zeros((3, 2)), rng.uniform(-0.08, 0.08, 3)))
        out.append((f"jet-leg uneven, {lifted} up", f, np.tile([0, 0, 1.0], (3, 1)), 0.5, legs))
    for path in sorted((ROOT / "examples" / "stances").glob("*.json")):
        cs = load_stance(path)
        if len(cs) != 3:
            continue
        p = np.array([c.position for c in cs])
        p = p - p.mean(axis=0)
        scale = 0.6 / max(np.ptp(p[:, 0]), np.ptp(p[:, 1]))  # HyQ's stance is about 0.7 m
        p = p * min(1.0, scale)
        nominal = JL_FEET - JL_FEET[:, :].mean(axis=0)
        order = []
        for q in p:
            d = [np.linalg.norm(q[:2] - nominal[i, :2]) if JL_LEGS[i] not in order else np.inf
                 for i in range(4)]  # fmt: skip
            order.append(JL_LEGS[int(np.argmin(d))])
        legs = tuple(order)
        shift = np.mean([JL_FEET[JL_LEGS.index(x)] for x in legs], axis=0)
        feet = p + shift
        out.append((path.stem, feet, np.array([c.normal for c in cs]), min(c.mu for c in cs), legs))
    return out


def jetleg_region(feet: np.ndarray, normals: np.ndarray, mu: float, legs: tuple[str, ...],
                  mass: float, edges: int = 4) -> np.ndarray:  # fmt: skip
    """jet-leg's feasible region (iterative projection, FRICTION_AND_ACTUATION; its HyQ)."""
    from jet_leg.dynamics.computational_dynamics import ComputationalDynamics
    from jet_leg.maths.iterative_projection_parameters import IterativeProjectionParameters

    cd = ComputationalDynamics("hyq")
    p = IterativeProjectionParameters()
    all_feet = JL_FEET.copy()
    all_n = np.tile([0.0, 0.0, 1.0], (4, 1))
    for f, n, leg in zip(feet, normals, legs, strict=True):
        all_feet[JL_LEGS.index(leg)] = f
        all_n[JL_LEGS.index(leg)] = n
    p.setContactsPosWF(all_feet)
    p.setCoMPosWF(np.zeros(3))
    p.setTorqueLims(np.tile(JL_TAU, (4, 1)))
    p.setActiveContacts([1 if x in legs else 0 for x in JL_LEGS])
    p.setConstraintModes(["FRICTION_AND_ACTUATION"] * 4)
    p.setContactNormals(all_n)
    p.setFrictionCoefficient(mu)
    p.setNumberOfFrictionConesEdges(edges)
    p.setTotalMass(mass)
    hull, _, _ = cd.iterative_projection_bretl(p)
    if hull is False:
        return np.zeros((0, 2))
    return convex_hull(np.asarray(hull, dtype=float))


def hyq_contacts(robot: Any, feet: np.ndarray, normals: np.ndarray, mu: float,
                 legs: tuple[str, ...]) -> tuple[np.ndarray, list[Contact]] | None:  # fmt: skip
    """HyQ (example-robot-data) with its base at the origin, level, the stance feet on
    ``feet`` by IK; the contacts with jet-leg's torque limits as force limits (rows
    ``|g_leg - J^T f| <= tau``). ``None`` when the legs cannot reach."""
    from planner.crawl.kinematics import CrawlKinematics
    from robots import leg_force_limits

    kin = CrawlKinematics(robot)
    q = kin.with_base(kin.q_standing, np.zeros(3), np.eye(3))
    targets = {leg: f + kin.radius[leg] * n for f, n, leg in zip(feet, normals, legs, strict=True)}
    sol = kin.solve_feet(q, targets)
    if max(sol.errors.values()) > 1e-3:
        return None
    cs = []
    for f, n, leg in zip(feet, normals, legs, strict=True):
        lim = leg_force_limits(robot, sol.q, leg, normal=n)  # at the contact point for n
        J, g = lim.jacobian, lim.gravity_torque  # (3, n), (n,)
        A = np.vstack((-J.T, J.T))
        b = np.concatenate((JL_TAU - g, JL_TAU + g))
        cs.append(Contact(f, n, mu, leg, force_limits=ForceLimits(A, b, f"{leg} jet-leg limits")))
    return sol.q, cs


def independent_feasible(robot: Any, q: np.ndarray, cs: list[Contact], com: np.ndarray,
                         edges: int = 64) -> bool:  # fmt: skip
    """An LP written here: forces in circumscribed ``edges``-sided pyramids (a relaxation of
    the cones), the robot's weight held with its CoM at ``com`` (xy; net force and moment),
    the stance legs' joint torques ``g(q) - sum J_c(q)^T f_c`` from Pinocchio within jet-leg's
    limits (the legs fixed at q, as both regions assume). False: no force holds it."""
    import pinocchio as pin
    from scipy.optimize import linprog

    model, data = robot.model, robot.model.createData()
    g = pin.computeGeneralizedGravity(model, data, q)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    n = 3 * len(cs)
    tau = np.zeros((model.nv, n))
    a_eq = np.zeros((6, n))
    b_eq = np.array([0.0, 0.0, robot.mass * GRAVITY, 0.0, 0.0, 0.0])
    cxy = np.array([com[0], com[1], 0.0])
    rows, rhs = [], []
    for i, c in enumerate(cs):
        sl = slice(3 * i, 3 * i + 3)
        fid = robot.foot_frame_ids[c.name]
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        d = np.asarray(c.position) - data.oMf[fid].translation
        sk = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
        tau[:, sl] = -(J[:3] - sk @ J[3:]).T
        r = np.asarray(c.position) - cxy
        a_eq[:3, sl] = np.eye(3)
        a_eq[3:, sl] = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        nrm = np.asarray(c.normal)
        t1 = np.cross(nrm, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(nrm, t1)
        mu_out = c.mu / np.cos(np.pi / edges)
        for a in np.linspace(0, 2 * np.pi, edges, endpoint=False):
            row = np.zeros(n)
            row[sl] = np.cos(a) * t1 + np.sin(a) * t2 - mu_out * nrm
            rows.append(row)
            rhs.append(0.0)
    for c in cs:
        for k, j in enumerate(np.asarray(robot.chains[c.name].q_index) - 1):  # v index
            for s in (1.0, -1.0):
                rows.append(s * tau[j])
                rhs.append(JL_TAU[k] - s * g[j])
    res = linprog(np.zeros(n), np.array(rows), np.array(rhs), a_eq, b_eq,
                  bounds=[(None, None)] * n, method="highs")  # fmt: skip
    return res.status == 0


def jetleg_main() -> None:
    import robots
    from stability import is_feasible
    from stability.geometry import contains, polygon_area

    robot = robots.load("hyq")
    mass = float(robot.mass)
    print(
        "| stance | jet-leg IP (ms) | exact+limits (ms) | exact+limits clarabel (ms) "
        "| poly8+limits (ms) | area jet-leg / exact (cm²) "
        "| jet-leg points infeasible (exact / LP) | exact points infeasible (LP) |"
    )
    print("|---|---:|---:|---:|---:|---|---:|---:|")
    tj, te, tc, tp = [], [], [], []
    rng = np.random.default_rng(0)
    for name, feet, normals, mu, legs in hyq_stances():
        got = hyq_contacts(robot, feet, normals, mu, legs)
        if got is None:
            print(f"| {name} | legs cannot reach | | | | | | |")
            continue
        q, cs = got
        try:
            jl = jetleg_region(feet, normals, mu, legs, mass)
        except Exception as exc:  # jet-leg's own failures are a result of the comparison
            print(f"| {name} | jet-leg failed: {type(exc).__name__} | | | | | | |")
            continue
        args = (feet, normals, mu, legs, mass)
        t_jl = cpu_median(lambda a=args: jetleg_region(*a), budget=0.3) * 1e3
        ex = feasible_region(cs, "exact", tolerance=1e-4, mass=mass)
        exact = partial(feasible_region, cs, "exact", tolerance=1e-4, mass=mass)
        t_ex = cpu_median(exact, budget=0.3) * 1e3
        t_cl = cpu_median(with_oracle("clarabel", exact), budget=0.3) * 1e3
        tc.append(t_cl)
        t_p8 = cpu_median(partial(feasible_region, cs, "polyhedral", edges=8, mass=mass), 0.3) * 1e3
        tj.append(t_jl)
        te.append(t_ex)
        tp.append(t_p8)
        bad_ex = bad_lp = n = 0
        if len(jl) >= 3:
            lo, hi = jl.min(axis=0), jl.max(axis=0)
            pts = rng.uniform(lo, hi, (600, 2))
            pts = pts[contains(jl, pts)][:150]
            n = len(pts)
            for pt in pts:
                bad_ex += not is_feasible(cs, pt, mass=mass)
                bad_lp += not independent_feasible(robot, q, cs, pt)
        ex_bad = 0
        if len(ex.vertices) >= 3:
            lo, hi = ex.vertices.min(axis=0), ex.vertices.max(axis=0)
            pts = rng.uniform(lo, hi, (300, 2))
            pts = pts[contains(ex.vertices, pts)][:50]
            ex_bad = sum(not independent_feasible(robot, q, cs, pt) for pt in pts)
        a_jl = polygon_area(jl) if len(jl) >= 3 else 0.0
        areas = f"{a_jl * 1e4:.0f} / {ex.area * 1e4:.0f}"
        print(
            f"| {name} (mu {mu:g}) | {t_jl:.1f} | {t_ex:.1f} | {t_cl:.1f} | {t_p8:.1f} | {areas} | "
            f"{bad_ex} / {bad_lp} of {n} | {ex_bad} of {len(pts) if len(ex.vertices) >= 3 else 0} |"
        )
    if tj:
        med = " | ".join(f"**{np.median(t):.1f}**" for t in (tj, te, tc, tp))
        print(f"| **median** | {med} | | | |")
        ratio = np.median(tj) / np.median(tp)
        print(f"\njet-leg IP / poly8+limits: {ratio:.1f}x (CPU medians, one run)")


if __name__ == "__main__" and "--jet-leg" in sys.argv:
    jetleg_main()
