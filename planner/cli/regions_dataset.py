"""``crawlstance regions-dataset``: random stances, their regions and labelled CoM points, as
one Parquet file (docs/datasets.md).

    crawlstance regions-dataset --out FILE.parquet [--count N] [--contacts 3] [--seed S]
        [--method exact|polyhedral|outer] [--edges E] [--tolerance T]
        [--points-per-stance K] [--threads T]

Stances come from the library's own seeded generator (``stability.stance.random_uneven_stances``),
their regions from ``stability.feasible_regions`` (compiled over the cores). Each stance gets K
CoM points, half uniform in its region and half uniform in the region's bounding box grown on
every side by a quarter of its size, labelled by exact containment: inside the certified inner
polygon, feasible; outside the certified outer polygon (or, for a region without one, outside
the inner polygon grown by its certified tolerance), infeasible; in between (only the exact
method has a band), by ``stability.is_feasible`` (the conic test). For the pyramid methods the
polygon is the exact projection of their polytope, so it is both the inner and the outer
polygon and the labels are those of the pyramid model. One row per stance, written in row groups
as the stances are done (``--chunk``), with a progress bar on stderr.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from planner.cli.args import check_writable
from stability.errors import InputError
from stability.feasible_region import METHODS

#: ``point_source`` codes: how a point's label was decided.
INSIDE_INNER, OUTSIDE_OUTER, CONIC_TEST = 0, 1, 2
#: How far around the region the points are drawn: the bounding box grown on each side by this
#: fraction of its larger side (at least ``MIN_SPREAD`` metres).
SPREAD = 0.25
MIN_SPREAD = 0.02


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "regions-dataset",
        help="random stances, their regions and labelled CoM points, as Parquet",
        description="Sample random uneven stances (seeded), compute their feasible CoM regions "
        "in batch over all cores and write them with labelled CoM points to a Parquet file "
        "(columns: docs/datasets.md).",
    )
    p.add_argument("--out", metavar="FILE.parquet", required=True, help="the Parquet file")
    p.add_argument("--count", type=_positive, default=1000, help="stances (default 1000)")
    p.add_argument("--contacts", type=_positive, default=3, help="contacts per stance (3)")
    p.add_argument("--seed", type=_non_negative, default=0, help="generator seed (default 0)")
    p.add_argument("--method", default="exact", choices=METHODS, help="region method (exact)")
    p.add_argument("--edges", type=_positive, default=8, help="pyramid sides (default 8)")
    p.add_argument("--tolerance", type=float, default=1e-4, help="exact: metres (1e-4)")
    p.add_argument(
        "--points-per-stance", type=_non_negative, default=32, help="labelled CoM points (32)"
    )
    p.add_argument("--threads", type=_positive, default=None, help="threads (default all cores)")
    p.add_argument("--chunk", type=_positive, default=2048, help="stances per row group (2048)")
    p.set_defaults(func=run)


def _at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = minimum - 1
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return value

    return parse


_positive, _non_negative = _at_least(1), _at_least(0)


def schema() -> Any:
    """The table's pyarrow schema (docs/datasets.md)."""
    import pyarrow as pa

    xyz = pa.list_(pa.list_(pa.float64(), 3))
    xy = pa.list_(pa.list_(pa.float64(), 2))
    return pa.schema(
        [
            ("stance", pa.int64()),
            ("positions", xyz),
            ("normals", xyz),
            ("mu", pa.list_(pa.float64())),
            ("method", pa.string()),
            ("status", pa.string()),
            ("message", pa.string()),
            ("area", pa.float64()),
            ("tolerance", pa.float64()),
            ("vertices", xy),
            ("outer_vertices", xy),
            ("points", xy),
            ("feasible", pa.list_(pa.bool_())),
            ("point_source", pa.list_(pa.int8())),
        ]
    )


def sample_points(
    rng: np.random.Generator, inner: np.ndarray, outer: np.ndarray, xy: np.ndarray, k: int
) -> np.ndarray:
    """``k`` points (k, 2): half uniform in the polygon ``inner`` (when it has an area), the
    rest uniform in the bounding box of ``outer`` (else ``inner``, else the contacts ``xy``)
    grown on every side by ``SPREAD`` of its larger side (at least ``MIN_SPREAD`` m)."""
    base = outer if len(outer) else (inner if len(inner) else xy)
    lo, hi = base.min(axis=0), base.max(axis=0)
    grow = max(SPREAD * float(np.max(hi - lo)), MIN_SPREAD)
    n_in = k // 2 if len(inner) >= 3 else 0
    box = rng.uniform(lo - grow, hi + grow, size=(k - n_in, 2))
    if n_in == 0:
        return box
    # uniform in the convex polygon: a fan triangle by area, then a uniform point in it
    a, b, c = inner[0], inner[1:-1], inner[2:]
    w = np.abs((b[:, 0] - a[0]) * (c[:, 1] - a[1]) - (b[:, 1] - a[1]) * (c[:, 0] - a[0]))
    tri = rng.choice(len(w), size=n_in, p=w / w.sum())
    u, v = rng.uniform(size=(2, n_in))
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    pts = a + u[:, None] * (b[tri] - a) + v[:, None] * (c[tri] - a)
    return np.concatenate((pts, box))


