"""Terrains built from a dictionary (the ``terrain`` table of problem and scenario files).

Each kind's keys are its constructor's parameters (:mod:`vhwalkgen.io.mapping` reads them from the
signature, with their defaults); ``kind`` chooses the constructor.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vhwalkgen.mapping import Table, Tagged, register
from vhwalkgen.terrain.base import Terrain
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.heightmap import HeightmapTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain
from vhwalkgen.terrain.sinusoid2d import Sine2DTerrain
from vhwalkgen.terrain.slope import SlopeTerrain
from vhwalkgen.terrain.stairs import StairsTerrain

__all__ = ["terrain_from_dict", "TERRAIN_KEYS", "TERRAINS"]


def _stairs(
    edges: tuple[float, ...], levels: tuple[float, ...], transition: float = 0.05, base: float = 0.0
) -> Terrain:
    """Stairs in a file: ``edges`` and ``levels`` are required there."""
    return StairsTerrain(edges, levels, transition, base)


def _heightmap(
    file: str | tuple[tuple[float, ...], ...],
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
    scale: float = 1.0,
) -> Terrain:
    """A heightmap in a file: ``file`` is a path (``.npy`` or an image) or the rows of heights inline."""
    if isinstance(file, str):
        return HeightmapTerrain.from_file(file, resolution, origin, scale)
    return HeightmapTerrain(np.array(file, dtype=float), resolution, origin)


#: The file's terrain table: ``kind`` names the constructor, the other keys are its parameters.
TERRAINS = Tagged(
    {
        cls.kind: Table(build)
        for cls, build in (
            (FlatTerrain, FlatTerrain),
            (SineTerrain, SineTerrain),
            (SlopeTerrain, SlopeTerrain),
            (Sine2DTerrain, Sine2DTerrain),
            (StairsTerrain, _stairs),
            (HeightmapTerrain, _heightmap),
        )
    }
)
register(Terrain, TERRAINS)

#: The keys of every terrain kind's table besides ``kind`` (what :func:`terrain_from_dict` accepts).
TERRAIN_KEYS: dict[str, tuple[str, ...]] = {kind: tuple(t.layout) for kind, t in TERRAINS.tables.items()}


def terrain_from_dict(spec: Any, field: str = "terrain") -> Terrain:
    """Build a terrain from ``{"kind": "flat", "height": h}``, ``{"kind": "sine", ...}``, ...

    Raises:
        ConfigError: Unknown kind, unknown or invalid parameters, named inside ``field``.
    """
    terrain: Terrain = TERRAINS.decode(spec, field)
    return terrain
