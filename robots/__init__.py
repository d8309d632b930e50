"""crawlstance.robots: quadruped models through Pinocchio, from example-robot-data by name or
from any URDF with a short robot description file.

Kinematics and inertia (meshes only for the link capsules, ``robots.robot_capsules``, read on
first use): ``robots.load(name)`` builds the model in a few
milliseconds and caches it; ``robots.load("path/to/robot.toml")`` (or
``robots.from_description``) does the same for a described robot. Knows no stability and no
planner.
"""

from robots.catalog import KNOWN, SPECS, WITH_ARMS, RobotSpec
from robots.collision import Capsule, RobotCapsules, robot_capsules
from robots.described import from_description
from robots.description import RobotDescription, read_description
from robots.errors import RobotError, RobotWarning
from robots.force_polytope import LegForceLimits, force_limits, leg_force_limits
from robots.ik import IKResult, LegChain
from robots.legs import LEGS
from robots.loading import ModelFiles, clear_cache, load, model_files
from robots.model import Robot, RobotParts
from robots.payload import Payload, format_payload, parse_payload

__all__ = [
    "KNOWN",
    "LEGS",
    "SPECS",
    "WITH_ARMS",
    "Capsule",
    "IKResult",
    "LegChain",
    "LegForceLimits",
    "ModelFiles",
    "Payload",
    "Robot",
    "RobotCapsules",
    "RobotDescription",
    "RobotError",
    "RobotParts",
    "RobotSpec",
    "RobotWarning",
    "clear_cache",
    "force_limits",
    "format_payload",
    "from_description",
    "leg_force_limits",
    "load",
    "model_files",
    "parse_payload",
    "read_description",
    "robot_capsules",
]
