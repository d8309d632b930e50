"""crawlstance.stability: feasible center-of-mass regions of frictional contacts.

Static-equilibrium geometry after Or & Rimon. Knows no robot and no terrain; imports in about the
time numpy takes (solvers load on first use). Frame: world, z up; units: SI; forces inside this
package are scaled by the robot's weight unless a function says newtons.
"""

from stability.batch import BatchRegions, feasible_regions
from stability.contact import Contact, as_contacts
from stability.critical import CriticalCurves, critical_curves
from stability.equilibrium import GRAVITY
from stability.errors import CrawlstanceError, InputError, OutOfRangeError
from stability.feasibility import ForceWitness, force_witness, is_feasible
from stability.feasible_region import (
    EXACT_ALGORITHMS,
    METHODS,
    feasible_region,
    gravito_inertial_region,
)
from stability.force_limits import ForceLimits
from stability.gravito_inertial import GravitoInertialRegion
from stability.region import FeasibleRegion
from stability.stance import load_stance

__all__ = [
    "EXACT_ALGORITHMS",
    "GRAVITY",
    "METHODS",
    "BatchRegions",
    "Contact",
    "CrawlstanceError",
    "CriticalCurves",
    "FeasibleRegion",
    "ForceLimits",
    "ForceWitness",
    "GravitoInertialRegion",
    "InputError",
    "OutOfRangeError",
    "as_contacts",
    "critical_curves",
    "feasible_region",
    "feasible_regions",
    "force_witness",
    "gravito_inertial_region",
    "is_feasible",
    "load_stance",
]
