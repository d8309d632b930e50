"""Summary PNGs of a sweep's table: success rate and smallest margin against each swept input.

One PNG per swept input (a terrain parameter ``param:<kind>.<key>``, friction, margin, region
method, goal distance; an input with a single value is not swept and gets none), each with two
panels and a line per robot: the share of cells that reached their goal, and the median (with
the spread from the smallest to the largest) of the smallest CoM margin over the reached plans.
Inputs with more than ``BINS`` distinct numeric values are binned (equal-count bins). Error rows
count as not reached.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

BINS = 8  #: most points on a numeric axis


def swept_inputs(rows: list[dict[str, Any]]) -> list[str]:
    """The inputs that take more than one value in ``rows``."""
    names = [k for k in (rows[0] if rows else {}) if k.startswith("param:")]
    names += ["friction", "margin", "region_method", "goal_distance"]
    out = []
    for name in names:
        values = {_value(r, name) for r in rows} - {None}
        if len(values) > 1:
            out.append(name)
    return out


def write_summary(table: Any, out: str | Path) -> list[Path]:
    """Write the PNGs of ``table`` (a pyarrow table of sweep rows) into ``out``; their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = table.to_pylist()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    robots = sorted({r["robot"] for r in rows})
    for name in swept_inputs(rows):
        fig, (ax_rate, ax_margin) = plt.subplots(1, 2, figsize=(10, 4))
        for robot in robots:
            mine = [r for r in rows if r["robot"] == robot and _value(r, name) is not None]
            if not mine:
                continue
            xs, labels, groups = _groups(mine, name)
            rate = [np.mean([r["status"] == "reached" for r in g]) for g in groups]
            ax_rate.plot(xs, rate, "o-", label=robot)
            margins = [[r["min_margin"] for r in g if _reached(r)] for g in groups]
            have = [i for i, m in enumerate(margins) if m]
            if have:
                mid = [1000 * float(np.median(margins[i])) for i in have]
                lo = [1000 * min(margins[i]) for i in have]
                hi = [1000 * max(margins[i]) for i in have]
                x = [xs[i] for i in have]
                ax_margin.plot(x, mid, "o-", label=robot)
                ax_margin.fill_between(x, lo, hi, alpha=0.2)
            if labels is not None:
                for ax in (ax_rate, ax_margin):
                    ax.set_xticks(xs, labels, rotation=30, ha="right")
        ax_rate.set_ylim(-0.05, 1.05)
        ax_rate.set_ylabel("success rate (goal reached)")
        ax_margin.set_ylabel("smallest CoM margin of reached plans (mm)")
        for ax in (ax_rate, ax_margin):
            ax.set_xlabel(_label(name))
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle(f"sweep: {len(rows)} cells against {_label(name)}")
        fig.tight_layout()
        path = out / f"{_slug(name)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _reached(r: dict[str, Any]) -> bool:
    return r["status"] == "reached" and r.get("min_margin") is not None


def _value(r: dict[str, Any], name: str) -> Any:
    if name == "goal_distance":
        return round(math.hypot(r["goal_x"] - r["start_x"], r["goal_y"] - r["start_y"]), 9)
    if name == "margin" and r.get("margin") is None:
        return r.get("margin_used")
    return r.get(name)


def _groups(
    rows: list[dict[str, Any]], name: str
) -> tuple[list[float], list[str] | None, list[list[dict[str, Any]]]]:
    """x positions, tick labels (None for a numeric axis) and the rows of each point."""
    values = [_value(r, name) for r in rows]
    if any(isinstance(v, str) for v in values):
        keys = sorted(set(values))
        return (
            list(range(len(keys))), keys,
            [[r for r, v in zip(rows, values, strict=True) if v == k] for k in keys],
        )  # fmt: skip
    distinct = sorted(set(values))
    if len(distinct) <= BINS:
        return (
            distinct,
            None,
            [[r for r, v in zip(rows, values, strict=True) if v == k] for k in distinct],
        )
    edges = np.quantile(np.asarray(values, dtype=float), np.linspace(0, 1, BINS + 1))
    which = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
    groups = [[r for r, w in zip(rows, which, strict=True) if w == b] for b in range(BINS)]
    xs = [float(np.mean([_value(r, name) for r in g])) for g in groups if g]
    return xs, None, [g for g in groups if g]


def _label(name: str) -> str:
    units = {
        "friction": "friction mu",
        "margin": "margin (m)",
        "goal_distance": "goal distance (m)",
    }
    return units.get(name, name.removeprefix("param:"))


def _slug(name: str) -> str:
    return name.removeprefix("param:").replace(".", "_").replace(":", "_")
