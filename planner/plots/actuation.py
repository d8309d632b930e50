"""PNG of one stance's frictional region beside its actuation-aware region (the legs' torque
limits at a configuration q), with the CoM of the frames that rely on it. World x, y in metres;
matplotlib is imported when a figure is drawn."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from stability import Contact, FeasibleRegion

__all__ = ["plot_actuation_regions", "slope_demo_figure"]


def _closed(v: np.ndarray) -> np.ndarray:
    return np.vstack((v, v[:1])) if len(v) > 2 else v


def plot_actuation_regions(
    contacts: Sequence[Contact],
    frictional: FeasibleRegion,
    actuation: FeasibleRegion,
    path: str | Path,
    *,
    coms: dict[str, np.ndarray] | None = None,
    title: str = "",
    more: Sequence[tuple[FeasibleRegion, str]] = (),
    labels: tuple[str, str] = ("frictional region", "actuation-aware region (torque limits)"),
) -> Path:
    """Write a PNG: the stance's contacts, the frictional region (shaded blue), the
    actuation-aware region (shaded orange), ``more`` regions (each with its label, e.g. the
    actuation-aware region at another configuration), and ``coms`` (label -> (n, 2) CoM xy,
    e.g. the frames of a frictional-only plan and of an actuation-aware one; the first set in
    red beside the orange region, the next ones in the colours of ``more``). ``labels``: the
    legend's names of the first two regions. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(path)
    fig, ax = plt.subplots(figsize=(7.0, 6.0), dpi=110)
    colours = iter(("tab:green", "tab:purple", "tab:brown"))
    for reg, colour, label in (
        (frictional, "tab:blue", labels[0]),
        (actuation, "tab:orange", labels[1]),
        *((r, next(colours, "tab:gray"), lab) for r, lab in more),
    ):
        if len(reg.vertices) >= 3:
            v = _closed(reg.vertices)
            ax.fill(v[:, 0], v[:, 1], color=colour, alpha=0.3, lw=0)
            ax.plot(
                v[:, 0],
                v[:, 1],
                "-",
                color=colour,
                lw=1.5,
                label=f"{label}, {reg.area * 1e4:.1f} cm²",
            )
    xy = np.array([c.position[:2] for c in contacts])
    ax.plot(xy[:, 0], xy[:, 1], "ks", ms=7, label="stance feet")
    for c in contacts:
        at = (float(c.position[0]), float(c.position[1]))
        ax.annotate(f"{c.name} z={c.position[2]:.2f}", at, textcoords="offset points",
                    xytext=(5, 5), fontsize=8)  # fmt: skip
    markers = iter(("x", "+", "o", "^"))
    # the k-th CoM set in the colour of the k-th actuation-aware region (its configuration's)
    tones = iter(("tab:red", "tab:green", "tab:purple", "tab:brown"))
    for label, pts in (coms or {}).items():
        p = np.asarray(pts, dtype=float).reshape(-1, 2)
        ax.plot(p[:, 0], p[:, 1], next(markers, "."), color=next(tones, "k"), ms=6, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title, fontsize=10)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def slope_demo_figure(path: str | Path, goal: float = 0.5) -> Path:
    """``docs/img/actuation_region_slope.png``: solo12 (2.7 N m per joint) with 3 kg 5 cm above
    its base on a 20 degree slope, both plans walking ``goal`` m uphill. The first swing's stance
    (both plans lift LH first from the same start): its exact frictional region, the exact
    actuation-aware region at the frictional plan's lift-off q with that plan's swing CoMs, and
    the one at the actuation-aware plan's lift-off q with its swing CoMs."""
    import robots
    from planner.actuation import actuation_contacts
    from planner.crawl import CrawlOptions, CrawlPlanner
    from planner.terrain.spec import terrain_from_spec
    from stability import feasible_region

    robot = robots.load("solo12", payload=(3.0, (0.0, 0.0, 0.05)))
    terrain = terrain_from_spec("slope:angle=20")
    swings = {}
    for method in ("auto", "actuation"):
        planner = CrawlPlanner(robot, terrain, CrawlOptions(region_method=method))
        frames = planner.plan((0.0, 0.0), (goal, 0.0)).frames
        first = next(i for i, f in enumerate(frames) if f.phase == "swing")
        end = next((i for i in range(first, len(frames)) if frames[i].phase != "swing"), None)
        swings[method] = frames[first:end]
    f0 = swings["auto"][0]
    contacts = [Contact(c.position, c.normal, c.mu, name=c.leg) for c in f0.contacts]
    fr = feasible_region(contacts, "exact")
    mass = float(robot.mass)
    regions = {}
    for method, fs in swings.items():
        limited = actuation_contacts(robot, fs[0].q, contacts)
        regions[method] = feasible_region(limited, "exact", mass=mass)
    legs = "/".join(c.name for c in contacts)
    return plot_actuation_regions(
        contacts,
        fr,
        regions["auto"],
        path,
        coms={
            "CoM of the frictional plan's first swing (auto)": np.array(
                [f.com[:2] for f in swings["auto"]]
            ),
            "CoM of the actuation-aware plan's first swing": np.array(
                [f.com[:2] for f in swings["actuation"]]
            ),
        },
        more=[(regions["actuation"], "actuation-aware region at the actuation plan's pose")],
        labels=("frictional region", "actuation-aware region at the frictional plan's pose"),
        title=(
            f"solo12 + 3 kg payload, 20° slope: stance {legs}, first swing\n"
            "(torque limits 2.7 N m at each plan's lift-off q; exact regions)"
        ),
    )


if __name__ == "__main__":  # python -m planner.plots.actuation [PATH]
    import sys

    print(
        slope_demo_figure(
            sys.argv[1] if len(sys.argv) > 1 else "docs/img/actuation_region_slope.png"
        )
    )
