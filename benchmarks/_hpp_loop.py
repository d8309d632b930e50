"""hpp-centroidal-dynamics' loop over many stances, run by bench_batch.py in a subprocess whose
LD_LIBRARY_PATH points at the wheel's cmeel.prefix/lib (the wheel sets no library path).

Reads ``{"stances": [[{"position", "normal", "mu"}, ...], ...], "edges": 8}`` on stdin, calls
``setNewContacts`` with the polytope projection algorithm (PP, cdd inside) once per stance (one
``Equilibrium`` object reused, as a loop over stances would), and prints the CPU seconds
(``time.process_time``) and wall seconds of the whole loop and how many calls succeeded.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def main() -> None:
    import hpp_centroidal_dynamics as hcd

    job = json.load(sys.stdin)
    arrays = [
        (
            np.array([c["position"] for c in s], dtype=float),
            np.array([c["normal"] for c in s], dtype=float),
            float(s[0]["mu"]),  # hpp takes one friction coefficient for all contacts
        )
        for s in job["stances"]
    ]
    eq = hcd.Equilibrium("bench", 1.0, int(job["edges"]), hcd.SolverLP.SOLVER_LP_QPOASES)
    algo = hcd.EquilibriumAlgorithm.EQUILIBRIUM_ALGORITHM_PP
    eq.setNewContacts(*arrays[0], algo)  # warm-up
    ok = 0
    c0, w0 = time.process_time(), time.perf_counter()
    for P, N, mu in arrays:
        ok += bool(eq.setNewContacts(P, N, mu, algo))
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    json.dump({"cpu": cpu, "wall": wall, "ok": ok, "n": len(arrays)}, sys.stdout)


if __name__ == "__main__":
    main()
