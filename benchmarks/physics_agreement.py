"""Agreement of MuJoCo physics (planner/physics.py) with the exact feasible CoM region.

For the public stances and the seeded random stances of tests/stability/test_physics_regions.py:
how many CoM positions inside (at several margins) stand and how many outside fall, where the
physics boundary lies relative to the exact region along 12 rays from the inscribed centre, the
closed-form checks (slope friction angle, flat-ground tipping edge), and the time per simulation.
Prints markdown tables.

    .venv/bin/python benchmarks/physics_agreement.py [--region stability|own] [--rays 12]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.sim.stance_check import (  # noqa: E402
    com_fall_distance,
    find_fall_threshold,
    stance_stands,
)
from stability import Contact, feasible_region  # noqa: E402
from stability.geometry import largest_inscribed_circle, signed_distance  # noqa: E402
from tests.stability.coulomb_support import exact_region_vertices  # noqa: E402
from tests.stability.test_physics_regions import (  # noqa: E402
    MASS,
    NEAR_OUTSIDE,
    STANCES,
    _outside_points,
    _top,
)


def ring(centre: np.ndarray, radius: float, n: int = 6) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return centre + radius * np.column_stack((np.cos(a), np.sin(a)))


def boundary_along(v: np.ndarray, centre: np.ndarray, d: np.ndarray) -> float:
    lo, hi = 0.0, 2.0
    for _ in range(50):
        m = 0.5 * (lo + hi)
        if signed_distance(v, (centre + m * d)[None])[0] >= 0:
            lo = m
        else:
            hi = m
    return lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--region", choices=("stability", "own"), default="stability")
    ap.add_argument("--rays", type=int, default=12)
    args = ap.parse_args()

    stand_times: list[float] = []
    fall_times: list[float] = []

    def run(cs: list[Contact], xy: np.ndarray, h: float, **kw: float) -> bool:
        t = time.perf_counter()
        r = stance_stands(cs, [*xy, _top(cs) + h], MASS, **kw)  # type: ignore[arg-type]
        (stand_times if r.stood else fall_times).append(time.perf_counter() - t)
        return r.stood

    print(f"Region: {args.region}; mass {MASS} kg; CoM 0.3 m above the highest contact unless")
    print("stated; 'k/n' = cases where physics agrees with the region.\n")
    print(
        "| stance | inradius (mm) | stand: centre at 0.1 & 0.6 m | margin >= 0.5 r | 0.25 r "
        "| 0.1 r | fall: 2 cm out at 0.1 & 0.6 m | 1.5 mm out (1.5 s) "
        "| physics boundary - region (mm) min / median / max |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    totals = np.zeros(2, dtype=int)
    for name, cs in STANCES:
        if args.region == "stability":
            v = np.asarray(feasible_region(cs, "exact").vertices)
        else:
            v = exact_region_vertices(cs)
        centre, r = largest_inscribed_circle(v)
        cells = []
        ok = sum(run(cs, centre, h) for h in (0.1, 0.6))
        cells.append(f"{ok}/2")
        asserted = [ok, 2]
        for frac in (0.5, 0.75, 0.9):  # distance from the centre; margin >= (1 - frac) r
            pts = ring(centre, frac * r)
            ok = sum(run(cs, p, 0.3) for p in pts)
            cells.append(f"{ok}/{len(pts)}")
            if frac == 0.5:
                asserted[0] += ok
                asserted[1] += len(pts)
        out = _outside_points(v, max(0.02, 0.2 * r))
        ok = sum(not run(cs, p, h) for p in out for h in (0.1, 0.6))
        cells.append(f"{ok}/{2 * len(out)}")
        asserted[0] += ok
        asserted[1] += 2 * len(out)
        near = _outside_points(v, NEAR_OUTSIDE, count=8)
        ok = sum(not run(cs, p, 0.3, duration=1.5) for p in near)
        cells.append(f"{ok}/{len(near)}")
        asserted[0] += ok
        asserted[1] += len(near)
        totals += asserted
        sds = []
        for a in np.linspace(0.0, 2 * np.pi, args.rays, endpoint=False):
            d = np.array([np.cos(a), np.sin(a)])
            s_reg = boundary_along(v, centre, d)
            s = com_fall_distance(
                cs, [*centre, _top(cs) + 0.3], d, MASS, s_reg + 0.05, tol=2e-4, duration=1.5
            )
            sds.append(-float(signed_distance(v, (centre + s * d)[None])[0]) * 1e3)
        sd = np.array(sds)
        cells.append(f"{sd.min():.1f} / {np.median(sd):.1f} / {sd.max():.1f}")
        print(f"| {name} | {r * 1e3:.1f} | " + " | ".join(cells) + " |", flush=True)
    print(f"\nAsserted cases (the tests' set) agreeing: {totals[0]}/{totals[1]}.")

    print("\n| closed form | physics | truth | error |")
    print("|---|---|---|---|")
    tri = np.array([[0.0, 0.0], [0.5, 0.05], [0.15, 0.45]])
    for mu in (0.3, 0.5, 0.7, 1.0):

        def on_slope(angle: float, mu: float = mu) -> bool:
            a = np.radians(angle)
            n = [-np.sin(a), 0.0, np.cos(a)]
            cs = [Contact([x, y, x * np.tan(a)], n, mu) for x, y in tri]
            g = tri.mean(axis=0)
            return stance_stands(cs, [*g, g[0] * np.tan(a) + 0.2], MASS).stood

        th = find_fall_threshold(on_slope, 1.0, 70.0, 0.01)
        truth = float(np.degrees(np.arctan(mu)))
        print(
            f"| slope angle at which 3 feet slide, mu = {mu} | {th:.2f} deg | atan(mu) = "
            f"{truth:.2f} deg | {th - truth:+.2f} deg |"
        )
    flat = [Contact([x, y, 0.0], [0, 0, 1], 0.5) for x, y in tri]
    g = tri.mean(axis=0)
    for i in range(3):
        a, b = tri[i], tri[(i + 1) % 3]
        e = b - a
        n = np.array([e[1], -e[0]]) / np.linalg.norm(e)
        to_edge = float((a - g) @ n)
        s = com_fall_distance(flat, [*g, 0.3], n, MASS, to_edge + 0.03, tol=1e-4)
        print(
            f"| flat ground, CoM from the centroid towards edge {i} | tips at {s * 1e3:.1f} mm "
            f"| edge at {to_edge * 1e3:.1f} mm | {(s - to_edge) * 1e3:+.1f} mm |"
        )

    print(
        f"\nTime per stance_stands call (0.6 s simulated unless stated): median "
        f"{np.median(stand_times) * 1e3:.0f} ms when it stands (n={len(stand_times)}, incl. "
        f"1.5 s runs), {np.median(fall_times) * 1e3:.0f} ms when it falls (stops at the fall, "
        f"n={len(fall_times)})."
    )


if __name__ == "__main__":
    main()
