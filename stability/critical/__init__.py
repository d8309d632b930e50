"""The paper's exact method for three contacts (critical curves, Sections III and IV).

Modules, one concept each: ``constants`` (every constant the compiled kernels compile in),
``assumptions`` (``supports``: when the method applies), ``parametrization`` (the force charts of
docs/math.md §5), ``dual`` (dual bounds and the closed-form candidates), ``newton`` (Newton on the
critical-curve conditions), ``certify`` (the proven Hausdorff bound), ``refine`` (adaptive
directions), ``region`` (the public region and the numpy reference) and ``curves`` (the critical
curves themselves, a study tool). The compiled pipeline is in ``stability/_numba/critical_*.py``.
"""

from stability.critical.assumptions import supports, supports_validated
from stability.critical.curves import CriticalCurves, CurvePiece, critical_curves
from stability.critical.region import (
    METHOD,
    closed_form_region,
    critical_region,
    critical_region_validated,
)

__all__ = [
    "METHOD",
    "CriticalCurves",
    "CurvePiece",
    "closed_form_region",
    "critical_curves",
    "critical_region",
    "critical_region_validated",
    "supports",
    "supports_validated",
]
