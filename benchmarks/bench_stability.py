"""Feasible-region benchmarks: crawlstance against hpp-centroidal-dynamics, pypoman and jet-leg.

Run:  .venv/bin/python benchmarks/bench_stability.py   (or `make bench`, which installs the peers)

Per public stance (examples/stances/*.json), in one process run (hpp in a subprocess of it):
median wall times of crawlstance's polyhedral (8/16/32 edges), outer (8) and exact (tolerance 1e-4
and 1e-5) regions, hpp's polytope projection (PP, cdd), pypoman's Bretl projection (cvxopt LPs)
and cdd projection, jet-leg's support region (Bretl, 8 edges, hyq); ratios peer / crawlstance;
areas relative to the stance's reference exact-cone area; `contains` / `margin` on 100,000 points.
Prints markdown tables. Peers that are not installed are reported as such and skipped.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

from _timing import median_seconds  # noqa: E402

from stability import Contact, feasible_region  # noqa: E402
from stability.cones import halfspace_rows  # noqa: E402
from stability.equilibrium import com_matrix, equilibrium_matrix  # noqa: E402
from stability.geometry import convex_hull, hausdorff, polygon_area  # noqa: E402

EDGES = (8, 16, 32)


def load_stances() -> list[dict[str, Any]]:
    out = []
    for path in sorted((ROOT / "examples" / "stances").glob("*.json")):
        d = json.loads(path.read_text())
        d["contacts_obj"] = [Contact(c["position"], c["normal"], c["mu"]) for c in d["contacts"]]
        out.append(d)
    return out


def area_of(vertices: Any) -> float:
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    return polygon_area(convex_hull(v)) if len(v) >= 3 else 0.0


# ----------------------------------------------------------------------------- crawlstance


def bench_crawlstance(cs: list[Contact]) -> dict[str, Any]:
    res: dict[str, Any] = {}
    for e in EDGES:
        res[f"poly{e}"] = median_seconds(lambda e=e: feasible_region(cs, "polyhedral", edges=e))
        res[f"poly{e}_region"] = feasible_region(cs, "polyhedral", edges=e)
    res["outer8"] = median_seconds(lambda: feasible_region(cs, "outer", edges=8))
    res["outer8_region"] = feasible_region(cs, "outer", edges=8)
    for tol in (1e-4, 1e-5):
        key = f"exact{tol:.0e}"
        try:
            region = feasible_region(cs, "exact", tolerance=tol)
        except (NotImplementedError, ImportError) as exc:
            res[key] = None
            res[key + "_why"] = type(exc).__name__
            continue
        res[key] = median_seconds(
            lambda tol=tol: feasible_region(cs, "exact", tolerance=tol), budget=1.0, min_reps=3
        )
        res[key + "_region"] = region
    return res


def bench_contains(cs: list[Contact]) -> tuple[float, float]:
    region = feasible_region(cs, "polyhedral", edges=8)
    rng = np.random.default_rng(0)
    lo, hi = region.vertices.min(axis=0), region.vertices.max(axis=0)
    pad = 0.2 * (hi - lo)
    pts = rng.uniform(lo - pad, hi + pad, size=(100_000, 2))
    return (
        median_seconds(lambda: region.contains(pts), budget=0.5),
        median_seconds(lambda: region.margin(pts), budget=0.5),
    )


# ----------------------------------------------------------------------------- peers


def _force_formulation(cs: list[Contact], edges: int) -> tuple[Any, Any, Any]:
    """The same inscribed pyramids as crawlstance's, in force variables, the way a pypoman user
    writes them: A f <= 0 per contact, H f = b, x~ = L f."""
    k = len(cs)
    A = np.zeros((k * edges, 3 * k))
    for i, c in enumerate(cs):
        A[i * edges : (i + 1) * edges, 3 * i : 3 * i + 3] = halfspace_rows(c, edges)
    p = np.array([c.position for c in cs])
    b = np.array([0.0, 0.0, 1.0, 0.0])
    return (com_matrix(p), np.zeros(2)), (A, np.zeros(k * edges)), (equilibrium_matrix(p), b)


def bench_pypoman(cs: list[Contact], edges: int = 8) -> dict[str, Any]:
    try:
        import pypoman
    except ImportError as exc:
        return {"error": f"not installed ({exc.name})"}
    proj, ineq, eq = _force_formulation(cs, edges)
    out: dict[str, Any] = {}
    import cvxopt

    cvxopt.solvers.options["show_progress"] = False

    def bretl() -> Any:
        return pypoman.project_polytope(proj, ineq, eq, method="bretl")

    try:
        out["bretl"] = median_seconds(bretl)
        out["bretl_vertices"] = np.array(bretl())
    except Exception as exc:  # peers fail in their own ways; report, do not crash
        out["bretl"] = None
        out["bretl_error"] = f"{type(exc).__name__}: {exc}"[:80]

    def cdd() -> Any:
        return pypoman.project_polytope(proj, ineq, eq, method="cdd")

    try:
        out["cdd"] = median_seconds(cdd)
        out["cdd_vertices"] = np.array(cdd())
    except Exception as exc:
        out["cdd"] = None
        out["cdd_error"] = f"{type(exc).__name__}: {exc}"[:80]
    return out


_JETLEG: Any = None


def bench_jetleg(cs: list[Contact]) -> dict[str, Any]:
    global _JETLEG
    if len(cs) > 4:
        return {"error": "more than 4 contacts"}
    if len({c.mu for c in cs}) > 1:
        return {"error": "one mu only"}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            from jet_leg.dynamics.computational_dynamics import ComputationalDynamics
            from jet_leg.maths.iterative_projection_parameters import (
                IterativeProjectionParameters,
            )
    except ImportError as exc:
        return {"error": f"not installed ({exc.name})"}
    if _JETLEG is None:
        _JETLEG = ComputationalDynamics("hyq")
    P = np.zeros((4, 3))
    N = np.tile([0.0, 0.0, 1.0], (4, 1))
    for i, c in enumerate(cs):
        P[i], N[i] = c.position, c.normal
    params = IterativeProjectionParameters()
    params.setContactsPosWF(P)
    params.setCoMPosWF(P[: len(cs)].mean(axis=0) + np.array([0.0, 0.0, 0.5]))
    params.setActiveContacts([1 if i < len(cs) else 0 for i in range(4)])
    params.setContactNormals(N)
    params.setConstraintModes(["ONLY_FRICTION"] * 4)
    params.setFrictionCoefficient(cs[0].mu)
    params.setNumberOfFrictionConesEdges(8)
    params.setTotalMass(10.0)

    def run() -> Any:
        import contextlib
        import io

        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return _JETLEG.iterative_projection_bretl(params)[0]

    try:
        sec = median_seconds(run, budget=0.5)
        hull = run()
    except Exception as exc:
        return {"error": f"{type(exc).__name__}: {exc}"[:80]}
    if hull is False:
        return {"error": "no region"}
    return {"seconds": sec, "vertices": np.asarray(hull, dtype=float)}


def bench_hpp(stances: list[dict[str, Any]]) -> list[dict[str, Any]] | str:
    try:
        import importlib.util

        spec = importlib.util.find_spec("cmeel")
    except ImportError:
        spec = None
    site = Path(np.__file__).resolve().parents[1]
    lib = site / "cmeel.prefix" / "lib"
    if spec is None or not any(lib.glob("python3*")):
        return "not installed"
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = f"{lib}:{env.get('LD_LIBRARY_PATH', '')}".rstrip(":")
    job = {
        "stances": [s["contacts"] for s in stances if len(s["contacts"]) >= 3],
        "edges": list(EDGES),
    }
    proc = subprocess.run(
        [sys.executable, str(HERE / "_hpp_worker.py")],
        input=json.dumps(job),
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
        check=False,
    )
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        return f"failed: {last[:80]}"
    return list(json.loads(proc.stdout))


# ----------------------------------------------------------------------------- report


def ms(x: float | None) -> str:
    return "n/a" if x is None else (f"{x * 1e3:.3f}" if x < 0.01 else f"{x * 1e3:.1f}")


def ratio(a: float | None, b: float | None) -> str:
    return "n/a" if a is None or b is None or b == 0 else f"{a / b:.1f}x"


def med(xs: list[float | None]) -> float | None:
    ys = [x for x in xs if x is not None]
    return statistics.median(ys) if ys else None


def main() -> None:
    stances = load_stances()
    print(f"# Stability benchmarks ({len(stances)} public stances, medians of wall times)\n")
    print(
        f"python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} cores; "
        "times in ms\n"
    )
    t0 = time.perf_counter()
    hpp = bench_hpp(stances)
    print(f"hpp: {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    hpp_rows = iter(hpp) if isinstance(hpp, list) else None
    rows = []
    for s in stances:
        cs = s["contacts_obj"]
        r = {"name": s["name"], "k": len(cs), "ref": s["reference"]["exact_area_m2"]}
        t0 = time.perf_counter()
        r.update(bench_crawlstance(cs))
        r["contains"], r["margin"] = bench_contains(cs)
        t1 = time.perf_counter()
        r["pypoman"] = bench_pypoman(cs)
        t2 = time.perf_counter()
        r["jetleg"] = bench_jetleg(cs)
        t3 = time.perf_counter()
        print(
            f"{s['name']}: crawlstance {t1 - t0:.1f} s, pypoman {t2 - t1:.1f} s, "
            f"jet-leg {t3 - t2:.1f} s",
            file=sys.stderr,
            flush=True,
        )
        r["hpp"] = next(hpp_rows) if hpp_rows is not None and len(cs) >= 3 else None
        rows.append(r)

    hpp_note = "" if isinstance(hpp, list) else f" (hpp: {hpp})"
    print("## Region wall times (ms)" + hpp_note + "\n")
    head = [
        "stance",
        "k",
        "poly 8",
        "poly 16",
        "poly 32",
        "outer 8",
        "exact 1e-4",
        "exact 1e-5",
        "hpp 8",
        "hpp 16",
        "hpp 32",
        "pypoman Bretl 8",
        "pypoman cdd 8",
        "jet-leg 8",
    ]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        h = r["hpp"] or {}
        cells = [
            r["name"],
            str(r["k"]),
            ms(r["poly8"]),
            ms(r["poly16"]),
            ms(r["poly32"]),
            ms(r["outer8"]),
            ms(r["exact1e-04"]) if r["exact1e-04"] is not None else r.get("exact1e-04_why", "n/a"),
            ms(r["exact1e-05"]) if r["exact1e-05"] is not None else r.get("exact1e-05_why", "n/a"),
            ms(h.get("8", {}).get("seconds")),
            ms(h.get("16", {}).get("seconds")),
            ms(h.get("32", {}).get("seconds")),
            ms(r["pypoman"].get("bretl")),
            ms(r["pypoman"].get("cdd")),
            ms(r["jetleg"].get("seconds")),
        ]
        print("| " + " | ".join(cells) + " |")

    three = [r for r in rows if r["k"] == 3]
    print("\n## Medians over the 3-contact stances, ratios peer / crawlstance (same run)\n")
    print("| quantity | crawlstance | hpp | ratio | pypoman Bretl | ratio | jet-leg | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for e in EDGES:
        ours = med([r[f"poly{e}"] for r in three])
        theirs = med([(r["hpp"] or {}).get(str(e), {}).get("seconds") for r in three])
        pyp = med([r["pypoman"].get("bretl") for r in three]) if e == 8 else None
        jl = med([r["jetleg"].get("seconds") for r in three]) if e == 8 else None
        print(
            f"| polyhedral {e} edges | {ms(ours)} | {ms(theirs)} | {ratio(theirs, ours)} | "
            f"{ms(pyp)} | {ratio(pyp, ours)} | {ms(jl)} | {ratio(jl, ours)} |"
        )
    for key, label in (("exact1e-04", "exact, tol 1e-4"), ("exact1e-05", "exact, tol 1e-5")):
        print(f"| {label} | {ms(med([r[key] for r in three]))} | | | | | | |")
    print(f"| contains, 100k points | {ms(med([r['contains'] for r in rows]))} | | | | | | |")
    print(f"| margin, 100k points | {ms(med([r['margin'] for r in rows]))} | | | | | | |")

    print("\n## Region area / reference exact-cone area\n")
    print(
        "crawlstance polyhedral lies inside the true region and outer contains it; the peers' "
        "8-edge polygons are compared with the same reference. 'H to ours' is the Hausdorff "
        "distance (mm) from pypoman's polygon to crawlstance's polygon of the same pyramids.\n"
    )
    head = [
        "stance",
        "poly 8",
        "poly 16",
        "poly 32",
        "outer 8",
        "exact 1e-4",
        "hpp 8",
        "hpp 32",
        "Bretl 8",
        "Bretl: H to ours (mm)",
        "cdd 8",
        "jet-leg 8",
    ]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        ref = r["ref"]
        h = r["hpp"] or {}

        def a(v: Any, ref: float = ref) -> str:
            return "n/a" if v is None else f"{area_of(v) / ref:.4f}"

        bre = r["pypoman"].get("bretl_vertices")
        ours8 = r["poly8_region"].vertices
        hd = "n/a" if bre is None else f"{hausdorff(convex_hull(bre), ours8) * 1e3:.2f}"
        ex = r.get("exact1e-04_region")
        cells = [
            r["name"],
            a(r["poly8_region"].vertices),
            a(r["poly16_region"].vertices),
            a(r["poly32_region"].vertices),
            a(r["outer8_region"].vertices),
            a(ex.vertices) if ex is not None else "n/a",
            a(h.get("8", {}).get("vertices")),
            a(h.get("32", {}).get("vertices")),
            a(bre),
            hd,
            a(r["pypoman"].get("cdd_vertices")),
            a(r["jetleg"].get("vertices")),
        ]
        print("| " + " | ".join(cells) + " |")
    errors = [
        (r["name"], k, v)
        for r in rows
        for peer in ("pypoman", "jetleg")
        for k, v in r[peer].items()
        if k.endswith("error")
    ]
    if errors:
        print("\nPeer failures: " + "; ".join(f"{n} {k}: {v}" for n, k, v in errors))


if __name__ == "__main__":
    main()
