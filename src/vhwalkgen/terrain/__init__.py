"""Terrains the feet stand on: a height and its gradient at any (x, y)."""

from vhwalkgen.terrain.base import Terrain
from vhwalkgen.terrain.factory import terrain_from_dict
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.heightmap import HeightmapTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain
from vhwalkgen.terrain.sinusoid2d import Sine2DTerrain
from vhwalkgen.terrain.slope import SlopeTerrain
from vhwalkgen.terrain.stairs import StairsTerrain

__all__ = [
    "Terrain",
    "FlatTerrain",
    "SineTerrain",
    "Sine2DTerrain",
    "SlopeTerrain",
    "StairsTerrain",
    "HeightmapTerrain",
    "terrain_from_dict",
]
