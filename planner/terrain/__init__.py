"""Terrains: height, normal and friction at any (x, y), built from a spec string."""

from planner.terrain.base import *  # noqa: F403
from planner.terrain.base import FrictionMap, Terrain, terrain_from_spec
from planner.terrain.maps import Heightmap, Rough

__all__ = ["FrictionMap", "Heightmap", "Rough", "Terrain", "terrain_from_spec"]
