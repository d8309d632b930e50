"""crawlstance.robots: quadruped models from example-robot-data through Pinocchio.

Kinematics and inertia only (no meshes): ``robots.load(name)`` builds the model from the URDF
and SRDF in a few milliseconds and caches it. Knows no stability and no planner.
"""

from robots.catalog import KNOWN, LEGS, SPECS, WITH_ARMS, RobotSpec
from robots.ik import IKResult, LegChain
from robots.model import Robot, load, model_files

__all__ = [
    "KNOWN",
    "LEGS",
    "SPECS",
    "WITH_ARMS",
    "IKResult",
    "LegChain",
    "Robot",
    "RobotSpec",
    "load",
    "model_files",
]
