"""``force_witness``: contact forces that hold the robot still with its CoM above a point.

The forces are the equilibrium that maximises the smallest Euclidean distance of a force from
its cone boundary (the max-margin problem of ``max_margin.py``: a second-order cone program for
true cones, a linear program for pyramids, solved by clarabel). World frame; forces are
weight-scaled (the weight is 1) unless a mass in kilograms is given, then newtons with
``stability.GRAVITY``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from stability.contact import Contact, FloatArray
from stability.equilibrium import GRAVITY, equilibrium_residual, gravity_wrench, wrench_matrix
from stability.feasibility.conic import solve_at
from stability.feasibility.inputs import validated_query
from stability.feasibility.margins import exact_cone_margins, pyramid_margins
from stability.force_limits import has_limits
from stability.io import real
from stability.ranges import in_range

WITNESS_TOLERANCE = 1e-10  #: clarabel tolerance of the force-witness problem


@dataclass(frozen=True)
class ForceWitness:
    """Contact forces holding a CoM still.

    Attributes:
        forces: (k, 3) world frame, newtons when a mass was given, else weight-scaled.
        cone_margins: (k,) Euclidean distance of each force from its cone's boundary, same units
            as ``forces`` (>= 0: inside). For ``method="polyhedral"`` the distance to the
            inscribed pyramid's boundary.
        residual: max-abs residual of the six equilibrium equations (1) for the weight-scaled
            forces (dimensionless for forces, metres for torques).
        com_xy: (2,) the CoM the forces hold, metres.
        newtons: whether ``forces`` are in newtons.
        method: ``"exact"`` or ``"polyhedral"``.
        limit_margins: (k,) per contact the smallest distance ``(b - A f) / |A_row|`` of its
            force from its force limits' hyperplanes (>= 0: the limits hold), units of
            ``forces``; ``inf`` for a contact without limits; None when no contact has any.
    """

    forces: FloatArray
    cone_margins: FloatArray
    residual: float
    com_xy: FloatArray
    newtons: bool
    method: str = "exact"
    limit_margins: FloatArray | None = None

    @property
    def min_margin(self) -> float:
        """The smallest cone margin (units of ``forces``)."""
        return float(np.min(self.cone_margins))

    def to_dict(self) -> dict[str, Any]:
        return {
            "forces": self.forces.tolist(),
            "cone_margins": self.cone_margins.tolist(),
            "residual": self.residual,
            "com": self.com_xy.tolist(),
            "units": "N" if self.newtons else "weight",
            "method": self.method,
            **(
                {}
                if self.limit_margins is None
                else {"limit_margins": [float(v) for v in self.limit_margins]}
            ),
        }


def force_witness(
    contacts: Iterable[Contact | dict[str, Any] | Sequence[Any]],
    com_xy: ArrayLike,
    mass: float | None = None,
    method: str = "exact",
    edges: int = 8,
) -> ForceWitness | None:
    """Contact forces (world frame) that hold the CoM above ``com_xy``, or None if none exist.

    The forces maximise the smallest Euclidean distance of any force from its friction cone's
    boundary (``method="exact"``: true cones, an SOCP; ``"polyhedral"``: the inscribed pyramids,
    an LP), i.e. the equilibrium farthest from slipping. ``mass`` in kg gives newtons
    (``GRAVITY`` m/s^2); without it forces are weight-scaled. Contacts with ``force_limits``
    need ``mass``; the forces then also satisfy ``A f <= b`` (the margin maximised is the
    smaller of the cone margin and the distance from every limit's hyperplane).
    """
    cs, xy, n = validated_query(contacts, com_xy, method, edges, mass)
    m = None if mass is None else real(mass, "mass", positive=True)
    kind = "pyramid" if method == "polyhedral" else "exact"
    x = solve_at(cs, xy, kind, n, WITNESS_TOLERANCE)
    if x is None or x[-1] < -1e-9:
        return None
    # Remove the solver's residual on all six equations (minimum-norm correction), posed in the
    # normalised frame of the solve (ranges.py; the forces are the same in both frames).
    ncs, norm = in_range(cs)
    Gm = wrench_matrix(np.array([c.position for c in ncs], dtype=float))
    w = gravity_wrench(norm.to_normalised(xy))
    fv = x[:-1]
    fv = fv + np.linalg.lstsq(Gm, w - Gm @ fv, rcond=None)[0]
    f = fv.reshape(-1, 3)
    margins = pyramid_margins(cs, f, n) if method == "polyhedral" else exact_cone_margins(cs, f)
    residual = equilibrium_residual(cs, f, xy)
    scale = 1.0 if m is None else m * GRAVITY
    lm = None
    if has_limits(cs):
        lm = np.full(len(cs), np.inf)
        for i, c in enumerate(cs):
            if c.force_limits is not None:
                fl = c.force_limits  # weight-scaled (validated_query)
                lm[i] = float(np.min((fl.b - fl.A @ f[i]) / np.linalg.norm(fl.A, axis=1)))
        lm = lm * scale
    return ForceWitness(f * scale, margins * scale, residual, xy, m is not None, method, lm)


__all__ = ["WITNESS_TOLERANCE", "ForceWitness", "force_witness"]
