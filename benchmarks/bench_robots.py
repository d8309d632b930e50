"""Robots, leg IK and posture checks: medians, printed as markdown tables.

    .venv/bin/python benchmarks/bench_robots.py [--quick]

Side by side: our mesh-free load against example_robot_data's own ``load`` (meshes parsed);
closed-form IK against damped least squares; our CoM against the bare Pinocchio call; a full
``check_posture`` with an exact 3-contact region split into its parts. Targets (issue 4): load
<= 20 ms, 4-leg closed-form IK <= 50 us, check_posture (exact, 3 contacts) <= 25 ms. Described
robots (examples/descriptions/*.toml, URDFs of the pybullet wheel) load beside a catalog robot.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np


def median_time(fn: Callable[[], object], repeat: int, warmup: int = 1) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def feasible_tripod_pose(robot, terrain, stance=("LF", "RF", "LH")):
    """Standing on the terrain, then the base moved (feet fixed) halfway towards the tripod's
    centroid, so that the tripod holds the CoM."""
    from planner.posture import check_posture, standing_on

    q4 = standing_on(robot, terrain, base=(0.0, 0.0))
    rep = check_posture(robot, q4, terrain)
    feet = {c.name: c.position for c in rep.contacts}
    normals = {c.name: c.normal for c in rep.contacts}
    centroid = np.mean([feet[leg][:2] for leg in stance], axis=0)
    base = q4[:3].copy()
    base[:2] += 0.5 * (centroid - rep.com[:2])
    res = robot.leg_ik(base, robot.base_pose(q4)[1], feet, normals=normals)
    return res.q if res.success else q4


def robot_row(name: str, quick: bool) -> tuple:
    import pinocchio as pin

    import robots
    from robots.loading import build

    rep = 30 if quick else 200
    robot = robots.load(name)
    t_load = median_time(lambda: build(name), 7 if quick else 25)
    t_erd = float("nan")
    if not quick:
        import example_robot_data as erd

        t_erd = median_time(lambda: erd.load(name), 1, warmup=0)
    targets = robot.contact_points(robot.q_standing)
    # Solo 8 has no HAA joint: no lateral base move, no roll.
    base = robot.q_standing[:3] + np.array([0.01, 0.0 if name == "solo8" else 0.01, -0.01])
    rpy = np.array([0.0 if name == "solo8" else 0.02, 0.03, 0.0])
    assert robot.leg_ik(base, rpy, targets).success
    t_cf = median_time(lambda: robot.leg_ik(base, rpy, targets), rep)
    t_dls = median_time(lambda: robot.leg_ik(base, rpy, targets, method="dls"), rep // 4)
    t_reach = median_time(lambda: robot.reachable("LF", base, rpy, targets["LF"]), rep)
    q = robot.q_standing
    t_com = median_time(lambda: robot.com(q), rep)
    t_pin = median_time(lambda: pin.centerOfMass(robot.model, robot.data, q, False), rep)
    return name, robot.mass, t_load, t_erd, t_cf, t_dls, t_reach, t_com, t_pin


def posture_row(name: str, spec: str, quick: bool) -> str:
    import robots
    from planner.posture import check_posture
    from planner.terrain import terrain_from_spec
    from stability import feasible_region, force_witness

    rep = 5 if quick else 15
    robot = robots.load(name)
    terrain = terrain_from_spec(spec)
    q = feasible_tripod_pose(robot, terrain)
    stance = ("LF", "RF", "LH")
    report = check_posture(robot, q, terrain, stance=stance, actuation=False)
    t_all = median_time(
        lambda: check_posture(robot, q, terrain, stance=stance, actuation=False), rep
    )
    try:
        t_act = median_time(lambda: check_posture(robot, q, terrain, stance=stance), rep)
        act_txt = f"{t_act * 1e3:.1f}"
    except robots.RobotError:  # no known torque limits
        act_txt = "-"
    contacts = report.contacts
    t_reg = median_time(lambda: feasible_region(contacts), rep)
    com_xy = report.com[:2]
    t_wit = median_time(lambda: force_witness(contacts, com_xy, mass=robot.mass), rep)
    t_poly = median_time(
        lambda: check_posture(
            robot, q, terrain, stance=stance, method="polyhedral", actuation=False
        ),
        rep,
    )
    method = report.region.method if report.region is not None else "-"
    return (
        f"| {name} | {spec} | {t_all * 1e3:.1f} | {t_reg * 1e3:.1f} | "
        f"{t_wit * 1e3:.1f} | {method} | {report.feasible} | {t_poly * 1e3:.1f} | {act_txt} |"
    )


def described_rows(quick: bool) -> list[str]:
    """Load time of the example description files (URDFs of the pybullet wheel) beside
    solo12's, each built anew (``robots.loading.build``: no cache)."""
    import warnings

    import robots
    from robots.loading import build

    examples = Path(__file__).resolve().parents[1] / "examples" / "descriptions"
    rep = 7 if quick else 25
    rows = []
    warnings.simplefilter("ignore", robots.RobotWarning)
    for source in ["solo12", *sorted(str(p) for p in examples.glob("*.toml"))]:
        robot = build(source)
        t_load = median_time(lambda s=source: build(s), rep)
        derived = any("standing configuration" in d for d in robot.derivations)
        targets = robot.contact_points(robot.q_standing)
        base, rpy = robot.q_standing[:3] + 0.01, np.array([0.02, 0.03, 0.0])
        t_ik = median_time(
            lambda r=robot, b=base, e=rpy, t=targets: r.leg_ik(b, e, t), 30 if quick else 200
        )
        where = "catalog" if source == "solo12" else Path(source).name
        rows.append(
            f"| {robot.name} | {where} | {robot.mass:.2f} | {t_load * 1e3:.1f} | "
            f"{'yes' if derived else 'no (SRDF)'} | {t_ik * 1e6:.0f} |"
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no erd.load")
    args = parser.parse_args()

    import robots

    rows = [robot_row(name, args.quick) for name in robots.KNOWN + robots.WITH_ARMS]
    print("## Robots: load, leg IK, CoM (medians)\n")
    print(
        "| robot | mass (kg) | load, ours (ms) | erd.load with meshes (ms) | IK 4 legs closed "
        "form (us) | IK 4 legs DLS (us) | reachable 1 leg (us) | com() (us) | "
        "pin.centerOfMass (us) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, mass, tl, te, tc, td, tr, tcom, tpin in rows:
        erd_txt = "-" if np.isnan(te) else f"{te * 1e3:.0f}"
        print(
            f"| {name} | {mass:.2f} | {tl * 1e3:.1f} | {erd_txt} | {tc * 1e6:.0f} | "
            f"{td * 1e6:.0f} | {tr * 1e6:.0f} | {tcom * 1e6:.1f} | {tpin * 1e6:.1f} |"
        )

    print("\n## Described robots (examples/descriptions/*.toml, no meshes) beside a catalog one\n")
    print(
        "| robot | source | mass (kg) | load, uncached (ms) | of which: standing "
        "configuration derived | IK 4 legs closed form (us) |"
    )
    print("|---|---|---|---|---|---|")
    for row in described_rows(args.quick):
        print(row)

    print("\n## check_posture with an exact 3-contact region, stance LF RF LH (medians, ms)\n")
    print(
        "| robot | terrain | check_posture | of which: feasible_region | force_witness | "
        "region method | feasible | check_posture, polyhedral region (8 edges) | "
        "check_posture with the actuation-aware region |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name in robots.KNOWN:
        for spec in ("flat", "rough:seed=3,amplitude=0.03"):
            print(posture_row(name, spec, args.quick))


if __name__ == "__main__":
    main()
