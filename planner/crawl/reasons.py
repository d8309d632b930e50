"""Failure records (``planner.crawl.state.Failure``) from what each part of a step reports.

The swing, the motion and the body-pose QP say why they failed in words with numbers; this
module reads the number that says how far from passing each one was, so that a stuck step's
reason can name the attempt closest to passing. Metres unless stated.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

from planner.crawl.state import Failure

_NUM = r"(-?\d+(?:\.\d+)?(?:e-?\d+)?)"


def swing_failure(leg: str, foothold: tuple[float, float], text: str) -> Failure:
    """A failed swing trajectory ("the foot passes G m above the terrain ... needs N m")."""
    m = re.search(rf"passes {_NUM} m above.*needs {_NUM} m", text)
    if m:
        gap, need = float(m.group(1)), float(m.group(2))
        detail = f"swing clearance {gap:.3f} < {need:.3f} m"
        return Failure(leg, "swing clearance", detail, need - gap, foothold, text=text)
    return Failure(leg, "swing clearance", _first_clause(text), math.inf, foothold, text=text)


def motion_failure(leg: str, foothold: tuple[float, float], text: str, margin: float) -> Failure:
    """A failed swing or body-shift motion (a foot that cannot follow, joint limits, the CoM
    leaving the 4-foot safe set)."""
    m = re.search(rf"margin {_NUM} m", text)
    if m and "safe set" in text:
        v = float(m.group(1))
        detail = f"shift CoM margin {v:.3f} < {margin:.3f} m"
        return Failure(
            leg, "body shift leaves the safe set", detail, margin - v, foothold, text=text
        )
    first = text.split(";")[0]
    m = re.search(rf" hits .* is {_NUM} mm inside", first)
    if m:  # the leg met the terrain (what a raised swing met after that comes later)
        v = float(m.group(1)) * 1e-3
        return Failure(leg, "swing: leg collision", f"leg collision by {v * 1000:.1f} mm", v,
                       foothold, text=text)  # fmt: skip
    m = re.search(rf"by {_NUM} (mm|rad)", text) or re.search(rf"error {_NUM} (mm)", text)
    kind = "joint limits" if "joint" in text else "foot unreachable"
    if m:
        v = float(m.group(1)) * (1e-3 if m.group(2) == "mm" else 1.0)
        unit = "rad" if m.group(2) == "rad" else "m"
        detail = f"{kind} by {v:.3f} {unit}"
        return Failure(leg, f"{'swing' if 'swing' in text else 'shift'}: {kind}", detail, v,
                       foothold, text=text)  # fmt: skip
    return Failure(leg, kind, _first_clause(text), math.inf, foothold, text=text)


def pose_failure(
    leg: str,
    foothold: tuple[float, float],
    violations: Mapping[str, float],
    message: str,
    margin: float,
) -> Failure:
    """A body-pose QP left with violations (name -> amount: m, or rad for joint limits)."""
    text = f"body pose QP: {message}"
    if not violations:
        return Failure(leg, "body pose QP failed", _first_clause(message), math.inf, foothold,
                       text=text)  # fmt: skip
    name, v = max(violations.items(), key=lambda kv: kv[1])
    if name.startswith("CoM outside the shrunk region at "):
        where = name.removeprefix("CoM outside the shrunk region at ")
        detail = f"CoM margin at {where} {margin - v:.3f} < {margin:.3f} m"
    elif name.startswith("joint limits"):
        detail = f"{name} exceeded by {v:.3f} rad"
    else:
        detail = f"{name} by {v * 1000:.1f} mm"
    return Failure(leg, "body pose QP infeasible", detail, float(v), foothold, text=text)


def _first_clause(text: str) -> str:
    head = text.split(";")[0]
    return head if len(head) <= 120 else head[:117] + "..."
