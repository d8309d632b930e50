"""Terrains: height, normal and friction at any (x, y), built from a spec string.

``base`` (the ``Terrain`` interface, ``FrictionMap``), ``analytic`` (flat, slope, stairs, gaps,
stones), ``maps`` (rough, heightmap), ``spec`` (the registry of kinds, the parser,
``GRAMMAR``); ``packed`` and ``height_kernels``: compiled point queries of the closed-form and
rough kinds.
"""

from planner.terrain.analytic import Flat, Gaps, Slope, Stairs, Stones
from planner.terrain.base import (
    LAYERS,
    MAX_COORDINATE,
    MAX_FRICTION,
    PENALTY_SIGMA,
    Block,
    FrictionMap,
    Keepout,
    Option,
    Terrain,
    UnsteppableError,
)
from planner.terrain.maps import Heightmap, Rough
from planner.terrain.spec import GRAMMAR, KINDS, terrain_from_spec

__all__ = [
    "GRAMMAR",
    "KINDS",
    "LAYERS",
    "MAX_COORDINATE",
    "MAX_FRICTION",
    "PENALTY_SIGMA",
    "Block",
    "Flat",
    "FrictionMap",
    "Gaps",
    "Heightmap",
    "Keepout",
    "Option",
    "Rough",
    "Slope",
    "Stairs",
    "Stones",
    "Terrain",
    "UnsteppableError",
    "terrain_from_spec",
]
