"""PNG plots of the paper's critical-curve geometry (in the spirit of Or & Rimon Figs. 1-3).

* ``plot_stance_P``: contacts, friction cones (their horizontal slices at unit height above each
  contact) and the region ``P = P+ u P-`` of the ``r`` plane.
* ``plot_critical_curves``: left, the ``r``-plane critical curves (3A on the boundary of ``P``,
  3B folds, type-2 points ``r*``, type-1 lines); right, their ``Phi`` images in the CoM plane with
  the exact region shaded.
* ``plot_region_vs_polyhedral``: the exact region against inscribed and circumscribed pyramid
  regions.
* ``write_curve_plots(contacts, base)``: all three, next to ``base`` (``base-P.png``,
  ``base-curves.png``, ``base-polyhedral.png``); used by ``crawlstance region --curves``.

Units: metres, world frame (z up). matplotlib is imported only here.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stability import Contact, FeasibleRegion, critical_curves, feasible_region
from stability.critical import supports
from stability.errors import InputError

_COLORS = {"3A": "tab:blue", "3B": "tab:green", "2": "tab:red", "1": "tab:purple", "V": "k"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _closed(v: np.ndarray) -> np.ndarray:
    return np.vstack((v, v[:1])) if len(v) else v


def _cone_slice(c: Contact, height: float, n: int = 120) -> np.ndarray:
    """Horizontal slice of the cone at ``height`` above the contact: {x~ + h v : (v, 1) in C}."""
    s, t = c.tangents()
    phi = np.linspace(0, 2 * np.pi, n)
    g = c.normal[None] + c.mu * (np.cos(phi)[:, None] * s + np.sin(phi)[:, None] * t)
    g = g / g[:, 2:3]
    return c.position[:2] + height * g[:, :2]


def plot_stance_P(contacts: Sequence[Contact], path: str | Path, curves=None) -> Path:
    """Contacts, cone slices and the region P of the ``r`` plane (grey)."""

    plt = _plt()
    cs = list(contacts)
    cc = curves if curves is not None else critical_curves(cs)
    X, Y, mask = cc.P_grid
    fig, ax = plt.subplots(figsize=(6.5, 6))
    ax.contourf(X, Y, mask.astype(float), levels=[0.5, 1.5], colors=["0.85"])
    tri = np.array([c.position[:2] for c in cs])
    ax.plot(*_closed(tri).T, "k-", lw=1.5, label="support triangle")
    height = 0.25 * float(np.max(np.ptp(tri, axis=0)))
    for i, c in enumerate(cs):
        sl = _cone_slice(c, height)
        lab = f"cone slice {height:.2f} m above the contact" if i == 0 else None
        ax.plot(*sl.T, "-", color="tab:orange", lw=1, label=lab)
        ax.plot(*c.position[:2], "ko", ms=6)
        ax.annotate(
            f"{c.name or i}  z={c.position[2]:.2f}  mu={c.mu:.2f}",
            c.position[:2],
            textcoords="offset points",
            xytext=(6, 6),
            fontsize=8,
        )
        n = c.normal
        ax.arrow(*c.position[:2], 0.3 * n[0], 0.3 * n[1], width=0.002, color="tab:gray")
    ax.set_xlim(cc.window[0], cc.window[1])
    ax.set_ylim(cc.window[2], cc.window[3])
    return _finish(fig, ax, path, "contacts, friction-cone slices, region P (grey) in the r plane")


def plot_critical_curves(
    contacts: Sequence[Contact],
    path: str | Path,
    region: FeasibleRegion | None = None,
    curves=None,
) -> Path:
    """r-plane critical curves (left) and their CoM-plane images with the exact region (right)."""

    plt = _plt()
    cs = list(contacts)
    cc = curves if curves is not None else critical_curves(cs)
    reg = region if region is not None else feasible_region(cs, method="exact", tolerance=1e-5)
    X, Y, mask = cc.P_grid
    tri = np.array([c.position[:2] for c in cs])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 6))
    a1.contourf(X, Y, mask.astype(float), levels=[0.5, 1.5], colors=["0.88"])
    a1.plot(*_closed(tri).T, "k-", lw=1.2)
    a1.plot(*tri.T, "ko")
    seen: set[str] = set()
    for p in cc.pieces:
        lab = None if p.kind in seen else f"type {p.kind}"
        seen.add(p.kind)
        col = _COLORS.get(p.kind, "k")
        if p.kind in ("3A", "3B"):
            a1.plot(*p.r.T, ".", ms=1.5, color=col, label=lab)
            a2.plot(*p.x.T, ".", ms=1.5, color=col, label=lab)
        elif p.kind == "2":
            a1.plot(*p.r.T, "x", ms=8, color=col, label=lab)
            a2.plot(*p.x.T, "-", lw=2, color=col, label=lab)
        elif p.kind == "1":
            a1.plot(*p.r.T, ":", lw=1, color=col, label=lab)
            a2.plot(*p.x.T, "-", lw=3, color=col, alpha=0.7, label=lab)
        elif p.kind == "V":
            a2.plot(*p.x.T, "s", ms=7, color=col, label=lab)
    a1.set_xlim(cc.window[0], cc.window[1])
    a1.set_ylim(cc.window[2], cc.window[3])
    a1.set_aspect("equal")
    a1.set_title("r plane: P (grey), 3A/3B curves, type-2 points r*, type-1 lines")
    a1.legend(loc="upper right", fontsize=8)
    if len(reg.vertices) >= 3:
        a2.fill(
            *reg.vertices.T, color="tab:orange", alpha=0.25, label=f"exact region ({reg.method})"
        )
        a2.plot(*_closed(reg.vertices).T, "-", color="tab:orange", lw=1.5)
    a2.plot(*_closed(tri).T, "k:", lw=1)
    a2.plot(*tri.T, "ko")
    a2.set_aspect("equal")
    a2.set_title(f"CoM plane: critical images, exact region (tol {reg.tolerance:.1e} m)")
    a2.set_xlabel("x (m)")
    a2.set_ylabel("y (m)")
    a2.legend(loc="upper right", fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


def plot_region_vs_polyhedral(
    contacts: Sequence[Contact],
    path: str | Path,
    edges: Sequence[int] = (4, 8, 16),
    region: FeasibleRegion | None = None,
) -> Path:
    """The exact region against inscribed (conservative) and circumscribed pyramid regions."""
    plt = _plt()
    cs = list(contacts)
    reg = region if region is not None else feasible_region(cs, method="exact", tolerance=1e-5)
    tri = np.array([c.position[:2] for c in cs])
    fig, ax = plt.subplots(figsize=(7, 6.5))
    ax.plot(*_closed(tri).T, "k:", lw=1, label="support polygon")
    if len(reg.vertices) >= 3:
        ax.fill(*reg.vertices.T, color="0.8", label=f"exact ({reg.method}), area {reg.area:.4g} m2")
    cmap = plt.get_cmap("tab10")
    for k, n in enumerate(edges):
        for outer, style in ((False, "--"), (True, "-.")):
            try:
                pr = feasible_region(cs, method="outer" if outer else "polyhedral", edges=n)
            except ValueError:
                continue
            if len(pr.vertices) < 2:
                continue
            kind = "circumscribed" if outer else "inscribed"
            ax.plot(
                *_closed(pr.vertices).T,
                style,
                color=cmap(k),
                lw=1.2,
                label=f"{kind} n={n}, area {pr.area:.4g}",
            )
    return _finish(fig, ax, path, "exact region vs polyhedral (pyramid) regions", "best", 7)


def _finish(
    fig: Any, ax: Any, path: str | Path, title: str, legend: str = "upper right", size: int = 8
) -> Path:
    """Equal axes in metres, title and legend; write the PNG and close the figure."""
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc=legend, fontsize=size)
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight", format="png")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def curve_plot_paths(base: str | Path) -> list[Path]:
    """The files ``write_curve_plots(contacts, base)`` writes: ``<base>-P.png``,
    ``<base>-curves.png`` and ``<base>-polyhedral.png`` (a ``.png`` suffix of ``base`` dropped)."""
    b = Path(base)
    if b.suffix.lower() == ".png":
        b = b.with_suffix("")
    return [Path(f"{b}-{kind}.png") for kind in ("P", "curves", "polyhedral")]


def write_curve_plots(
    contacts: Sequence[Contact], base: str | Path, region: FeasibleRegion | None = None
) -> list[Path]:
    """Write ``<base>-P.png``, ``<base>-curves.png`` and ``<base>-polyhedral.png`` (``base``
    without suffix, e.g. the stem of ``--plot``). Needs three upward, non-collinear contacts
    (else :class:`stability.errors.InputError`)."""
    cs = list(contacts)
    if not supports(cs):
        raise InputError(
            "--curves needs three upward, non-collinear contacts (the paper's assumptions)"
        )
    p_path, curves_path, poly_path = curve_plot_paths(base)
    cc = critical_curves(cs)
    reg = region if region is not None else feasible_region(cs, method="exact", tolerance=1e-5)
    return [
        plot_stance_P(cs, p_path, curves=cc),
        plot_critical_curves(cs, curves_path, region=reg, curves=cc),
        plot_region_vs_polyhedral(cs, poly_path, region=reg),
    ]
