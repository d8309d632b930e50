"""Static PNG plots of feasible CoM regions, in the spirit of Or & Rimon's Fig. 3.

matplotlib is imported inside the functions (and with the non-interactive Agg backend), so
importing this module is cheap. Coordinates: world x, y in metres.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stability import Contact, FeasibleRegion, feasible_region
from stability.geometry import convex_hull

#: An extra layer drawn on the axes (for example critical curves): ``overlay(ax)``.
Overlay = Callable[[Any], None]

PYRAMID_COLOURS = {4: "tab:red", 8: "tab:orange", 16: "tab:green", 32: "tab:purple"}


def _closed(v: np.ndarray) -> np.ndarray:
    return np.vstack((v, v[:1])) if len(v) > 2 else v


def plot_regions(
    contacts: Sequence[Contact],
    exact: FeasibleRegion,
    path: str | Path,
    *,
    edges: Sequence[int] = (4, 8, 16),
    extra: FeasibleRegion | None = None,
    title: str = "",
    overlays: Sequence[Overlay] = (),
) -> Path:
    """Write a PNG: contacts (horizontal projections, heights, normal tilts), their support
    polygon, the exact region (shaded), inscribed-pyramid regions for ``edges`` (outlines),
    ``extra`` (e.g. the region of the method the user asked for), the largest inscribed circle
    of the exact region, and any ``overlays``. Returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(path)
    fig, ax = plt.subplots(figsize=(7.0, 6.0), dpi=110)
    xy = np.array([c.position[:2] for c in contacts])
    support = convex_hull(xy)
    if len(support) >= 2:
        s = _closed(support)
        ax.plot(s[:, 0], s[:, 1], ":", color="0.35", lw=1.2, label="support polygon")

    if not exact.is_empty:
        v = _closed(exact.vertices)
        if len(exact.vertices) >= 3:
            ax.fill(v[:, 0], v[:, 1], color="tab:blue", alpha=0.25, lw=0)
        nv = len(exact.vertices)
        if nv >= 3:
            label = f"exact (area {exact.area * 1e4:.1f} cm², tol {exact.tolerance:.0e} m)"
        elif nv == 2:
            length = float(np.linalg.norm(exact.vertices[1] - exact.vertices[0]))
            label = f"exact (a segment, {length:.3f} m, tol {exact.tolerance:.0e} m)"
        else:
            label = "exact (a single point)"
        marker = "o" if len(exact.vertices) < 3 else None
        ax.plot(v[:, 0], v[:, 1], "-", color="tab:blue", lw=2.0, marker=marker, label=label)
    for n in edges:
        try:
            r = feasible_region(contacts, method="polyhedral", edges=n)
        except (ValueError, RuntimeError) as exc:
            print(f"plot: polyhedral region with {n} edges skipped: {exc}", file=sys.stderr)
            continue
        if r.is_empty:
            continue
        v = _closed(r.vertices)
        share = f" ({r.area / exact.area:.1%} of exact)" if exact.area > 0 else ""
        colour = PYRAMID_COLOURS.get(n, "0.4")
        ax.plot(
            v[:, 0], v[:, 1], "--", lw=1.2, color=colour, label=f"inscribed {n}-pyramids{share}"
        )
    if extra is not None and not extra.is_empty:
        v = _closed(extra.vertices)
        label = extra.method + (f", {extra.edges} edges" if extra.edges else "")
        ax.plot(v[:, 0], v[:, 1], "-.", lw=1.5, color="k", label=label)
    if len(exact.vertices) >= 3:
        centre, radius = exact.inscribed_circle()
        a = np.linspace(0, 2 * np.pi, 200)
        circle = centre + radius * np.column_stack((np.cos(a), np.sin(a)))
        label = f"largest inscribed circle (r {radius:.3f} m)"
        ax.plot(circle[:, 0], circle[:, 1], "-", color="tab:cyan", lw=1.0, label=label)
        ax.plot(*centre, "+", color="tab:cyan", ms=10)

    allxy = np.vstack((xy, exact.vertices)) if len(exact.vertices) else xy
    span = float(np.max(np.ptp(allxy, axis=0))) or 1.0
    mid = xy.mean(axis=0)
    for i, c in enumerate(contacts):
        label = c.name or f"{i}"
        ax.plot(c.position[0], c.position[1], "o", color="k", ms=7, zorder=5)
        tilt = np.degrees(np.arccos(np.clip(c.normal[2], -1.0, 1.0)))
        away = c.position[:2] - mid
        away = away / np.linalg.norm(away) if np.linalg.norm(away) > 1e-12 else np.array([1, 0])
        ax.annotate(
            f"{label}: z={c.position[2]:+.2f} m\nμ={c.mu:g}, tilt {tilt:.0f}°",
            (float(c.position[0]), float(c.position[1])),
            textcoords="offset points",
            xytext=(10 * np.sign(away[0]), 8 * np.sign(away[1])),
            fontsize=8,
            ha="left" if away[0] >= 0 else "right",
            va="bottom" if away[1] >= 0 else "top",
        )
        horiz = c.normal[:2]
        if np.linalg.norm(horiz) > 1e-9:
            tip = c.position[:2] + 0.15 * span * horiz
            base = (float(c.position[0]), float(c.position[1]))
            style = {"arrowstyle": "->", "color": "0.3", "lw": 1.0}
            ax.annotate("", (float(tip[0]), float(tip[1])), base, arrowprops=style)
    ax.plot([], [], color="0.3", lw=1.0, label="normal, horizontal part")
    for overlay in overlays:
        overlay(ax)
    lo, hi = allxy.min(axis=0), allxy.max(axis=0)
    pad = 0.22 * span
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    if exact.is_empty:
        ax.text(0.5, 0.5, "no feasible CoM (empty region)", transform=ax.transAxes,
                ha="center", color="tab:red")  # fmt: skip
    ax.set_title(title or "feasible CoM region", fontsize=10)
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")  # exactly the path given, whatever its suffix
    plt.close(fig)
    return out
