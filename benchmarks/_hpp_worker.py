"""hpp-centroidal-dynamics worker, run by bench_stability.py in a subprocess whose
LD_LIBRARY_PATH points at the wheel's cmeel.prefix/lib (the wheel sets no library path).

Reads ``{"stances": [[{"position", "normal", "mu"}, ...], ...], "edges": [8, 16, 32]}`` on stdin
and prints, per stance and edge count, the median time of ``setNewContacts`` with the polytope
projection algorithm (PP, cdd inside) and the CoM polygon of its inequalities ``H w <= h``.
"""

from __future__ import annotations

import json
import sys

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from _timing import median_seconds


def polygon_of(H: np.ndarray, h: np.ndarray) -> list[list[float]]:
    """Vertices of {c : H w(c) <= h} with w(c) = m (g, c x g), m = 1, g = (0, 0, -9.81)."""
    from scipy.optimize import linprog
    from scipy.spatial import HalfspaceIntersection

    g = 9.81
    w0 = np.array([0.0, 0.0, -g, 0.0, 0.0, 0.0])
    D = np.zeros((6, 2))
    D[3, 1] = -g  # (c x g)_x = -g c_y
    D[4, 0] = g  # (c x g)_y = g c_x
    A = H @ D
    b = h.reshape(-1) - H @ w0
    keep = np.linalg.norm(A, axis=1) > 1e-12
    A, b = A[keep], b[keep]
    nrm = np.linalg.norm(A, axis=1)
    res = linprog(
        [0, 0, -1],
        A_ub=np.column_stack((A, nrm)),
        b_ub=b,
        bounds=[(None, None), (None, None), (0, None)],
        method="highs",
    )
    if res.status != 0 or res.x[2] <= 1e-12:
        return []
    hs = HalfspaceIntersection(np.column_stack((A, -b)), res.x[:2])
    pts = hs.intersections
    from scipy.spatial import ConvexHull

    return pts[ConvexHull(pts).vertices].tolist()


def main() -> None:
    import hpp_centroidal_dynamics as hcd

    job = json.load(sys.stdin)
    out = []
    for stance in job["stances"]:
        P = np.array([c["position"] for c in stance], dtype=float)
        N = np.array([c["normal"] for c in stance], dtype=float)
        mu = float(stance[0]["mu"])  # hpp takes one friction coefficient for all contacts
        row = {}
        for edges in job["edges"]:
            eq = hcd.Equilibrium("bench", 1.0, int(edges), hcd.SolverLP.SOLVER_LP_QPOASES)
            algo = hcd.EquilibriumAlgorithm.EQUILIBRIUM_ALGORITHM_PP

            def run(eq=eq, algo=algo, P=P, N=N, mu=mu):
                if not eq.setNewContacts(P, N, mu, algo):
                    raise RuntimeError("hpp setNewContacts failed")

            budget = 0.4 if edges <= 16 else 1.0
            sec = median_seconds(run, budget=budget, min_reps=3 if edges > 16 else 5)
            H, h = eq.getPolytopeInequalities()
            row[str(edges)] = {"seconds": sec, "vertices": polygon_of(np.asarray(H), np.asarray(h))}
        out.append(row)
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
