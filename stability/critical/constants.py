"""Every constant the paper's exact method uses, shared by the numpy reference and the compiled
kernels (``stability/_numba/critical_*.py``).

numba freezes module globals into the compiled code, so the kernels import their constants
from here and from nowhere else in this package: editing the numpy reference (``dual.py``,
``newton.py``, ``refine.py``, ``region.py`` ...) keeps numba's on-disk cache, while editing
this file drops it (it is listed in ``stability._numba.cache.KERNEL_SOURCES``). numpy only.
"""

from __future__ import annotations

import numpy as np

#: ``FeasibleRegion.method`` of a region certified by this method.
METHOD = "exact-critical"
#: Largest accepted equilibrium residual of a returned vertex (weight-scaled forces).
RESIDUAL_TOL = 1e-9
#: Largest accepted cone residual (``parametrization.cone_residual``) of a returned vertex.
CONE_TOL = 1e-9
#: The other two contacts of each contact ``i`` (row ``i``).
OTHERS = np.array([[1, 2], [0, 2], [0, 1]])
#: Newton step lengths tried in order (backtracking and the fraction-to-the-apex rule).
ALPHAS = np.array([1.0, 0.5, 0.25, 0.1, 0.03, 0.01])
#: Newton iterations per solve.
NEWTON_ITERS = 30
#: Bisection steps of the ``a_i = 0`` duals.
VERTEX_DUAL_ITERS = 36
#: Compiled ``a_i = 0`` duals whose minimum lies beyond the bisection's interval (a dual ray,
#: as for a region that is one point): doublings of ``y4`` past its end (up to 4096 times it).
RAY_DOUBLINGS = 12
#: Angle-chart grid of the seeds: ``SEED_GRID x SEED_GRID`` per solved contact and root.
SEED_GRID = 8
#: The compiled pipeline's grid (``_numba.critical_pipeline``; ``SEED_GRID`` when it finds
#: fewer than three seeds and the grids differ). 6 x 6 costs about half as much, but on 3,000
#: stances with cones up to 97 % of the upward limit it gave 16 regions to the conic method at
#: 1e-4 m where 8 x 8 gives 7 (docs/critical.md).
SEED_GRID_COMPILED = 8
#: Continuation: at most this many Newton solves per direction, steps down to this (radians).
CONTINUATION_STEPS = 24
CONTINUATION_MIN_STEP = 1e-7
#: Compiled continuation: Newton iterations a step (a converging step takes at most 18 on the
#: bench's stances, most 3 to 8; a step that needs more is halved).
CONTINUATION_ITERS = 14
#: Compiled continuation: none for a direction whose closed-form dual bound is within this
#: fraction of the refinement target of its best verified point (it costs the certificate
#: nothing; 1e-3 made regions stall at 1e-6 m: a skipped direction leaves no converged
#: neighbour to warm-start the next rounds).
CONTINUATION_SKIP = 1e-6
#: A chord normal this close (fraction of the interval) to an end is not used as a new direction.
CHORD_MARGIN = 0.001
#: Refinement stops when every interval's bound is below this fraction of the tolerance: the
#: whole tolerance (the certificate's bound is the largest interval bound, the same numbers;
#: 0.9 certified regions to 0.84 of the tolerance in the median, for about 3 % more work).
TARGET_FRACTION = 1.0
#: Relative rounding margin added to every dual bound (of the stance scale and of the value).
BOUND_MARGIN = 1e-13

__all__ = [
    "ALPHAS",
    "BOUND_MARGIN",
    "CHORD_MARGIN",
    "CONE_TOL",
    "CONTINUATION_ITERS",
    "CONTINUATION_MIN_STEP",
    "CONTINUATION_SKIP",
    "CONTINUATION_STEPS",
    "METHOD",
    "NEWTON_ITERS",
    "OTHERS",
    "RAY_DOUBLINGS",
    "RESIDUAL_TOL",
    "SEED_GRID",
    "SEED_GRID_COMPILED",
    "TARGET_FRACTION",
    "VERTEX_DUAL_ITERS",
]
