"""Feasible CoM regions of an uneven-terrain stance: exact, polyhedral and outer, with a plot.

Run:  .venv/bin/python examples/stance_regions.py [--out out/example]
Prints the regions of three feet on uneven, slippery terrain, tests a few CoM positions, finds
the forces that hold the safest CoM, and writes regions.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from stability import Contact, feasible_region, force_witness, is_feasible
from stability.geometry import polygon_area


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/example")
    args = ap.parse_args()

    # Three feet at different heights on tilted patches, mu = 0.2 (positions in m, world frame).
    contacts = [
        Contact([0.0, 0.0, 0.0], [0.509, 0.392, 0.766], 0.2, name="LH"),
        Contact([0.5, 0.05, 0.15], [-0.462, 0.190, 0.866], 0.2, name="RF"),
        Contact([0.15, 0.45, 0.30], [0.078, -0.333, 0.940], 0.2, name="LF"),
    ]
    exact = feasible_region(contacts, "exact", tolerance=1e-5)
    triangle = polygon_area(np.array([c.position[:2] for c in contacts]))
    print(
        f"exact ({exact.method}): {len(exact.vertices)} vertices, area {exact.area:.5f} m^2 "
        f"({100 * exact.area / triangle:.0f} % of the support triangle), certified to "
        f"{exact.tolerance:.1e} m"
    )
    for edges in (4, 8, 16):
        inner = feasible_region(contacts, "polyhedral", edges=edges)
        outer = feasible_region(contacts, "outer", edges=edges)
        print(
            f"  {edges:2d}-sided pyramids: inscribed {100 * inner.area / exact.area:5.1f} %, "
            f"circumscribed {100 * outer.area / exact.area:5.1f} % of the exact area"
        )

    centre, radius = exact.inscribed_circle()
    print(f"safest CoM (x, y) = ({centre[0]:.3f}, {centre[1]:.3f}) m, margin {radius:.3f} m")
    triangle_centroid = np.mean([c.position[:2] for c in contacts], axis=0)
    for name, xy in (("inscribed centre", centre), ("triangle centroid", triangle_centroid)):
        print(
            f"  {name}: feasible {is_feasible(contacts, xy)}, "
            f"margin {float(exact.margin(xy)):+.3f} m"
        )
    witness = force_witness(contacts, centre, mass=12.0)
    assert witness is not None
    for c, f in zip(contacts, witness.forces, strict=True):
        print(f"  force on {c.name}: ({f[0]:+7.2f}, {f[1]:+7.2f}, {f[2]:+7.2f}) N")

    from planner.plots.regions import plot_regions

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    png = plot_regions(contacts, exact, out / "regions.png", title="three feet, mu = 0.2")
    print(f"plot: {png}")


if __name__ == "__main__":
    main()
