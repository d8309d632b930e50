"""MuJoCo physics checks: does a rigid body on frictional point contacts stand still
(``planner.sim.stance_check``); ``mujoco`` is imported only when a check runs."""

from planner.sim.stance_check import (
    PhysicsResult,
    com_fall_distance,
    find_fall_threshold,
    stance_stands,
)

__all__ = ["PhysicsResult", "com_fall_distance", "find_fall_threshold", "stance_stands"]
