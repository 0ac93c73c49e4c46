"""Terrains the feet stand on: a height and its gradient at any (x, y)."""

from vhwalkgen.terrain.base import Terrain, terrain_from_dict
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain

__all__ = ["Terrain", "FlatTerrain", "SineTerrain", "terrain_from_dict"]