def label(
    contacts: list[Any],
    pts: np.ndarray,
    inner: np.ndarray,
    outer: np.ndarray,
    tol: float,
    exact: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Labels (feasible) and their sources (``INSIDE_INNER``, ``OUTSIDE_OUTER``, ``CONIC_TEST``)
    of ``pts`` for a region with the inner polygon ``inner``, the certified outer polygon
    ``outer`` (may be empty) and the certified tolerance ``tol`` (m): without an outer polygon
    the true region lies in ``inner`` grown by ``tol``. An empty region: every point is
    infeasible. ``exact`` False (pyramid methods): the polygon is exact, no band."""
    from stability import is_feasible
    from stability.geometry import contains

    feasible = np.zeros(len(pts), dtype=bool)
    source = np.full(len(pts), OUTSIDE_OUTER, dtype=np.int8)
    if len(inner) == 0:
        return feasible, source
    ins = contains(inner, pts) if len(inner) >= 3 else np.zeros(len(pts), dtype=bool)
    feasible[ins] = True
    source[ins] = INSIDE_INNER
    if not exact:
        return feasible, source
    if len(outer) >= 3:
        band = ~ins & contains(outer, pts)
    elif len(inner) >= 3:
        band = ~ins & contains(inner, pts, tol)
    else:
        band = ~ins  # a point or a segment: the conic test decides
    for j in np.flatnonzero(band).tolist():
        feasible[j] = bool(is_feasible(contacts, pts[j], "exact"))
        source[j] = CONIC_TEST
    return feasible, source


def _rows(
    stances: list[list[Any]], first: int, res: Any, rng: np.random.Generator, k: int, exact: bool
) -> dict[str, list[Any]]:
    cols: dict[str, list[Any]] = {name: [] for name in schema().names}
    for i, cs in enumerate(stances):
        inner = res.polygon(i)
        got = res.outer_polygon(i)
        outer = np.zeros((0, 2)) if got is None else got
        xy = np.array([c.position[:2] for c in cs])
        if res.statuses[i] == "invalid" or k == 0:
            pts = np.zeros((0, 2))
            feas, src = np.zeros(0, dtype=bool), np.zeros(0, dtype=np.int8)
        else:
            pts = sample_points(rng, inner, outer, xy, k)
            feas, src = label(cs, pts, inner, outer, float(res.tolerances[i]), exact)
        cols["stance"].append(first + i)
        cols["positions"].append([c.position.tolist() for c in cs])
        cols["normals"].append([c.normal.tolist() for c in cs])
        cols["mu"].append([c.mu for c in cs])
        cols["method"].append(res.methods[i])
        cols["status"].append(res.statuses[i])
        cols["message"].append(res.messages[i])
        cols["area"].append(float(res.areas[i]))
        cols["tolerance"].append(float(res.tolerances[i]))
        cols["vertices"].append(inner.tolist())
        cols["outer_vertices"].append(outer.tolist())
        cols["points"].append(pts.tolist())
        cols["feasible"].append(feas.tolist())
        cols["point_source"].append(src.tolist())
    return cols


def run(args: argparse.Namespace) -> int:
    import pyarrow as pa
    import pyarrow.parquet as pq
    from tqdm import tqdm

    from stability import feasible_regions
    from stability.stance import random_uneven_stances

    if args.contacts != 3:
        raise InputError(
            f"--contacts: the stance generator (stability.stance.random_uneven_stances) makes "
            f"three-contact stances, got {args.contacts}"
        )
    out = Path(args.out)
    check_writable(out, "--out")
    out.parent.mkdir(parents=True, exist_ok=True)
    stances = random_uneven_stances(args.count, seed=args.seed)
    rng = np.random.default_rng([args.seed, 1])
    meta = {
        "generator": "stability.stance.random_uneven_stances",
        "seed": str(args.seed),
        "count": str(args.count),
        "method": args.method,
        "edges": str(args.edges),
        "tolerance": repr(args.tolerance),
        "points_per_stance": str(args.points_per_stance),
    }
    sch = schema().with_metadata({f"crawlstance.{k}": v for k, v in meta.items()})
    tmp = out.with_name(out.name + ".part")
    counts = {"ok": 0, "empty": 0, "fallback": 0, "invalid": 0}
    with (
        tqdm(total=args.count, desc="regions-dataset", unit="stance", file=sys.stderr) as bar,
        pq.ParquetWriter(tmp, sch) as writer,
    ):
        for lo in range(0, args.count, args.chunk):
            part = stances[lo : lo + args.chunk]
            res = feasible_regions(
                part, args.method, args.edges, args.tolerance, threads=args.threads
            )
            cols = _rows(part, lo, res, rng, args.points_per_stance, args.method == "exact")
            writer.write_table(pa.Table.from_pydict(cols, schema=sch))
            for s in res.statuses:
                counts[s] += 1
            bar.update(len(part))
    tmp.replace(out)
    summary = ", ".join(f"{v} {k}" for k, v in counts.items() if v)
    print(f"wrote {out}: {args.count} stances ({summary})")
    return 0


__all__ = ["CONIC_TEST", "INSIDE_INNER", "OUTSIDE_OUTER", "label", "register", "run", "schema"]
