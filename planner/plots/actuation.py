"""PNG of one stance's frictional region beside its actuation-aware region (the legs' torque
limits at a configuration q), with the CoM of the frames that rely on it. World x, y in metres;
matplotlib is imported when a figure is drawn."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from stability import Contact, FeasibleRegion

__all__ = ["plot_actuation_regions"]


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
) -> Path:
    """Write a PNG: the stance's contacts, the frictional region (shaded blue), the
    actuation-aware region (shaded orange), and ``coms`` (label -> (n, 2) CoM xy, e.g. the
    frames of a frictional-only plan and of an actuation-aware one). Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(path)
    fig, ax = plt.subplots(figsize=(7.0, 6.0), dpi=110)
    for reg, colour, label in (
        (frictional, "tab:blue", "frictional region"),
        (actuation, "tab:orange", "actuation-aware region (torque limits)"),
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
    for label, pts in (coms or {}).items():
        p = np.asarray(pts, dtype=float).reshape(-1, 2)
        ax.plot(p[:, 0], p[:, 1], next(markers, "."), ms=5, label=label)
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
