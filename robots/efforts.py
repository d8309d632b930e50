"""The joints' torque limits (N m): the documented value where the URDF's is a placeholder.

One rule for every user (force polytopes, the MuJoCo model, the whole-body controller): a
joint's limit is, in this order, the catalog's documented value (``RobotSpec.efforts``: for
example Solo's 2.7 N m) or a description file's ``[limits]`` effort, else the URDF's when it is
a real number (finite, positive, below ``robots.urdf.PLACEHOLDER_EFFORT``); a joint with
neither has no known limit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.catalog import RobotSpec
from robots.errors import RobotError
from robots.urdf import PLACEHOLDER_EFFORT

__all__ = ["joint_efforts", "missing_efforts"]

FloatArray = NDArray[np.float64]


def joint_efforts(spec: RobotSpec, model: Any) -> FloatArray:
    """Torque limit (N m) of every actuated joint, in Pinocchio's v order (shape (nv - 6,),
    one entry a joint: every joint after the free flyer is 1-dof); NaN where none is known."""
    urdf = np.asarray(model.effortLimit, dtype=float)
    out = np.full(int(model.nv) - 6, math.nan)
    for jid in range(2, int(model.njoints)):
        name = str(model.names[jid])
        iv = int(model.joints[jid].idx_v)
        if name in spec.efforts:
            out[iv - 6] = spec.efforts[name]
        elif math.isfinite(urdf[iv]) and 0.0 < urdf[iv] < PLACEHOLDER_EFFORT:
            out[iv - 6] = urdf[iv]
    return out


def missing_efforts(robot_name: str, names: list[str], efforts: FloatArray) -> None:
    """``RobotError`` naming the joints of ``names`` whose entry of ``efforts`` is NaN."""
    bad = [n for n, e in zip(names, efforts.tolist(), strict=True) if math.isnan(e)]
    if bad:
        raise RobotError(
            f"{robot_name}: no torque limit known for joints {', '.join(bad)} (the URDF's are "
            f"placeholders or missing: >= {PLACEHOLDER_EFFORT:g} N m, 0 or absent); set them in "
            "the robot description's [limits] (joint = [lower, upper, effort]) or in "
            "robots.catalog"
        )
