"""Terrains: height, normal and friction at any (x, y), built from a spec string.

``base`` (the ``Terrain`` interface, ``FrictionMap``), ``analytic`` (flat, slope, stairs, gaps,
stones), ``maps`` (rough, heightmap), ``spec`` (the registry of kinds, the parser, ``GRAMMAR``).
"""

from planner.terrain.analytic import Flat, Gaps, Slope, Stairs, Stones
from planner.terrain.base import MAX_COORDINATE, MAX_FRICTION, FrictionMap, Option, Terrain
from planner.terrain.maps import Heightmap, Rough
from planner.terrain.spec import GRAMMAR, KINDS, terrain_from_spec

__all__ = [
    "GRAMMAR",
    "KINDS",
    "MAX_COORDINATE",
    "MAX_FRICTION",
    "Flat",
    "FrictionMap",
    "Gaps",
    "Heightmap",
    "Option",
    "Rough",
    "Slope",
    "Stairs",
    "Stones",
    "Terrain",
    "terrain_from_spec",
]
